"""Edge lists: a network as node coordinates and edges, in an ``.npz`` or two CSV files.

Read by :func:`lmpnet.readers.read` (``.npz``; an edges ``.csv`` with its nodes CSV), written
by :func:`write_edge_list` (exactly: float64 arrays, or 17 significant digits).

- ``.npz``: ``positions (N, d)``, ``edges (E, 2)`` (0-based rows), optional ``k``,
  ``rest_length`` (per edge), ``boundary (N,)`` and ``cell``.
- CSV: the edges file has a header ``i,j[,k][,rest_length]``; the nodes file
  ``[id,]x,y[,z][,boundary]`` (``boundary`` 1/0 or true/false). ``i`` and ``j`` are the nodes'
  ``id`` (or their rows from 0 without an ``id`` column). Lines starting with ``#`` are
  comments. A bad value is an error naming the file, the line and the field.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from lmpnet.errors import NetworkError
from lmpnet.network import Network
from lmpnet.readers import Reading, assemble

__all__ = ["read_csv", "read_npz", "write_edge_list"]


def _cell(cell, where: str):
    if cell is None or (isinstance(cell, str) and cell == "bounds"):
        return None
    cell = np.asarray(cell, dtype=float).ravel()
    if len(cell) not in (4, 6) or not np.isfinite(cell).all():
        raise NetworkError(f"{where}: cell = {cell.tolist()}; expected (xlo, ylo, xhi, yhi) or "
                           "the six of 3D")  # fmt: skip
    return tuple(cell.tolist())


def read_npz(path: Path, options: dict, cell, k) -> Reading:
    """:func:`lmpnet.readers.read` of an ``.npz`` (``options``: the :func:`assemble` ones)."""
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as error:
        raise NetworkError(f"{path}: not a readable .npz file ({error})") from error
    with data:
        missing = [name for name in ("positions", "edges") if name not in data.files]
        if missing:
            raise NetworkError(f"{path}: no array {' or '.join(missing)} (has: "
                               f"{', '.join(data.files) or 'nothing'})")  # fmt: skip
        arrays = {name: data[name] for name in data.files}
    edges = arrays["edges"]
    n = len(arrays["positions"])
    if edges.ndim != 2 or edges.shape[1] != 2 or not np.issubdtype(edges.dtype, np.integer):
        raise NetworkError(f"{path}: field edges: {edges.dtype} {edges.shape}; expected (E, 2) "
                           "integers")  # fmt: skip
    bad = (edges < 0) | (edges >= n)
    if bad.any():
        b = int(np.flatnonzero(bad.any(axis=1))[0])
        raise NetworkError(f"{path}: field edges[{b}] = {edges[b].tolist()} is out of range "
                           f"[0, {n})")  # fmt: skip
    per_edge = {}
    for name, default in (("k", k), ("rest_length", 0.0)):
        value = arrays.get(name, default)
        if np.ndim(value) and np.shape(value) != (len(edges),):
            raise NetworkError(f"{path}: field {name} has shape {np.shape(value)}; expected "
                               f"({len(edges)},)")  # fmt: skip
        per_edge[name] = value
    attributes = {"boundary": arrays["boundary"]} if "boundary" in arrays else {}
    given = arrays.get("cell")
    return assemble(arrays["positions"], edges, where=f"{path}",
                    cell=_cell(cell if cell is not None else given, str(path)),
                    attributes=attributes, **per_edge, **options)  # fmt: skip


def _csv_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = [row for row in csv.reader(f) if row and not row[0].startswith("#")]
    if not rows:
        raise NetworkError(f"{path}: empty CSV file (expected a header line)")
    header = [name.strip().lower() for name in rows[0]]
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise NetworkError(f"{path}, line {line}: {len(row)} field(s) {row!r}; the header "
                               f"has {len(header)} ({','.join(header)})")  # fmt: skip
    return header, rows[1:]


def _column(path: Path, header, rows, name: str, dtype=float) -> np.ndarray:
    j = header.index(name)
    values = [row[j].strip() for row in rows]
    try:
        return np.array(values, dtype=dtype)
    except ValueError:
        for line, value in enumerate(values, start=2):
            try:
                dtype(value)
            except ValueError:
                raise NetworkError(f"{path}, line {line}, field {name}: {value!r} is not "
                                   f"{'an integer' if dtype is int else 'a number'}") from None
        raise


def read_csv(path: Path, nodes: Path, options: dict, cell, k) -> Reading:
    """:func:`lmpnet.readers.read` of an edges CSV and its ``nodes`` CSV."""
    if not nodes.is_file():
        raise NetworkError(f"{nodes}: no such file (the nodes CSV of {path})")
    node_header, node_rows = _csv_rows(nodes)
    axes = [a for a in ("x", "y", "z") if a in node_header]
    if axes not in (["x", "y"], ["x", "y", "z"]):
        raise NetworkError(f"{nodes}: header {','.join(node_header)}; expected columns x,y "
                           "(and z in 3D)")  # fmt: skip
    positions = np.column_stack([_column(nodes, node_header, node_rows, a) for a in axes])
    ids = np.arange(len(positions))
    if "id" in node_header:
        ids = _column(nodes, node_header, node_rows, "id", int)
        unique, counts = np.unique(ids, return_counts=True)
        if (counts > 1).any():
            line = 2 + int(np.flatnonzero(ids == unique[counts > 1][0])[1])
            raise NetworkError(f"{nodes}, line {line}, field id: {int(unique[counts > 1][0])} "
                               "repeats an earlier id")  # fmt: skip
    attributes = {}
    if "boundary" in node_header:
        flags = [row[node_header.index("boundary")].strip().lower() for row in node_rows]
        truth = {"1": True, "true": True, "0": False, "false": False}
        for line, flag in enumerate(flags, start=2):
            if flag not in truth:
                raise NetworkError(f"{nodes}, line {line}, field boundary: {flag!r}; expected "
                                   "1, 0, true or false")  # fmt: skip
        attributes["boundary"] = np.array([truth[f] for f in flags])
    header, rows = _csv_rows(path)
    if not {"i", "j"} <= set(header):
        raise NetworkError(f"{path}: header {','.join(header)}; expected columns i,j "
                           "(and optionally k, rest_length)")  # fmt: skip
    pairs = np.column_stack([_column(path, header, rows, c, int) for c in ("i", "j")])
    order = np.argsort(ids, kind="stable")
    where = np.searchsorted(ids[order], pairs)
    found = (where < len(ids)) & (ids[order][np.minimum(where, len(ids) - 1)] == pairs)
    if not found.all():
        b = int(np.flatnonzero(~found.all(axis=1))[0])
        raise NetworkError(f"{path}, line {b + 2}: edge {pairs[b].tolist()} names a node that "
                           f"is not in {nodes.name}")  # fmt: skip
    per_edge = {"k": k, "rest_length": 0.0}
    for name in per_edge:
        if name in header:
            per_edge[name] = _column(path, header, rows, name)
    return assemble(positions, order[where], where=str(path), cell=_cell(cell, str(path)),
                    node_ids=ids, edge_ids=np.arange(2, len(rows) + 2), attributes=attributes,
                    **per_edge, **options)  # fmt: skip


def write_edge_list(network: Network, path: str | Path, nodes: str | Path | None = None) -> Path:
    """Write ``network`` as an edge list :func:`read` reads back with ``boundary="attribute"``.

    ``.npz``: ``positions``, ``edges``, ``k``, ``rest_length``, ``boundary``, ``cell`` (float64,
    exact). ``.csv``: the edges CSV ``i,j,k,rest_length`` at ``path`` and the nodes CSV
    ``id,x,y[,z],boundary`` at ``nodes`` (default ``<stem>_nodes.csv`` beside it), numbers
    written with 17 significant digits (exact). Periodic and bent networks are refused (an edge
    list has no images or angles).
    """
    path = Path(path)
    if network.periodic or network.n_angles:
        raise NetworkError("write_edge_list: an edge list has no periodic images or angles")
    if path.suffix.lower() == ".npz":
        np.savez(path, positions=network.positions, edges=network.edges, k=network.k,
                 rest_length=network.rest_length, boundary=network.boundary,
                 cell=np.array(network.cell))  # fmt: skip
        return path
    nodes = Path(nodes) if nodes is not None else path.with_name(f"{path.stem}_nodes.csv")
    axes = "xyz"[: network.dim]
    with open(nodes, "w") as f:
        f.write(f"id,{','.join(axes)},boundary\n")
        for i, (x, held) in enumerate(zip(network.positions.tolist(), network.boundary.tolist(),
                                          strict=True)):  # fmt: skip
            f.write(f"{i},{','.join(f'{c:.17g}' for c in x)},{int(held)}\n")
    with open(path, "w") as f:
        f.write("i,j,k,rest_length\n")
        for (i, j), kb, lt in zip(network.edges.tolist(), network.k.tolist(),
                                  network.rest_length.tolist(), strict=True):  # fmt: skip
            f.write(f"{i},{j},{kb:.17g},{lt:.17g}\n")
    return path
