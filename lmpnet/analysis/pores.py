"""Pores: the bounded faces of a network drawn in the plane.

Each edge is drawn as the straight segment between its two nodes. Where segments cross (class IV
nearest-neighbour networks have crossing edges) they are split at the crossing by shapely's
noding (``shapely.unary_union`` of the segments, GEOS OverlayNG), and
the faces of the resulting planar arrangement are found with ``shapely.polygonize_full``:

    segments --unary_union--> noded segments --polygonize_full--> bounded faces (polygons)

Noding is done by snap rounding on a grid of ``grid_size`` (default :data:`GRID` = 1e-9, in the
units of the positions: ``l_tri`` for lmpnet's networks): every vertex and crossing moves by at
most half a grid step, so areas change by ~1e-9 relative, far below any physical meaning, and
the noding is robust for any input. Plain floating-point noding (``grid_size=None``) is exact to
round-off but not robust: on a relaxed class IV network (harmonic, zero rest length), where
springs collapse whole pieces onto points and lines (hundreds of bonds shorter than 1e-9), it
produced an invalid, self-intersecting ring.

Only bounded faces are produced, so the outer (unbounded) face is excluded by construction.
Edges that bound no face are dropped and counted: *dangles* (an end hangs free) and *cut edges*
(a bridge with the same face on both sides). A face may have holes: a block of the network that
sits inside a face, joined to its rim only by a bridge or not at all, is a hole of that face.
A face's area is its polygon's area (holes subtracted), and the hole is also a face of its own,
so every point of the drawn network's interior is counted exactly once:
``sum(areas) == area(union of faces)``.

**Fast path.** Most drawings have no crossings at all (the lattice classes, relaxed or not).
For them :func:`faces` first tries the planar embedding that the drawing itself defines: the
half-edges at every node sorted by angle (the rotation system), each face the orbit of
``next(u -> v) = the half-edge out of v just clockwise of v -> u``, its signed area the shoelace
sum over its half-edges. This is the drawing's face structure exactly when it is a plane
embedding, which is checked, not assumed: the graph is connected, Euler's formula
``V - E + F = 2`` holds, exactly one face (the outer one) is negatively oriented, and the bounded
faces' areas add up to the outer one's to round-off (a crossing makes two faces overlap, so
their sum would exceed it). Edges shorter than the grid (twin nodes collapsed onto one point)
are contracted first, as snap rounding would. Drawings with two edges leaving a node in the
same direction, bridges or dangles (an edge with the same face on both sides), or a face that
visits a node twice go to the arrangement path (below) or the noding. Vectorized numpy and scipy's
``connected_components``; measured ~1 s for 3e5 edges instead of ~30 s, 3 s for 3e6 edges
instead of 160 s and 7 GB, linear in ``E`` up to the sorts.

**Arrangement path.** Drawings of :data:`NODING_BELOW` edges or more that are not plane
embeddings (crossings: class IV; collapsed pieces, dangles, bridges, several pieces: relaxed
class III, class IV) are noded in numpy by :mod:`lmpnet.analysis.arrangement`: vertices rounded
to the grid as GEOS rounds them, proper crossings split exactly, the few segments that come
closer than ``4 grid_size`` other than at a shared node (with everything joined to them by
crossings) noded by shapely on the same grid, the faces walked from the rotation system as
above, pieces nested in faces subtracted as holes. Same faces, areas to the grid and dangle /
cut-edge counts as the noding (tested); ~20 CPU s and ~1 GB for a relaxed 1e6-node class IV
network, where the noding takes ~170 s and ~4 GB. Smaller drawings keep the noding (under
~0.3 s there); ``method="arrangement"`` asks for the arrangement path at any size.

Nothing here is normalized: areas are in the units of ``positions`` squared; see
:func:`lmpnet.analysis.measures.pore_areas` for areas over ``A0 = sqrt(3)/4 l_tri^2``.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lmpnet.analysis.arrangement import arrangement, orbits, polygons, rotation, walks
from lmpnet.errors import NetworkError

__all__ = [
    "GRID",
    "METHODS",
    "NODING_BELOW",
    "Faces",
    "arrangement_faces",
    "count_crossings",
    "faces",
    "plane_faces",
]

GRID = 1e-9
"""Default snap-rounding grid of the noding, in the units of the positions (``l_tri``)."""


@dataclass(frozen=True, eq=False)
class Faces:
    """The bounded faces of a drawn network.

    Attributes:
        polygons: ``(F,)`` object array of ``shapely.Polygon``, one per face (holes included as
            interior rings). Order: as GEOS returns them (no meaning), or the plane path's face
            order. A property: ``shapes`` holds them, or the function that builds them (the
            plane path builds them on first use: 0.7 s of its 1 s at 3e5 edges).
        areas: ``(F,)`` float, each face's area (its polygon's area, holes subtracted), in the
            units of the positions squared.
        n_edges: number of edges drawn.
        n_segments: number of segments after noding (``n_edges + 2 n_crossings`` when every
            crossing is a proper crossing of two edges).
        n_crossings: number of pairs of edges whose segments properly cross (interiors meet at
            one point), see :func:`count_crossings`.
        n_dangles: noded segments dropped because one end hangs free.
        n_cut_edges: noded segments dropped because they bound the same face on both sides.
        grid_size: the snap-rounding grid of the noding (None: floating-point noding, or the
            plane-embedding path, which needs none).
        method: ``"plane"`` (the drawing was proven a plane embedding and its faces read off
            directly), ``"arrangement"`` (noded in numpy, :func:`arrangement_faces`) or
            ``"noding"`` (shapely noding and polygonize). The arrangement path counts
            ``n_crossings`` among the edges after merging the nodes that round to one grid
            point (:func:`count_crossings` counts the unmerged edges: more where pieces
            collapsed), and ``n_segments`` after dropping repeated segments.
    """

    shapes: np.ndarray | Callable[[], np.ndarray]
    areas: np.ndarray
    n_edges: int
    n_segments: int
    n_crossings: int
    n_dangles: int
    n_cut_edges: int
    grid_size: float | None
    method: str = "noding"

    @functools.cached_property
    def polygons(self) -> np.ndarray:
        """``(F,)`` shapely polygons (built on first use by the plane-embedding path)."""
        return self.shapes() if callable(self.shapes) else self.shapes

    @property
    def n_faces(self) -> int:
        return int(self.areas.shape[0])

    @property
    def total_area(self) -> float:
        """Sum of the face areas (= area of their union, since faces do not overlap)."""
        return float(self.areas.sum())

    @property
    def n_holes(self) -> np.ndarray:
        """``(F,)`` int, the number of holes (interior rings) of each face."""
        return shapely.get_num_interior_rings(self.polygons)

    def __repr__(self) -> str:
        return (
            f"Faces(n_faces={self.n_faces}, total_area={self.total_area:.6g}, "
            f"n_edges={self.n_edges}, n_crossings={self.n_crossings}, "
            f"n_dangles={self.n_dangles}, n_cut_edges={self.n_cut_edges})"
        )


def _check(positions: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(positions, dtype=float)
    if x.ndim != 2 or x.shape[1] != 2:
        raise NetworkError(f"positions.shape = {x.shape}; expected (N, 2)")
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"positions[{i}] = {x[i].tolist()} is not finite")
    e = np.asarray(edges)
    if e.ndim != 2 or e.shape[1] != 2 or not np.issubdtype(e.dtype, np.integer):
        raise NetworkError(f"edges: shape {e.shape}, dtype {e.dtype}; expected (E, 2) integers")
    out = (e < 0) | (e >= x.shape[0])
    if out.any():
        b = int(np.flatnonzero(out.any(axis=1))[0])
        raise NetworkError(f"edges[{b}] = {e[b].tolist()} is out of range [0, {x.shape[0]})")
    return x, e


def _orientation(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Rowwise sign of ``(b - a) x (c - a)``: +1 left turn, -1 right turn, 0 collinear."""
    return np.sign(
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )


def count_crossings(positions: np.ndarray, edges: np.ndarray) -> int:
    """The number of pairs of edges whose straight segments properly cross.

    A proper crossing: the two segments share no node and each one's endpoints lie strictly on
    opposite sides of the other's line. Touching at an endpoint, T-junctions and collinear
    overlaps are not counted (noding in :func:`faces` handles them all the same). Candidate
    pairs come from a shapely ``STRtree`` of bounding boxes, the test is vectorized numpy.

    Args:
        positions: ``(N, 2)`` node positions.
        edges: ``(E, 2)`` node indices.

    Returns:
        The number of crossing pairs.
    """
    x, e = _check(positions, edges)
    lines = shapely.linestrings(x[e])
    i, j = shapely.STRtree(lines).query(lines)
    keep = i < j
    i, j = i[keep], j[keep]
    shared = (e[i][:, :, None] == e[j][:, None, :]).any(axis=(1, 2))
    i, j = i[~shared], j[~shared]
    p, q, r, s = x[e[i, 0]], x[e[i, 1]], x[e[j, 0]], x[e[j, 1]]
    crossing = (_orientation(p, q, r) * _orientation(p, q, s) < 0) & (
        _orientation(r, s, p) * _orientation(r, s, q) < 0
    )
    return int(crossing.sum())


METHODS = ("auto", "noding", "arrangement")

NODING_BELOW = 10_000
"""``method="auto"`` nodes drawings of fewer edges than this with shapely (under ~0.3 s there),
larger ones by :mod:`lmpnet.analysis.arrangement` (same faces and areas to the grid)."""


def faces(
    positions: np.ndarray,
    edges: np.ndarray,
    *,
    grid_size: float | None = GRID,
    method: str = "auto",
) -> Faces:
    """The bounded faces (pores) of the network drawn with straight edges at ``positions``.

    Crossing edges are split at their crossings before faces are found (see the module
    docstring); drawings proven to be plane embeddings take the fast path instead
    (:func:`plane_faces`), and large drawings the arrangement path (:func:`arrangement_faces`).
    The outer face is never returned. Vectorized: ~0.15 s for 8485 edges by noding, ~0.02 s by
    the fast path.

    Args:
        positions: ``(N, 2)`` node positions (any configuration: initial, relaxed, sheared).
        edges: ``(E, 2)`` node indices of the edges.
        grid_size: snap-rounding grid of the noding, in the units of ``positions``; None for
            floating-point noding (exact to round-off, but can fail on degenerate drawings).
        method: ``"auto"`` (the plane path where it applies, else the arrangement path from
            :data:`NODING_BELOW` edges on, else noding), ``"noding"`` (always shapely) or
            ``"arrangement"`` (the plane path skipped, the arrangement path at any size;
            noding where its checks fail or ``grid_size`` is None).

    Returns:
        A :class:`Faces` with the polygons and their areas (units of ``positions`` squared).

    Raises:
        NetworkError: malformed positions or edges, a bad ``grid_size``, or a drawing the
            noding could not handle (only with ``grid_size=None``).

    Example:
        >>> import numpy as np
        >>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
        >>> edges = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]])
        >>> f = faces(square, edges)  # both diagonals: they cross at the centre
        >>> f.n_faces, f.n_crossings, f.areas.tolist()
        (4, 1, [0.25, 0.25, 0.25, 0.25])
    """
    x, e = _check(positions, edges)
    if grid_size is not None and not (np.isfinite(grid_size) and grid_size > 0):
        raise NetworkError(f"grid_size = {grid_size!r}; expected a finite grid > 0, or None")
    if method not in METHODS:
        raise NetworkError(f"method = {method!r}; expected one of {', '.join(METHODS)}")
    planar = plane_faces(x, e, grid_size or 0.0) if method == "auto" else None
    if planar is not None:
        return planar
    big = method == "arrangement" or (method == "auto" and e.shape[0] >= NODING_BELOW)
    if big and grid_size is not None:
        drawn = arrangement_faces(x, e, grid_size)
        if drawn is not None:
            return drawn
    lines = shapely.linestrings(x[e])
    advice = "" if grid_size is None else f" even on a grid of {grid_size:g}"
    try:
        noded = shapely.get_parts(shapely.unary_union(lines, grid_size=grid_size))
    except shapely.errors.GEOSException as error:
        raise NetworkError(f"noding the drawn edges failed{advice}: {error}") from error
    polygons, cuts, dangles, invalid = shapely.polygonize_full(noded)
    if not shapely.is_empty(invalid):
        # Only floating-point noding of a degenerate drawing gets here (rings of a proper
        # noding cannot self-intersect): say so rather than return wrong faces.
        raise NetworkError(
            f"polygonize found {shapely.get_num_geometries(invalid)} self-intersecting ring(s) "
            f"after noding{advice}: the drawing is degenerate (collapsed or collinear edges); "
            "use snap rounding (grid_size > 0)"
        )
    polygons = shapely.get_parts(polygons)
    areas = shapely.area(polygons)
    # Zero-area faces could only come from degenerate (collinear) rings: not pores.
    keep = areas > 0
    return Faces(
        shapes=polygons[keep],
        areas=areas[keep],
        n_edges=int(e.shape[0]),
        n_segments=int(noded.shape[0]),
        n_crossings=count_crossings(x, e),
        n_dangles=int(shapely.get_num_geometries(dangles)),
        n_cut_edges=int(shapely.get_num_geometries(cuts)),
        grid_size=None if grid_size is None else float(grid_size),
    )


def arrangement_faces(positions: np.ndarray, edges: np.ndarray, grid_size: float = GRID
                      ) -> Faces | None:  # fmt: skip
    """The bounded faces of any drawing, noded in numpy (:mod:`lmpnet.analysis.arrangement`).

    Crossings, dangles, bridges, nested pieces and collapsed pieces are all handled; the
    segments that come closer than ``4 grid_size`` other than at a shared node (and those
    joined to them by crossings) are noded by shapely with the same grid. None when the result
    fails its checks (then :func:`faces` nodes the whole drawing with shapely). ~20 s and
    ~1 GB for a relaxed 1e6-node class IV network, where noding takes ~170 s and ~4 GB.
    """
    x, e = _check(positions, edges)
    if e.shape[0] == 0:
        return None
    drawn = arrangement(x, e, grid_size)
    if drawn is None:
        return None
    return Faces(
        shapes=functools.partial(polygons, drawn),
        areas=drawn.areas,
        n_edges=int(e.shape[0]),
        n_segments=int(drawn.u.shape[0]),
        n_crossings=drawn.n_crossings,
        n_dangles=drawn.n_dangles,
        n_cut_edges=drawn.n_cut_edges,
        grid_size=float(grid_size),
        method="arrangement",
    )


def plane_faces(positions: np.ndarray, edges: np.ndarray, min_length: float = GRID) -> Faces | None:
    """The bounded faces of a drawing that is a plane embedding, or None (module docstring).

    None means "not proven planar and simple" (crossings, bridges, dangles, zero-length edges,
    ties of direction, a disconnected graph, a face visiting a node twice): :func:`faces` then
    nodes the drawing with shapely. The faces are the same either way (tested); this path is
    exact (no snap rounding), so ``grid_size`` is None in its result. Edges shorter than
    ``min_length`` (pieces of relaxed networks collapsed onto a point) are contracted first, as
    snap rounding on a grid of that size merges them, and the repeated edges dropped
    (``n_segments`` counts the edges left); a drawing that is still not a plane embedding
    (pieces collapsed onto a line cross or overlap) goes to noding.
    """
    x, e = _check(positions, edges)
    if e.shape[0] == 0 or np.any(e[:, 0] == e[:, 1]):
        return None
    d = x[e[:, 1]] - x[e[:, 0]]
    short = np.hypot(d[:, 0], d[:, 1]) < max(min_length, np.finfo(float).tiny)
    if not short.any():
        return _plane(x, e)
    # Collapsed pieces (twin nodes pulled onto one point): contract every edge shorter than
    # min_length, as snap rounding on that grid would, and drop the repeated edges this makes.
    n = x.shape[0]
    _, label = connected_components(
        coo_matrix((np.ones(int(short.sum())), (e[short, 0], e[short, 1])), shape=(n, n)),
        directed=False,
    )
    first = np.full(label.max() + 1, n)
    np.minimum.at(first, label, np.arange(n))
    merged = np.sort(label[e], axis=1)
    merged = np.unique(merged[merged[:, 0] != merged[:, 1]], axis=0)
    faces_ = _plane(x[first], merged)
    if faces_ is None:
        return None
    return dataclasses.replace(faces_, n_edges=int(e.shape[0]))


def _plane(x: np.ndarray, e: np.ndarray) -> Faces | None:
    """:func:`plane_faces` of a drawing with no edge shorter than its ``min_length``."""
    n, m = x.shape[0], e.shape[0]
    if m == 0:
        return None
    pieces, _ = connected_components(
        coo_matrix((np.ones(m), (e[:, 0], e[:, 1])), shape=(n, n)), directed=False
    )
    if pieces != 1:
        return None  # not one connected drawing (isolated nodes included)
    rotated = rotation(x, e[:, 0], e[:, 1])  # half-edge 2b: e[b,0] -> e[b,1]; 2b + 1 reverse
    if rotated is None:
        return None  # two edges leave a node in the same direction: overlapping segments
    origin, following = rotated
    target = e[:, ::-1].reshape(-1)
    face = orbits(following)
    n_faces = int(face.max()) + 1
    if n - m + n_faces != 2 or np.any(face[0::2] == face[1::2]):
        return None  # not genus 0, or a bridge / dangle (same face on both sides)
    if _revisits(face, origin, n):
        return None  # a face visits a node twice (blocks joined at one node)
    # Shoelace about each face's first vertex (absolute coordinates would lose ~eps |x|^2).
    first = np.full(n_faces, 2 * m)
    np.minimum.at(first, face, np.arange(2 * m))
    a, b = x[origin] - x[origin[first[face]]], x[target] - x[origin[first[face]]]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    signed = np.bincount(face, weights=cross, minlength=n_faces) / 2.0
    negative = np.flatnonzero(signed < 0)
    if len(negative) != 1 or np.any(signed == 0):
        return None
    bounded = np.ones(n_faces, dtype=bool)
    bounded[negative] = False
    areas = signed[bounded]
    scale = np.abs(cross).sum() / 2.0
    if abs(areas.sum() + signed[negative[0]]) > 64 * np.finfo(float).eps * scale:
        return None  # bounded faces overlap: the drawing has crossings
    return Faces(
        shapes=functools.partial(_rings, x, origin, following, face, first, bounded),
        areas=areas,
        n_edges=m,
        n_segments=m,
        n_crossings=0,
        n_dangles=0,
        n_cut_edges=0,
        grid_size=None,
        method="plane",
    )


def _revisits(face: np.ndarray, origin: np.ndarray, n: int) -> bool:
    """True if some face has two half-edges leaving the same node.

    Keys ``face * n + origin`` in int64: scipy's component labels are int32, in which the keys
    of a 1e6-node network wrap around and collide (seen: relaxed class I, 1e6 nodes).
    """
    visits = np.sort(face.astype(np.int64) * n + origin)
    return bool(np.any(visits[1:] == visits[:-1]))


def _rings(x, origin, following, face, first, bounded) -> np.ndarray:
    """Polygons of the bounded faces, vertices in walk order (counterclockwise)."""
    coords, rows = walks(x, origin, following, face, first, np.flatnonzero(bounded))
    return shapely.polygons(shapely.linearrings(coords, indices=rows))
