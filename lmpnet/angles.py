r"""The geometry of angles between springs that meet at a node: which pairs, and their angles.

An angle is a triplet ``(i, c, j)`` of nodes: the centre ``c`` and two arms ``a = x_i - x_c``,
``b = x_j - x_c`` that are both edges. Its unsigned angle ``theta = |atan2(a x b, a . b)|`` lies
in ``[0, pi]`` (``atan2`` is accurate to round-off at every angle, also near 0 and pi). The
network validates its angles with it and the bending energy (:mod:`lmpnet.bending`) is built on
it; neither is imported here.

**Choosing the angles** (:func:`choose_angles`): ``"consecutive"``, every pair of arms
consecutive in angular order around a node (``d`` pairs at a node of degree ``d >= 3``, one at
degree 2); ``"straight"``, every pair of arms at a node whose initial angle is within
``max_deviation`` of pi (the fibres of a lattice: opposite arms).
"""

from __future__ import annotations

import numpy as np

from lmpnet.errors import ParameterError

__all__ = ["DEFAULT_MAX_DEVIATION", "PAIRS", "angles_at", "arms", "choose_angles", "signed_angles"]

PAIRS = ("consecutive", "straight")
"""Which pairs of arms at a node get an angle (see :func:`choose_angles`)."""

DEFAULT_MAX_DEVIATION = np.pi / 6
"""``"straight"`` pairs: initial angle within 30 degrees of pi by default."""


def arms(x: np.ndarray, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, 2)`` arms ``a = x_i - x_c`` and ``b = x_j - x_c``."""
    centre = x[angles[:, 1]]
    return x[angles[:, 0]] - centre, x[angles[:, 2]] - centre


def signed_angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(A,)`` signed angle ``s = atan2(a x b, a . b)`` from ``a`` to ``b``, in ``(-pi, pi]``."""
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    return np.arctan2(cross, dot)


def angles_at(positions: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``(A,)`` unsigned angles ``theta`` in ``[0, pi]`` of the triplets ``(A, 3)`` at
    ``positions`` ``(N, 2)``."""
    a, b = arms(np.asarray(positions, dtype=float), np.asarray(angles))
    return np.abs(signed_angles(a, b))


def _half_edges(positions: np.ndarray, edges: np.ndarray):
    """Both directions of every edge sorted by centre node, then polar angle of the arm.

    Returns ``centre (2E,)``, ``other (2E,)``, ``start (2E,)`` (first row of the centre's
    group) and ``degree (2E,)`` (the centre's group size), in that order.
    """
    centre = np.concatenate([edges[:, 0], edges[:, 1]])
    other = np.concatenate([edges[:, 1], edges[:, 0]])
    arm = positions[other] - positions[centre]
    phi = np.arctan2(arm[:, 1], arm[:, 0])
    order = np.lexsort((other, phi, centre))  # ties in phi (overlapping arms) by node index
    centre, other = centre[order], other[order]
    first = np.r_[True, centre[1:] != centre[:-1]]
    starts = np.flatnonzero(first)
    sizes = np.diff(np.r_[starts, len(centre)])
    group = np.cumsum(first) - 1
    return centre, other, starts[group], sizes[group]


def choose_angles(
    positions: np.ndarray,
    edges: np.ndarray,
    pairs: str = "consecutive",
    max_deviation: float = DEFAULT_MAX_DEVIATION,
) -> np.ndarray:
    """``(A, 3)`` int triplets ``(i, c, j)`` of arms meeting at a node ``c``.

    Args:
        positions: ``(N, 2)`` node positions (the initial ones: they decide the order and, for
            ``"straight"``, which pairs are straight).
        edges: ``(E, 2)`` node indices of the springs.
        pairs: ``"consecutive"``: each arm with the next one counter-clockwise around ``c``
            (``d`` pairs at a node of degree ``d >= 3``, the one pair at degree 2, none at
            degree 1); ``"straight"``: every pair of arms at ``c`` with
            ``|theta - pi| <= max_deviation`` (one arm may belong to several such pairs if
            ``max_deviation`` is large).
        max_deviation: radians, for ``"straight"`` only, in ``[0, pi]``.

    Triplets come sorted by centre node, then by the polar angle of arm ``i`` (deterministic).
    No per-angle Python loop: ``"straight"`` loops over the offsets up to the largest degree.
    """
    if pairs not in PAIRS:
        raise ParameterError(f"pairs = {pairs!r}; expected one of {', '.join(map(repr, PAIRS))}")
    if not (np.isfinite(max_deviation) and 0 <= max_deviation <= np.pi):
        raise ParameterError(f"max_deviation = {max_deviation!r}; expected radians in [0, pi]")
    x = np.asarray(positions, dtype=float)
    edges = np.asarray(edges, dtype=np.int64)
    centre, other, start, degree = _half_edges(x, edges)
    row = np.arange(len(centre))
    rank = row - start  # position of the arm in its centre's angular order
    if pairs == "consecutive":
        nxt = start + (rank + 1) % np.maximum(degree, 1)
        use = (degree >= 3) | ((degree == 2) & (rank == 0))
        p, q = row[use], nxt[use]
        return np.column_stack([other[p], centre[p], other[q]])
    found = []
    for m in range(1, int(degree.max(initial=0))):
        p = row[rank + m < degree]
        q = p + m
        triplets = np.column_stack([other[p], centre[p], other[q]])
        straight = np.abs(angles_at(x, triplets) - np.pi) <= max_deviation
        found.append(np.column_stack([p[straight], triplets[straight]]))
    if not found:
        return np.empty((0, 3), dtype=np.int64)
    rows = np.concatenate(found)
    return rows[np.argsort(rows[:, 0], kind="stable"), 1:]
