"""The four network classes in three dimensions, as pure functions of their parameters and a seed.

The 3D analogues of :mod:`lmpnet.generate` (lengths in units of the nearest-neighbour spacing,
``l_tri = 1``; same seed, same network bit for bit; classes II and III of seed ``s`` start from
the class I network of seed ``s``):

- **I** (:func:`length_disorder`): the fcc lattice (:func:`fcc_lattice`, degree 12 inside), each
  node moved by ``(dx, dy, dz)`` uniform in ``[-dl, dl]^3``; held: the nodes on the box's faces,
  at their unperturbed fcc sites (``boundary_at = "lattice"``, default, as in 2D) or where the
  perturbation put them (``"perturbed"``).
- **II** (:func:`stiffness_disorder`): class I with a fraction of the edges at ``D = 1``.
- **III** (:func:`topological_disorder`): class I with a fraction of the edges deleted, none
  pushing a degree below ``min_degree`` (default 4) nor cutting a piece off the boundary.
- **IV** (:func:`nearest_neighbour`): uniform random nodes in a cube joined to their
  ``neighbors`` nearest (default 6), the largest connected component; held: the nodes within
  ``boundary_layer`` of the cube's faces. The defaults have about the fcc lattice's density
  (``sqrt(2)`` nodes per unit volume) and size.

Default sizes: a 16^3 grid, 2048 fcc nodes (10 800 edges) in a cube of side 10.6, about the
paper's 2900 nodes; 676 of them on the faces (held).

Pores have no 3D counterpart here (:func:`lmpnet.analysis.pore_areas` refuses 3D networks);
bending and periodic cells are 2D only.
"""

from __future__ import annotations

import numpy as np

from lmpnet.checks import check_flag, check_number, check_seed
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
    "fcc_lattice",
    "length_disorder",
    "nearest_neighbour",
    "stiffness_disorder",
    "topological_disorder",
]

SPACING = 1.0 / np.sqrt(2.0)
"""The grid spacing of :func:`fcc_lattice`: fcc sites are the grid points of even coordinate
sum, ``sqrt(2)`` grid spacings apart, so a spacing of ``1 / sqrt(2)`` makes the nearest
neighbours 1 apart (cube edge ``a = sqrt(2)``)."""

# Grid offsets to the nearest neighbours, one of each +-pair: (1,1,0), (1,-1,0), ... .
_OFFSETS = np.array([(1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1)])


def fcc_lattice(nx: int = 16, ny: int = 16, nz: int = 16):
    """The fcc lattice on an ``nx`` by ``ny`` by ``nz`` grid: positions ``(N, 3)`` (the grid points
    of even ``i + j + k``, spacing :data:`SPACING`), nearest-neighbour edges ``(E, 2)`` (12 per
    interior node, length 1) and the held mask (the nodes on the box's six faces)."""
    for name, value in (("nx", nx), ("ny", ny), ("nz", nz)):
        check_number(name, value, lo=3, integer=True)
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1)
    sites = grid.reshape(-1, 3)
    sites = sites[sites.sum(axis=1) % 2 == 0]
    index = np.full((nx, ny, nz), -1)
    index[tuple(sites.T)] = np.arange(len(sites))
    shape = np.array([nx, ny, nz])
    edges = []
    for offset in _OFFSETS:
        other = sites + offset
        inside = np.all((other >= 0) & (other < shape), axis=1)
        edges.append(np.column_stack([index[tuple(sites[inside].T)],
                                      index[tuple(other[inside].T)]]))  # fmt: skip
    edges = np.sort(np.concatenate(edges), axis=1)
    edges = edges[np.lexsort((edges[:, 1], edges[:, 0]))]
    held = np.any((sites == 0) | (sites == shape - 1), axis=1)
    return sites * SPACING, edges, held


def _cell(nx: int, ny: int, nz: int) -> tuple[float, ...]:
    return (0.0, 0.0, 0.0, (nx - 1) * SPACING, (ny - 1) * SPACING, (nz - 1) * SPACING)


def length_disorder(
    seed: int,
    nx: int = 16,
    ny: int = 16,
    nz: int = 16,
    dl: float = 0.35,
    boundary_at: str = "lattice",
) -> Network:
    """Class I in 3D: the fcc lattice with every node moved uniformly in ``[-dl, dl]^3``; the
    faces held at their lattice sites (``boundary_at = "lattice"``) or perturbed."""
    seed = check_seed(seed)
    check_dl(dl)
    positions, edges, held = fcc_lattice(nx, ny, nz)
    sites = hold_at(positions, held, boundary_at)
    rng = np.random.default_rng(seed)
    positions = positions + rng.uniform(-dl, dl, size=positions.shape)
    params = {"dim": 3, "nx": nx, "ny": ny, "nz": nz, "dl": float(dl), "boundary_at": boundary_at}
    return Network(positions, edges, held, cell=_cell(nx, ny, nz), kind="I", params=params,
                   seed=seed, held_positions=sites)  # fmt: skip


def _with_rng(seed: int, nx: int, ny: int, nz: int, dl: float, boundary_at: str):
    base = length_disorder(seed, nx=nx, ny=ny, nz=nz, dl=dl, boundary_at=boundary_at)
    return base, after_class_one(base)


def stiffness_disorder(
    seed: int,
    nx: int = 16,
    ny: int = 16,
    nz: int = 16,
    dl: float = 0.35,
    stiffness_fraction: float = 1.0,
    boundary_at: str = "lattice",
) -> Network:
    """Class II in 3D: class I with ``round(p E)`` edges drawn at random set to D = 1."""
    check_number("stiffness_fraction", stiffness_fraction, lo=0.0, hi=1.0)
    base, rng = _with_rng(check_seed(seed), nx, ny, nz, dl, boundary_at)
    return switch_stiffness(base, rng, stiffness_fraction)


def topological_disorder(
    seed: int,
    nx: int = 16,
    ny: int = 16,
    nz: int = 16,
    dl: float = 0.35,
    delete_fraction: float = 0.25,
    min_degree: int = 4,
    boundary_at: str = "lattice",
    protect_boundary: bool = False,
) -> Network:
    """Class III in 3D: class I with ``round(f E)`` edges deleted, each only while both its
    nodes keep degree ``>= min_degree`` (1 to 6, default 4) and every node its path to the
    boundary (:func:`lmpnet.generate.delete_edges`, as in 2D, ``protect_boundary`` too)."""
    check_number("delete_fraction", delete_fraction, lo=0.0, hi=1.0)
    check_number("min_degree", min_degree, lo=1, hi=6, integer=True)
    base, rng = _with_rng(check_seed(seed), nx, ny, nz, dl, boundary_at)
    return delete_edges(base, rng, delete_fraction, min_degree, default_min_degree=4,
                        protect_boundary=check_flag("protect_boundary", protect_boundary))


def nearest_neighbour(
    seed: int,
    n_nodes: int = 1700,
    side: float = 10.6,
    neighbors: int = 6,
    boundary_layer: float = 1.0,
) -> Network:
    """Class IV in 3D: ``n_nodes`` uniform in a cube of ``side``, each joined to its ``neighbors``
    nearest; mutual pairs merged, the largest connected component kept; nodes within
    ``boundary_layer`` of the cube's faces held."""
    seed = check_seed(seed)
    check_number("neighbors", neighbors, lo=1, integer=True)
    check_number("n_nodes", n_nodes, lo=neighbors + 1, integer=True)
    check_number("side", side, lo=0.0, lo_open=True)
    check_number("boundary_layer", boundary_layer, lo=0.0, hi=side / 2, lo_open=True)
    rng = np.random.default_rng(seed)
    points, edges = nearest_pairs(rng.uniform(0.0, side, size=(n_nodes, 3)), neighbors)
    held = np.minimum(points, side - points).min(axis=1) <= boundary_layer
    params = {"dim": 3, "n_nodes": n_nodes, "side": float(side), "neighbors": neighbors,
              "boundary_layer": float(boundary_layer)}  # fmt: skip
    return Network(points, edges, held, cell=(0.0, 0.0, 0.0, *(float(side),) * 3), kind="IV",
                   params=params, seed=seed)  # fmt: skip


CLASSES = {
    "I": length_disorder,
    "II": stiffness_disorder,
    "III": topological_disorder,
    "IV": nearest_neighbour,
}
"""The generator of each network class in 3D."""
