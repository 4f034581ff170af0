"""Tabulated bonds (``bond_style table spline N``) generated from :mod:`lmpnet.springs`.

One file holds one section per bond type (keyword ``T<type>``), each ``N`` rows ``i r E F`` on
``r`` in ``[0, r_max]`` with ``F = -dE/dr`` and the end derivatives ``dF/dr`` given (``FP``), all
written with ``%.17g`` (``%.6g`` makes cg stall, docs/lammps-notes.md).

Two LAMMPS traps, and how they are kept away:

- a bond of length exactly 0 gives NaN forces (LAMMPS divides ``F`` by ``r``), after which
  ``minimize`` may never return: lmpnet refuses a start with a zero-length bond, and a network
  with bonds that relax onto length 0 (:func:`collapsing_edges`: dangling trees and "twin"
  nodes, which zero-rest-length springs pull onto one point; class IV has hundreds), before
  LAMMPS runs;
- ``spline`` reads past its arrays silently for ``r`` in ``[r_max, r_max + dr)`` (beyond that
  LAMMPS stops with "Bond length > table outer cutoff"): :func:`table_range` puts ``r_max``
  well above every length that can occur, and the engine checks the final lengths against it.

Interpolation error: LAMMPS splines ``E`` with clamped ends (exact ``dE/dr``), so
``|dE| <= 5/384 dr^4 max|E''''| = 5/384 dr^4 6 c4`` per bond, with ``dr = r_max / (N - 1)``;
``F`` is a cubic in ``r`` and its clamped spline is exact up to round-off.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lmpnet.engines.lammps.datafile import BondTypes, bond_types
from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.springs import Springs, spring_curvature

__all__ = [
    "COLLAPSED",
    "MAX_TABLE_TYPES",
    "check_table_types",
    "collapsing_edges",
    "energy_error_bound",
    "table_range",
    "write_tables",
]

MAX_TABLE_TYPES = 256
"""More table sections than this take too long to read (T^2: 223 took 8.7 s, 405 took 28 s)."""


COLLAPSED = 1e-9
"""A relaxed bond shorter than this (in l_tri) counts as collapsed onto length 0."""


def check_table_types(springs: Springs, stiffness_bins: int | None, where: str = "") -> None:
    """Refuse tabulated springs that would need more than :data:`MAX_TABLE_TYPES` bond types
    (one table each; more take minutes to read), saying how to bin them; ``where`` names the
    network in the message (e.g. ``" on seed 3"``)."""
    types = bond_types(springs, "table", stiffness_bins)
    if types.n_types > MAX_TABLE_TYPES:
        raise ParameterError(
            f"engine.bond_style = 'table' gives {types.n_types} bond types{where} (more than "
            f"{MAX_TABLE_TYPES} take minutes to read): set engine.stiffness_bins <= "
            f"{MAX_TABLE_TYPES}, or use the exact bond style"
        )


def collapsing_edges(network: Network, springs: Springs, start: np.ndarray) -> np.ndarray:
    """Indices of zero-rest-length edges that relax onto length 0 (shorter than COLLAPSED).

    Found from the exact harmonic minimum (one sparse solve): interior nodes that it puts on one
    point, such as dangling trees and "twins" (adjacent nodes with the same other neighbours,
    joined by equal springs), sit there by symmetry for the quartic law as well. Class IV
    networks have hundreds of them.
    """
    from lmpnet.engines.reference import harmonic_solution

    x = harmonic_solution(springs, network.interior, start)
    lengths = np.linalg.norm(springs.bond_vectors(x), axis=1)
    return np.flatnonzero((springs.lt == 0) & (lengths < COLLAPSED * network.l_tri))


def table_range(lengths: np.ndarray, gamma: float = 0.0) -> float:
    """A table end ``r_max`` safely beyond every length a minimization from ``lengths`` reaches.

    Zero-rest-length springs only shorten on relaxation; the margin covers line-search trial
    steps and the strain of a later shear: ``r_max = 2 (1 + |gamma|) max(l) + 1``.
    """
    return float(2.0 * (1.0 + abs(gamma)) * np.max(lengths) + 1.0)


def energy_error_bound(types: BondTypes, r_max: float, points: int) -> np.ndarray:
    """``(T,)`` bound on the spline error of one bond's energy, per type (see module docstring)."""
    dr = r_max / (points - 1)
    return 5.0 / 384.0 * dr**4 * 6.0 * types.c4


def write_tables(path: str | Path, types: BondTypes, r_max: float, points: int) -> Path:
    """Write the table file: section ``T<t>`` for bond type ``t`` (1-based)."""
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise ParameterError(f"table_points = {points!r}; expected an integer >= 2")
    if not (np.isfinite(r_max) and r_max > 0):
        raise ParameterError(f"table_max = {r_max!r}; expected a finite length > 0")
    if types.n_types > MAX_TABLE_TYPES:
        raise ParameterError(
            f"bond_style table with {types.n_types} distinct bond types: one table section per "
            f"type costs O(T^2) to read (405 types took 28 s); set stiffness_bins (at most "
            f"{MAX_TABLE_TYPES}) or use bond_style class2, which is exact"
        )
    path = Path(path)
    r = np.linspace(0.0, r_max, points)
    index = np.arange(1, points + 1)
    with open(path, "w") as out:
        out.write(
            f"# lmpnet spring tables: {types.n_types} types, {points} points on [0, {r_max!r}]\n"
        )
        for t in range(types.n_types):
            c2, c4, lt = types.c2[t], types.c4[t], types.lt[t]
            energy, force = Springs.tabulate(r, c2, c4, lt)
            fp_lo, fp_hi = -spring_curvature(np.array([0.0, r_max]), c2, c4, lt)
            out.write(f"\nT{t + 1}\nN {points} FP {fp_lo:.17g} {fp_hi:.17g}\n\n")
            rows = np.column_stack([index, r, energy, force])
            out.write(("%d %.17g %.17g %.17g\n" * points) % tuple(rows.ravel().tolist()))
    return path
