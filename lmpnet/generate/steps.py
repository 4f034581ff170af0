"""The steps every generator shares: parameter checks, where the boundary is held, and the
disorder steps that build classes II-III from class I (2D and 3D alike).

- :func:`check_dl`: the lattice perturbation's bound (the other checks are
  :mod:`lmpnet.checks`');
- :func:`hold_at`: the ``held_positions`` of a perturbed lattice (``boundary_at``);
- :func:`after_class_one`: the random generator past class I's draws, from which classes II and
  III draw on (so they start from the very class I network of the same seed);
- :func:`switch_stiffness` (class II), :func:`delete_edges` (class III), :func:`nearest_pairs`
  (class IV's graph).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from lmpnet.checks import check_choice, check_number
from lmpnet.errors import ParameterError
from lmpnet.network import Network

__all__ = [
    "BOUNDARY_AT",
    "CHOICES",
    "MAX_DL",
    "after_class_one",
    "check_dl",
    "delete_edges",
    "hold_at",
    "nearest_pairs",
    "switch_stiffness",
]

BOUNDARY_AT = ("lattice", "perturbed")
"""Where classes I-III hold their boundary: at its unperturbed lattice sites, or perturbed."""


CHOICES = {"boundary_at": BOUNDARY_AT}
"""The allowed values of each generator parameter that is a choice among names."""


MAX_DL = 0.5
"""The largest node perturbation ``dl`` of the lattice classes (2D and 3D), in ``l_tri``: half
the spacing. Interior nodes lie at least ``sqrt(3)/2`` (2D; ``1/sqrt(2)`` in 3D) from the cell's
sides, so with ``dl <= 0.5`` every interior node stays inside the cell whose area the stress
divides by; the paper's sweeps go up to 0.5 (figure 6)."""


def check_dl(dl):
    """``dl`` if it is a number in ``[0, MAX_DL]``, else a ParameterError that says why."""
    check_number("dl", dl, lo=0.0)
    if dl > MAX_DL:
        raise ParameterError(
            f"dl = {dl!r}; expected <= {MAX_DL} (half the lattice spacing l_tri: a node moved "
            "further can leave the cell, and the stress, over the cell's area, means nothing; "
            "the paper's sweeps go up to 0.5)"
        )
    return dl



def hold_at(lattice: np.ndarray, boundary: np.ndarray, boundary_at: str) -> np.ndarray | None:
    """The ``held_positions`` of a perturbed lattice: the held nodes' rows of the unperturbed
    ``lattice`` (``boundary_at = "lattice"``), or None (``"perturbed"``: held where they are)."""
    if check_choice("boundary_at", boundary_at, BOUNDARY_AT) == "perturbed":
        return None
    return np.array(lattice[boundary])


def after_class_one(base: Network) -> np.random.Generator:
    """The random generator of class I network ``base``'s seed, past the draws that moved its
    nodes: classes II and III draw on from there (2D and 3D)."""
    rng = np.random.default_rng(base.seed)
    rng.uniform(size=base.positions.shape)  # replay the draws of class I, then continue
    return rng


def switch_stiffness(base: Network, rng: np.random.Generator, fraction: float) -> Network:
    """Class II from a class I ``base``: ``round(fraction E)`` edges drawn by ``rng`` at D = 1."""
    n_switched = round(fraction * base.n_edges)
    switched = np.zeros(base.n_edges, dtype=bool)
    switched[rng.permutation(base.n_edges)[:n_switched]] = True
    return base.replace(
        stiffness_disorder=switched, kind="II",
        params={**base.params, "stiffness_fraction": float(fraction)},
    )  # fmt: skip


def delete_edges(
    base: Network,
    rng: np.random.Generator,
    delete_fraction: float,
    min_degree: int,
    default_min_degree: int,
    protect_boundary: bool = False,
) -> Network:
    """Class III from a class I ``base`` (see :func:`topological_disorder`): edges in ``rng``'s
    order, deleted while both nodes keep degree ``>= min_degree`` and every node its path to
    the boundary (and, with ``protect_boundary``, neither node is held). ``params`` records
    ``min_degree`` unless it is ``default_min_degree``, ``protect_boundary`` when True."""
    seed = base.seed
    target = round(delete_fraction * base.n_edges)
    degree = base.degree.copy()
    open_ = ~base.boundary if protect_boundary else np.ones(base.n_nodes, dtype=bool)
    keep = np.ones(base.n_edges, dtype=bool)
    held = base.boundary
    neighbours = [set() for _ in range(base.n_nodes)]
    for i, j in base.edges.tolist():
        neighbours[i].add(j)
        neighbours[j].add(i)
    deleted = refused = 0
    if target:
        for b in rng.permutation(base.n_edges).tolist():
            i, j = base.edges[b].tolist()
            if degree[i] > min_degree and degree[j] > min_degree and open_[i] and open_[j]:
                neighbours[i].discard(j)
                neighbours[j].discard(i)
                if not _still_held(neighbours, held, i, j):
                    neighbours[i].add(j)
                    neighbours[j].add(i)
                    refused += 1
                    continue
                keep[b] = False
                degree[i] -= 1
                degree[j] -= 1
                deleted += 1
                if deleted == target:
                    break
    if deleted < target:
        why = f" and {refused} deletion(s) refused as they would cut a piece off the boundary"
        protected = ", protect_boundary = True: no edge at a held node" if protect_boundary else ""
        raise ParameterError(
            f"delete_fraction = {delete_fraction!r} asks for {target} deleted edges, but only "
            f"{deleted} ({deleted / base.n_edges:.4f} of {base.n_edges}) could be deleted while "
            f"every node keeps degree >= {min_degree} (min_degree = {min_degree}"
            f"{why if refused else ''}{protected}; seed {seed})"
        )
    params = {**base.params, "delete_fraction": float(delete_fraction)}
    if min_degree != default_min_degree:
        params["min_degree"] = int(min_degree)
    if protect_boundary:
        params["protect_boundary"] = True
    return base.keep_edges(keep, kind="III", params=params)


def _still_held(neighbours: list[set], held: np.ndarray, i: int, j: int) -> bool:
    """True if, without the edge ``(i, j)``, both ``i`` and ``j`` still reach the boundary.

    ``neighbours`` must already lack the edge. The held nodes count as one node (the ground):
    the deletion is safe iff ``i`` still reaches ``j`` or both reach the ground. Two
    breadth-first searches, from ``i`` and from ``j``, grow a layer in turn and stop as soon as
    one meets the other side, or both have met the ground, or one runs out (then that side is a
    piece cut off the boundary): the cost is bounded by the smaller side, and a shared neighbour
    (a triangle, the common case) answers at once.
    """
    if (held[i] and held[j]) or neighbours[i] & neighbours[j]:
        return True
    seen = [{i}, {j}]
    fronts = [[i], [j]]
    grounded = [bool(held[i]), bool(held[j])]
    while True:
        for s in (0, 1):
            if grounded[s]:
                continue
            if not fronts[s]:
                return False  # this side ran out without meeting a held node: cut off
            layer = []
            for node in fronts[s]:
                for m in neighbours[node]:
                    if m in seen[1 - s]:
                        return True
                    if held[m]:
                        grounded[s] = True
                    elif m not in seen[s]:
                        seen[s].add(m)
                        layer.append(m)
            fronts[s] = layer
        if grounded[0] and grounded[1]:
            return True


def nearest_pairs(points: np.ndarray, neighbors: int, box: float | None = None):
    """``(points, edges)``: each point joined to its ``neighbors`` nearest (minimum image in a
    periodic cube of side ``box``), mutual pairs merged, only the largest connected component
    kept (point order preserved, edges renumbered)."""
    n = len(points)
    tree = cKDTree(points) if box is None else cKDTree(points, boxsize=box)
    _, nearest = tree.query(points, k=neighbors + 1)
    pairs = np.column_stack([np.repeat(np.arange(n), neighbors), nearest[:, 1:].ravel()])
    pairs = np.unique(np.sort(pairs, axis=1), axis=0)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    kept = np.flatnonzero(labels == np.argmax(np.bincount(labels)))
    new_index = np.full(n, -1)
    new_index[kept] = np.arange(len(kept))
    edges = new_index[pairs]
    return points[kept], edges[(edges >= 0).all(axis=1)]
