"""The paper's four network classes, as pure functions of their parameters and a seed.

All lengths are in units of the lattice spacing ``l_tri = 1``. Every generator draws from
``numpy.random.default_rng(seed)`` in a fixed order, so the same seed gives the same network bit
for bit; classes II and III with seed ``s`` start from the very class I network of seed ``s``
(positions are drawn first), so disorder classes can be compared realization by realization.

- **I** (:func:`length_disorder`): triangular lattice of ``ny`` rows of ``nx`` nodes, odd rows
  offset by half a spacing, each node moved by ``(dx, dy)`` uniform in ``[-dl, dl]^2``.
- **II** (:func:`stiffness_disorder`): class I with a fraction of the edges set to ``D = 1``.
- **III** (:func:`topological_disorder`): class I with a fraction of the edges deleted, each
  only while both its nodes keep degree >= ``min_degree`` (default 3: no deletion pushes a degree
  below 3; the lattice's corners, of degree 2 and 3, keep all their edges). ``min_degree`` 1 or 2
  lets the mean degree fall below 4, the rigidity threshold (:mod:`lmpnet.rigidity`); an edge
  whose deletion would cut an interior piece off the boundary is then skipped.
- **IV** (:func:`nearest_neighbour`): uniform random nodes joined to their nearest neighbours.

Where the boundary is held (classes I-III, ``boundary_at``): every node, the boundary's
included, is perturbed to build the initial network and its ``l0``; by default
(``"lattice"``) the relaxation holds the boundary nodes at their *unperturbed* lattice sites
(:attr:`~lmpnet.network.Network.held_positions`), the paper's reading, under which class I
relaxes back to the regular lattice; ``"perturbed"`` holds them where the perturbation put them.
Class IV has no lattice: its boundary is held where it is.

``periodic=True`` (every class) builds the network in a periodic cell instead
(:class:`~lmpnet.network.Network`'s ``images``): the lattice of ``nx`` by ``ny`` nodes (``ny``
even) wraps around in both directions in a cell of ``nx`` by ``ny sqrt(3)/2``, every node has
degree 6, and only node 0 is held (it fixes the rigid translation); class IV's neighbours are
found across the cell's sides (minimum image). The random draws are the same as without it.
"""

from __future__ import annotations

import numpy as np

from lmpnet.checks import check_flag, check_number, check_seed
from lmpnet.errors import ParameterError
from lmpnet.generate.steps import (
    after_class_one,
    check_dl,
    delete_edges,
    hold_at,
    nearest_pairs,
    switch_stiffness,
)
from lmpnet.network import Network

__all__ = [
    "CLASSES",
    "length_disorder",
    "nearest_neighbour",
    "periodic_triangular_lattice",
    "stiffness_disorder",
    "topological_disorder",
    "triangular_lattice",
]

ROW_HEIGHT = np.sqrt(3.0) / 2.0


def periodic_triangular_lattice(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The periodic triangular lattice: positions ``(nx*ny, 2)``, edges ``(3 nx ny, 2)`` and
    their ``images`` ``(3 nx ny, 2)`` in the cell ``(0, 0, nx, ny sqrt(3)/2)`` (``ny`` even).

    Node ``r * nx + c`` sits where it sits in :func:`triangular_lattice`; edges run along the
    rows and between rows as there, the last column and row joined to the first across the cell.
    """
    check_number("nx", nx, lo=3, integer=True)
    check_number("ny", ny, lo=4, integer=True)
    if ny % 2:
        raise ParameterError(f"ny = {ny!r}; a periodic triangular lattice needs an even ny")
    rows, cols = np.divmod(np.arange(nx * ny), nx)
    positions = np.column_stack([cols + 0.5 * (rows % 2), rows * ROW_HEIGHT])
    # Neighbours (dc, dr) of a node in an even and in an odd row: right, and the two above.
    steps = {0: ((1, 0), (-1, 1), (0, 1)), 1: ((1, 0), (0, 1), (1, 1))}
    edges, images = [], []
    for parity, moves in steps.items():
        r, c = rows[rows % 2 == parity], cols[rows % 2 == parity]
        for dc, dr in moves:
            c2, r2 = c + dc, r + dr
            edges.append(np.column_stack([r * nx + c, (r2 % ny) * nx + c2 % nx]))
            images.append(np.column_stack([np.floor_divide(c2, nx), np.floor_divide(r2, ny)]))
    edges, images = np.concatenate(edges), np.concatenate(images)
    order = np.lexsort((edges[:, 1], edges[:, 0]))
    return positions, edges[order], images[order]


def triangular_lattice(nx: int = 50, ny: int = 58) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The regular triangular lattice: positions ``(nx*ny, 2)``, edges ``(E, 2)``, boundary mask.

    Node ``r * nx + c`` sits at ``(c + (r % 2) / 2, r * sqrt(3)/2)``. Edges: ``(ny)(nx-1)`` along
    the rows and ``(ny-1)(2 nx - 1)`` between rows (8485 in all for 50 x 58). The boundary is the
    first and last row and the first and last node of every row.
    """
    check_number("nx", nx, lo=2, integer=True)
    check_number("ny", ny, lo=2, integer=True)
    rows, cols = np.divmod(np.arange(nx * ny), nx)
    positions = np.column_stack([cols + 0.5 * (rows % 2), rows * ROW_HEIGHT])
    index = np.arange(nx * ny).reshape(ny, nx)
    along = np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()])
    # Between row r and r+1: an even row's node c touches c-1 and c above; an odd row's, c and c+1.
    even, odd = index[0:-1:2], index[1:-1:2]
    up_even, up_odd = index[1::2], index[2::2]
    between = [
        np.column_stack([even.ravel(), up_even.ravel()]),
        np.column_stack([even[:, 1:].ravel(), up_even[:, :-1].ravel()]),
        np.column_stack([odd.ravel(), up_odd.ravel()]),
        np.column_stack([odd[:, :-1].ravel(), up_odd[:, 1:].ravel()]),
    ]
    edges = np.concatenate([along, *between])
    edges = edges[np.lexsort((edges[:, 1], edges[:, 0]))]
    boundary = (rows == 0) | (rows == ny - 1) | (cols == 0) | (cols == nx - 1)
    return positions, edges, boundary


def _lattice_cell(nx: int, ny: int) -> tuple[float, float, float, float]:
    # The rectangle the boundary outlines: (nx - 1/2) x (ny - 1) sqrt(3)/2 (DESIGN.md).
    return (0.0, 0.0, nx - 0.5, (ny - 1) * ROW_HEIGHT)


def length_disorder(
    seed: int,
    nx: int = 50,
    ny: int = 58,
    dl: float = 0.35,
    periodic: bool = False,
    boundary_at: str = "lattice",
) -> Network:
    """Class I: the triangular lattice with every node moved uniformly in ``[-dl, dl]^2``.

    The boundary is held at its lattice sites (``boundary_at = "lattice"``, default) or where
    the perturbation put it (``"perturbed"``); see the module docstring.
    """
    seed = check_seed(seed)
    check_dl(dl)
    params = {"nx": nx, "ny": ny, "dl": float(dl), "boundary_at": boundary_at}
    if check_flag("periodic", periodic):
        positions, edges, images = periodic_triangular_lattice(nx, ny)
        boundary = np.arange(nx * ny) == 0
        cell, params["periodic"] = (0.0, 0.0, float(nx), ny * ROW_HEIGHT), True
    else:
        positions, edges, boundary = triangular_lattice(nx, ny)
        cell, images = _lattice_cell(nx, ny), None
    rng = np.random.default_rng(seed)
    held = hold_at(positions, boundary, boundary_at)
    positions = positions + rng.uniform(-dl, dl, size=positions.shape)
    return Network(positions, edges, boundary, cell=cell, kind="I", params=params, seed=seed,
                   images=images, held_positions=held)  # fmt: skip


def _with_rng(seed: int, nx: int, ny: int, dl: float, periodic: bool, boundary_at: str):
    base = length_disorder(seed, nx=nx, ny=ny, dl=dl, periodic=periodic, boundary_at=boundary_at)
    return base, after_class_one(base)


def stiffness_disorder(
    seed: int,
    nx: int = 50,
    ny: int = 58,
    dl: float = 0.35,
    stiffness_fraction: float = 1.0,
    periodic: bool = False,
    boundary_at: str = "lattice",
) -> Network:
    """Class II: class I with ``round(p E)`` edges (Python's round) drawn at random set to D = 1."""
    check_number("stiffness_fraction", stiffness_fraction, lo=0.0, hi=1.0)
    base, rng = _with_rng(check_seed(seed), nx, ny, dl, periodic, boundary_at)
    return switch_stiffness(base, rng, stiffness_fraction)


def topological_disorder(
    seed: int,
    nx: int = 50,
    ny: int = 58,
    dl: float = 0.35,
    delete_fraction: float = 0.25,
    min_degree: int = 3,
    periodic: bool = False,
    boundary_at: str = "lattice",
    protect_boundary: bool = False,
) -> Network:
    """Class III: class I with ``round(f E)`` edges deleted, none pushing a degree below
    ``min_degree``.

    Edges are visited in a random order; one is deleted when both its nodes have degree
    ``> min_degree`` and its deletion leaves every node connected to the boundary (the held nodes
    together count as one: a deletion may split the network into pieces so long as each piece
    touches the boundary, as :class:`~lmpnet.network.Network` requires). At the default
    ``min_degree = 3`` the connectivity rule never binds on the lattices (bit for bit the
    networks of the degree rule alone); at ``min_degree`` 1 or 2 it does, and the edges it skips
    stay in the network.

    Mean degree ``z = 2 E / N``: 5.85 for the intact 50 x 58 lattice, 4.39 at ``f = 0.25``
    (the paper's setting), 4 (Maxwell's threshold in 2D) at ``f = 0.316``. At ``min_degree = 3``
    deletion runs out near ``f = 0.46`` (``z = 3.16``, seed 0); ``min_degree`` 1 or 2 goes
    further and lets dangling ends and chains appear (degree 1 or 2 nodes are floppy).

    Args:
        seed, nx, ny, dl: as :func:`length_disorder` (the class I network the deletion starts
            from).
        delete_fraction: fraction ``f`` of the class I edges to delete, in ``[0, 1]``.
        min_degree: smallest degree a deletion may leave at either node, 1, 2 or 3 (default 3).
            ``params`` records it only when it is not the default, so the paper's networks
            keep their ``params``.
        periodic, boundary_at: as :func:`length_disorder`.
        protect_boundary: never delete an edge at a held node (default False; the paper does
            not say, and its appendix value lies between the two readings). Recorded in
            ``params`` only when True.

    Raises:
        ParameterError: a parameter out of range, or a fraction that cannot be reached (the
            message names ``min_degree`` and how many deletions the connectivity rule refused).
    """
    check_number("delete_fraction", delete_fraction, lo=0.0, hi=1.0)
    check_number("min_degree", min_degree, lo=1, hi=3, integer=True)
    protect_boundary = check_flag("protect_boundary", protect_boundary)
    base, rng = _with_rng(check_seed(seed), nx, ny, dl, periodic, boundary_at)
    return delete_edges(base, rng, delete_fraction, min_degree, default_min_degree=3,
                        protect_boundary=protect_boundary)  # fmt: skip


PAPER_NODES, PAPER_SIDE = 2696, 49.0
"""Class IV of the paper: 2696 nodes in a 49 x 49 square (its node density, 1.12 per l_tri^2)."""


def nearest_neighbour(
    seed: int,
    n_nodes: int = 2696,
    side: float | None = None,
    neighbors: int = 4,
    boundary_layer: float = 1.0,
    periodic: bool = False,
) -> Network:
    """Class IV: ``n_nodes`` uniform in a square of ``side``, each joined to its nearest neighbours.

    ``side`` defaults to the paper's node density, 2696 nodes in a 49 x 49 square:
    ``side = sqrt(n_nodes / (2696 / 49^2))`` (49 at the default ``n_nodes``), so a network of
    another size given by ``n_nodes`` alone has the paper's density, and its mean bond length
    stays near the paper's; ``params["side"]`` holds the side used.

    Mutual pairs are merged, only the largest connected component is kept (node order preserved),
    and nodes within ``boundary_layer`` of the square's edges are the boundary. ``params`` keeps
    the requested ``n_nodes``; ``Network.n_nodes`` is the size of the kept component.
    Periodic: neighbours across the square's sides count (minimum image), and only the first
    kept node is held (``boundary_layer`` is then unused).
    """
    seed = check_seed(seed)
    check_number("neighbors", neighbors, lo=1, integer=True)
    check_number("n_nodes", n_nodes, lo=neighbors + 1, integer=True)
    if side is None:
        side = PAPER_SIDE * float(np.sqrt(n_nodes / PAPER_NODES))  # the paper's node density
    check_number("side", side, lo=0.0, lo_open=True)
    check_number("boundary_layer", boundary_layer, lo=0.0, hi=side / 2, lo_open=True)
    rng = np.random.default_rng(seed)
    points = rng.uniform(0.0, side, size=(n_nodes, 2))
    periodic = check_flag("periodic", periodic)
    points, edges = nearest_pairs(points, neighbors, side if periodic else None)
    params = {"n_nodes": n_nodes, "side": float(side), "neighbors": neighbors,
              "boundary_layer": float(boundary_layer)}  # fmt: skip
    images = None
    if periodic:
        images = -np.rint((points[edges[:, 1]] - points[edges[:, 0]]) / side).astype(np.int64)
        held, params["periodic"] = np.arange(len(points)) == 0, True
    else:
        held = np.minimum(points, side - points).min(axis=1) <= boundary_layer
    return Network(points, edges, held, cell=(0.0, 0.0, float(side), float(side)), kind="IV",
                   params=params, seed=seed, images=images)  # fmt: skip


CLASSES = {
    "I": length_disorder,
    "II": stiffness_disorder,
    "III": topological_disorder,
    "IV": nearest_neighbour,
}
"""The generator of each network class."""
