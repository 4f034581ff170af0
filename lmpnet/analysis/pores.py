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

Nothing here is normalized: areas are in the units of ``positions`` squared; see
:func:`lmpnet.analysis.measures.pore_areas` for areas over ``A0 = sqrt(3)/4 l_tri^2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from lmpnet.errors import NetworkError

__all__ = ["GRID", "Faces", "count_crossings", "faces"]

GRID = 1e-9
"""Default snap-rounding grid of the noding, in the units of the positions (``l_tri``)."""


@dataclass(frozen=True, eq=False)
class Faces:
    """The bounded faces of a drawn network.

    Attributes:
        polygons: ``(F,)`` object array of ``shapely.Polygon``, one per face (holes included as
            interior rings). Order: as GEOS returns them (no meaning).
        areas: ``(F,)`` float, each face's area (its polygon's area, holes subtracted), in the
            units of the positions squared.
        n_edges: number of edges drawn.
        n_segments: number of segments after noding (``n_edges + 2 n_crossings`` when every
            crossing is a proper crossing of two edges).
        n_crossings: number of pairs of edges whose segments properly cross (interiors meet at
            one point), see :func:`count_crossings`.
        n_dangles: noded segments dropped because one end hangs free.
        n_cut_edges: noded segments dropped because they bound the same face on both sides.
        grid_size: the snap-rounding grid of the noding (None: floating-point noding).
    """

    polygons: np.ndarray
    areas: np.ndarray
    n_edges: int
    n_segments: int
    n_crossings: int
    n_dangles: int
    n_cut_edges: int
    grid_size: float | None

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


def faces(positions: np.ndarray, edges: np.ndarray, *, grid_size: float | None = GRID) -> Faces:
    """The bounded faces (pores) of the network drawn with straight edges at ``positions``.

    Crossing edges are split at their crossings before faces are found (see the module
    docstring). The outer face is never returned. Vectorized: ~0.15 s for 8485 edges.

    Args:
        positions: ``(N, 2)`` node positions (any configuration: initial, relaxed, sheared).
        edges: ``(E, 2)`` node indices of the edges.
        grid_size: snap-rounding grid of the noding, in the units of ``positions``; None for
            floating-point noding (exact to round-off, but can fail on degenerate drawings).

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
        polygons=polygons[keep],
        areas=areas[keep],
        n_edges=int(e.shape[0]),
        n_segments=int(noded.shape[0]),
        n_crossings=count_crossings(x, e),
        n_dangles=int(shapely.get_num_geometries(dangles)),
        n_cut_edges=int(shapely.get_num_geometries(cuts)),
        grid_size=None if grid_size is None else float(grid_size),
    )
