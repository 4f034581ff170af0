"""Edge lists: a network as node coordinates and edges, in an ``.npz`` or two CSV files.

Read by :func:`lmpnet.readers.read` (``.npz``; an edges ``.csv`` with its nodes CSV), written
by :func:`write_edge_list` (exactly: float64 arrays, or 17 significant digits).

- ``.npz``: ``positions (N, d)``, ``edges (E, 2)`` (0-based rows), optional ``k``,
  ``rest_length``, ``l0``, ``stiffness_disorder`` (per edge), ``boundary (N,)``,
  ``held_positions (N, d)`` (where each held node is held; rows of the others NaN) and ``cell``.
- CSV: the edges file has a header ``i,j[,k][,rest_length][,l0][,stiffness_disorder]``; the
  nodes file ``[id,]x,y[,z][,boundary][,held_x,held_y[,held_z]]`` (``boundary`` and
  ``stiffness_disorder`` 1/0 or true/false). ``i`` and ``j`` are the nodes' ``id`` (or their
  rows from 0 without an ``id`` column). Lines starting with ``#`` are comments, blank lines are
  skipped. A bad value is an error naming the file, the line (as an editor counts it) and the
  field.

A file that has a ``boundary`` column or array is read with it by default (the rule
``attribute``), as :func:`write_edge_list` writes it; without one the default is a layer of
width 1 at the cell's sides. Every field of a network held at its boundary round-trips exactly
(its initial lengths and stiffness switch included), so a relaxation of the read network is the
written one's.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from lmpnet.assembly import Boundary
from lmpnet.errors import NetworkError
from lmpnet.network import Network
from lmpnet.readers.reading import Reading, assemble

__all__ = ["read_csv", "read_npz", "write_edge_list"]

_TRUTH = {"1": True, "true": True, "0": False, "false": False}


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
    for name, default in (("k", k), ("rest_length", 0.0), ("l0", None),
                          ("stiffness_disorder", None)):  # fmt: skip
        value = arrays.get(name, default)
        if value is None:
            continue
        if np.ndim(value) and np.shape(value) != (len(edges),):
            raise NetworkError(f"{path}: field {name} has shape {np.shape(value)}; expected "
                               f"({len(edges)},)")  # fmt: skip
        per_edge[name] = value
    attributes = {"boundary": arrays["boundary"]} if "boundary" in arrays else {}
    given = arrays.get("cell")
    k, rest = per_edge.pop("k"), per_edge.pop("rest_length")
    return assemble(arrays["positions"], edges, where=f"{path}",
                    cell=_cell(cell if cell is not None else given, str(path)),
                    attributes=attributes, k=k, rest_length=rest, per_edge=per_edge,
                    held_at=arrays.get("held_positions"),
                    **_with_default_rule(options, attributes))  # fmt: skip


def _with_default_rule(options: dict, attributes: dict) -> dict:
    """``options`` with the boundary rule the file implies when none was given: its own
    ``boundary`` column (``attribute``), else a layer of width 1."""
    if options["boundary"] is not None:
        return options
    return {**options, "boundary": Boundary.attribute() if "boundary" in attributes
            else Boundary.layer()}  # fmt: skip


class _Rows(list):
    """The data rows of a CSV file, with the file's line number of each (``lines``)."""

    lines: list[int]


def _csv_rows(path: Path) -> tuple[list[str], _Rows]:
    """The header and the data rows, comments (``#``) and blank lines left out; every row keeps
    its line number in the file (1-based, as an editor counts)."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        numbered = [(reader.line_num, row) for row in reader]
    numbered = [(n, row) for n, row in numbered if row and not row[0].startswith("#")]
    if not numbered:
        raise NetworkError(f"{path}: empty CSV file (expected a header line)")
    header = [name.strip().lower() for name in numbered[0][1]]
    rows = _Rows(row for _, row in numbered[1:])
    rows.lines = [n for n, _ in numbered[1:]]
    for line, row in zip(rows.lines, rows, strict=True):
        if len(row) != len(header):
            raise NetworkError(f"{path}, line {line}: {len(row)} field(s) {row!r}; the header "
                               f"has {len(header)} ({','.join(header)})")  # fmt: skip
    return header, rows


def _column(path: Path, header, rows: _Rows, name: str, dtype=float) -> np.ndarray:
    j = header.index(name)
    values = [row[j].strip() for row in rows]
    if dtype is bool:
        for line, flag in zip(rows.lines, values, strict=True):
            if flag.lower() not in _TRUTH:
                raise NetworkError(f"{path}, line {line}, field {name}: {flag!r}; expected "
                                   "1, 0, true or false")  # fmt: skip
        return np.array([_TRUTH[flag.lower()] for flag in values])
    try:
        return np.array(values, dtype=dtype)
    except ValueError:
        for line, value in zip(rows.lines, values, strict=True):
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
            line = node_rows.lines[int(np.flatnonzero(ids == unique[counts > 1][0])[1])]
            raise NetworkError(f"{nodes}, line {line}, field id: {int(unique[counts > 1][0])} "
                               "repeats an earlier id")  # fmt: skip
    attributes = {}
    if "boundary" in node_header:
        attributes["boundary"] = _column(nodes, node_header, node_rows, "boundary", bool)
    held_axes = [f"held_{a}" for a in axes]
    held_at = None
    if set(held_axes) <= set(node_header):
        held_at = np.column_stack([_column(nodes, node_header, node_rows, a) for a in held_axes])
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
        raise NetworkError(f"{path}, line {rows.lines[b]}: edge {pairs[b].tolist()} names a "
                           f"node that is not in {nodes.name}")  # fmt: skip
    values = {"k": k, "rest_length": 0.0}
    for name in values:
        if name in header:
            values[name] = _column(path, header, rows, name)
    per_edge = {name: _column(path, header, rows, name, dtype)
                for name, dtype in (("l0", float), ("stiffness_disorder", bool))
                if name in header}  # fmt: skip
    return assemble(positions, order[where], where=str(path), cell=_cell(cell, str(path)),
                    node_ids=ids, edge_ids=np.array(rows.lines), attributes=attributes,
                    per_edge=per_edge, held_at=held_at, **values,
                    **_with_default_rule(options, attributes))  # fmt: skip


def write_edge_list(network: Network, path: str | Path, nodes: str | Path | None = None) -> Path:
    """Write ``network`` as an edge list that :func:`lmpnet.readers.read` reads back exactly.

    ``.npz``: ``positions``, ``edges``, ``k``, ``rest_length``, ``l0``, ``stiffness_disorder``,
    ``boundary``, ``held_positions`` (``(N, d)``, NaN rows for the free nodes; only when the
    network holds its boundary elsewhere than at ``positions``), ``cell`` (float64, exact).
    ``.csv``: the edges CSV ``i,j,k,rest_length,l0,stiffness_disorder`` at ``path`` and the
    nodes CSV ``id,x,y[,z],boundary[,held_x,held_y[,held_z]]`` at ``nodes`` (default
    ``<stem>_nodes.csv`` beside it), numbers with 17 significant digits (exact). Periodic and
    bent networks are refused (an edge list has no images or angles).
    """
    path = Path(path)
    if network.periodic or network.n_angles:
        raise NetworkError("write_edge_list: an edge list has no periodic images or angles")
    held_at = None
    if network.held_positions is not None:
        held_at = np.full(network.positions.shape, np.nan)
        held_at[network.boundary] = network.held_positions
    if path.suffix.lower() == ".npz":
        optional = {} if held_at is None else {"held_positions": held_at}
        np.savez(path, positions=network.positions, edges=network.edges, k=network.k,
                 rest_length=network.rest_length, l0=network.l0,
                 stiffness_disorder=network.stiffness_disorder, boundary=network.boundary,
                 cell=np.array(network.cell), **optional)  # fmt: skip
        return path
    nodes = Path(nodes) if nodes is not None else path.with_name(f"{path.stem}_nodes.csv")
    axes = "xyz"[: network.dim]
    held_columns = "" if held_at is None else "," + ",".join(f"held_{a}" for a in axes)
    with open(nodes, "w") as f:
        f.write(f"id,{','.join(axes)},boundary{held_columns}\n")
        for i, (x, held) in enumerate(zip(network.positions.tolist(), network.boundary.tolist(),
                                          strict=True)):  # fmt: skip
            site = "" if held_at is None else "," + ",".join(f"{c:.17g}" for c in held_at[i])
            f.write(f"{i},{','.join(f'{c:.17g}' for c in x)},{int(held)}{site}\n")
    with open(path, "w") as f:
        f.write("i,j,k,rest_length,l0,stiffness_disorder\n")
        for (i, j), kb, lt, l0, sd in zip(network.edges.tolist(), network.k.tolist(),
                                          network.rest_length.tolist(), network.l0.tolist(),
                                          network.stiffness_disorder.tolist(),
                                          strict=True):  # fmt: skip
            f.write(f"{i},{j},{kb:.17g},{lt:.17g},{l0:.17g},{int(sd)}\n")
    return path
