r"""The field's standard networks, beside the paper's four classes in :func:`make_network`.

Each is a pure function of its parameters and a seed (``numpy.random.default_rng(seed)``, drawn
in a fixed order: same seed, same network, bit for bit), in units of ``l_tri = 1``, held at its
cell's sides; what touches no held node is removed (:func:`lmpnet.readers.held_pieces`).

- ``"diluted"`` (:func:`diluted_lattice`): the triangular lattice of class I (held frame, cell,
  optional node displacement ``dl``) with every bond kept with probability ``p``: the standard
  model of rigidity percolation (central forces, springs at rest: rigid above
  ``p_c ~ 0.66``, Jacobs & Thorpe 1995; connected above ``2 sin(pi/18) ~ 0.347``).
- ``"mikado"`` (:func:`mikado`): ``n_fibres`` straight fibres of length ``L`` with uniform
  centres and orientations in a square of ``side``, cut by its sides, crosslinked at every
  crossing; each fibre is a chain of springs between its crosslinks, the points where fibres
  meet the sides are held, the free tips beyond a fibre's last crosslink are not part of the
  network and dangling ends (interior nodes of degree 1) are removed until none is left. The
  density of crossings is :math:`n^2 L^2 / \pi` per area (``n`` fibres per area; each fibre
  crosses :math:`2 n L^2 / \pi` others), the standard model of semiflexible fibre networks
  (with :meth:`~lmpnet.network.Network.with_bending` ``pairs="straight"``).
- ``"delaunay"`` (:func:`delaunay`): the Delaunay triangulation (scipy, Qhull) of ``n_nodes``
  uniform points in a square, held in a layer at its sides: fully triangulated,
  ``E = 3N - 3 - h`` (``h`` hull nodes), mean degree -> 6.
- ``"voronoi"`` (:func:`voronoi`): the Voronoi diagram (scipy) of ``n_cells`` uniform points in a
  square, cut at its sides (the points mirrored across each side close every cell on the
  wall); the nodes are the Voronoi vertices, degree 3 inside, and the points where cell walls
  meet the square's sides, held: a foam-like network (``V - E + n_cells = 1``, Euler, with ``V``
  the interior vertices and ``E`` the walls).
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import Delaunay, Voronoi

from lmpnet.checks import check_number, check_seed
from lmpnet.generate.plane import _lattice_cell, triangular_lattice
from lmpnet.generate.steps import hold_at
from lmpnet.network import Network
from lmpnet.readers import held_pieces

__all__ = ["MODELS", "crossings", "delaunay", "diluted_lattice", "fibres", "mikado", "voronoi"]


def _held_network(positions, edges, held, held_positions=None, **fields) -> Network:
    """The network of what is joined to a held node (nodes renumbered in order);
    ``held_positions``: one row per held node of ``held``, or None."""
    keep, _ = held_pieces(len(positions), edges, held)
    index = np.full(len(positions), -1)
    index[keep] = np.arange(int(keep.sum()))
    kept = keep[edges[:, 0]]
    if held_positions is not None:
        held_positions = held_positions[keep[held]]
    return Network(positions[keep], index[edges[kept]], held[keep],
                   held_positions=held_positions, **fields)  # fmt: skip


def diluted_lattice(
    seed: int,
    nx: int = 50,
    ny: int = 58,
    p: float = 0.8,
    dl: float = 0.0,
    boundary_at: str = "lattice",
) -> Network:
    """The bond-diluted triangular lattice: class I's lattice, each bond kept with probability
    ``p`` (one uniform draw per bond, after class I's node displacements in ``[-dl, dl]^2``),
    pieces that touch no held node removed. With ``dl > 0`` the boundary is held as class I's
    (``boundary_at``: at its lattice sites, or ``"perturbed"``)."""
    seed = check_seed(seed)
    check_number("p", p, lo=0.0, hi=1.0, lo_open=True)
    check_number("dl", dl, lo=0.0)
    lattice, edges, held = triangular_lattice(nx, ny)
    rng = np.random.default_rng(seed)
    positions = lattice + rng.uniform(-dl, dl, size=lattice.shape)
    kept = rng.random(len(edges)) < p
    params = {"nx": nx, "ny": ny, "p": float(p), "dl": float(dl), "boundary_at": boundary_at}
    return _held_network(positions, edges[kept], held, hold_at(lattice, held, boundary_at),
                         cell=_lattice_cell(nx, ny), kind="diluted", params=params,
                         seed=seed)  # fmt: skip


def fibres(rng: np.random.Generator, n_fibres: int, length: float, side: float) -> np.ndarray:
    """``(F,)`` shapely LineStrings: ``n_fibres`` of ``length`` with centres uniform in the
    square ``[0, side]^2`` and angles uniform in ``[0, pi)``, cut by the square's sides."""
    centres = rng.uniform(0.0, side, size=(n_fibres, 2))
    angle = rng.uniform(0.0, np.pi, size=n_fibres)
    half = 0.5 * length * np.column_stack([np.cos(angle), np.sin(angle)])
    lines = shapely.linestrings(np.stack([centres - half, centres + half], axis=1))
    return shapely.clip_by_rect(lines, 0.0, 0.0, side, side)


def crossings(lines: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every crossing of straight segments: ``pairs (C, 2)`` (``i < j``), ``points (C, 2)`` and
    ``t (C, 2)``, the distance of the crossing from each segment's start (shapely's STRtree
    finds the pairs, ``intersection`` and ``line_locate_point`` the rest)."""
    tree = shapely.STRtree(lines)
    pairs = tree.query(lines, predicate="intersects").T
    pairs = pairs[pairs[:, 0] < pairs[:, 1]]
    points = shapely.intersection(lines[pairs[:, 0]], lines[pairs[:, 1]])
    single = shapely.get_type_id(points) == 0  # Point; collinear overlaps have measure zero
    pairs, points = pairs[single], points[single]
    t = np.column_stack([shapely.line_locate_point(lines[pairs[:, c]], points) for c in (0, 1)])
    return pairs, shapely.get_coordinates(points), t


def mikado(
    seed: int, n_fibres: int = 500, length: float = 4.0, side: float = 20.0
) -> Network:
    """The Mikado network (module docstring): ``n_fibres`` fibres of ``length`` in a square of
    ``side``, crosslinked at every crossing, held where they meet the sides.

    Default density ``n L^2 = 20`` (``n = n_fibres / side^2``): about 3200 crosslinks.
    """
    seed = check_seed(seed)
    check_number("n_fibres", n_fibres, lo=2, integer=True)
    check_number("side", side, lo=0.0, lo_open=True)
    check_number("length", length, lo=0.0, hi=side, lo_open=True)
    lines = fibres(np.random.default_rng(seed), n_fibres, length, side)
    pairs, points, t = crossings(lines)
    ends = shapely.get_coordinates(shapely.boundary(lines), return_index=True)
    coords, fibre = ends
    on_wall = np.minimum(coords, side - coords).min(axis=1) <= 1e-9 * side
    coords, fibre = coords[on_wall], fibre[on_wall]
    wall_t = shapely.line_locate_point(lines[fibre], shapely.points(coords))
    # Nodes: the crossings, then the wall points. Incidences (fibre, distance along it, node).
    n_cross = len(points)
    crossing = np.arange(n_cross)
    node = np.concatenate([crossing, crossing, n_cross + np.arange(len(coords))])
    along = np.concatenate([t[:, 0], t[:, 1], wall_t])
    which = np.concatenate([pairs[:, 0], pairs[:, 1], fibre])
    order = np.lexsort((along, which))
    node, which = node[order], which[order]
    chained = which[1:] == which[:-1]  # consecutive nodes along one fibre
    edges = np.column_stack([node[:-1][chained], node[1:][chained]])
    positions = np.concatenate([points, coords])
    held = np.arange(len(positions)) >= n_cross
    edges = _prune_dangling(len(positions), edges, held)
    return _held_network(positions, edges, held, cell=(0.0, 0.0, float(side), float(side)),
                         kind="mikado", params={"n_fibres": n_fibres, "length": float(length),
                                                "side": float(side)}, seed=seed)  # fmt: skip


def _prune_dangling(n: int, edges: np.ndarray, held: np.ndarray) -> np.ndarray:
    """The edges left once interior nodes of degree 1 are removed, again and again."""
    while True:
        degree = np.bincount(edges.ravel(), minlength=n)
        dangling = (degree == 1) & ~held
        if not dangling.any():
            return edges
        edges = edges[~dangling[edges].any(axis=1)]


def delaunay(
    seed: int, n_nodes: int = 2696, side: float = 49.0, boundary_layer: float = 1.0
) -> Network:
    """The Delaunay triangulation of ``n_nodes`` uniform points in a square of ``side``; the
    nodes within ``boundary_layer`` of its sides are held (class IV's rule and density)."""
    seed = check_seed(seed)
    check_number("n_nodes", n_nodes, lo=3, integer=True)
    check_number("side", side, lo=0.0, lo_open=True)
    check_number("boundary_layer", boundary_layer, lo=0.0, hi=side / 2, lo_open=True)
    points = np.random.default_rng(seed).uniform(0.0, side, size=(n_nodes, 2))
    simplices = Delaunay(points).simplices
    edges = np.concatenate([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    held = np.minimum(points, side - points).min(axis=1) <= boundary_layer
    return _held_network(points, edges, held, cell=(0.0, 0.0, float(side), float(side)),
                         kind="delaunay", params={"n_nodes": n_nodes, "side": float(side),
                                                  "boundary_layer": float(boundary_layer)},
                         seed=seed)  # fmt: skip


def voronoi(seed: int, n_cells: int = 900, side: float = 30.0) -> Network:
    """The Voronoi network of ``n_cells`` uniform points in a square of ``side`` (module
    docstring): Voronoi vertices joined by cell walls, held where walls meet the sides."""
    seed = check_seed(seed)
    check_number("n_cells", n_cells, lo=2, integer=True)
    check_number("side", side, lo=0.0, lo_open=True)
    points = np.random.default_rng(seed).uniform(0.0, side, size=(n_cells, 2))
    mirrored = [points]
    for axis in (0, 1):
        for wall in (0.0, side):
            image = points.copy()
            image[:, axis] = 2 * wall - image[:, axis]
            mirrored.append(image)
    diagram = Voronoi(np.concatenate(mirrored))
    inner = (diagram.ridge_points < n_cells).all(axis=1)  # walls between two cells in the box
    ridges = np.array(diagram.ridge_vertices, dtype=object)[inner]
    ridges = np.array(ridges.tolist(), dtype=np.int64)
    used, edges = np.unique(ridges, return_inverse=True)
    positions = diagram.vertices[used]
    tol = 1e-9 * side
    positions = np.clip(positions, 0.0, side)  # wall points computed a round-off outside
    held = np.minimum(positions, side - positions).min(axis=1) <= tol
    return _held_network(positions, edges.reshape(-1, 2), held,
                         cell=(0.0, 0.0, float(side), float(side)), kind="voronoi",
                         params={"n_cells": n_cells, "side": float(side)}, seed=seed)  # fmt: skip


MODELS = {"diluted": diluted_lattice, "mikado": mikado, "delaunay": delaunay, "voronoi": voronoi}
"""The generator of each of the field's networks (2D), registered in
:func:`lmpnet.generate.generators` beside the paper's classes."""
