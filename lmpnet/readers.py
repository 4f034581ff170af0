"""Networks from elsewhere: LAMMPS data files, edge lists (CSV, ``.npz``) and networkx graphs.

Every reader returns a validated :class:`~lmpnet.network.Network` (:func:`read_network`) or a
:class:`Reading` with it and what was read (:func:`read`). Bad input raises
:class:`~lmpnet.errors.NetworkError` naming the file, the line (or field) and the value.

**The boundary** (which nodes are held) is chosen by a :class:`Boundary` rule:

- ``Boundary.layer(width=1.0)`` (the default): every node within ``width`` of a side of the cell
  (class IV's rule; the cell is the LAMMPS box, or the bounding box of an edge list's nodes);
- ``Boundary.types(2, ...)``: the atoms of the given LAMMPS atom types;
- ``Boundary.group("held", "groups.ndx")``: the atoms of a LAMMPS group, as LAMMPS writes it
  with ``group2ndx groups.ndx held``;
- ``Boundary.mask(mask)``: an explicit ``(N,)`` bool mask over the file's nodes, in file order;
- ``Boundary.periodic()``: a periodic cell (2D; the box with its tilt), nothing held but one
  node per network, which fixes the rigid translation (see :class:`~lmpnet.network.Network`).

**What is dropped.** Real networks have isolated nodes and pieces that touch no held node,
which nothing holds. By default a reader keeps the nodes joined to a held node (periodic: the
largest piece), drops the rest, warns (:class:`~lmpnet.errors.DroppedWarning`) and records
the counts (``Reading.dropped_nodes``, ``dropped_edges``, ``dropped_pieces``, and in
``network.params``); ``strict=True`` refuses instead, naming the first such node or piece.

**Stiffness** (LAMMPS files): ``bond_style harmonic`` is ``E = K (r - r0)^2``, so a bond type's
coefficients give ``k = 2 K`` and ``rest_length = r0`` (at ``D = l0``; converted in
:meth:`lmpnet.springs.Springs.from_lammps_harmonic`, the inverse of lmpnet's own
``K = k / 2``). The coefficients come from the data file's ``Bond Coeffs`` section (which
LAMMPS's ``write_data`` writes as ``Bond Coeffs # harmonic``) or from ``bond_coeffs``; without
either every spring has ``k`` (default 1) and rest length 0.

Provenance: ``network.params`` holds the ``file``, its ``sha256``, the ``format`` and the
``boundary`` rule, so a stored network says where it came from.
"""

from __future__ import annotations

import hashlib
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lmpnet.errors import DroppedWarning, NetworkError
from lmpnet.network import Network

__all__ = [
    "RULES",
    "Boundary",
    "Reading",
    "assemble",
    "from_networkx",
    "held_pieces",
    "minimum_images",
    "read",
    "read_network",
    "sha256",
]

RULES = ("layer", "types", "group", "mask", "periodic", "attribute")
"""The boundary rules (:class:`Boundary`)."""


@dataclass(frozen=True, eq=False)
class Boundary:
    """A rule that says which nodes are held. Build it with the class methods.

    Attributes:
        rule: one of :data:`RULES` (``attribute``: the nodes' own ``boundary`` values, as an
            ``.npz`` file, a nodes CSV or a networkx graph may carry them).
        width: the layer's width (``layer``), in the file's length unit.
        values: the atom types (``types``), or the group's name (``group``).
        index_file: the ``.ndx`` file of the group (``group``).
        mask: ``(N,)`` bool over the file's nodes (``mask``).
    """

    rule: str
    width: float = 1.0
    values: tuple = ()
    index_file: str | None = None
    mask: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise NetworkError(f"boundary rule {self.rule!r}; expected one of {', '.join(RULES)}")
        if self.rule == "layer" and not (np.isfinite(self.width) and self.width > 0):
            raise NetworkError(f"boundary layer width = {self.width!r}; expected a number > 0")

    @classmethod
    def layer(cls, width: float = 1.0) -> Boundary:
        return cls("layer", width=float(width))

    @classmethod
    def types(cls, *types: int | str) -> Boundary:
        if not types:
            raise NetworkError("Boundary.types() needs at least one atom type")
        return cls("types", values=tuple(str(t) for t in types))

    @classmethod
    def group(cls, name: str, index_file: str | Path) -> Boundary:
        return cls("group", values=(str(name),), index_file=str(index_file))

    @classmethod
    def from_mask(cls, mask) -> Boundary:
        mask = np.asarray(mask)
        if mask.ndim != 1 or mask.dtype != bool:
            raise NetworkError(f"boundary mask: {mask.dtype} {mask.shape}; expected (N,) bool")
        return cls("mask", mask=mask.copy())

    @classmethod
    def periodic(cls) -> Boundary:
        return cls("periodic")

    @classmethod
    def attribute(cls) -> Boundary:
        return cls("attribute")

    def describe(self) -> str:
        """The rule in words, for ``network.params`` and the store."""
        if self.rule == "layer":
            return f"layer {self.width:g}"
        if self.rule == "types":
            return f"types {' '.join(self.values)}"
        if self.rule == "group":
            return f"group {self.values[0]} ({self.index_file})"
        return self.rule


def as_boundary(value) -> Boundary:
    """A :class:`Boundary` from a rule or its shorthand: None (layer of width 1), a rule name
    (``"layer"``, ``"periodic"``, ``"attribute"``) or an ``(N,)`` bool mask."""
    if value is None:
        return Boundary.layer()
    if isinstance(value, Boundary):
        return value
    if isinstance(value, str):
        if value in ("layer", "periodic", "attribute"):
            return getattr(Boundary, value)()
        raise NetworkError(f"boundary = {value!r}; expected a Boundary, a mask, or one of "
                           "'layer', 'periodic', 'attribute'")  # fmt: skip
    return Boundary.from_mask(value)


def sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (hex), its identity in the provenance."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass(frozen=True, eq=False)
class Reading:
    """A network read from elsewhere, and what the reader did.

    Attributes:
        network: the validated network (only what is joined to a held node).
        node_ids: ``(N,)`` the file's identifier of each node kept (LAMMPS atom IDs, CSV ``id``
            or row, networkx node labels).
        edge_ids: ``(E,)`` the file's identifier of each edge kept (LAMMPS bond IDs, rows).
        dropped_nodes, dropped_edges, dropped_pieces: what was not joined to a held node
            (isolated nodes count as pieces).
        image_flags: ``(N, d)`` the LAMMPS image flags of the kept atoms, if the file has them.
        source: ``{"file", "sha256", "format", "boundary"}``.
    """

    network: Network
    node_ids: np.ndarray
    edge_ids: np.ndarray
    dropped_nodes: int = 0
    dropped_edges: int = 0
    dropped_pieces: int = 0
    image_flags: np.ndarray | None = None
    source: Mapping[str, Any] = field(default_factory=dict)

    def summary(self) -> str:
        n = self.network
        return (f"{n.n_nodes} nodes, {n.n_edges} edges, {int(n.boundary.sum())} held; dropped "
                f"{self.dropped_nodes} node(s), {self.dropped_edges} edge(s) in "
                f"{self.dropped_pieces} piece(s)")  # fmt: skip


# -- from arrays to a network: the boundary, what is dropped ------------------------------------


def minimum_images(positions: np.ndarray, edges: np.ndarray, cell, tilt: float = 0.0):
    """``(E, 2)`` int cell shifts of each edge's second node that make it the closest image, in
    LAMMPS's order (``y`` first, moving ``x`` by the tilt, then ``x``): the bond LAMMPS computes
    in a periodic box."""
    xlo, ylo, xhi, yhi = cell
    lx, ly = xhi - xlo, yhi - ylo
    d = positions[edges[:, 1]] - positions[edges[:, 0]]
    nb = -np.rint(d[:, 1] / ly)
    nx = -np.rint((d[:, 0] + nb * tilt) / lx)
    return np.column_stack([nx, nb]).astype(np.int64)


def held_pieces(n: int, edges: np.ndarray, held: np.ndarray, largest: bool = False):
    """``(keep (N,) bool, labels (N,))``: the nodes with an edge in a piece that has a held
    node (``largest``: the nodes of the largest piece instead), and each node's piece."""
    adjacency = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    n_pieces, labels = connected_components(adjacency, directed=False)
    joined = np.bincount(edges.ravel(), minlength=n) > 0
    if largest:
        return labels == np.argmax(np.bincount(labels[joined], minlength=n_pieces)), labels
    grounded = np.zeros(n_pieces, dtype=bool)
    grounded[labels[held & joined]] = True
    return grounded[labels] & joined, labels


def _select(rule: Boundary, positions, cell, where: str, attributes: Mapping[str, np.ndarray]):
    """``(N,)`` bool: the nodes ``rule`` holds (before anything is dropped)."""
    n, d = positions.shape
    if rule.rule == "layer":
        lo, hi = np.array(cell[:d]), np.array(cell[d:])
        held = np.minimum(positions - lo, hi - positions).min(axis=1) <= rule.width
        if not held.any():
            raise NetworkError(f"{where}: no node within boundary layer width {rule.width:g} of "
                               f"the cell {tuple(cell)}'s sides; widen it or choose another "
                               "boundary rule")  # fmt: skip
        return held
    if rule.rule == "mask":
        if rule.mask.shape != (n,):
            raise NetworkError(f"{where}: boundary mask has shape {rule.mask.shape}; expected "
                               f"({n},), one per node of the file")  # fmt: skip
        return rule.mask.copy()
    if rule.rule == "periodic":
        return np.zeros(n, dtype=bool)
    name = {"types": "types", "group": "group", "attribute": "boundary"}[rule.rule]
    if name not in attributes:
        raise NetworkError(f"{where}: boundary rule {rule.rule!r} needs {name}, which this "
                           "format does not carry")  # fmt: skip
    if rule.rule in ("attribute", "group"):
        return np.asarray(attributes[name], dtype=bool)
    values = np.asarray(attributes[name]).astype(str)
    held = np.isin(values, rule.values)
    if not held.any():
        raise NetworkError(f"{where}: no atom of type {' or '.join(rule.values)} (types "
                           f"present: {', '.join(sorted(set(values.tolist())))})")  # fmt: skip
    return held


def assemble(
    positions: np.ndarray,
    edges: np.ndarray,
    *,
    boundary: Boundary,
    where: str,
    cell=None,
    tilt: float = 0.0,
    k=1.0,
    rest_length=0.0,
    node_ids=None,
    edge_ids=None,
    attributes: Mapping[str, np.ndarray] | None = None,
    strict: bool = False,
    source: Mapping[str, Any] | None = None,
    l_tri: float = 1.0,
    image_flags: np.ndarray | None = None,
    per_edge: Mapping[str, Any] | None = None,
    fields: Mapping[str, Any] | None = None,
    held_at: np.ndarray | None = None,
) -> Reading:
    """The :class:`Reading` of nodes and edges read from ``where``: the boundary chosen by
    ``boundary``, what touches no held node dropped (or refused with ``strict``), validated.

    Args:
        positions: ``(N, d)`` node coordinates; edges ``(E, 2)`` 0-based node rows.
        cell: ``(lo..., hi...)``; default the bounding box of ``positions``.
        tilt: the periodic cell's ``xy`` (``boundary`` periodic only).
        k, rest_length: per edge (or scalars).
        node_ids, edge_ids: the file's identifiers (default: rows).
        attributes: per-node arrays the rules read (``types``, ``group``, ``boundary``).
        per_edge: more per-edge Network fields (``l0``, ``stiffness_disorder``); fields: more
            Network fields (``kind``, ``seed``).
        held_at: ``(N, d)`` where each node is held if it is (rows of the others unused), or
            None: held where they are (:attr:`~lmpnet.network.Network.held_positions`).
    """
    positions = np.asarray(positions, dtype=float)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n, e = len(positions), len(edges)
    node_ids = np.arange(n) if node_ids is None else np.asarray(node_ids)
    edge_ids = np.arange(e) if edge_ids is None else np.asarray(edge_ids)
    if positions.ndim != 2 or positions.shape[1] not in (2, 3):
        raise NetworkError(f"{where}: positions have shape {positions.shape}; expected (N, 2) "
                           "or (N, 3)")  # fmt: skip
    bad = ~np.isfinite(positions).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"{where}: node {node_ids[i]} has non-finite coordinates "
                           f"{positions[i].tolist()}")  # fmt: skip
    if e == 0:
        raise NetworkError(f"{where}: no edges (bonds): a network needs at least one spring")
    d = positions.shape[1]
    if cell is None:
        cell = (*positions.min(axis=0), *positions.max(axis=0))
    cell = tuple(float(c) for c in cell)
    periodic = boundary.rule == "periodic"
    if periodic and d != 2:
        raise NetworkError(f"{where}: a periodic network is 2D only (this one is {d}D)")
    held = _select(boundary, positions, cell, where, attributes or {})
    keep, labels = held_pieces(n, edges, held, largest=periodic)
    degree = np.bincount(edges.ravel(), minlength=n)
    if periodic:  # the largest piece, held at its first node
        held = np.zeros(n, dtype=bool)
        held[np.flatnonzero(keep)[:1]] = True
    if not keep.any():
        raise NetworkError(f"{where}: no held node has an edge ({int(held.sum())} held by "
                           f"{boundary.describe()}): nothing holds the network")  # fmt: skip
    kept_edges = keep[edges[:, 0]]
    dropped = _dropped(keep, kept_edges, labels, degree, node_ids, where, periodic, strict)
    index = np.full(n, -1)
    index[keep] = np.arange(int(keep.sum()))
    new_edges = index[edges[kept_edges]]
    images = None
    if periodic:
        images = minimum_images(positions[keep], new_edges, cell, tilt)
    params = {**(source or {}), "boundary": boundary.describe(), **dropped}
    values = {"k": k, "rest_length": rest_length, **(per_edge or {})}
    values = {name: _edge_values(value, kept_edges) for name, value in values.items()}
    values.update({"kind": "file" if source and "file" in source else "custom", **(fields or {})})
    if held_at is not None:  # (periodic: if the node chosen to hold has a place to be held)
        rows = np.asarray(held_at, dtype=float)[keep & held]
        values["held_positions"] = rows if np.isfinite(rows).all() else None
    try:
        network = Network(
            positions[keep], new_edges, held[keep], cell=cell, params=params, l_tri=l_tri,
            images=images, tilt=float(tilt) if periodic else 0.0, **values,
        )  # fmt: skip
    except NetworkError as error:
        message = _in_file_terms(str(error), node_ids[keep], edge_ids[kept_edges])
        raise NetworkError(f"{where}: {message}") from error
    return Reading(
        network, node_ids[keep], edge_ids[kept_edges],
        image_flags=None if image_flags is None else np.asarray(image_flags)[keep],
        source=dict(source or {}), **dropped,
    )  # fmt: skip


def _dropped(keep, kept_edges, labels, degree, node_ids, where, periodic, strict) -> dict:
    """The counts of what is not kept; warn about it, or refuse it (``strict``)."""
    dropped = {"dropped_nodes": int((~keep).sum()), "dropped_edges": int((~kept_edges).sum()),
               "dropped_pieces": len(np.unique(labels[~keep]))}  # fmt: skip
    if not dropped["dropped_nodes"]:
        return dropped
    isolated = int(((~keep) & (degree == 0)).sum())
    what = (f"{dropped['dropped_nodes']} node(s) ({isolated} isolated) and "
            f"{dropped['dropped_edges']} edge(s) in {dropped['dropped_pieces']} piece(s) "
            f"{'not in the largest piece' if periodic else 'that touch no held node'}, the "
            f"first node {node_ids[int(np.flatnonzero(~keep)[0])]}")  # fmt: skip
    if strict:
        raise NetworkError(f"{where}: {what} (strict: nothing is dropped; fix the file or read "
                           "with strict=False)")  # fmt: skip
    warnings.warn(f"{where}: dropped {what}", DroppedWarning, stacklevel=4)
    return dropped


def _edge_values(value, kept: np.ndarray):
    return value[kept] if np.ndim(value) else value


def _in_file_terms(message: str, node_ids: np.ndarray, edge_ids: np.ndarray) -> str:
    """A Network's message with the file's identifiers of its first node and edge added."""
    match = re.search(r"(edges|k|l0|rest_length)\[(\d+)\]", message)
    if match and int(match.group(2)) < len(edge_ids):
        return f"{message} (edge {edge_ids[int(match.group(2))]} of the file)"
    match = re.search(r"(positions\[|node )(\d+)", message)
    if match and int(match.group(2)) < len(node_ids):
        return f"{message} (node {node_ids[int(match.group(2))]} of the file)"
    return message


# -- reading -------------------------------------------------------------------------------------

FORMATS = ("lammps", "npz", "csv")
"""The file formats :func:`read` knows; by suffix ``.npz``, ``.csv``, anything else LAMMPS."""


def read(
    path: str | Path,
    *,
    boundary: Boundary | str | np.ndarray | None = None,
    strict: bool = False,
    format: str | None = None,
    nodes: str | Path | None = None,
    cell: Sequence[float] | str | None = None,
    k: float = 1.0,
    bond_coeffs: Mapping[int | str, Sequence[float]] | None = None,
    atom_style: str | None = None,
    dim: int | None = None,
    l_tri: float = 1.0,
) -> Reading:
    """Read a network from a file (module docstring): LAMMPS data file, ``.npz`` or CSV.

    Args:
        path: the file: a LAMMPS data file (any atom style with bonds), an ``.npz`` with
            ``positions (N, d)`` and ``edges (E, 2)`` (optional ``k``, ``rest_length``,
            ``boundary``, ``cell``), or an edges CSV (header ``i,j[,k][,rest_length]``; ``i``,
            ``j`` are the nodes CSV's ``id`` column, or its rows from 0 without one).
        boundary: the :class:`Boundary` rule (default a layer of width 1 at the cell's sides).
        strict: refuse a file with nodes that touch no held node instead of dropping them.
        format: ``"lammps"``, ``"npz"`` or ``"csv"`` (default: from the suffix).
        nodes: the nodes CSV of an edges CSV (header ``[id,]x,y[,z][,boundary]``).
        cell: ``(lo..., hi...)``; LAMMPS files default to their box (``"bounds"``: the bounding
            box of the nodes, the default of the other formats).
        k: the stiffness of every spring without coefficients (a LAMMPS file without harmonic
            coefficients, an edge list without a ``k`` column).
        bond_coeffs: LAMMPS only, ``{bond type: (K, r0)}`` harmonic coefficients that the
            input deck set (they override the data file's).
        atom_style: LAMMPS only, the ``Atoms`` columns in MDAnalysis's words (``"id resid type
            x y z"``), when the section's ``# style`` comment does not say.
        dim: 2 or 3; default 2 when every node has the same z (LAMMPS) or ``positions`` has 2
            columns.
        l_tri: the length unit the measures use.
    """
    path = Path(path)
    if not path.is_file():
        raise NetworkError(f"{path}: no such file")
    format = format or {".npz": "npz", ".csv": "csv"}.get(path.suffix.lower(), "lammps")
    if format not in FORMATS:
        raise NetworkError(f"format = {format!r}; expected one of {', '.join(FORMATS)}")
    rule = as_boundary(boundary)
    source = {"file": str(path.resolve()), "sha256": sha256(path), "format": format}
    options = {"boundary": rule, "strict": strict, "source": source, "l_tri": l_tri}
    if format == "lammps":
        from lmpnet.lammps_data import read_data_file

        return read_data_file(path, rule, options, cell=cell, k=k, bond_coeffs=bond_coeffs,
                              atom_style=atom_style, dim=dim)  # fmt: skip
    for name, value in (("bond_coeffs", bond_coeffs), ("atom_style", atom_style)):
        if value is not None:
            raise NetworkError(f"{name} is for LAMMPS data files, not {format}")
    from lmpnet import edge_list

    if format == "npz":
        return edge_list.read_npz(path, options, cell, k)
    if nodes is None:
        raise NetworkError(f"{path}: an edges CSV needs its nodes CSV: read(edges, nodes=...)")
    return edge_list.read_csv(path, Path(nodes), options, cell, k)


def read_network(path: str | Path, **options) -> Network:
    """The network of :func:`read` (same arguments); its ``params`` say where it came from."""
    return read(path, **options).network


# -- networkx ------------------------------------------------------------------------------------


def from_networkx(
    graph,
    pos: str | Mapping | None = "pos",
    *,
    boundary: Boundary | str | np.ndarray | None = None,
    strict: bool = False,
    cell: Sequence[float] | None = None,
    k: str | float = "k",
    rest_length: str | float = "rest_length",
    l_tri: float = 1.0,
) -> Network:
    """A network from a ``networkx`` graph: the inverse of :meth:`Network.to_networkx`.

    Nodes are taken in the graph's order; ``node_ids`` of the reading are the node labels.

    Args:
        graph: an undirected graph (a ``MultiGraph``'s parallel edges are one edge, error).
        pos: the node attribute holding coordinates (``(x, y)`` or ``(x, y, z)``), or a mapping
            ``node -> coordinates`` (as ``networkx.spring_layout`` returns).
        boundary: the rule; default: the nodes' ``boundary`` attribute when every node has one
            (as :meth:`~Network.to_networkx` writes), else a layer of width 1 at the cell's
            sides. ``"periodic"``: a periodic cell, ``cell`` (or the graph's ``cell``) with the
            graph's ``tilt`` attribute; each edge is its nodes' closest image.
        cell: default the graph's ``cell`` attribute, else the bounding box of the nodes.
        k, rest_length: edge attribute names (edges without it get 1 and 0) or numbers.
    """
    import networkx as nx

    if graph.is_directed() or graph.is_multigraph():
        raise NetworkError(f"graph: a {type(graph).__name__}; expected an undirected "
                           "networkx.Graph (convert with nx.Graph(graph))")  # fmt: skip
    nodes = list(graph.nodes)
    if not nodes:
        raise NetworkError("graph has no nodes")
    coords = pos if isinstance(pos, Mapping) else nx.get_node_attributes(graph, pos)
    missing = [v for v in nodes if v not in coords]
    if missing:
        raise NetworkError(f"graph: node {missing[0]!r} has no position ({pos!r} attribute; "
                           f"{len(missing)} node(s) without)")  # fmt: skip
    lengths = {len(np.ravel(coords[v])) for v in nodes}
    if len(lengths) != 1:
        raise NetworkError(f"graph: positions of {sorted(lengths)} coordinates; expected all "
                           "2 or all 3")  # fmt: skip
    positions = np.array([np.ravel(coords[v]) for v in nodes], dtype=float)
    index = {v: i for i, v in enumerate(nodes)}
    edge_list = list(graph.edges(data=True))
    if all("index" in data for _, _, data in edge_list):  # lmpnet's own export: its order
        edge_list.sort(key=lambda item: item[2]["index"])
    edges = np.array([(index[u], index[v]) for u, v, _ in edge_list], dtype=np.int64)

    def edge_values(value, default):
        if not isinstance(value, str):
            return value
        return np.array([data.get(value, default) for _, _, data in edge_list], dtype=float)

    held = [graph.nodes[v].get("boundary") for v in nodes]
    images = [data.get("image") for _, _, data in edge_list]
    if boundary is None and edge_list and all(i is not None for i in images):
        boundary = Boundary.periodic()  # lmpnet's export of a periodic network
    elif boundary is None and all(h is not None for h in held):
        boundary = Boundary.attribute()
    rule = as_boundary(boundary)
    if cell is None:
        cell = graph.graph.get("cell")
    per_edge = {}
    if all("l0" in data for _, _, data in edge_list):
        per_edge["l0"] = edge_values("l0", 0.0)
    if all("stiffness_disorder" in data for _, _, data in edge_list):
        per_edge["stiffness_disorder"] = edge_values("stiffness_disorder", 0.0).astype(bool)
    fields = {name: graph.graph[name] for name in ("kind", "seed") if name in graph.graph}
    held_at = None
    at = [graph.nodes[v].get("held_at") for v in nodes]
    if rule.rule in ("attribute", "periodic") and any(a is not None for a in at) and all(
        a is not None for a, h in zip(at, held, strict=True) if h
    ):
        held_at = np.array([a if a is not None else np.full(positions.shape[1], np.nan)
                            for a in at], dtype=float)  # fmt: skip
    reading = assemble(
        positions, edges, boundary=rule, where="graph", cell=cell,
        tilt=float(graph.graph.get("tilt", 0.0)), k=edge_values(k, 1.0),
        rest_length=edge_values(rest_length, 0.0), node_ids=np.array(nodes, dtype=object),
        attributes={"boundary": np.array(held, dtype=bool)} if rule.rule == "attribute" else {},
        strict=strict, source={"format": "networkx"}, l_tri=l_tri, per_edge=per_edge,
        fields=fields, held_at=held_at,
    )  # fmt: skip
    network = reading.network
    if rule.rule == "periodic" and all(i is not None for i in images) and len(images) == len(
        network.edges
    ):
        # Each edge is its nodes' closest image; the graph's images agree up to the edge's
        # direction (an undirected graph does not keep it).
        given = np.array(images, dtype=np.int64)
        same = (given == network.images).all(axis=1) | (given == -network.images).all(axis=1)
        if not same.all():
            b = int(np.flatnonzero(~same)[0])
            raise NetworkError(f"graph: edge {edge_list[b][:2]} has image {images[b]}, but its "
                               f"closest image is {network.images[b].tolist()} (up to sign): "
                               "is an edge longer than half the cell?")  # fmt: skip
    return network
