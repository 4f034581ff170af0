"""The checks of a network's fields, one small validator per field.

Each takes the value as given and returns it as the network stores it (an ``int64`` or float
array, a tuple), or raises :class:`~lmpnet.errors.NetworkError` naming the field, the first
offending index and its value (freud's ``array.shape = (10, 3); expected (..., 2)``). The
network calls them in a fixed order (positions, edges, boundary, springs, cell, held nodes,
angles), so a network with two faults reports the first of that order.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from lmpnet.angles import angles_at
from lmpnet.errors import NetworkError

__all__ = [
    "box",
    "check_angles",
    "check_boundary",
    "check_cell",
    "check_each",
    "check_edges",
    "check_held",
    "check_held_positions",
    "check_l_tri",
    "check_lengths",
    "check_periodic",
    "check_positions",
    "check_stiffness",
    "check_two_d_only",
    "edge_keys",
    "finite_rows",
    "first_bad",
    "frozen",
    "has_edges",
    "per_item",
]

CELL_NAMES = {2: ("xlo", "ylo", "xhi", "yhi"), 3: ("xlo", "ylo", "zlo", "xhi", "yhi", "zhi")}
"""The names of the ``cell`` bounds in 2D and 3D."""


def frozen(array: np.ndarray) -> np.ndarray:
    """A read-only copy of ``array``."""
    array = np.array(array, copy=True)
    array.setflags(write=False)
    return array


def first_bad(mask: np.ndarray) -> int:
    """The index of the first True of ``mask``."""
    return int(np.flatnonzero(mask)[0])


def per_item(name: str, value, count: int, dtype, default, per: str = "edge") -> np.ndarray:
    """``value`` (``default`` if None; a scalar is repeated) as a ``(count,)`` array."""
    if value is None:
        value = default
    array = np.asarray(value, dtype=dtype)
    if array.ndim == 0:
        array = np.full(count, array, dtype=dtype)
    if array.shape != (count,):
        raise NetworkError(f"{name}.shape = {array.shape}; expected ({count},) (one per {per})")
    return array


def check_each(name: str, values: np.ndarray, ok: np.ndarray, rule: str) -> np.ndarray:
    """``values`` if ``ok`` everywhere; else ``"name[i] = value; rule"`` of the first not ok."""
    if not ok.all():
        i = first_bad(~ok)
        raise NetworkError(f"{name}[{i}] = {float(values[i])!r}; {rule}")
    return values


def finite_rows(name: str, x: np.ndarray, count: str = "") -> np.ndarray:
    """``x`` ``(N, d)`` if every row is finite; else ``"name[i] = [...] is not finite"`` (with
    the number of such rows, as ``count`` names them, if given)."""
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        i = first_bad(bad)
        many = f" ({int(bad.sum())} non-finite {count})" if count else ""
        raise NetworkError(f"{name}[{i}] = {x[i].tolist()} is not finite{many}")
    return x


def box(cell, tilt: float) -> np.ndarray:
    """``(2, 2)`` the periodic cell's vectors as rows: ``a = (Lx, 0)``, ``b = (tilt, Ly)``."""
    xlo, ylo, xhi, yhi = cell
    return np.array([[xhi - xlo, 0.0], [tilt, yhi - ylo]])


def edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Sorted unique keys ``min * n + max`` of undirected edges."""
    return np.sort(np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1]))


def has_edges(keys: np.ndarray, pairs: np.ndarray, n: int) -> np.ndarray:
    """``(P,)`` bool: is each node pair ``(P, 2)`` an edge (``keys`` from :func:`edge_keys`)?"""
    if len(keys) == 0:
        return np.zeros(len(pairs), dtype=bool)
    query = np.minimum(pairs[:, 0], pairs[:, 1]) * n + np.maximum(pairs[:, 0], pairs[:, 1])
    where = np.clip(np.searchsorted(keys, query), 0, len(keys) - 1)
    return keys[where] == query


def _check_rows(name: str, rows: np.ndarray, n: int, twice: np.ndarray, what: str) -> None:
    """Every node index of ``rows`` in ``[0, n)``, and no row where ``twice`` (one node used
    twice), else ``"name[i] = [...] is out of range"`` or ``"name[i] = [...] what"``."""
    out = (rows < 0) | (rows >= n)
    if out.any():
        i = first_bad(out.any(axis=1))
        raise NetworkError(f"{name}[{i}] = {rows[i].tolist()} is out of range [0, {n})")
    if twice.any():
        i = first_bad(twice)
        raise NetworkError(f"{name}[{i}] = {rows[i].tolist()} {what}")


# -- the fields -----------------------------------------------------------------------------------


def check_positions(positions) -> np.ndarray:
    """``(N, 2)`` or ``(N, 3)`` finite floats."""
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] not in (2, 3):
        raise NetworkError(f"positions.shape = {positions.shape}; expected (N, 2) or (N, 3)")
    return finite_rows("positions", positions, count="node(s)")


def check_edges(edges, n: int) -> np.ndarray:
    """``(E, 2)`` int64 node indices in ``[0, n)``, ``E >= 1``: no self-loop, no edge twice."""
    edges = np.asarray(edges)
    if edges.size == 0:
        raise NetworkError("edges is empty: a network needs at least one spring")
    if edges.ndim != 2 or edges.shape[1] != 2:
        raise NetworkError(f"edges.shape = {edges.shape}; expected (E, 2)")
    if not np.issubdtype(edges.dtype, np.integer):
        raise NetworkError(f"edges.dtype = {edges.dtype}; expected an integer type")
    edges = edges.astype(np.int64)
    _check_rows("edges", edges, n, edges[:, 0] == edges[:, 1], "is a self-loop")
    key = np.sort(edges, axis=1)
    key = key[:, 0] * n + key[:, 1]
    _, counts = np.unique(key, return_counts=True)
    if (counts > 1).any():
        where = np.flatnonzero(key == np.unique(key)[counts > 1][0])
        raise NetworkError(
            f"edges{where.tolist()} repeat the edge {edges[where[0]].tolist()} "
            f"({int((counts > 1).sum())} repeated edge(s))"
        )
    return edges


def check_boundary(boundary, n: int) -> np.ndarray:
    """``(n,)`` bool with at least one True."""
    boundary = np.asarray(boundary)
    if boundary.shape != (n,):
        raise NetworkError(f"boundary.shape = {boundary.shape}; expected ({n},)")
    if boundary.dtype != bool:
        raise NetworkError(f"boundary.dtype = {boundary.dtype}; expected bool")
    if not boundary.any():
        raise NetworkError("boundary has no True entry: no node is held, nothing fixes the net")
    return boundary


def check_periodic(images, tilt, cell, n_edges: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``images`` checked (``(E, 2)`` int64) and the shifts ``images @ box`` they make, or
    ``(None, None)`` (then ``tilt`` must be 0)."""
    if not np.isfinite(tilt):
        raise NetworkError(f"tilt = {tilt!r}; expected a finite number")
    if images is None:
        if tilt != 0:
            raise NetworkError(f"tilt = {tilt!r} needs a periodic network (images)")
        return None, None
    if cell is None:
        raise NetworkError("a periodic network (images given) needs its cell")
    images = np.asarray(images)
    if images.shape != (n_edges, 2) or not np.issubdtype(images.dtype, np.integer):
        raise NetworkError(f"images: shape {images.shape}, dtype {images.dtype}; expected "
                           f"({n_edges}, 2) integers (one cell shift per edge)")  # fmt: skip
    images = images.astype(np.int64)
    return images, images @ box(cell, tilt)


def check_stiffness(k, n_edges: int) -> np.ndarray:
    """``(E,)`` spring constants, finite and > 0 (a scalar is every edge's)."""
    k = per_item("k", k, n_edges, float, 1.0)
    return check_each("k", k, np.isfinite(k) & (k > 0), "spring constants must be finite and > 0")


def check_lengths(l0, rest_length, stiffness_disorder, lengths: np.ndarray):
    """``(l0, rest_length, stiffness_disorder)`` per edge: ``l0 >= 0`` (default ``lengths``),
    ``rest_length >= 0``, both finite; ``l0 > 0`` where ``stiffness_disorder``."""
    e = len(lengths)
    l0 = per_item("l0", l0, e, float, lengths)
    check_each("l0", l0, np.isfinite(l0) & (l0 >= 0), "initial lengths must be finite and >= 0")
    rest = per_item("rest_length", rest_length, e, float, 0.0)
    check_each("rest_length", rest, np.isfinite(rest) & (rest >= 0), "must be finite and >= 0")
    sd = per_item("stiffness_disorder", stiffness_disorder, e, bool, False)
    bad = sd & (l0 <= 0)
    if bad.any():
        b = first_bad(bad)
        raise NetworkError(
            f"l0[{b}] = {float(l0[b])!r} with stiffness_disorder[{b}] = True: k/l0 is "
            "undefined for a zero initial length"
        )
    return l0, rest, sd


def check_cell(cell, positions: np.ndarray) -> tuple[float, ...]:
    """``cell`` as ``(lo..., hi...)`` floats with every ``hi > lo`` (default: the bounding box
    of ``positions``)."""
    dim = positions.shape[1]
    names = CELL_NAMES[dim]
    if cell is None:
        lo, hi = positions.min(axis=0), positions.max(axis=0)
        checked = tuple(float(c) for c in (*lo, *hi))
    else:
        checked = tuple(float(c) for c in cell)
        if len(checked) != 2 * dim or not np.isfinite(checked).all():
            raise NetworkError(f"cell = {cell!r}; expected finite ({', '.join(names)})")
    if not all(checked[dim + a] > checked[a] for a in range(dim)):
        given = "" if cell is not None else " (the bounding box of positions: pass cell)"
        raise NetworkError(f"cell = {checked}{given}; expected every hi > lo ({', '.join(names)})")
    return checked


def check_two_d_only(dim: int, images, angles) -> None:
    """A 3D network can be neither periodic nor bent."""
    if dim == 3 and (images is not None or (angles is not None and np.size(angles))):
        raise NetworkError("a 3D network can be neither periodic nor bent (images, angles: "
                           "2D only)")  # fmt: skip


def check_l_tri(l_tri) -> float:
    """The lattice spacing, a finite length > 0."""
    if not (np.isfinite(l_tri) and l_tri > 0):
        raise NetworkError(f"l_tri = {l_tri!r}; expected a finite length > 0")
    return float(l_tri)


def check_held_positions(held, n_held: int, dim: int) -> np.ndarray | None:
    """``held_positions`` as a ``(n_held, dim)`` finite float array, or None."""
    if held is None:
        return None
    held = np.asarray(held, dtype=float)
    if held.shape != (n_held, dim):
        raise NetworkError(f"held_positions.shape = {held.shape}; expected ({n_held}, {dim}) "
                           "(one row per held node, in node order)")  # fmt: skip
    return finite_rows("held_positions", held)


def check_held(n: int, edges: np.ndarray, boundary: np.ndarray) -> None:
    """Raise if an interior node is isolated or in a piece touching no boundary node."""
    adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    n_pieces, labels = connected_components(adjacency, directed=False)
    held = np.zeros(n_pieces, dtype=bool)
    held[labels[boundary]] = True
    floppy = ~held[labels]
    if not floppy.any():
        return
    isolated = floppy & (np.bincount(edges.ravel(), minlength=n) == 0)
    if isolated.any():
        raise NetworkError(
            f"node {first_bad(isolated)} is interior and has no edge ({int(isolated.sum())} "
            "isolated interior node(s)): nothing holds it"
        )
    members = np.flatnonzero(labels == labels[first_bad(floppy)])
    raise NetworkError(
        f"nodes {members[:10].tolist()}{'...' if len(members) > 10 else ''} form a piece of "
        f"{len(members)} node(s) that touches no boundary node ({int(floppy.sum())} floppy "
        "node(s) in all): it cannot be held"
    )


# -- angles ---------------------------------------------------------------------------------------


def _check_triplets(angles, n: int, edges: np.ndarray) -> None:
    """Every angle's nodes in range, two different arms, both edges, no angle twice."""
    _check_rows("angles", angles, n, angles[:, 0] == angles[:, 2], "has the same arm twice")
    keys = edge_keys(edges, n)
    for arm, cols in (("(i, c)", [0, 1]), ("(c, j)", [1, 2])):
        missing = ~has_edges(keys, angles[:, cols], n)
        if missing.any():
            a = first_bad(missing)
            raise NetworkError(
                f"angles[{a}] = {angles[a].tolist()}: its arm {arm} = "
                f"{angles[a, cols].tolist()} is not an edge"
            )
    if len(angles) == 0:
        return
    key = np.column_stack(
        [angles[:, 1], angles[:, [0, 2]].min(axis=1), angles[:, [0, 2]].max(axis=1)]
    )
    order = np.lexsort(key.T[::-1])  # by centre, then the two arms (faster than unique)
    same = (key[order[1:]] == key[order[:-1]]).all(axis=1)
    if same.any():
        repeated = key[order[first_bad(same)]]
        where = np.flatnonzero((key == repeated).all(axis=1))
        raise NetworkError(
            f"angles{where.tolist()} repeat the angle {angles[where[0]].tolist()} "
            f"({int(same.sum())} repeat(s))"
        )


def check_angles(n, edges, positions, angles, bending_k, theta0, periodic: bool = False):
    """Validated ``angles (A, 3)`` int64, ``bending_k (A,)`` > 0 and ``theta0 (A,)`` in
    ``[0, pi]`` (default: the angles at ``positions``); no angle on a ``periodic`` network."""
    angles = np.empty((0, 3), dtype=np.int64) if angles is None else np.asarray(angles)
    if angles.size == 0:
        angles = np.empty((0, 3), dtype=np.int64)
    if angles.ndim != 2 or angles.shape[1] != 3:
        raise NetworkError(f"angles.shape = {angles.shape}; expected (A, 3)")
    if not np.issubdtype(angles.dtype, np.integer):
        raise NetworkError(f"angles.dtype = {angles.dtype}; expected an integer type")
    angles = angles.astype(np.int64)
    n_angles = len(angles)
    if n_angles == 0 and bending_k is not None and np.ndim(bending_k) == 0 and theta0 is None:
        return angles, np.empty(0), np.empty(0)  # no bending: nothing to check or pay for
    _check_triplets(angles, n, edges)
    kb = per_item("bending_k", bending_k, n_angles, float, 1.0, per="angle")
    check_each("bending_k", kb, np.isfinite(kb) & (kb > 0), "must be finite and > 0")
    if theta0 is None:
        theta0 = angles_at(positions, angles)
    theta0 = per_item("theta0", theta0, n_angles, float, 0.0, per="angle")
    ok = np.isfinite(theta0) & (theta0 >= 0) & (theta0 <= np.pi)
    check_each("theta0", theta0, ok, "expected radians in [0, pi]")
    if n_angles and periodic:
        raise NetworkError(
            f"{n_angles} angle(s) on a periodic network: bending measures its arms from "
            "the positions, not across the cell's sides; bend a network held at its boundary"
        )
    return angles, kb, theta0
