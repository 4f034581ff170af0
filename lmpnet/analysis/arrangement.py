"""The faces of any straight-line drawing, noded in numpy: the arrangement path of
:func:`lmpnet.analysis.pores.faces`.

shapely's noding (``unary_union`` with snap rounding, then ``polygonize_full``) costs ~100 s and
~4 GB for a 1e6-node drawing with crossings or collapsed pieces. This module does the same in
numpy, and hands to shapely only the few segments it cannot node exactly:

1. every vertex is rounded to the grid exactly as GEOS's fixed precision model rounds it
   (``floor(x s + 1/2) / s``, ``s = 1 / grid`` snapped to an integer), vertices that round to
   one point are merged, the edges they collapse dropped, repeated edges dropped;
2. candidate pairs of segments come from a uniform grid of cells (bounding boxes overlapping by
   more than ``tol``); each pair is a proper crossing (each segment's endpoints strictly on
   both sides of the other's line, every endpoint farther than ``tol`` from the other
   segment), or *degenerate* (the segments come closer than ``tol`` anywhere else than at a
   shared vertex: T-junctions, collinear overlaps, near-touches), or disjoint;
3. proper crossings split both segments at their crossing point (floating point, not rounded);
   two split points of one segment closer than ``tol`` make their segments degenerate too;
4. the degenerate segments, and every segment joined to one by a chain of crossings or
   degenerate contacts, are noded by shapely (``unary_union`` with the same grid) - GEOS's own
   answer for them - and their noded pieces joined back by their (rounded) end coordinates;
5. the faces are the orbits of the rotation system of the noded drawing (the half-edges at
   each vertex sorted by angle; ``next(u -> v)`` = the half-edge out of ``v`` just clockwise of
   ``v -> u``), with signed areas by the shoelace formula; a component's outer face is its
   orbit of least area, and a component that sits inside a bounded face of another one is a
   hole of the innermost such face (winding numbers), its outer area subtracted.

The result is checked, not assumed: each component must satisfy Euler's formula
``V - E + F = 2``, have exactly one orbit of area <= 0 (its outer face), and no two half-edges
may leave a vertex in the same direction; otherwise (or with more than :data:`MAX_PIECES`
components carrying faces) the answer is None and the caller nodes the whole drawing with
shapely. The areas are shapely's to the grid's precision (tested), faces with zero area (only
degenerate rings) are dropped as shapely's path drops them, and dangles (edges removed by
repeatedly pruning free ends) and cut edges (the other edges with one face on both sides) are
counted as ``polygonize_full`` counts them. One algorithm from the noding to the faces, so it
is one module; its steps are separate functions.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = [
    "MAX_PIECES",
    "Arrangement",
    "arrangement",
    "orbits",
    "polygons",
    "rotation",
    "snap",
    "walks",
]

MAX_PIECES = 100
"""Most components with bounded faces the nesting test handles (else: shapely). The test costs
``O(F + E)`` per component; the networks lmpnet builds are one component."""

PAIR_CHUNK = 500_000
"""Candidate pairs classified at once (bounds the memory of step 2: ~100 bytes a pair)."""


@dataclass(frozen=True)
class Arrangement:
    """The noded drawing and its bounded faces (see the module docstring).

    Attributes:
        x: ``(V, 2)`` vertices of the noded drawing (rounded input vertices, crossing points,
            the vertices of shapely's noding of the degenerate segments).
        u, v: ``(M,)`` the noded segments' vertex indices.
        orbit: ``(2M,)`` the face (orbit) of each half-edge (``2k``: ``u[k] -> v[k]``,
            ``2k + 1`` the reverse).
        following: ``(2M,)`` the next half-edge of each half-edge's face.
        first: ``(n_orbits,)`` one half-edge of each orbit (its smallest).
        bounded: ``(F,)`` the orbits that are bounded faces with area > 0, in output order.
        areas: ``(F,)`` their areas (holes subtracted).
        holes: ``{face: [outer orbits of the components inside it]}``.
        n_crossings: proper crossings between the rounded input segments.
        n_dangles, n_cut_edges: as ``polygonize_full`` counts them.
        n_degenerate: input segments handed to shapely.
    """

    x: np.ndarray
    u: np.ndarray
    v: np.ndarray
    orbit: np.ndarray
    following: np.ndarray
    first: np.ndarray
    bounded: np.ndarray
    areas: np.ndarray
    holes: dict
    n_crossings: int
    n_dangles: int
    n_cut_edges: int
    n_degenerate: int


def snap(x: np.ndarray, grid: float) -> np.ndarray:
    """``x`` rounded to the grid as GEOS's fixed precision model rounds it (bit for bit)."""
    scale = 1.0 / grid
    if abs(scale - round(scale)) < 1e-9 * scale:
        scale = float(round(scale))
    if scale < 1.0:
        return np.floor(x / grid + 0.5) * grid
    return np.floor(x * scale + 0.5) / scale


def _unique_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unique rows, inverse) of an ``(n, 2)`` float array, exact equality."""
    keys = np.ascontiguousarray(points).view(np.complex128).ravel()
    unique, inverse = np.unique(keys, return_inverse=True)
    return np.column_stack([unique.real, unique.imag]), inverse.ravel()


def _unique_edges(u: np.ndarray, v: np.ndarray, n: int, counts: bool = False) -> tuple:
    """Edges without self-loops and repeats, each as (min, max) (and their multiplicity)."""
    keep = u != v
    a, b = np.minimum(u[keep], v[keep]), np.maximum(u[keep], v[keep])
    key, count = np.unique(a.astype(np.int64) * n + b, return_counts=True)
    return (key // n, key % n, count) if counts else (key // n, key % n)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _distance(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Rowwise distance of point ``r`` from the segment ``p q``."""
    d = q - p
    length2 = np.einsum("ij,ij->i", d, d)
    t = np.clip(np.einsum("ij,ij->i", r - p, d) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    return np.hypot(*(p + t[:, None] * d - r).T)


def candidate_pairs(lo: np.ndarray, hi: np.ndarray):
    """Pairs ``(i, j)``, ``i != j``, of boxes ``[lo, hi]`` that overlap, each pair once.

    A uniform grid of cells of twice the mean box size; a pair is reported by the cell holding
    the lower-left corner of the two boxes' intersection. Yields chunks of ~:data:`PAIR_CHUNK`.
    """
    m = lo.shape[0]
    size = float(np.mean(hi - lo)) * 2.0
    origin = lo.min(axis=0)
    c0 = np.floor((lo - origin) / size).astype(np.int64)
    c1 = np.floor((hi - origin) / size).astype(np.int64)
    width = int(c1[:, 0].max()) + 1
    span = c1 - c0 + 1
    count = span[:, 0] * span[:, 1]
    box = np.repeat(np.arange(m), count)
    k = np.arange(box.shape[0]) - np.repeat(np.cumsum(count) - count, count)
    cell = (c0[box, 1] + k // span[box, 0]) * width + c0[box, 0] + k % span[box, 0]
    del k
    order = np.argsort(cell, kind="stable")
    cell, box = cell[order], box[order]
    del order
    starts = np.flatnonzero(np.r_[True, cell[1:] != cell[:-1]])
    sizes = np.diff(np.r_[starts, cell.shape[0]])
    partners = np.repeat(sizes, sizes) - (np.arange(cell.shape[0]) - np.repeat(starts, sizes)) - 1
    ends = np.cumsum(partners)
    begin = 0
    while begin < cell.shape[0]:
        stop = int(np.searchsorted(ends, ends[begin] - partners[begin] + PAIR_CHUNK, "right"))
        stop = max(stop, begin + 1)
        count = partners[begin:stop]
        a = np.repeat(np.arange(begin, stop), count)
        b = a + 1 + np.arange(a.shape[0]) - np.repeat(np.cumsum(count) - count, count)
        i, j = box[a], box[b]
        corner = np.maximum(lo[i], lo[j])
        home = np.floor((corner - origin) / size).astype(np.int64)
        mine = home[:, 1] * width + home[:, 0] == cell[a]
        ok = mine & np.all(corner <= np.minimum(hi[i], hi[j]), axis=1)
        yield i[ok], j[ok]
        begin = stop


def _classify(x, u, v, length, i, j, tol, weight):
    """Proper crossings ``(i, j, t along i, t along j, point)``, degenerate pairs, and the
    number of crossing pairs of input edges (``weight``: input edges per segment).

    A point's distance from a segment is at least its distance from the segment's line
    (``|cross| / length``): the exact distances are computed only where that is below ``tol``.
    """
    shared = (u[i] == u[j]) | (u[i] == v[j]) | (v[i] == u[j]) | (v[i] == v[j])
    # Segments sharing a vertex: degenerate when one's other end comes near the other segment.
    s_i, s_j = i[shared], j[shared]
    common = np.where((u[s_i] == u[s_j]) | (u[s_i] == v[s_j]), u[s_i], v[s_i])
    end_i = np.where(u[s_i] == common, v[s_i], u[s_i])
    end_j = np.where(u[s_j] == common, v[s_j], u[s_j])
    c, a, b = x[common], x[end_i], x[end_j]
    o = np.abs(_cross(a - c, b - c))
    maybe = np.flatnonzero((o < tol * length[s_i]) | (o < tol * length[s_j]))
    c, a, b = c[maybe], a[maybe], b[maybe]
    near = maybe[(_distance(c, a, b) < tol) | (_distance(c, b, a) < tol)]
    degenerate = [np.column_stack([s_i[near], s_j[near]])]
    i, j = i[~shared], j[~shared]
    p, q, r, s = x[u[i]], x[v[i]], x[u[j]], x[v[j]]
    o1, o2 = _cross(q - p, r - p), _cross(q - p, s - p)
    o3, o4 = _cross(s - r, p - r), _cross(s - r, q - r)
    li, lj = tol * length[i], tol * length[j]
    maybe = np.flatnonzero((np.minimum(np.abs(o1), np.abs(o2)) < li)
                           | (np.minimum(np.abs(o3), np.abs(o4)) < lj))  # fmt: skip
    pm, qm, rm, sm = p[maybe], q[maybe], r[maybe], s[maybe]
    close = np.zeros(i.shape[0], dtype=bool)
    near_i = np.minimum(_distance(pm, qm, rm), _distance(pm, qm, sm))
    near_j = np.minimum(_distance(rm, sm, pm), _distance(rm, sm, qm))
    close[maybe] = np.minimum(near_i, near_j) < tol
    crossing = (o1 * o2 < 0) & (o3 * o4 < 0)
    proper = crossing & ~close
    degenerate.append(np.column_stack([i[close], j[close]]))
    t = o3[proper] / (o3[proper] - o4[proper])
    tj = o1[proper] / (o1[proper] - o2[proper])
    point = p[proper] + t[:, None] * (q[proper] - p[proper])
    count = int(np.sum(weight[i[crossing]] * weight[j[crossing]]))
    return (i[proper], j[proper], t, tj, point), np.concatenate(degenerate), count


def _node(x: np.ndarray, u: np.ndarray, v: np.ndarray, tol: float, weight: np.ndarray):
    """Steps 2-3: crossings, their split points, and the degenerate segments (mask)."""
    p, q = x[u], x[v]
    lo, hi = np.minimum(p, q) - tol, np.maximum(p, q) + tol
    length = np.hypot(*(q - p).T)
    found, bad, n_crossings = [], [], 0
    for i, j in candidate_pairs(lo, hi):
        crossings, degenerate, count = _classify(x, u, v, length, i, j, tol, weight)
        found.append(crossings)
        bad.append(degenerate)
        n_crossings += count
    ci, cj, ti, tj, point = (np.concatenate(parts) for parts in zip(*found, strict=True))
    bad = np.concatenate(bad)
    m = u.shape[0]
    # Split points along each segment (crossing k is vertex k of the crossings).
    k = np.arange(ci.shape[0])
    seg, param, crossing = np.r_[ci, cj], np.r_[ti, tj], np.r_[k, k]
    other = np.r_[cj, ci]
    order = np.lexsort((param, seg))
    seg, param, crossing, other = seg[order], param[order], crossing[order], other[order]
    # Two neighbouring split points of a segment: one of them near the other's crossing segment
    # is a sliver face narrower than tol (or two crossings at one point).
    same = np.flatnonzero(seg[1:] == seg[:-1])
    here, there = point[crossing[same]], point[crossing[same + 1]]
    tight = (
        (np.hypot(*(there - here).T) < tol)
        | (_distance(x[u[other[same + 1]]], x[v[other[same + 1]]], here) < tol)
        | (_distance(x[u[other[same]]], x[v[other[same]]], there) < tol)
    )
    pairs = np.r_[crossing[same][tight], crossing[same + 1][tight]]
    seeds = np.zeros(m, dtype=bool)
    seeds[bad.ravel()] = True
    seeds[ci[pairs]] = seeds[cj[pairs]] = True
    # Dirty: every segment joined to a seed by crossings or degenerate contacts.
    links = np.r_[ci, bad[:, 0]], np.r_[cj, bad[:, 1]]
    _, piece = connected_components(coo_matrix((np.ones(links[0].shape[0]), links), shape=(m, m)),
                                    directed=False)  # fmt: skip
    touched = np.zeros(int(piece.max()) + 1, dtype=bool)
    touched[piece[seeds]] = True
    dirty = touched[piece]
    return (seg, param, crossing, point), dirty, piece, n_crossings


def _pieces(x, u, v, splits, dirty, piece, grid, originals):
    """Step 3-4: the noded segments ``(X, a, b)`` of the clean and the degenerate parts.

    ``originals`` gives the input segments, unrounded, of the degenerate part (GEOS computes
    crossings from the unrounded input; near-collinear pieces are sensitive to it).
    """
    seg, param, crossing, point = splits
    n = x.shape[0]
    clean = ~dirty[seg]
    seg, param, vertex = seg[clean], param[clean], n + crossing[clean]
    ok = np.flatnonzero(~dirty)
    seg = np.r_[ok, ok, seg]
    param = np.r_[np.zeros(ok.shape[0]), np.ones(ok.shape[0]), param]
    vertex = np.r_[u[ok], v[ok], vertex]
    order = np.lexsort((param, seg))
    seg, vertex = seg[order], vertex[order]
    same = seg[1:] == seg[:-1]
    a, b = vertex[:-1][same], vertex[1:][same]
    xs = np.vstack([x, point])
    if not dirty.any():
        return xs, a, b
    # One union per piece (pieces do not interact; one union of all grows faster than E).
    segments, merged = originals(dirty)
    order = np.argsort(piece[merged], kind="stable")
    label = np.unique(piece[merged][order], return_inverse=True)[1]
    groups = shapely.multilinestrings(shapely.linestrings(segments[order]), indices=label)
    noded = shapely.get_parts(shapely.union(groups, shapely.MultiLineString(), grid_size=grid))
    coords, index = shapely.get_coordinates(noded, return_index=True)
    keep = index[1:] == index[:-1]
    ends = np.column_stack([np.flatnonzero(keep), np.flatnonzero(keep) + 1])
    unique, inverse = _unique_points(np.vstack([x, coords]))
    # Rows of ``unique`` that are input vertices keep their index; the others are new.
    label = np.full(unique.shape[0], -1, dtype=np.int64)
    label[inverse[:n]] = np.arange(n)
    new = label < 0
    label[new] = xs.shape[0] + np.arange(int(new.sum()))
    mapped = label[inverse[n:]]
    return (np.vstack([xs, unique[new]]), np.r_[a, mapped[ends[:, 0]]],
            np.r_[b, mapped[ends[:, 1]]])  # fmt: skip


def _originals(positions, edges, merged, u, v, n, dirty) -> tuple[np.ndarray, np.ndarray]:
    """``(K, 2, 2)`` the unrounded input segments whose merged segment is degenerate, and
    ``(K,)`` the index of that merged segment."""
    a, b = np.minimum(merged[:, 0], merged[:, 1]), np.maximum(merged[:, 0], merged[:, 1])
    key = a.astype(np.int64) * n + b
    at = np.minimum(np.searchsorted(u.astype(np.int64) * n + v, key), u.shape[0] - 1)
    wanted = (a != b) & (u[at] == a) & (v[at] == b) & dirty[at]
    return np.asarray(positions, dtype=float)[edges[wanted]], at[wanted]


def rotation(x: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Step 5: ``(origin, following)`` of the ``2M`` half-edges (``2k``: ``a[k] -> b[k]``,
    ``2k + 1`` the reverse): ``following[h]`` is the half-edge out of ``h``'s target just
    clockwise of ``h``'s twin; None when two half-edges leave a vertex in the same direction."""
    n, m = x.shape[0], a.shape[0]
    origin = np.column_stack([a, b]).reshape(-1)
    target = np.column_stack([b, a]).reshape(-1)
    d = x[target] - x[origin]
    angle = np.arctan2(d[:, 1], d[:, 0])
    # Sort by (origin, angle) as one int64 key: origin, then the angle's rank (equal angles,
    # a tie that fails the check below, get consecutive ranks; lexsort is ~2x slower).
    rank = np.empty(2 * m, dtype=np.int64)
    rank[np.argsort(angle)] = np.arange(2 * m)
    order = np.argsort(origin.astype(np.int64) * (2 * m) + rank)
    o_sorted, a_sorted = origin[order], angle[order]
    if np.any((o_sorted[1:] == o_sorted[:-1]) & (a_sorted[1:] == a_sorted[:-1])):
        return None
    count = np.bincount(o_sorted, minlength=n)
    start = np.cumsum(count) - count
    position = np.empty(2 * m, dtype=np.int64)
    position[order] = np.arange(2 * m)
    twin = np.arange(2 * m) ^ 1
    node = origin[twin]
    clockwise = start[node] + (position[twin] - start[node] - 1) % count[node]
    return origin, order[clockwise]


def orbits(following: np.ndarray) -> np.ndarray:
    """``(H,)`` the orbit (face) of each half-edge under the permutation ``following``."""
    h = following.shape[0]
    _, orbit = connected_components(
        coo_matrix((np.ones(h), (np.arange(h), following)), shape=(h, h)),
        directed=True, connection="strong",
    )  # fmt: skip
    return orbit


def _dangles(n: int, a: np.ndarray, b: np.ndarray) -> int:
    """Edges removed by repeatedly pruning vertices of degree 1 (polygonize's dangles)."""
    alive = np.ones(a.shape[0], dtype=bool)
    while True:
        degree = np.bincount(a[alive], minlength=n) + np.bincount(b[alive], minlength=n)
        leaf = alive & ((degree[a] == 1) | (degree[b] == 1))
        if not leaf.any():
            return int((~alive).sum())
        alive &= ~leaf


def _winding(x, origin, target, orbit, faces, point) -> np.ndarray:
    """Winding number of ``point`` about each orbit in ``faces`` (Sunday's crossing rule)."""
    chosen = np.zeros(int(orbit.max()) + 1, dtype=bool)
    chosen[faces] = True
    h = np.flatnonzero(chosen[orbit])
    p, q = x[origin[h]] - point, x[target[h]] - point
    side = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
    up = (p[:, 1] <= 0) & (q[:, 1] > 0) & (side > 0)
    down = (p[:, 1] > 0) & (q[:, 1] <= 0) & (side < 0)
    total = np.zeros(orbit.max() + 1, dtype=np.int64)
    np.add.at(total, orbit[h], up.astype(np.int64) - down)
    return total[faces]


def _nesting(x, origin, target, orbit, signed, comp_of, outer, comp, a):
    """``{face: [outer orbits inside it]}``: components inside bounded faces of others."""
    n_faces = np.bincount(comp_of, minlength=outer.shape[0])
    carriers = np.flatnonzero(n_faces >= 2)
    holes: dict = {}
    if carriers.shape[0] < 2:
        return holes
    bounded = np.setdiff1d(np.flatnonzero(np.isin(comp_of, carriers)), outer)
    lo = np.full((orbit.max() + 1, 2), np.inf)
    hi = np.full((orbit.max() + 1, 2), -np.inf)
    np.minimum.at(lo, orbit, x[origin])
    np.maximum.at(hi, orbit, x[origin])
    vertex_of = np.full(outer.shape[0], -1)
    vertex_of[comp[a]] = a
    for c in carriers:
        point = x[vertex_of[c]]
        boxed = np.all((lo[bounded] <= point) & (point <= hi[bounded]), axis=1)
        near = bounded[(comp_of[bounded] != c) & boxed]
        if near.shape[0] == 0:
            continue
        around = near[_winding(x, origin, target, orbit, near, point) != 0]
        if around.shape[0]:
            holes.setdefault(int(around[np.argmin(signed[around])]), []).append(int(outer[c]))
    return holes


def arrangement(positions: np.ndarray, edges: np.ndarray, grid: float) -> Arrangement | None:
    """The noded drawing of ``edges`` at ``positions`` and its bounded faces (module docstring).

    Args:
        positions: ``(N, 2)`` finite positions.
        edges: ``(E, 2)`` node indices in range.
        grid: the snap-rounding grid (> 0), in the units of the positions.

    Returns:
        The :class:`Arrangement`, or None when a check fails (the caller nodes with shapely).
    """
    unique, inverse = _unique_points(snap(np.asarray(positions, dtype=float), grid))
    u, v, weight = _unique_edges(inverse[edges[:, 0]], inverse[edges[:, 1]], unique.shape[0],
                                 counts=True)  # fmt: skip
    if u.shape[0] == 0:
        return None
    tol = 4.0 * grid
    splits, dirty, piece, n_crossings = _node(unique, u, v, tol, weight)
    x, a, b = _pieces(
        unique,
        u,
        v,
        splits,
        dirty,
        piece,
        grid,
        functools.partial(_originals, positions, edges, inverse[edges], u, v, unique.shape[0]),
    )
    a, b = _unique_edges(a, b, x.shape[0])
    faces = _faces(x, a, b)
    if faces is None:
        return None
    orbit, following, first, inner, signed, holes = faces
    areas = signed.copy()
    for face, rings in holes.items():
        areas[face] += signed[rings].sum()
    bounded = np.flatnonzero(inner & (areas > 0))
    n_bridges = int(np.sum(orbit[0::2] == orbit[1::2]))
    n_dangles = _dangles(x.shape[0], a, b)
    return Arrangement(
        x=x, u=a, v=b, orbit=orbit, following=following, first=first, bounded=bounded,
        areas=areas[bounded], holes=holes, n_crossings=n_crossings, n_dangles=n_dangles,
        n_cut_edges=n_bridges - n_dangles, n_degenerate=int(dirty.sum()),
    )  # fmt: skip


def _faces(x: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Step 5 on the noded drawing: ``(orbit, following, first, inner, signed, holes)``, or
    None when a check fails (module docstring). ``inner`` marks the orbits that are not a
    component's outer face, ``signed`` is every orbit's shoelace area."""
    turned = rotation(x, a, b)
    if turned is None:
        return None
    origin, following = turned
    target = np.column_stack([b, a]).reshape(-1)
    orbit = orbits(following)
    n_orbits, n, h = int(orbit.max()) + 1, x.shape[0], 2 * a.shape[0]
    _, comp = connected_components(coo_matrix((np.ones(a.shape[0]), (a, b)), shape=(n, n)),
                                   directed=False)  # fmt: skip
    first = np.full(n_orbits, h)
    np.minimum.at(first, orbit, np.arange(h))
    comp_of = comp[origin[first]]
    n_comp = int(comp.max()) + 1
    used = np.zeros(n, dtype=bool)
    used[a] = used[b] = True
    euler = (np.bincount(comp[used], minlength=n_comp) - np.bincount(comp[a], minlength=n_comp)
             + np.bincount(comp_of, minlength=n_comp))  # fmt: skip
    if np.any(euler[np.unique(comp[a])] != 2):
        return None
    base = x[origin[first[orbit]]]  # shoelace about each orbit's first vertex
    cross = _cross(x[origin] - base, x[target] - base)
    signed = np.bincount(orbit, weights=cross, minlength=n_orbits) / 2.0
    by_comp = np.lexsort((signed, comp_of))
    head = np.r_[True, comp_of[by_comp][1:] != comp_of[by_comp][:-1]]
    outer = np.full(n_comp, -1)
    outer[comp_of[by_comp[head]]] = by_comp[head]
    inner = np.ones(n_orbits, dtype=bool)
    inner[outer[outer >= 0]] = False
    if np.any(signed[inner] <= 0):
        return None
    if np.sum(np.bincount(comp_of, minlength=n_comp) >= 2) > MAX_PIECES:
        return None
    holes = _nesting(x, origin, target, orbit, signed, comp_of, outer, comp, a)
    return orbit, following, first, inner, signed, holes


def walks(x, origin, following, orbit, first, chosen) -> tuple[np.ndarray, np.ndarray]:
    """``(coords, rows)``: the vertices of each orbit in ``chosen`` in walk order, from its
    half-edge ``first[orbit]`` on; all orbits at once (step ``s`` puts every ``s``-th vertex)."""
    size = np.bincount(orbit, minlength=first.shape[0])[chosen]
    rows = np.repeat(np.arange(chosen.shape[0]), size)
    offsets = np.cumsum(size) - size
    coords = np.empty((rows.shape[0], 2))
    h = first[chosen].copy()
    live = np.arange(chosen.shape[0])
    for step in range(int(size.max()) if chosen.shape[0] else 0):
        live = live[size[live] > step]
        coords[offsets[live] + step] = x[origin[h[live]]]
        h[live] = following[h[live]]
    return coords, rows


def _rings(arr: Arrangement, orbit: int) -> list[np.ndarray]:
    """The closed rings of one orbit once its bridges (one face on both sides) are removed."""
    origin = np.column_stack([arr.u, arr.v]).reshape(-1)
    walk = [int(arr.first[orbit])]
    while (h := int(arr.following[walk[-1]])) != walk[0]:
        walk.append(h)
    walk = [h for h in walk if arr.orbit[h] != arr.orbit[h ^ 1]]
    rings, used = [], np.zeros(len(walk), dtype=bool)
    for begin in range(len(walk)):
        if used[begin]:
            continue
        ring, at = [begin], begin
        used[begin] = True
        while True:  # the next unused half-edge leaving where this one ends
            end, at = origin[walk[at] ^ 1], (at + 1) % len(walk)
            while origin[walk[at]] != end or (used[at] and at != begin):
                at = (at + 1) % len(walk)
            if at == begin:
                break
            ring.append(at)
            used[at] = True
        if len(ring) >= 3:
            rings.append(arr.x[origin[[walk[k] for k in ring]]])
    return rings


def _area(ring: np.ndarray) -> float:
    d = ring - ring[0]
    return float(np.sum(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]) / 2.0)


def polygons(arr: Arrangement) -> np.ndarray:
    """``(F,)`` shapely polygons of the bounded faces, holes as interior rings.

    A face walked without bridges or nested components is its walk; the others (few) are split
    into rings in Python: the shell is the ring of largest area, the rest are holes.
    """
    bridge = arr.orbit[0::2] == arr.orbit[1::2]
    special = np.zeros(arr.first.shape[0], dtype=bool)
    special[arr.orbit[0::2][bridge]] = True
    special[list(arr.holes)] = True
    out = np.empty(arr.bounded.shape[0], dtype=object)
    plain = ~special[arr.bounded]
    origin = np.column_stack([arr.u, arr.v]).reshape(-1)
    coords, rows = walks(arr.x, origin, arr.following, arr.orbit, arr.first, arr.bounded[plain])
    out[plain] = shapely.polygons(shapely.linearrings(coords, indices=rows))
    for k in np.flatnonzero(~plain):
        face = int(arr.bounded[k])
        rings = _rings(arr, face)
        for hole in arr.holes.get(face, []):
            rings += _rings(arr, hole)
        shell = max(range(len(rings)), key=lambda r: _area(rings[r]))
        out[k] = shapely.Polygon(rings[shell], [r for i, r in enumerate(rings) if i != shell])
    return out
