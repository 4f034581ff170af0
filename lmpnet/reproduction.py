r"""The paper's numbers, and lmpnet's measurement of one realization the way lmpnet reads them.

:data:`PAPER_TABLE` holds the paper's appendix table (linear springs, 10 realizations) and
:data:`PAPER_MODULUS_IV` its class IV modulus; :func:`realization` measures one realization as
the report ``figures/REPRODUCTION.md`` (``examples/reproduction.py``) tabulates it: the table's
statistics, every reading of the shear modulus, and optionally the samples that are ranked.

Readings of the shear modulus (:func:`realization`'s ``mu_*`` entries, all in units of ``k``):

- ``mu_virial``: :func:`lmpnet.shear.shear_modulus`, the virial stress over the cell area;
- ``mu_lw``: the same sheared states under the paper's length-weighted average;
- ``mu_tension_virial``, ``mu_tension_lw``: the part from the change of tension alone
  (:func:`lmpnet.shear.tension_modulus`, prestress removed);
- ``mu_affine_virial``, ``mu_affine_lw``: the affine modulus of the unrelaxed initial network
  (:func:`lmpnet.shear.affine_modulus`);
- ``mu0 = sqrt(3) k / 4``; the report also divides by ``sqrt(3) k / 2`` (the spring energy
  written ``k (dl)^2``, LAMMPS's ``K`` convention) and by the regular lattice's modulus under
  the same reading.

The bound on class II (:func:`line_bound`): with every lattice edge present, each edge lies on
exactly one maximal straight line of the lattice (:func:`lattice_lines`), and each such line
runs from a held ring node to a held ring node. Along a line of ``n`` edges from ``a`` to
``b``, the relaxed lengths add up to at least ``|x_b - x_a|`` (triangle inequality), whatever
the springs. Summed over the lines, ``<l1> >= (1/E) sum_lines |x_b - x_a|``, which is exactly
``l_tri`` when the ring is held at its lattice sites (``|x_b - x_a| = n l_tri``). No stiffness
law, quartic term or larger held set can bring the mean relaxed length below it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lmpnet.analysis import bond_lengths, pore_areas
from lmpnet.errors import ParameterError
from lmpnet.generate import make_network
from lmpnet.network import Network
from lmpnet.shear import affine_modulus, shear_modulus, tension_modulus

__all__ = [
    "PAPER_MODULUS_IV",
    "PAPER_TABLE",
    "SAMPLES",
    "lattice_lines",
    "line_bound",
    "realization",
]

PAPER_TABLE = {
    "I": {"n_edges": 8485, "mean_l0": 1.0423, "ratio": 0.9594, "degree": 5.85},
    "II": {"n_edges": 8485, "mean_l0": 1.0423, "ratio": 0.9485, "degree": 5.85},
    "III": {"n_edges": 6364, "mean_l0": 1.0427, "ratio": 0.8444, "degree": 4.39},
    "IV": {"n_edges": 6537, "mean_l0": 0.8436, "ratio": 0.6448, "degree": 4.85},
}
"""The paper's appendix table, linear springs, 10 realizations: edges, ``<l0> / l_tri``,
``<l1> / <l0>`` and the mean degree ``2 E / N`` of each class (II at 100 % stiffness disorder,
III at 25 % deleted)."""

PAPER_MODULUS_IV = 0.744
"""The paper's ``mu / mu0`` of the nearest-neighbour networks (class IV)."""

SAMPLES = ("lengths", "stretches", "pores")
"""The per-bond or per-pore samples :func:`realization` can return for ranking."""


def lattice_lines(network: Network) -> list[np.ndarray]:
    """The maximal straight lines of a triangular-lattice network (classes I-III), as node paths.

    Node ``r * nx + c`` of the lattice sits at ``(c + (r % 2) / 2, r sqrt(3)/2)`` (``nx`` from
    ``network.params``); every edge joins lattice neighbours, in one of three directions. The
    edges of one direction fall into paths (a node has at most two edges of one direction);
    each path is returned as its nodes in order, from one end to the other.

    Raises:
        ParameterError: not a lattice network (no ``nx``, periodic, 3D), or an edge that does
            not join lattice neighbours.
    """
    if "nx" not in network.params or network.periodic or network.dim != 2:
        raise ParameterError("lattice_lines: a 2D triangular-lattice network (classes I-III, "
                             "held at its boundary) is needed")  # fmt: skip
    nx = int(network.params["nx"])
    rows, cols = np.divmod(np.arange(network.n_nodes), nx)
    site = np.column_stack([cols + 0.5 * (rows % 2), rows.astype(float)])
    step = site[network.edges[:, 1]] - site[network.edges[:, 0]]
    step[(step[:, 1] < 0) | ((step[:, 1] == 0) & (step[:, 0] < 0))] *= -1  # one sign per line
    directions = {(1.0, 0.0): 0, (0.5, 1.0): 1, (-0.5, 1.0): 2}
    keys = [directions.get((float(a), float(b))) for a, b in step]
    if None in keys:
        b = keys.index(None)
        raise ParameterError(f"edge {b} {network.edges[b].tolist()} joins no lattice neighbours")
    keys = np.array(keys)
    lines = []
    for direction in range(3):
        edges = network.edges[keys == direction]
        n = network.n_nodes
        graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
        _, labels = connected_components(graph, directed=False)
        on = np.unique(edges)
        for label in np.unique(labels[on]):
            nodes = on[labels[on] == label]
            # Along one direction a path's nodes are ordered by their lattice position.
            order = np.lexsort((site[nodes, 0], site[nodes, 1]))
            lines.append(nodes[order])
    return lines


def line_bound(network: Network, positions: np.ndarray | None = None) -> float:
    """``(1/E) sum_lines |x_b - x_a|``: the least mean relaxed length of a lattice network whose
    every line ends at held nodes (module docstring), at ``positions`` (default: where the
    network is held, :attr:`~lmpnet.network.Network.start_positions`).

    Raises:
        ParameterError: a line does not end at held nodes on both sides (an edge was deleted:
            the bound does not apply), or see :func:`lattice_lines`.
    """
    x = network.start_positions if positions is None else network.check_positions(positions)
    total = 0.0
    for line in lattice_lines(network):
        a, b = line[0], line[-1]
        if not (network.boundary[a] and network.boundary[b]):
            raise ParameterError(f"the lattice line {a} .. {b} does not end at held nodes on both "
                                 "sides: the bound needs every lattice edge")  # fmt: skip
        total += float(np.linalg.norm(x[b] - x[a]))
    return total / network.n_edges


def realization(
    kind: str,
    seed: int,
    law: str = "harmonic",
    samples: tuple[str, ...] = (),
    params: Mapping[str, Any] | None = None,
    engine: str = "lammps",
    gamma: float = 1e-3,
) -> dict[str, Any]:
    """One realization, relaxed and sheared: the report's scalars, and the ``samples`` asked for.

    The arguments are positional in this order so that :func:`lmpnet.ensemble.map_tasks` can
    send them to worker processes as one tuple.

    Args:
        kind, seed: :func:`lmpnet.make_network`'s.
        law, engine: the spring law and engine (LAMMPS by default, as the report).
        samples: any of :data:`SAMPLES` (relaxed bond lengths / l_tri, stretches l1 / l0, pore
            areas / A0), returned as arrays under ``"samples"``.
        params: the class's generator parameters (default: the paper's).
        gamma: the shear modulus's strain step.

    Returns:
        ``n_edges``, ``mean_l0`` (``<l0> / l_tri``), ``ratio`` (``<l1> / <l0>``), ``degree``
        (``2 E / N``), ``lattice_deviation`` (``max |l1 / l_tri - 1|``), ``line_bound``
        (:func:`line_bound` over ``l_tri``, NaN where it does not apply), ``force_norm``,
        ``error_bound`` (the relaxation's), ``mu0``, the ``mu_*`` readings of the module
        docstring and ``mu_error_bound``; plain floats and ints.
    """
    unknown = sorted(set(samples) - set(SAMPLES))
    if unknown:
        raise ParameterError(f"samples {unknown}; expected a subset of {', '.join(SAMPLES)}")
    network = make_network(kind, seed=seed, **(params or {}))
    modulus = shear_modulus(network, law, engine, gamma=gamma, rigidity=False)
    relaxed = modulus.relaxed
    l0, l1, l_tri = network.l0, relaxed.bond_lengths, network.l_tri
    try:
        bound = line_bound(network) / l_tri
    except ParameterError:  # not every lattice line ends at held nodes (class III, IV)
        bound = float("nan")
    out = {
        "n_edges": network.n_edges,
        "mean_l0": float(l0.mean() / l_tri),
        "ratio": float(l1.mean() / l0.mean()),
        "degree": 2.0 * network.n_edges / network.n_nodes,
        "lattice_deviation": float(np.abs(l1 / l_tri - 1.0).max()),
        "line_bound": bound,
        "force_norm": relaxed.force_norm,
        "error_bound": relaxed.error_bound,
        "mu0": modulus.mu0,
        "mu_virial": modulus.mu,
        "mu_lw": modulus.difference("length_weighted"),
        "mu_tension_virial": tension_modulus(modulus, "virial"),
        "mu_tension_lw": tension_modulus(modulus, "length_weighted"),
        "mu_affine_virial": affine_modulus(network, law),
        "mu_affine_lw": affine_modulus(network, law, average="length_weighted"),
        "mu_error_bound": modulus.error_bound,
    }
    measured = {
        "lengths": lambda: bond_lengths(relaxed) / l_tri,
        "stretches": lambda: relaxed.stretches,
        "pores": lambda: pore_areas(relaxed),
    }
    if samples:
        out["samples"] = {name: measured[name]() for name in samples}
    return out
