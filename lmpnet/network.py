"""The immutable spring network.

A :class:`Network` is the undeformed ("initial") configuration of a 2D (or 3D) network of springs:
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

from lmpnet.angles import DEFAULT_MAX_DEVIATION, angles_at, choose_angles
from lmpnet.errors import NetworkError

__all__ = ["Network"]


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, copy=True)
    array.setflags(write=False)
    return array


def _per_edge(name: str, value, n_edges: int, dtype, default, per: str = "edge") -> np.ndarray:
    if value is None:
        value = default
    array = np.asarray(value, dtype=dtype)
    if array.ndim == 0:
        array = np.full(n_edges, array, dtype=dtype)
    if array.shape != (n_edges,):
        raise NetworkError(f"{name}.shape = {array.shape}; expected ({n_edges},) (one per {per})")
    return array


def _first_bad(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


@dataclass(frozen=True, eq=False)
class Network:
    """A 2D (or 3D) spring network in its initial configuration.

    Attributes:
        positions: ``(N, d)`` float, initial node positions in units of ``l_tri``; ``d = 2``, or
            ``d = 3`` for a 3D network (then neither periodic nor bent).
        edges: ``(E, 2)`` int, node indices of each spring. Edge ``b`` is LAMMPS bond ``b + 1``
            and node ``i`` is LAMMPS atom ``i + 1``.
        boundary: ``(N,)`` bool, True for nodes held in place during relaxation.
        k: ``(E,)`` float > 0, spring constants.
        l0: ``(E,)`` float >= 0, initial lengths; by default ``|x_j - x_i|`` of ``positions``.
        rest_length: ``(E,)`` float >= 0, eigen (rest) lengths ``lt``; default 0.
        stiffness_disorder: ``(E,)`` bool, True where ``D = 1`` (stiffness ``k / l0``), False where
            ``D = l0`` (length disorder only).
        cell: ``(xlo, ylo, xhi, yhi)``, the rectangle the boundary outlines; its area is the ``A``
            of the stress (3D: ``(xlo, ylo, zlo, xhi, yhi, zhi)``, its volume). Defaults to the
            bounding box of ``positions``.
        kind: network class (``"I"``, ``"II"``, ``"III"``, ``"IV"``) or ``"custom"``.
        params: the generator parameters (read-only mapping).
        seed: the generator seed, if any.
        l_tri: the lattice spacing that lengths are measured in (1 for lmpnet's generators).
        angles: ``(A, 3)`` int triplets ``(i, c, j)`` with bending rigidity (centre ``c``; both
            arms ``(i, c)`` and ``(c, j)`` are edges; no angle twice). Default: none. Angle
            ``a`` is LAMMPS angle ``a + 1``. See :mod:`lmpnet.bending` and :meth:`with_bending`.
        bending_k: ``(A,)`` float > 0, bending stiffness ``kb`` of each angle (energy/rad^2).
        theta0: ``(A,)`` float in ``[0, pi]``, rest angles in radians; by default the angles
            of ``positions`` (bending-stress-free as built).
        images: ``(E, 2)`` int, the cell shift of each spring's second node (periodic networks,
            module docstring), or None (a network held at its boundary).
        tilt: the cell's tilt ``xy`` (periodic networks; 0 otherwise).
        held_positions: ``(B, d)`` float, where each held node is held during relaxation
            (``B`` the number of held nodes, rows in node order), or None: held at
            ``positions``. The lattice classes hold their boundary at its unperturbed lattice
            sites (:mod:`lmpnet.generate`, ``boundary_at``) while ``positions`` (and so ``l0``)
            stay perturbed. :attr:`start_positions` is where a relaxation starts.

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
    angles: np.ndarray | None = None
    bending_k: np.ndarray | float = 1.0
    theta0: np.ndarray | None = None
    images: np.ndarray | None = None
    tilt: float = 0.0
    held_positions: np.ndarray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        positions = np.asarray(self.positions, dtype=float)
        if positions.ndim != 2 or positions.shape[1] not in (2, 3):
            raise NetworkError(f"positions.shape = {positions.shape}; expected (N, 2) or (N, 3)")
        dim = positions.shape[1]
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

        names = _CELL_NAMES[dim]
        if self.cell is None:
            lo, hi = positions.min(axis=0), positions.max(axis=0)
            cell = tuple(float(c) for c in (*lo, *hi))
        else:
            cell = tuple(float(c) for c in self.cell)
            if len(cell) != 2 * dim or not np.isfinite(cell).all():
                raise NetworkError(f"cell = {self.cell!r}; expected finite ({', '.join(names)})")
        if not all(cell[dim + a] > cell[a] for a in range(dim)):
            given = "" if self.cell is not None else " (the bounding box of positions: pass cell)"
            raise NetworkError(f"cell = {cell}{given}; expected every hi > lo ({', '.join(names)})")
        if dim == 3 and (self.images is not None or (self.angles is not None
                                                     and np.size(self.angles))):  # fmt: skip
            raise NetworkError("a 3D network can be neither periodic nor bent (images, angles: "
                               "2D only)")  # fmt: skip
        if not (np.isfinite(self.l_tri) and self.l_tri > 0):
            raise NetworkError(f"l_tri = {self.l_tri!r}; expected a finite length > 0")

        _check_held(n, edges, boundary)
        held_positions = _check_held_positions(self.held_positions, int(boundary.sum()), dim)
        angles, bending_k, theta0 = _check_angles(
            n, edges, positions, self.angles, self.bending_k, self.theta0
        )
        if len(angles) and images is not None:
            raise NetworkError(
                f"{len(angles)} angle(s) on a periodic network: bending measures its arms from "
                "the positions, not across the cell's sides; bend a network held at its boundary"
            )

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
        set_(self, "angles", _frozen(angles))
        set_(self, "bending_k", _frozen(bending_k))
        set_(self, "theta0", _frozen(theta0))
        set_(self, "images", None if images is None else _frozen(images))
        set_(self, "tilt", float(self.tilt))
        set_(self, "held_positions", None if held_positions is None else _frozen(held_positions))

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
    def n_angles(self) -> int:
        return self.angles.shape[0]

    @property
    def interior(self) -> np.ndarray:
        """``(N,)`` bool, the nodes free to move."""
        return ~self.boundary

    @property
    def dim(self) -> int:
        """The dimension, 2 or 3 (the columns of ``positions``)."""
        return self.positions.shape[1]

    @property
    def area(self) -> float:
        """Area ``A`` of the cell (its volume in 3D), the normalization of the virial stress."""
        lo, hi = np.array(self.cell[: self.dim]), np.array(self.cell[self.dim :])
        return float(np.prod(hi - lo))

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
    def start_positions(self) -> np.ndarray:
        """``(N, d)`` where a relaxation starts: ``positions``, with every held node at its
        :attr:`held_positions` row (a new array)."""
        x = np.array(self.positions)
        if self.held_positions is not None:
            x[self.boundary] = self.held_positions
        return x

    @property
    def degree(self) -> np.ndarray:
        """``(N,)`` int, the number of springs at each node."""
        return np.bincount(self.edges.ravel(), minlength=self.n_nodes)

    def held_faces(self) -> tuple[np.ndarray, np.ndarray]:
        """``(N,)`` bool masks of the held nodes on the bottom and on the top side of the cell.

        A held node belongs to the side of the cell it is nearest to where it is held
        (:attr:`start_positions`); one as near to the bottom (top) as to a left or right side
        counts as bottom (top). For the lattices held at their sites these are exactly the first
        and last rows; for class IV the boundary layer's nodes nearer the bottom (top) than any
        other side.
        """
        d = self.dim
        x = self.start_positions
        lo, hi = np.array(self.cell[:d]), np.array(self.cell[d:])
        gaps = np.minimum(np.abs(x - lo), np.abs(hi - x))
        side = np.delete(gaps, 1, axis=1).min(axis=1)  # the nearest side that is not y's
        y = x[:, 1]
        below, above = np.abs(y - lo[1]), np.abs(hi[1] - y)
        bottom = self.boundary & (below <= side) & (below <= above)
        top = self.boundary & (above <= side) & (above < below)
        return bottom, top

    def bond_vectors(self, positions: np.ndarray | None = None) -> np.ndarray:
        """``(E, d)`` vectors ``x[j] - x[i]`` of the edges ``(i, j)`` (default: initial ones)."""
        x = self.positions if positions is None else positions
        d = x[self.edges[:, 1]] - x[self.edges[:, 0]]
        return d if self.images is None else d + self.shifts

    def lengths(self, positions: np.ndarray | None = None) -> np.ndarray:
        """``(E,)`` edge lengths at ``positions`` (initial positions by default)."""
        return np.linalg.norm(self.bond_vectors(positions), axis=1)

    def replace(self, **changes) -> Network:
        """A validated copy with some fields changed (``dataclasses.replace``).

        New ``positions`` or ``edges`` without an explicit ``l0`` recompute ``l0`` from the
        (new) positions, and new ``positions`` or ``angles`` without an explicit ``theta0``
        recompute ``theta0``; ``angles=None`` removes the bending; a new ``boundary`` of a
        network with ``held_positions`` holds every node where it starts
        (:attr:`start_positions`: the nodes held before at their held positions, the newly
        held ones at their initial positions) unless ``held_positions`` is given. Use
        :meth:`keep_edges` to
        drop edges with their per-edge values (and the angles that lose an arm).
        """
        if ("positions" in changes or "edges" in changes) and "l0" not in changes:
            changes["l0"] = None
        if ("positions" in changes or "angles" in changes) and "theta0" not in changes:
            changes["theta0"] = None
        if "angles" in changes and changes["angles"] is None:  # no bending: its arrays go too
            changes.update(bending_k=1.0, theta0=None)
        boundary = np.asarray(changes.get("boundary", self.boundary))
        if "held_positions" not in changes and self.held_positions is not None and (
            boundary.shape == self.boundary.shape and boundary.dtype == bool
        ):  # every node held where it starts: its held position, or its initial one if new
            changes["held_positions"] = self.start_positions[boundary]
        return dataclasses.replace(self, **changes)

    def with_bending(
        self,
        kb: np.ndarray | float,
        pairs: str = "consecutive",
        max_deviation: float | None = None,
        theta0: np.ndarray | None = None,
    ) -> Network:
        """A validated copy with bending rigidity ``kb`` on the angles chosen by ``pairs``.

        Args:
            kb: bending stiffness (energy/rad^2), a scalar or one per chosen angle, >= 0;
                angles with ``kb = 0`` are left out (``kb = 0`` everywhere: no angles at all,
                exactly the network without bending).
            pairs: ``"consecutive"`` or ``"straight"`` (:func:`lmpnet.angles.choose_angles`).
            max_deviation: radians from pi of a ``"straight"`` pair (default 30 degrees).
            theta0: rest angles, one per chosen angle; default the initial angles.

        Any angles the network had are replaced.
        """
        if max_deviation is None:
            max_deviation = DEFAULT_MAX_DEVIATION
        elif pairs != "straight":
            raise NetworkError(f"max_deviation = {max_deviation!r} is for pairs = 'straight' only")
        chosen = choose_angles(self.positions, self.edges, pairs, max_deviation)
        kb = _per_edge("kb", kb, len(chosen), float, 0.0, per="chosen angle")
        bad = ~(np.isfinite(kb) & (kb >= 0))
        if bad.any():
            a = _first_bad(bad)
            raise NetworkError(f"kb[{a}] = {float(kb[a])!r}; bending stiffness must be >= 0")
        keep = kb > 0
        if theta0 is not None:
            theta0 = _per_edge("theta0", theta0, len(chosen), float, 0.0, "chosen angle")[keep]
        return dataclasses.replace(self, angles=chosen[keep], bending_k=kb[keep], theta0=theta0)

    def keep_edges(self, keep: np.ndarray, **changes) -> Network:
        """A validated copy with only the edges selected by ``keep`` (mask or indices).

        Every per-edge array (``k``, ``l0``, ``rest_length``, ``stiffness_disorder``) follows,
        and every angle that loses an arm is dropped (with its ``bending_k`` and ``theta0``).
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
        selected = self._edge_subset(keep, angles="angles" not in changes)
        return dataclasses.replace(self, **{**selected, **changes})

    def _edge_subset(self, keep: np.ndarray, angles: bool = True) -> dict:
        """The per-edge arrays of the edges ``keep``, and the angles whose arms both remain."""
        per_edge = ("edges", "k", "l0", "rest_length", "stiffness_disorder")
        if self.images is not None:
            per_edge += ("images",)
        selected = {name: getattr(self, name)[keep] for name in per_edge}
        if self.n_angles and angles:
            kept = _edge_keys(selected["edges"], self.n_nodes)
            whole = _has_edges(kept, self.angles[:, [0, 1]], self.n_nodes) & _has_edges(
                kept, self.angles[:, [1, 2]], self.n_nodes
            )
            selected.update(
                angles=self.angles[whole],
                bending_k=self.bending_k[whole],
                theta0=self.theta0[whole],
            )
        return selected

    def keep_nodes(self, keep: np.ndarray, edges: np.ndarray | None = None) -> Network:
        """A validated copy with only the nodes selected by the ``(N,)`` mask ``keep``, the
        edges between them (and in the ``(E,)`` mask ``edges``, if given) and the angles whose
        arms both remain, renumbered in order."""
        keep = np.asarray(keep)
        if keep.dtype != bool or keep.shape != (self.n_nodes,):
            raise NetworkError(f"keep: {keep.dtype} {keep.shape}; expected a ({self.n_nodes},) "
                               "bool mask")  # fmt: skip
        index = np.full(self.n_nodes, -1)
        index[keep] = np.arange(int(keep.sum()))
        among = (index[self.edges] >= 0).all(axis=1)
        selected = self._edge_subset(among if edges is None else among & edges)
        selected["edges"] = index[selected["edges"]]
        if "angles" in selected:
            selected["angles"] = index[selected["angles"]]
        if self.held_positions is not None:
            selected["held_positions"] = self.held_positions[keep[self.boundary]]
        return dataclasses.replace(self, positions=self.positions[keep],
                                   boundary=self.boundary[keep], **selected)  # fmt: skip

    def check_positions(self, positions: np.ndarray, name: str = "positions") -> np.ndarray:
        """Return ``positions`` as a ``(N, d)`` float array, or raise naming what is wrong."""
        x = np.asarray(positions, dtype=float)
        if x.shape != self.positions.shape:
            raise NetworkError(f"{name}.shape = {x.shape}; expected {self.positions.shape}")
        bad = ~np.isfinite(x).all(axis=1)
        if bad.any():
            i = _first_bad(bad)
            raise NetworkError(f"{name}[{i}] = {x[i].tolist()} is not finite")
        return x

    # -- export ------------------------------------------------------------------------------

    def to_networkx(self, positions: np.ndarray | None = None, plain: bool = False):
        """The network as a ``networkx.Graph``.

        Nodes carry ``pos`` (a tuple of ``d`` coordinates) and ``boundary`` (held nodes also
        ``held_at``, their :attr:`held_positions` row, when there are any); edges carry ``k``,
        ``l0``, ``rest_length``, ``stiffness_disorder``, ``index`` (the edge's row in
        ``edges``) and, periodic, ``image`` (its cell shift); the graph carries ``kind``,
        ``seed``, ``cell`` and, periodic, ``tilt``. Angles are not exported.
        :meth:`from_networkx` reads it back. With ``positions`` (e.g. a relaxed state's), the
        nodes are there and every edge also carries ``length``, its length at ``positions``.

        ``plain=True``: only numbers, booleans and text, which every graph format can hold
        (``networkx.write_graphml``, GEXF): ``x``, ``y`` (``z``) instead of ``pos``,
        ``held_x``... instead of ``held_at``, ``image_x``... instead of ``image``, the graph's
        ``cell_0``... instead of ``cell``, and no ``seed`` when it is None. Read such a graph
        back with ``Network.from_networkx(graph, pos={v: (d["x"], d["y"]) for v, d in
        graph.nodes(data=True)})``.
        """
        import networkx as nx

        x = self.positions if positions is None else self.check_positions(positions)
        if plain:
            return self._plain_graph(self.to_networkx(positions))
        tilt = {"tilt": self.tilt} if self.periodic else {}
        graph = nx.Graph(kind=self.kind, seed=self.seed, cell=self.cell, **tilt)
        held_at = {}
        if self.held_positions is not None:  # where held nodes are held, when not where they are
            held_at = dict(zip(np.flatnonzero(self.boundary).tolist(),
                               map(tuple, self.held_positions.tolist()), strict=True))  # fmt: skip
        for i in range(self.n_nodes):
            at = {"held_at": held_at[i]} if i in held_at else {}
            graph.add_node(i, pos=tuple(map(float, x[i])), boundary=bool(self.boundary[i]), **at)
        for b, (i, j) in enumerate(self.edges.tolist()):
            image = {} if self.images is None else {"image": tuple(self.images[b].tolist())}
            graph.add_edge(
                i,
                j,
                index=b,
                k=float(self.k[b]),
                l0=float(self.l0[b]),
                rest_length=float(self.rest_length[b]),
                stiffness_disorder=bool(self.stiffness_disorder[b]),
                **image,
            )
        if positions is not None:  # the lengths at these positions (a relaxed state's)
            lengths = self.lengths(x).tolist()
            for b, (i, j) in enumerate(self.edges.tolist()):
                graph.edges[i, j]["length"] = lengths[b]
        return graph

    @staticmethod
    def _plain_graph(graph):
        axes = "xyz"

        def spread(data: dict, name: str, prefix: str, names=axes) -> None:
            value = data.pop(name, None)
            if value is not None:
                data.update({f"{prefix}{names[a]}": v for a, v in enumerate(value)})

        for _, data in graph.nodes(data=True):
            spread(data, "pos", "")
            spread(data, "held_at", "held_")
        for _, _, data in graph.edges(data=True):
            spread(data, "image", "image_")
        spread(graph.graph, "cell", "cell_", names="0123456")
        if graph.graph.get("seed") is None:
            graph.graph.pop("seed", None)
        return graph

    @classmethod
    def from_networkx(cls, graph, pos="pos", **options) -> Network:
        """A network from a ``networkx`` graph, the inverse of :meth:`to_networkx`; see
        :func:`lmpnet.readers.from_networkx` for ``pos`` and the ``options`` (``boundary``,
        ``strict``, ``cell``, ``k``, ``rest_length``)."""
        from lmpnet.readers import from_networkx

        return from_networkx(graph, pos, **options)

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


_CELL_NAMES = {2: ("xlo", "ylo", "xhi", "yhi"), 3: ("xlo", "ylo", "zlo", "xhi", "yhi", "zhi")}


def _box(cell, tilt: float) -> np.ndarray:
    xlo, ylo, xhi, yhi = cell
    return np.array([[xhi - xlo, 0.0], [tilt, yhi - ylo]])


def _rebuild(cls, values):
    return cls(**values)


def _edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Sorted unique keys ``min * n + max`` of undirected edges."""
    return np.sort(np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1]))


def _has_edges(keys: np.ndarray, pairs: np.ndarray, n: int) -> np.ndarray:
    """``(P,)`` bool: is each node pair ``(P, 2)`` an edge (``keys`` from :func:`_edge_keys`)?"""
    if len(keys) == 0:
        return np.zeros(len(pairs), dtype=bool)
    query = np.minimum(pairs[:, 0], pairs[:, 1]) * n + np.maximum(pairs[:, 0], pairs[:, 1])
    where = np.clip(np.searchsorted(keys, query), 0, len(keys) - 1)
    return keys[where] == query


def _check_angles(n, edges, positions, angles, bending_k, theta0):
    """Validated ``angles (A, 3)``, ``bending_k (A,)``, ``theta0 (A,)`` (module docstring)."""
    angles = np.empty((0, 3), dtype=np.int64) if angles is None else np.asarray(angles)
    if angles.size == 0:
        angles = np.empty((0, 3), dtype=np.int64)
    if angles.ndim != 2 or angles.shape[1] != 3:
        raise NetworkError(f"angles.shape = {angles.shape}; expected (A, 3)")
    if not np.issubdtype(angles.dtype, np.integer):
        raise NetworkError(f"angles.dtype = {angles.dtype}; expected an integer type")
    angles = angles.astype(np.int64)
    n_angles = len(angles)
    if n_angles == 0 and bending_k is not None and np.ndim(bending_k) == 0 and theta0 is None:
        return angles, np.empty(0), np.empty(0)  # no bending: nothing to check or pay for
    out = (angles < 0) | (angles >= n)
    if out.any():
        a = _first_bad(out.any(axis=1))
        raise NetworkError(f"angles[{a}] = {angles[a].tolist()} is out of range [0, {n})")
    same = angles[:, 0] == angles[:, 2]
    if same.any():
        a = _first_bad(same)
        raise NetworkError(f"angles[{a}] = {angles[a].tolist()} has the same arm twice")
    keys = _edge_keys(edges, n)
    for arm, cols in (("(i, c)", [0, 1]), ("(c, j)", [1, 2])):
        missing = ~_has_edges(keys, angles[:, cols], n)
        if missing.any():
            a = _first_bad(missing)
            raise NetworkError(
                f"angles[{a}] = {angles[a].tolist()}: its arm {arm} = "
                f"{angles[a, cols].tolist()} is not an edge"
            )
    if n_angles:
        key = np.column_stack(
            [angles[:, 1], angles[:, [0, 2]].min(axis=1), angles[:, [0, 2]].max(axis=1)]
        )
        order = np.lexsort(key.T[::-1])  # by centre, then the two arms (faster than unique)
        same = (key[order[1:]] == key[order[:-1]]).all(axis=1)
        if same.any():
            repeated = key[order[_first_bad(same)]]
            where = np.flatnonzero((key == repeated).all(axis=1))
            raise NetworkError(
                f"angles{where.tolist()} repeat the angle {angles[where[0]].tolist()} "
                f"({int(same.sum())} repeat(s))"
            )
    kb = _per_edge("bending_k", bending_k, n_angles, float, 1.0, per="angle")
    bad = ~(np.isfinite(kb) & (kb > 0))
    if bad.any():
        a = _first_bad(bad)
        raise NetworkError(f"bending_k[{a}] = {float(kb[a])!r}; must be finite and > 0")
    if theta0 is None:
        theta0 = angles_at(positions, angles)
    theta0 = _per_edge("theta0", theta0, n_angles, float, 0.0, per="angle")
    bad = ~(np.isfinite(theta0) & (theta0 >= 0) & (theta0 <= np.pi))
    if bad.any():
        a = _first_bad(bad)
        raise NetworkError(f"theta0[{a}] = {float(theta0[a])!r}; expected radians in [0, pi]")
    return angles, kb, theta0


def _check_held_positions(held, n_held: int, dim: int) -> np.ndarray | None:
    """``held_positions`` as a ``(n_held, dim)`` finite float array, or None."""
    if held is None:
        return None
    held = np.asarray(held, dtype=float)
    if held.shape != (n_held, dim):
        raise NetworkError(f"held_positions.shape = {held.shape}; expected ({n_held}, {dim}) "
                           "(one row per held node, in node order)")  # fmt: skip
    bad = ~np.isfinite(held).all(axis=1)
    if bad.any():
        i = _first_bad(bad)
        raise NetworkError(f"held_positions[{i}] = {held[i].tolist()} is not finite")
    return held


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
