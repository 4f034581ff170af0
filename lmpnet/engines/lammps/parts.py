"""A part of a session's network: which of its nodes and springs, and the deck that cuts the rest.

A loading to failure leaves, after each break, a part of the network it loads
(``Network.keep_nodes``; :func:`lmpnet.network.derivation` records of what). The session of
the whole continues with the part (:meth:`~lmpnet.engines.lammps.session.Session.narrow`):
:func:`within` finds the part's nodes and springs in the session's network, :func:`cut_deck`
turns the lost springs off (``delete_bonds GROUP multi`` turns off every bond with both atoms in
the group: :func:`batches` groups the lost springs so that no kept one is in a group).
"""

from __future__ import annotations

import numpy as np

from lmpnet.engines.lammps.deck import Deck
from lmpnet.network import Network, derivation

__all__ = ["batches", "cut_deck", "within"]


def within(part: Network, whole: Network) -> tuple[np.ndarray, np.ndarray] | None:
    """``(nodes, edges)``: the indices of ``part``'s nodes and springs in ``whole``, when
    ``part`` came from ``whole`` by ``keep_nodes`` (through any number of steps), else None
    (also for ``whole`` itself)."""
    nodes = edges = None
    network = part
    while network is not whole:
        found = derivation(network)
        if found is None:
            return None
        network, n, e = found
        nodes, edges = (n, e) if nodes is None else (n[nodes], e[edges])
    return None if nodes is None else (nodes, edges)


def cut_deck(label: str, lost: np.ndarray, kept: np.ndarray, n: int) -> str:
    """The deck text turning off the bonds ``lost`` and none of ``kept`` (``(L, 2)``, ``(K, 2)``
    atom indices of ``n`` atoms): one group and one ``delete_bonds`` per :func:`batches`."""
    deck = Deck().add("cut_bonds", label=label, count=len(lost))
    for batch in batches(lost, kept, n):
        deck.add("cut_batch", ids=tuple(int(i) + 1 for i in batch))
    return deck.text


def batches(lost: np.ndarray, kept: np.ndarray, n: int) -> list[np.ndarray]:
    """Atom groups turning off exactly the bonds ``lost`` and none of ``kept`` (``(L, 2)``,
    ``(K, 2)`` atom indices): ``delete_bonds GROUP multi`` turns off every bond with both atoms
    in the group, so a group holds the atoms of lost bonds and no kept bond. Greedy: the lost
    bonds at one end of a kept bond inside the group wait for the next group (a lost bond alone
    never holds a kept one: a network has no edge twice)."""
    batches, todo = [], np.arange(len(lost))
    while todo.size:
        batch = todo
        while len(batch) > 1:
            inside = np.zeros(n, dtype=bool)
            inside[lost[batch].ravel()] = True
            clash = inside[kept[:, 0]] & inside[kept[:, 1]]
            if not clash.any():
                break
            waits = np.zeros(n, dtype=bool)
            waits[kept[clash, 0]] = True
            stays = ~waits[lost[batch]].any(axis=1)
            stays[0] |= not stays.any()
            batch = batch[stays]
        batches.append(np.unique(lost[batch]))
        todo = np.setdiff1d(todo, batch)
    return batches
