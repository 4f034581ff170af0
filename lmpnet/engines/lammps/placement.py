"""Where a session puts its atoms, and how its deck says so exactly.

A :class:`~lmpnet.engines.lammps.session.Session` moves the atoms to each new start in memory;
its deck must reach the same bits. This module holds what that takes:

- :func:`shear_strain`: the ``gamma`` whose shear ``x += gamma (y - y_c)`` of a kept state is
  the start bit for bit (the deck writes it into an atom-style formula);
- :func:`write_positions`: the one-frame dump a deck reads (``read_dump``) for a start no
  formula expresses;
- a periodic cell's side of it: the tilt LAMMPS holds (:func:`lammps_tilt`), the networks that
  differ only in it (:func:`same_but_tilt`: one session shears a cell by tilting it), and the
  unwrapped positions of LAMMPS's wrapped ones and image flags (:func:`unwrapped`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lmpnet.engines.lammps.datafile import periodic_box
from lmpnet.network import Network

__all__ = ["lammps_tilt", "same_but_tilt", "shear_strain", "unwrapped", "write_positions"]


def shear_strain(state: np.ndarray, start: np.ndarray, y_c: float) -> float | None:
    """A ``gamma`` with ``sheared_positions(state, gamma) == start`` bit for bit, or None.

    ``x + gamma (y - y_c)`` rounds, so ``gamma`` is not read off one atom (the quotient is
    thousands of ulps off where ``|x| >> |gamma (y - y_c)|``); but it is monotone in ``gamma``
    for each atom, so the ``gamma`` that give each atom's ``x`` exactly form an interval of
    doubles, found by bisection (:func:`_exact_interval`) on the atoms farthest from ``y_c``
    (then on all, if those admit a ``gamma`` that another atom refuses). Of the common interval
    the shortest decimal is taken: the deck reads ``0.001``, not ``0.0010000000000000152``."""
    d = state[:, 1] - y_c
    moved = d != 0
    if not np.array_equal(start[~moved, 0], state[~moved, 0]) or not moved.any():
        return None
    far = np.argsort(-np.abs(d))[: min(64, int(moved.sum()))]
    for atoms in (far, np.flatnonzero(moved)):
        lo, hi = _exact_interval(state[atoms, 0], d[atoms], start[atoms, 0])
        if lo > hi:
            return None
        middle = float(_double(lo + (hi - lo) // 2))
        for digits in range(1, 18):
            gamma = float(f"{middle:.{digits}g}")
            if lo <= _key(gamma) <= hi:
                break
        shifted = state.copy()
        shifted[:, 0] += gamma * d
        if np.array_equal(shifted, start):
            return gamma
    return None


def _exact_interval(x: np.ndarray, d: np.ndarray, target: np.ndarray) -> tuple[int, int]:
    """The ordered keys (:func:`_key`) ``[lo, hi]`` of the doubles ``g`` with
    ``x + g d == target`` for every atom (``lo > hi``: none), within ``2**42`` ulps of the
    atoms' median quotient; ``h(g) = sign(d) (x + g d)`` is non-decreasing in ``g``."""
    sign = np.sign(d)
    t = sign * target
    centre = int(_key(np.median((target - x) / d)))
    bounds = []
    for lower in (True, False):  # the first g with h >= t; the last g with h <= t
        lo = np.full(len(x), centre - 2**42, dtype=np.int64)
        hi = np.full(len(x), centre + 2**42, dtype=np.int64)
        for _ in range(43):
            mid = lo + (hi - lo) // 2
            h = sign * (x + _double(mid) * d)
            ok = h >= t if lower else h <= t
            lo, hi = (np.where(ok, lo, mid), np.where(ok, mid, hi)) if lower else (
                np.where(ok, mid, lo), np.where(ok, hi, mid))  # fmt: skip
        bounds.append(hi.max() if lower else lo.min())
    return int(bounds[0]), int(bounds[1])


def _key(g) -> np.ndarray:
    """Doubles as int64 in their order (``-0.0`` and ``0.0`` both 0)."""
    bits = np.asarray(g, dtype=np.float64).view(np.int64)
    return np.where(bits >= 0, bits, np.iinfo(np.int64).min - bits)


def _double(key) -> np.ndarray:
    """The inverse of :func:`_key`."""
    key = np.asarray(key, dtype=np.int64)
    return np.where(key >= 0, key, np.iinfo(np.int64).min - key).view(np.float64)


def lammps_tilt(network: Network) -> float | None:
    """The tilt LAMMPS holds for ``network``'s cell (reduced, :func:`periodic_box`), or None."""
    return float(periodic_box(network)[1, 0]) if network.periodic else None


def same_but_tilt(a: Network, b: Network) -> bool:
    """Whether periodic networks ``a`` and ``b`` differ at most in their tilt (a sheared cell's
    network, :func:`lmpnet.geometry.sheared_tilt`): what LAMMPS holds of them besides the box
    (atoms, held atom, bonds), the images lmpnet measures the springs with, and the initial
    positions (another realization of a lattice has the same bonds: not the same network)."""
    if not (a.periodic and b.periodic) or a.n_nodes != b.n_nodes or a.n_edges != b.n_edges:
        return False
    return all(np.array_equal(getattr(a, name), getattr(b, name))
               for name in ("cell", "edges", "images", "boundary", "positions"))  # fmt: skip


def unwrapped(lmp, x: np.ndarray, image: np.ndarray) -> np.ndarray:
    """``(N, 3)`` the unwrapped positions of wrapped ``x (N, 3)`` with LAMMPS image flags
    ``image (N,)``: ``xu = x + Lx ix + xy iy + xz iz``, ``yu = y + Ly iy + yz iz``,
    ``zu = z + Lz iz``, summed in that order (a dump's ``xu yu zu`` and ``fix store/state``'s,
    bit for bit: tests/test_lmp_binary.py)."""
    bits, mask, middle = (lmp.extract_setting(k) for k in ("IMGBITS", "IMGMASK", "IMGMAX"))
    image = image.astype(np.int64)
    i = [((image >> (k * bits)) & mask) - middle for k in range(3)]
    lo, hi, xy, yz, xz, *_ = lmp.extract_box()
    size = [hi[k] - lo[k] for k in range(3)]
    out = np.empty_like(x)
    out[:, 0] = x[:, 0] + size[0] * i[0] + xy * i[1] + xz * i[2]
    out[:, 1] = x[:, 1] + size[1] * i[1] + yz * i[2]
    out[:, 2] = x[:, 2] + size[2] * i[2]
    return out


def write_positions(path: Path, positions: np.ndarray, periodic: bool = False) -> None:
    """A one-frame dump of ``id x y z`` (``periodic``: ``id xu yu zu``, which ``read_dump``
    reads as unwrapped positions: image flags 0, remapped into the cell) at full precision."""
    n = len(positions)
    full = np.zeros((n, 3))
    full[:, : positions.shape[1]] = positions
    rows = np.column_stack([np.arange(1, n + 1), full])
    lo, hi = full.min(axis=0) - 1.0, full.max(axis=0) + 1.0  # read with "box no": unused
    bounds = "".join(f"{float(lo[i])!r} {float(hi[i])!r}\n" for i in range(3))
    columns = "xu yu zu" if periodic else "x y z"
    head = (f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ss ss ss\n"
            f"{bounds}ITEM: ATOMS id {columns}\n")  # fmt: skip
    body = ("%d %.17g %.17g %.17g\n" * n) % tuple(rows.ravel().tolist())
    path.write_text(head + body)
