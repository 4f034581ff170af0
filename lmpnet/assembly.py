"""From raw nodes and edges to the fields of a valid network: which nodes are held, what is dropped.

A reader (:mod:`lmpnet.readers`: LAMMPS data files, edge lists) and the networkx import
(:meth:`lmpnet.network.Network.from_networkx`) both end here: node coordinates ``(N, d)`` and
edges ``(E, 2)`` (0-based rows) as a file or a graph gives them, plus the file's identifiers.

**The boundary** (which nodes are held) is chosen by a :class:`Boundary` rule:

- ``Boundary.layer(width=1.0)`` (the default): every node within ``width`` of a side of the cell
  (class IV's rule; the cell is the LAMMPS box, or the bounding box of an edge list's nodes);
- ``Boundary.types(2, ...)``: the atoms of the given LAMMPS atom types;
- ``Boundary.group("held", "groups.ndx")``: the atoms of a LAMMPS group, as LAMMPS writes it
  with ``group2ndx groups.ndx held``;
- ``Boundary.from_mask(mask)``: an explicit ``(N,)`` bool mask over the file's nodes, in file
  order;
- ``Boundary.periodic()``: a periodic cell (2D; the box with its tilt), nothing held but one
  node per network, which fixes the rigid translation (see :class:`~lmpnet.network.Network`);
- ``Boundary.attribute()``: the nodes' own ``boundary`` values (an ``.npz``, a nodes CSV or a
  graph may carry them).

**What is dropped.** Nodes with no edge and pieces that touch no held node are held by nothing.
:func:`assemble_fields` keeps the nodes joined to a held node (periodic: the largest piece),
drops the rest, warns (:class:`~lmpnet.errors.DroppedWarning`) and records the counts
(``dropped_nodes``, ``dropped_edges``, ``dropped_pieces``, also in the network's ``params``);
``strict=True`` refuses instead, naming the first such node or piece.

Nothing here imports the network: :meth:`Assembled.build` is given the class to build (the
network's own classmethods pass theirs), so the network can use this module.
"""

from __future__ import annotations

import re
import sys
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lmpnet.errors import DroppedWarning, NetworkError

__all__ = [
    "RULES",
    "Assembled",
    "Boundary",
    "as_boundary",
    "assemble_fields",
    "held_pieces",
    "minimum_images",
    "warn_at_caller",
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


def warn_at_caller(message: str, category: type[Warning] = UserWarning) -> None:
    """Warn at the first frame outside lmpnet: the line of the user's code that read the file."""
    level, frame = 1, sys._getframe(0)
    while frame is not None and frame.f_globals.get("__name__", "").partition(".")[0] == "lmpnet":
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)


# -- geometry of what is held ---------------------------------------------------------------------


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


# -- assembly -------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Assembled:
    """What :func:`assemble_fields` made of a file's nodes and edges, before validation.

    Attributes:
        fields: the network's constructor arguments (positions, edges, boundary, per-edge
            values, cell, params, ...), of the kept nodes and edges only.
        node_ids: ``(N,)`` the file's identifier of each node kept.
        edge_ids: ``(E,)`` the file's identifier of each edge kept.
        dropped: ``{"dropped_nodes", "dropped_edges", "dropped_pieces"}`` counts.
        image_flags: ``(N, d)`` the kept atoms' LAMMPS image flags, or None.
        where: the file (or ``"graph"``) that error messages name.
    """

    fields: dict
    node_ids: np.ndarray
    edge_ids: np.ndarray
    dropped: dict
    image_flags: np.ndarray | None
    where: str

    def build(self, cls):
        """``cls(**fields)`` (the network class): its validation errors name ``where`` and the
        file's identifiers of the node or edge they concern."""
        try:
            return cls(**self.fields)
        except NetworkError as error:
            message = _in_file_terms(str(error), self.node_ids, self.edge_ids)
            raise NetworkError(f"{self.where}: {message}") from error


def _checked_nodes(positions, node_ids, where: str) -> np.ndarray:
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] not in (2, 3):
        raise NetworkError(f"{where}: positions have shape {positions.shape}; expected (N, 2) "
                           "or (N, 3)")  # fmt: skip
    bad = ~np.isfinite(positions).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"{where}: node {node_ids[i]} has non-finite coordinates "
                           f"{positions[i].tolist()}")  # fmt: skip
    return positions


def _held_and_kept(boundary: Boundary, positions, edges, cell, where, attributes):
    """``(held, keep, labels)``: the nodes held, those kept (joined to a held node; periodic:
    the largest piece, held at its first node) and each node's piece."""
    periodic = boundary.rule == "periodic"
    if periodic and positions.shape[1] != 2:
        raise NetworkError(f"{where}: a periodic network is 2D only "
                           f"(this one is {positions.shape[1]}D)")  # fmt: skip
    held = _select(boundary, positions, cell, where, attributes)
    keep, labels = held_pieces(len(positions), edges, held, largest=periodic)
    if periodic:
        held = np.zeros(len(positions), dtype=bool)
        held[np.flatnonzero(keep)[:1]] = True
    if not keep.any():
        raise NetworkError(f"{where}: no held node has an edge ({int(held.sum())} held by "
                           f"{boundary.describe()}): nothing holds the network")  # fmt: skip
    return held, keep, labels


def assemble_fields(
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
) -> Assembled:
    """The network fields of nodes and edges read from ``where``: the boundary chosen by
    ``boundary``, what touches no held node dropped (or refused with ``strict``).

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
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    node_ids = np.arange(len(positions)) if node_ids is None else np.asarray(node_ids)
    edge_ids = np.arange(len(edges)) if edge_ids is None else np.asarray(edge_ids)
    positions = _checked_nodes(positions, node_ids, where)
    if len(edges) == 0:
        raise NetworkError(f"{where}: no edges (bonds): a network needs at least one spring")
    if cell is None:
        cell = (*positions.min(axis=0), *positions.max(axis=0))
    cell = tuple(float(c) for c in cell)
    periodic = boundary.rule == "periodic"
    held, keep, labels = _held_and_kept(boundary, positions, edges, cell, where, attributes or {})
    kept_edges = keep[edges[:, 0]]
    degree = np.bincount(edges.ravel(), minlength=len(positions))
    dropped = _dropped(keep, kept_edges, labels, degree, node_ids, where, periodic, strict)
    index = np.full(len(positions), -1)
    index[keep] = np.arange(int(keep.sum()))
    new_edges = index[edges[kept_edges]]
    values = {"k": k, "rest_length": rest_length, **(per_edge or {})}
    values = {name: _edge_values(value, kept_edges) for name, value in values.items()}
    values.update({"kind": "file" if source and "file" in source else "custom", **(fields or {})})
    if held_at is not None:  # (periodic: if the node chosen to hold has a place to be held)
        rows = np.asarray(held_at, dtype=float)[keep & held]
        values["held_positions"] = rows if np.isfinite(rows).all() else None
    values.update(
        positions=positions[keep], edges=new_edges, boundary=held[keep], cell=cell, l_tri=l_tri,
        params={**(source or {}), "boundary": boundary.describe(), **dropped},
        images=minimum_images(positions[keep], new_edges, cell, tilt) if periodic else None,
        tilt=float(tilt) if periodic else 0.0,
    )  # fmt: skip
    flags = None if image_flags is None else np.asarray(image_flags)[keep]
    return Assembled(values, node_ids[keep], edge_ids[kept_edges], dropped, flags, where)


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
    warn_at_caller(f"{where}: dropped {what}", DroppedWarning)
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
