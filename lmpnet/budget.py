"""What a run will take, estimated before anything is built: memory and disk against the machine.

A scene states its size in a few numbers (``nx * ny`` nodes, ``realizations``,
``table_points`` per bond type), and a typing slip there (``nx = 10000000``, a billion
realizations) would otherwise end in a ``MemoryError`` deep in numpy, or a disk filled with
parts. :func:`network_size` turns a class's parameters into its node and edge counts without
building it; :func:`check_memory` and :func:`check_disk` refuse, with a
:class:`~lmpnet.errors.ParameterError` that names the setting, what it would take and what the
machine has, a run past the machine's physical memory or the free disk of the store's folder.

The estimates are measured upper bounds, not exact figures (2026-12-16, this machine, LAMMPS
engine, relaxation with its ``error_bound``; peak resident memory over the interpreter's):
about 3.1 kB per node at 90 000 nodes for classes I and III and 2.4 kB for class IV, i.e. at
most 1 kB per node plus 1 kB per edge (:data:`BYTES_PER_ITEM`). A spring table costs about
100 bytes per point and bond type (text file, then LAMMPS's spline arrays). A realization's
part file holds a few arrays per node and edge per stage (:data:`STORED_BYTES_PER_ITEM` per
node or edge and stage, at least :data:`MIN_PART_BYTES`), and the consolidated run file
holds them again.

Only the standard library asks the machine: ``os.sysconf`` for the physical memory,
``os.statvfs`` for the free disk.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from lmpnet.errors import ParameterError

__all__ = [
    "BYTES_PER_ITEM",
    "MAX_TABLE_POINTS",
    "check_disk",
    "check_memory",
    "free_disk",
    "machine_memory",
    "network_size",
    "realization_memory",
    "table_points_check",
]

BYTES_PER_ITEM = 1024
"""Peak memory of one realization per node and per edge (measured ~0.8 kB; see above)."""
TABLE_BYTES_PER_POINT = 100
"""Memory and file size of one spring-table point of one bond type (text line and splines)."""
STORED_BYTES_PER_ITEM = 64
"""Bytes a part file holds per node or edge and realization stage (a few float64 columns)."""
MIN_PART_BYTES = 32 * 1024
"""The smallest part file (HDF5 structure, attributes, the LAMMPS log): measured 20-30 kB."""
MAX_TABLE_POINTS = 100_000
"""The largest ``table_points``: the spline error on ``r^4`` is 5e-13 at 1e4 points
(LAMMPS-NOTES.md), so more points buy nothing but memory and read time (1e7 points took more
than 60 s; 256 types of 1e6 points would be ~25 GB)."""


def machine_memory() -> int | None:
    """The machine's physical memory in bytes (``os.sysconf``), or None where it is unknown."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return None
    return pages * size if pages > 0 and size > 0 else None


def free_disk(path: str | os.PathLike) -> int | None:
    """Bytes free to this user on the filesystem of ``path`` (its nearest existing folder)."""
    folder = Path(path).absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        stat = os.statvfs(folder)
    except (AttributeError, OSError):  # pragma: no cover - not POSIX
        return None
    return stat.f_bavail * stat.f_frsize


def network_size(kind: str, dim: int, params: Mapping[str, Any]) -> tuple[int, int]:
    """``(nodes, edges)`` of a class's network, from its parameters alone (upper bounds).

    Lattice classes (I-III, diluted): ``nx * ny`` nodes and at most 3 edges per node in 2D,
    half the ``nx * ny * nz`` grid points and at most 6 edges per node in 3D; class IV:
    ``n_nodes`` and at most ``neighbors`` edges per node; delaunay: ``n_nodes``, 3 edges per
    node; voronoi: 2 vertices and 3 walls per cell; mikado: the expected crossings of
    ``n_fibres`` segments of ``length`` in a square of ``side`` (``n^2 L^2 / (pi S^2)``, at
    most every pair) plus the fibres' ends, 2 edges per node. A network read from a file
    (``"file"``) counts 0 here (its size is the file's). Parameters of the wrong type count as
    0 (the generator names them).
    """

    def number(name, default=0):
        value = params.get(name, default)
        return value if isinstance(value, int) and not isinstance(value, bool) else 0

    def real(name):
        value = params.get(name, 0.0)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return float(value) if ok and value == value else 0.0

    if kind == "IV":
        nodes = number("n_nodes")
        return nodes, nodes * number("neighbors")
    if kind == "delaunay":
        return number("n_nodes"), 3 * number("n_nodes")
    if kind == "voronoi":
        return 2 * number("n_cells"), 3 * number("n_cells")
    if kind == "mikado":
        n, side = number("n_fibres"), real("side")
        expected = n * n * real("length") ** 2 / (3.141592653589793 * side * side) if side else 0
        nodes = int(min(n * (n - 1) // 2, 2 * expected)) + 2 * n
        return nodes, 2 * nodes
    if kind not in ("I", "II", "III", "diluted"):
        return 0, 0  # "file", or a class this estimate does not know
    if dim == 3:
        nodes = number("nx", 0) * number("ny", 0) * number("nz", 0) // 2
        return nodes, 6 * nodes
    nodes = number("nx", 0) * number("ny", 0)
    return nodes, 3 * nodes


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"  # pragma: no cover


def realization_memory(nodes: int, edges: int, table_points: int = 0, table_types: int = 0) -> int:
    """Estimated peak bytes of one realization (see the module docstring)."""
    return BYTES_PER_ITEM * (nodes + edges) + TABLE_BYTES_PER_POINT * table_points * table_types


def check_memory(
    what: str, nodes: int, edges: int, table_points: int = 0, table_types: int = 0,
    processes: int = 1, memory: int | None = None,
) -> int:  # fmt: skip
    """Refuse (ParameterError) a realization, or ``processes`` of them at once, past memory.

    Args:
        what: the setting to name in the message (``"network.nx = 100000, network.ny = ..."``).
        nodes, edges: the network's size (:func:`network_size`).
        table_points, table_types: spring tables (0: none).
        processes: realizations held at once (one per worker process).
        memory: the bytes to compare with (default :func:`machine_memory`).

    Returns:
        The estimated bytes of one realization.
    """
    need = realization_memory(nodes, edges, table_points, table_types)
    memory = machine_memory() if memory is None else memory
    if memory is not None and need * processes > memory:
        many = f" x {processes} processes" if processes > 1 else ""
        hint = " (fewer --processes, or " if processes > 1 else " ("
        raise ParameterError(
            f"{what}: one realization of {nodes} nodes and {edges} springs"
            + (f" with {table_types} tables of {table_points} points" if table_types else "")
            + f" needs about {_size(need)}{many} of memory (lmpnet.budget), more than this "
            f"machine's {_size(memory)}{hint}a smaller network)"
        )
    return need


def check_disk(
    what: str, path: str | os.PathLike, realizations: int, nodes: int, edges: int,
    stages: int, free: int | None = None,
) -> int:  # fmt: skip
    """Refuse (ParameterError) a store of ``realizations`` past the free disk at ``path``.

    Each realization's part holds about :data:`STORED_BYTES_PER_ITEM` bytes per node or edge
    and stage (at least :data:`MIN_PART_BYTES`); the consolidated run file holds them again.

    Returns:
        The estimated bytes of the store.
    """
    part = max(MIN_PART_BYTES, STORED_BYTES_PER_ITEM * (nodes + edges) * max(stages, 1))
    need = 2 * part * realizations
    free = free_disk(path) if free is None else free
    if free is not None and need > free:
        raise ParameterError(
            f"{what}: {realizations} realization(s) of about {_size(part)} each need about "
            f"{_size(need)} of disk for the store at {str(path)!r} (its parts and the run file; "
            f"lmpnet.budget), more than the {_size(free)} free there"
        )
    return need


def table_points_check(value: int) -> int:
    """``value`` if it is at most :data:`MAX_TABLE_POINTS`, else a ParameterError saying why."""
    if value > MAX_TABLE_POINTS:
        raise ParameterError(
            f"table_points = {value!r}; expected <= {MAX_TABLE_POINTS} (the spline error is "
            "already 5e-13 at 1e4 points; more only costs memory and read time: 1e7 took more "
            "than 60 s)"
        )
    return value

