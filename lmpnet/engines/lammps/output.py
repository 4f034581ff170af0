"""Reading what a LAMMPS run wrote: the log's minimization statistics and the dumps.

Dumps are parsed in one vectorized call each (no per-line Python loop), and per-bond rows,
which LAMMPS writes in its own order (rank by rank under MPI), are matched to the network's
edges through their atom IDs.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lmpnet.errors import LammpsError

__all__ = ["MinimizeStats", "align_bonds", "read_atoms", "read_bonds", "read_minimize_stats"]


@dataclass(frozen=True)
class MinimizeStats:
    """One ``Minimization stats`` block of a LAMMPS log."""

    stop_reason: str
    energy_initial: float
    energy_final: float
    fnorm_initial: float
    fnorm_final: float
    fmax_final: float
    iterations: int
    evaluations: int


_BLOCK = re.compile(
    r"Stopping criterion = (?P<stop>.*?)\n.*?"
    r"Energy initial, next-to-last, final =\s*\n\s*(?P<e0>\S+)\s+\S+\s+(?P<e1>\S+)\s*\n.*?"
    r"Force two-norm initial, final = (?P<f0>\S+) (?P<f1>\S+)\s*\n.*?"
    r"Force max component initial, final = \S+ (?P<fmax>\S+)\s*\n.*?"
    r"Iterations, force evaluations = (?P<it>\d+) (?P<ev>\d+)",
    re.S,
)


def read_minimize_stats(log_text: str) -> list[MinimizeStats]:
    """Every minimization block of a LAMMPS log, in order."""
    return [
        MinimizeStats(
            stop_reason=m["stop"].strip(),
            energy_initial=float(m["e0"]),
            energy_final=float(m["e1"]),
            fnorm_initial=float(m["f0"]),
            fnorm_final=float(m["f1"]),
            fmax_final=float(m["fmax"]),
            iterations=int(m["it"]),
            evaluations=int(m["ev"]),
        )
        for m in _BLOCK.finditer(log_text)
    ]


def _read_table(path: Path, header_lines: int, columns: int) -> np.ndarray:
    text = Path(path).read_text()
    head = text.split("\n", header_lines)
    if len(head) <= header_lines:
        raise LammpsError(f"dump {path} is truncated (fewer than {header_lines} header lines)")
    expected = int(head[3])
    with warnings.catch_warnings():
        # A malformed body would be reported as a DeprecationWarning; the size check says more.
        warnings.simplefilter("ignore", DeprecationWarning)
        values = np.fromstring(head[header_lines], sep=" ")  # C parser: 2x str.split
    if values.size != expected * columns:
        raise LammpsError(
            f"dump {path}: {values.size} values, expected {expected} rows of {columns} columns"
        )
    return values.reshape(expected, columns)


def _atom_columns(path: Path) -> list[str]:
    with open(path) as f:
        for number, line in enumerate(f):
            if line.startswith("ITEM: ATOMS"):
                return line.split()[2:]
            if number > 8:
                break
    raise LammpsError(f"dump {path} has no 'ITEM: ATOMS' line in its header")


def read_atoms(path: str | Path, n_nodes: int, dim: int = 2) -> dict[str, np.ndarray]:
    """Positions ``(N, d)`` and forces ``(N, d)`` of a ``write_dump ... id type x y z fx fy``
    (3D: ``... fx fy fz``; periodic cells ``xu yu zu``), found by the header's column names,
    so that dumps of earlier lmpnet versions (2D ``id type x y fx fy``) read too."""
    path = Path(path)
    columns = _atom_columns(path)
    table = _read_table(path, 9, len(columns))
    if len(table) != n_nodes:
        raise LammpsError(f"dump {path} has {len(table)} atoms; the network has {n_nodes}")

    def column(*names: str) -> int:
        for name in names:
            if name in columns:
                return columns.index(name)
        raise LammpsError(f"dump {path} has columns {' '.join(columns)}; no {' or '.join(names)}")

    ids = table[:, column("id")].astype(np.int64)
    order = np.argsort(ids)
    if not np.array_equal(ids[order], np.arange(1, n_nodes + 1)):
        raise LammpsError(f"dump {path}: atom IDs are not 1..{n_nodes}")
    table = table[order]
    x = [column(a, a + "u") for a in "xyz"[:dim]]
    f = [column("f" + a) for a in "xyz"[:dim]]
    return {"positions": table[:, x], "forces": table[:, f]}


def read_bonds(path: str | Path, edges: np.ndarray, dim: int = 2) -> dict[str, np.ndarray]:
    """Per-bond rows of ``batom1 batom2 dist dx dy force fx fy engpot`` (3D: ``dx dy dz`` and
    ``fx fy fz``), aligned with ``edges``.

    Returns ``lengths (E,)``, ``vectors (E, d)`` as ``x[j] - x[i]`` of edge ``(i, j)``,
    ``tensions (E,)`` (``-force``: LAMMPS's ``force`` is ``-dE/dr``, negative in tension),
    ``force_vectors (E, d)``, LAMMPS's force of the spring on node ``i``, and ``energies (E,)``.
    Raises :class:`LammpsError` if any bond is missing or repeated.
    """
    return align_bonds(_read_table(Path(path), 9, 5 + 2 * dim), edges, dim, source=f"dump {path}")


def align_bonds(table, edges, dim=2, *, aligned=False, return_index=False, source="LAMMPS"):
    """Per-bond rows ``(E, 5 + 2 d)`` (``batom1 batom2 dist d.. force f.. engpot``, in any
    order) as the dict of :func:`read_bonds`. ``aligned``: the rows are already in edge order;
    ``return_index``: also return ``index`` (row ``r`` is edge ``index[r]``)."""
    index = None
    if not aligned:
        index = _bond_index(table, edges, source)
        rows = np.empty_like(table)
        rows[index] = table
        table = rows
    aligned = table
    # LAMMPS's dx, dy are x[batom1] - x[batom2]; ours are x[j] - x[i] of edge (i, j).
    same_order = (aligned[:, 0].astype(np.int64) - 1) == edges[:, 0]
    sign = np.where(same_order, -1.0, 1.0)
    force = 3 + dim  # the column of LAMMPS's force, after dist and the d components
    out = {
        "lengths": aligned[:, 2],
        "vectors": aligned[:, 3:force] * sign[:, None],
        "tensions": -aligned[:, force],
        "force_vectors": aligned[:, force + 1 : force + 1 + dim] * -sign[:, None],
        "energies": aligned[:, -1],
    }
    return (out, index) if return_index else out


def _bond_index(table, edges, source) -> np.ndarray:
    """The edge of each row, matched by its atom IDs; an error if a bond is missing or repeated."""
    n_nodes = int(edges.max()) + 1
    a = table[:, 0].astype(np.int64) - 1
    b = table[:, 1].astype(np.int64) - 1
    key_rows = np.minimum(a, b) * n_nodes + np.maximum(a, b)
    key_edges = np.minimum(edges[:, 0], edges[:, 1]) * n_nodes + np.maximum(
        edges[:, 0], edges[:, 1]
    )
    order = np.argsort(key_edges)
    where = np.searchsorted(key_edges, key_rows, sorter=order)
    where = np.clip(where, 0, len(order) - 1)
    index = order[where]
    found = key_edges[index] == key_rows
    if len(table) != len(edges) or not found.all() or len(np.unique(index)) != len(edges):
        raise LammpsError(
            f"{source}: {len(table)} bond rows, {int(found.sum())} matched to the "
            f"{len(edges)} edges; bonds were lost or duplicated"
        )
    return index
