"""The immutable spring network.

A :class:`Network` is the undeformed ("initial") configuration of a 2D network of springs:
node positions, edges, which nodes are held (the boundary), and the per-edge parameters of the
spring laws of :mod:`lmpnet.springs`. Lengths are in units of the lattice spacing ``l_tri``.

A *periodic* network (``images`` given) lives in the periodic cell spanned by
``a = (Lx, 0)`` and ``b = (tilt, Ly)`` (``Lx, Ly`` the sides of ``cell``): spring ``b`` joins
node ``i`` to the image of node ``j`` shifted by ``images[b] = (n_a, n_b)`` cells, so its vector
is ``x_j - x_i + n_a a + n_b b``. Simple shear tilts the cell (``tilt += gamma Ly``). There is
no held boundary: one node is held (``boundary`` marks it), which fixes the rigid translation
the energy is invariant under and changes nothing else (its force vanishes at equilibrium,
since the forces of a translation-invariant energy sum to zero).

Networks are built only through validation: every array is copied, checked and made read-only
when the network is created, so a :class:`Network` that exists is a valid one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from lmpnet.errors import NetworkError

__all__ = ["Network"]


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, copy=True)
    array.setflags(write=False)
    return array


def _per_edge(name: str, value, n_edges: int, dtype, default) -> np.ndarray:
    if value is None:
        value = default
    array = np.asarray(value, dtype=dtype)
    if array.ndim == 0:
        array = np.full(n_edges, array, dtype=dtype)
    if array.shape != (n_edges,):
        raise NetworkError(f"{name}.shape = {array.shape}; expected ({n_edges},) (one per edge)")
    return array


def _first_bad(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


@dataclass(frozen=True, eq=False)
class Network:
    """A 2D spring network in its initial configuration.

    Attributes:
        positions: ``(N, 2)`` float, initial node positions in units of ``l_tri``.
        edges: ``(E, 2)`` int, node indices of each spring. Edge ``b`` is LAMMPS bond ``b + 1``
            and node ``i`` is LAMMPS atom ``i + 1``.
        boundary: ``(N,)`` bool, True for nodes held in place during relaxation.
        k: ``(E,)`` float > 0, spring constants.
        l0: ``(E,)`` float >= 0, initial lengths; by default ``|x_j - x_i|`` of ``positions``.
        rest_length: ``(E,)`` float >= 0, eigen (rest) lengths ``lt``; default 0.
        stiffness_disorder: ``(E,)`` bool, True where ``D = 1`` (stiffness ``k / l0``), False where
            ``D = l0`` (length disorder only).
        cell: ``(xlo, ylo, xhi, yhi)``, the rectangle the boundary outlines; its area is the ``A``
            of the stress. Defaults to the bounding box of ``positions``.
        kind: network class (``"I"``, ``"II"``, ``"III"``, ``"IV"``) or ``"custom"``.
        params: the generator parameters (read-only mapping).
        seed: the generator seed, if any.
        l_tri: the lattice spacing that lengths are measured in (1 for lmpnet's generators).
        images: ``(E, 2)`` int, the cell shift of each spring's second node (periodic networks,
            module docstring), or None (a network held at its boundary).
        tilt: the cell's tilt ``xy`` (periodic networks; 0 otherwise).

    Raises:
        NetworkError: (a ``ValueError``) for any inconsistent input; the message names the field,
            the offending index and value.
    """

    positions: np.ndarray
    edges: np.ndarray
    boundary: np.ndarray
    k: np.ndarray | float = 1.0
    l0: np.ndarray | None = None
    rest_length: np.ndarray | float = 0.0
    stiffness_disorder: np.ndarray | bool = False
    cell: tuple[float, float, float, float] | None = None
    kind: str = "custom"
    params: Mapping[str, Any] = field(default_factory=dict)
    seed: int | None = None
    l_tri: float = 1.0
    images: np.ndarray | None = None
    tilt: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        positions = np.asarray(self.positions, dtype=float)
        if positions.ndim != 2 or positions.shape[1] != 2:
            raise NetworkError(f"positions.shape = {positions.shape}; expected (N, 2)")
        n = positions.shape[0]
        bad = ~np.isfinite(positions).all(axis=1)
        if bad.any():
            i = _first_bad(bad)
            raise NetworkError(
                f"positions[{i}] = {positions[i].tolist()} is not finite "
                f"({int(bad.sum())} non-finite node(s))"
            )
        edges = np.asarray(self.edges)
        if edges.size == 0:
            raise NetworkError("edges is empty: a network needs at least one spring")
        if edges.ndim != 2 or edges.shape[1] != 2:
            raise NetworkError(f"edges.shape = {edges.shape}; expected (E, 2)")
        if not np.issubdtype(edges.dtype, np.integer):
            raise NetworkError(f"edges.dtype = {edges.dtype}; expected an integer type")
        edges = edges.astype(np.int64)
        out = (edges < 0) | (edges >= n)
        if out.any():
            b = _first_bad(out.any(axis=1))
            raise NetworkError(f"edges[{b}] = {edges[b].tolist()} is out of range [0, {n})")
        loops = edges[:, 0] == edges[:, 1]
        if loops.any():
            b = _first_bad(loops)
            raise NetworkError(f"edges[{b}] = {edges[b].tolist()} is a self-loop")
        key = np.sort(edges, axis=1)
        key = key[:, 0] * n + key[:, 1]
        _, counts = np.unique(key, return_counts=True)
        if (counts > 1).any():
            dup_key = np.unique(key)[counts > 1][0]
            where = np.flatnonzero(key == dup_key)
            raise NetworkError(
                f"edges{where.tolist()} repeat the edge {edges[where[0]].tolist()} "
                f"({int((counts > 1).sum())} repeated edge(s))"
            )
        boundary = np.asarray(self.boundary)
        if boundary.shape != (n,):
            raise NetworkError(f"boundary.shape = {boundary.shape}; expected ({n},)")
        if boundary.dtype != bool:
            raise NetworkError(f"boundary.dtype = {boundary.dtype}; expected bool")
        if not boundary.any():
            raise NetworkError("boundary has no True entry: no node is held, nothing fixes the net")

        e = edges.shape[0]
        k = _per_edge("k", self.k, e, float, 1.0)
        bad = ~(np.isfinite(k) & (k > 0))
        if bad.any():
            b = _first_bad(bad)
            raise NetworkError(f"k[{b}] = {float(k[b])!r}; spring constants must be finite and > 0")
        images, shifts = self._check_periodic(edges.shape[0])
        vectors = positions[edges[:, 1]] - positions[edges[:, 0]]
        lengths = np.linalg.norm(vectors if shifts is None else vectors + shifts, axis=1)
        l0 = _per_edge("l0", self.l0, e, float, lengths)
        bad = ~(np.isfinite(l0) & (l0 >= 0))
        if bad.any():
            b = _first_bad(bad)
            raise NetworkError(
                f"l0[{b}] = {float(l0[b])!r}; initial lengths must be finite and >= 0"
            )
        rest = _per_edge("rest_length", self.rest_length, e, float, 0.0)
        bad = ~(np.isfinite(rest) & (rest >= 0))
        if bad.any():
            b = _first_bad(bad)
            raise NetworkError(f"rest_length[{b}] = {float(rest[b])!r}; must be finite and >= 0")
        sd = _per_edge("stiffness_disorder", self.stiffness_disorder, e, bool, False)
        bad = sd & (l0 <= 0)
        if bad.any():
            b = _first_bad(bad)
            raise NetworkError(
                f"l0[{b}] = {float(l0[b])!r} with stiffness_disorder[{b}] = True: k/l0 is "
                "undefined for a zero initial length"
            )

        if self.cell is None:
            lo, hi = positions.min(axis=0), positions.max(axis=0)
            cell = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
        else:
            cell = tuple(float(c) for c in self.cell)
            if len(cell) != 4 or not np.isfinite(cell).all():
                raise NetworkError(f"cell = {self.cell!r}; expected finite (xlo, ylo, xhi, yhi)")
        if not (cell[2] > cell[0] and cell[3] > cell[1]):
            given = "" if self.cell is not None else " (the bounding box of positions: pass cell)"
            raise NetworkError(f"cell = {cell}{given}; expected xhi > xlo and yhi > ylo")
        if not (np.isfinite(self.l_tri) and self.l_tri > 0):
            raise NetworkError(f"l_tri = {self.l_tri!r}; expected a finite length > 0")

        _check_held(n, edges, boundary)

        set_(self, "positions", _frozen(positions))
        set_(self, "edges", _frozen(edges))
        set_(self, "boundary", _frozen(boundary))
        set_(self, "k", _frozen(k))
        set_(self, "l0", _frozen(l0))
        set_(self, "rest_length", _frozen(rest))
        set_(self, "stiffness_disorder", _frozen(sd))
        set_(self, "cell", cell)
        set_(self, "params", MappingProxyType(dict(self.params)))
        set_(self, "l_tri", float(self.l_tri))
        set_(self, "images", None if images is None else _frozen(images))
        set_(self, "tilt", float(self.tilt))

    def _check_periodic(self, n_edges: int) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``images`` checked (int64) and the shifts they make, or ``(None, None)``."""
        if not np.isfinite(self.tilt):
            raise NetworkError(f"tilt = {self.tilt!r}; expected a finite number")
        if self.images is None:
            if self.tilt != 0:
                raise NetworkError(f"tilt = {self.tilt!r} needs a periodic network (images)")
            return None, None
        if self.cell is None:
            raise NetworkError("a periodic network (images given) needs its cell")
        images = np.asarray(self.images)
        if images.shape != (n_edges, 2) or not np.issubdtype(images.dtype, np.integer):
            raise NetworkError(f"images: shape {images.shape}, dtype {images.dtype}; expected "
                               f"({n_edges}, 2) integers (one cell shift per edge)")  # fmt: skip
        images = images.astype(np.int64)
        return images, images @ _box(self.cell, self.tilt)

    # -- sizes and derived per-node / per-edge quantities ------------------------------------

    @property
    def n_nodes(self) -> int:
        return self.positions.shape[0]

    @property
    def n_edges(self) -> int:
        return self.edges.shape[0]

    @property
    def interior(self) -> np.ndarray:
        """``(N,)`` bool, the nodes free to move."""
        return ~self.boundary

    @property
    def area(self) -> float:
        """Area ``A`` of the cell, the normalization of the virial stress."""
        xlo, ylo, xhi, yhi = self.cell
        return (xhi - xlo) * (yhi - ylo)

    @property
    def periodic(self) -> bool:
        """True for a periodic network (``images`` given)."""
        return self.images is not None

    @property
    def box(self) -> np.ndarray:
        """``(2, 2)`` the periodic cell's vectors as rows: ``a = (Lx, 0)``, ``b = (tilt, Ly)``."""
        return _box(self.cell, self.tilt)

    @property
    def shifts(self) -> np.ndarray | None:
        """``(E, 2)`` each spring's image shift ``images @ box`` (periodic), else None."""
        return None if self.images is None else self.images @ self.box

    @property
    def degree(self) -> np.ndarray:
        """``(N,)`` int, the number of springs at each node."""
        return np.bincount(self.edges.ravel(), minlength=self.n_nodes)

    def bond_vectors(self, positions: np.ndarray | None = None) -> np.ndarray:
        """``(E, 2)`` vectors ``x[j] - x[i]`` of the edges ``(i, j)`` (default: initial ones)."""
        x = self.positions if positions is None else positions
        d = x[self.edges[:, 1]] - x[self.edges[:, 0]]
        return d if self.images is None else d + self.shifts

    def lengths(self, positions: np.ndarray | None = None) -> np.ndarray:
        """``(E,)`` edge lengths at ``positions`` (initial positions by default)."""
        return np.linalg.norm(self.bond_vectors(positions), axis=1)

    def replace(self, **changes) -> Network:
        """A validated copy with some fields changed (``dataclasses.replace``).

        New ``positions`` or ``edges`` without an explicit ``l0`` recompute ``l0`` from the
        (new) positions; use :meth:`keep_edges` to drop edges with their per-edge values.
        """
        if ("positions" in changes or "edges" in changes) and "l0" not in changes:
            changes["l0"] = None
        return dataclasses.replace(self, **changes)

    def keep_edges(self, keep: np.ndarray, **changes) -> Network:
        """A validated copy with only the edges selected by ``keep`` (mask or indices).

        Every per-edge array (``k``, ``l0``, ``rest_length``, ``stiffness_disorder``) follows.
        """
        keep = np.asarray(keep)
        if keep.dtype == bool and keep.shape != (self.n_edges,):
            raise NetworkError(f"keep.shape = {keep.shape}; expected ({self.n_edges},)")
        if (
            keep.dtype != bool
            and keep.size
            and not (np.issubdtype(keep.dtype, np.integer) and (np.abs(keep) < self.n_edges).all())
        ):
            raise NetworkError(f"keep must be a mask or edge indices in [0, {self.n_edges})")
        per_edge = ("edges", "k", "l0", "rest_length", "stiffness_disorder")
        if self.images is not None:
            per_edge += ("images",)
        selected = {name: getattr(self, name)[keep] for name in per_edge}
        return dataclasses.replace(self, **{**selected, **changes})

    def check_positions(self, positions: np.ndarray, name: str = "positions") -> np.ndarray:
        """Return ``positions`` as a ``(N, 2)`` float array, or raise naming what is wrong."""
        x = np.asarray(positions, dtype=float)
        if x.shape != self.positions.shape:
            raise NetworkError(f"{name}.shape = {x.shape}; expected {self.positions.shape}")
        bad = ~np.isfinite(x).all(axis=1)
        if bad.any():
            i = _first_bad(bad)
            raise NetworkError(f"{name}[{i}] = {x[i].tolist()} is not finite")
        return x

    # -- export ------------------------------------------------------------------------------

    def to_networkx(self, positions: np.ndarray | None = None):
        """The network as a ``networkx.Graph``.

        Nodes carry ``pos`` (a tuple) and ``boundary``; edges carry ``k``, ``l0``,
        ``rest_length``, ``stiffness_disorder`` and ``index`` (the edge's row in ``edges``).
        """
        import networkx as nx

        x = self.positions if positions is None else self.check_positions(positions)
        graph = nx.Graph(kind=self.kind, seed=self.seed, cell=self.cell)
        for i in range(self.n_nodes):
            graph.add_node(i, pos=(float(x[i, 0]), float(x[i, 1])), boundary=bool(self.boundary[i]))
        for b, (i, j) in enumerate(self.edges.tolist()):
            graph.add_edge(
                i,
                j,
                index=b,
                k=float(self.k[b]),
                l0=float(self.l0[b]),
                rest_length=float(self.rest_length[b]),
                stiffness_disorder=bool(self.stiffness_disorder[b]),
            )
        return graph

    def __reduce__(self):
        # Pickle (for worker processes) through the validating constructor; proxies become dicts.
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        values["params"] = dict(self.params)
        return (_rebuild, (type(self), values))

    def __repr__(self) -> str:
        return (
            f"Network(kind={self.kind!r}, seed={self.seed!r}, n_nodes={self.n_nodes}, "
            f"n_edges={self.n_edges}, n_boundary={int(self.boundary.sum())})"
        )


def _box(cell, tilt: float) -> np.ndarray:
    xlo, ylo, xhi, yhi = cell
    return np.array([[xhi - xlo, 0.0], [tilt, yhi - ylo]])


def _rebuild(cls, values):
    return cls(**values)


def _check_held(n: int, edges: np.ndarray, boundary: np.ndarray) -> None:
    """Raise if an interior node is isolated or in a piece touching no boundary node."""
    adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    n_pieces, labels = connected_components(adjacency, directed=False)
    held = np.zeros(n_pieces, dtype=bool)
    held[labels[boundary]] = True
    floppy = ~held[labels]
    if not floppy.any():
        return
    degree = np.bincount(edges.ravel(), minlength=n)
    isolated = floppy & (degree == 0)
    if isolated.any():
        i = _first_bad(isolated)
        raise NetworkError(
            f"node {i} is interior and has no edge ({int(isolated.sum())} isolated interior "
            "node(s)): nothing holds it"
        )
    piece = labels[_first_bad(floppy)]
    members = np.flatnonzero(labels == piece)
    raise NetworkError(
        f"nodes {members[:10].tolist()}{'...' if len(members) > 10 else ''} form a piece of "
        f"{len(members)} node(s) that touches no boundary node ({int(floppy.sum())} floppy "
        "node(s) in all): it cannot be held"
    )
