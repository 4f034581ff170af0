"""The deck of everything a LAMMPS session ran, step by step (``Session.write_deck``).

A :class:`~lmpnet.engines.lammps.session.Session` records each thing it did to its instance
after the set-up as one step, a tuple whose first item is its kind:

- ``("minimize", label, text, per_bond)``: a minimization (its deck text), then its dumps
  ``LABEL.atoms`` (and ``LABEL.bonds``); its state kept by ``fix store/state`` when a later
  step returns to it or shears it;
- ``("restore", name, count)``: the atoms set back to the kept state ``name``;
- ``("shear", origin, gamma, y_c, label)``: ``x += gamma (y - y_c)`` of the kept state
  ``origin`` (a periodic cell remapped after);
- ``("read_dump", file, positions)``: a start no formula expresses, written beside the deck;
- ``("tilt", tilt)``: a periodic cell tilted (``change_box``);
- ``("cutoff", reach)``: the ghost cutoff widened for a strained start;
- ``("cut", text)``: springs turned off (:func:`lmpnet.engines.lammps.parts.cut_deck`).

:func:`session_deck` turns them into the deck that ``lmp -in`` replays bit for bit on one rank.
"""

from __future__ import annotations

from pathlib import Path

from lmpnet.engines.lammps.deck import Deck
from lmpnet.engines.lammps.placement import write_positions
from lmpnet.engines.lammps.relax_deck import (
    axes,
    output_blocks,
    restore_blocks,
    shear_blocks,
    state_coordinates,
    tilt_blocks,
)
from lmpnet.network import Network

__all__ = ["session_deck"]


def session_deck(setup: str, steps: list[tuple], network: Network, folder: Path) -> Deck:
    """The deck of the set-up text ``setup`` and ``steps`` (module docstring) of a session of
    ``network`` (its current one: the same cell, dimension and periodicity throughout); the
    starts of ``read_dump`` steps are written into ``folder``."""
    needed = {s[1] for s in steps if s[0] in ("restore", "shear") and s[1]}
    dim, periodic, kept = network.dim, network.periodic, state_coordinates(network)
    deck = Deck()
    deck.blocks.append(setup)
    if "start" in needed:
        deck.add("store_state", name="start", coordinates=kept)
    for step in steps:
        kind = step[0]
        if kind == "minimize":
            _, label, text, per_bond = step
            deck.blocks.append(text)
            output_blocks(deck, label, network, per_bond)
            if label in needed:
                deck.add("store_state", name=label, coordinates=kept)
        elif kind == "cut":
            deck.blocks.append(step[1])
        elif kind == "cutoff":
            deck.blocks.append(f"comm_modify     cutoff {step[1]!r}\n")
        elif kind == "tilt":
            tilt_blocks(deck, step[1])
        elif kind == "restore":
            restore_blocks(deck, f"from_{step[1]}_{step[2]}", step[1], dim, periodic)
        elif kind == "shear":
            _, origin, gamma, y_c, label = step
            shear_blocks(deck, label, gamma, y_c, dim, origin, periodic)
        elif kind == "read_dump":  # a periodic cell's: read as unwrapped, remapped as read
            _, name, positions = step
            write_positions(folder / name, positions, periodic)
            deck.add("read_positions", file=name, coordinates=axes("", dim))
    return deck
