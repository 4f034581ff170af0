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

Networks are built only through validation: every array is copied, checked
(:mod:`lmpnet.network_checks`) and made read-only when the network is created, so a
:class:`Network` that exists is a valid one. Its networkx form, both ways: :mod:`lmpnet.graphs`.
"""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from lmpnet.angles import DEFAULT_MAX_DEVIATION, choose_angles
from lmpnet.assembly import Boundary
from lmpnet.errors import NetworkError
from lmpnet.graphs import from_graph, to_graph
from lmpnet.network_checks import (
    box,
    check_angles,
    check_boundary,
    check_cell,
    check_each,
    check_edges,
    check_held,
    check_held_positions,
    check_l_tri,
    check_lengths,
    check_periodic,
    check_positions,
    check_stiffness,
    check_two_d_only,
    edge_keys,
    finite_rows,
    frozen,
    has_edges,
    per_item,
)

__all__ = ["Network", "derivation"]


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
        positions = check_positions(self.positions)
        n, dim = positions.shape
        edges = check_edges(self.edges, n)
        boundary = check_boundary(self.boundary, n)
        k = check_stiffness(self.k, len(edges))
        images, shifts = check_periodic(self.images, self.tilt, self.cell, len(edges))
        vectors = positions[edges[:, 1]] - positions[edges[:, 0]]
        lengths = np.linalg.norm(vectors if shifts is None else vectors + shifts, axis=1)
        l0, rest, sd = check_lengths(self.l0, self.rest_length, self.stiffness_disorder, lengths)
        cell = check_cell(self.cell, positions)
        check_two_d_only(dim, self.images, self.angles)
        l_tri = check_l_tri(self.l_tri)
        check_held(n, edges, boundary)
        held_positions = check_held_positions(self.held_positions, int(boundary.sum()), dim)
        angles, bending_k, theta0 = check_angles(
            n, edges, positions, self.angles, self.bending_k, self.theta0, images is not None
        )
        arrays = {"positions": positions, "edges": edges, "boundary": boundary, "k": k, "l0": l0,
                  "rest_length": rest, "stiffness_disorder": sd, "angles": angles,
                  "bending_k": bending_k, "theta0": theta0, "images": images,
                  "held_positions": held_positions}  # fmt: skip
        for name, value in arrays.items():
            object.__setattr__(self, name, None if value is None else frozen(value))
        scalars = {"cell": cell, "params": MappingProxyType(dict(self.params)), "l_tri": l_tri,
                   "tilt": float(self.tilt)}  # fmt: skip
        for name, value in scalars.items():
            object.__setattr__(self, name, value)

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
        return box(self.cell, self.tilt)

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
        kb = per_item("kb", kb, len(chosen), float, 0.0, per="chosen angle")
        check_each("kb", kb, np.isfinite(kb) & (kb >= 0), "bending stiffness must be >= 0")
        keep = kb > 0
        if theta0 is not None:
            theta0 = per_item("theta0", theta0, len(chosen), float, 0.0, "chosen angle")[keep]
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
            kept = edge_keys(selected["edges"], self.n_nodes)
            whole = has_edges(kept, self.angles[:, [0, 1]], self.n_nodes) & has_edges(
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
        chosen = among if edges is None else among & edges
        selected = self._edge_subset(chosen)
        selected["edges"] = index[selected["edges"]]
        if "angles" in selected:
            selected["angles"] = index[selected["angles"]]
        if self.held_positions is not None:
            selected["held_positions"] = self.held_positions[keep[self.boundary]]
        part = dataclasses.replace(self, positions=self.positions[keep],
                                   boundary=self.boundary[keep], **selected)  # fmt: skip
        _PARTS[part] = (weakref.ref(self), np.flatnonzero(keep), np.flatnonzero(chosen))
        return part

    def check_positions(self, positions: np.ndarray, name: str = "positions") -> np.ndarray:
        """Return ``positions`` as a ``(N, d)`` float array, or raise naming what is wrong."""
        x = np.asarray(positions, dtype=float)
        if x.shape != self.positions.shape:
            raise NetworkError(f"{name}.shape = {x.shape}; expected {self.positions.shape}")
        return finite_rows(name, x)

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
        return to_graph(self, positions, plain)

    @classmethod
    def from_networkx(
        cls,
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
        """A network from a ``networkx`` graph: the inverse of :meth:`to_networkx`.

        Nodes are taken in the graph's order; the file identifiers in error messages are the
        node labels. A graph from elsewhere is read as a file is (:mod:`lmpnet.assembly`): its
        boundary chosen by a rule, the nodes and pieces that nothing holds dropped (warned, or
        refused with ``strict``).

        Args:
            graph: an undirected graph (a ``MultiGraph``'s parallel edges are one edge, error).
            pos: the node attribute holding coordinates (``(x, y)`` or ``(x, y, z)``), or a
                mapping ``node -> coordinates`` (as ``networkx.spring_layout`` returns).
            boundary: the rule (:class:`~lmpnet.assembly.Boundary`, a rule name or a mask);
                default: the nodes' ``boundary`` attribute when every node has one (as
                :meth:`to_networkx` writes), else a layer of width 1 at the cell's sides.
                ``"periodic"``: a periodic cell, ``cell`` (or the graph's ``cell``) with the
                graph's ``tilt`` attribute; each edge is its nodes' closest image.
            strict: refuse nodes that touch no held node instead of dropping them.
            cell: default the graph's ``cell`` attribute, else the bounding box of the nodes.
            k, rest_length: edge attribute names (edges without it get 1 and 0) or numbers.
            l_tri: the length unit the measures use.
        """
        return from_graph(cls, graph, pos, boundary=boundary, strict=strict, cell=cell, k=k,
                          rest_length=rest_length, l_tri=l_tri)  # fmt: skip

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


def _rebuild(cls, values):
    return cls(**values)


_PARTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""``part -> (weakref to whole, nodes, edges)`` for every ``whole.keep_nodes(...)``
(:func:`derivation`)."""


def derivation(network: Network) -> tuple[Network, np.ndarray, np.ndarray] | None:
    """``(whole, nodes, edges)`` when ``network`` came from ``whole.keep_nodes(...)`` and
    ``whole`` is still alive, else None: node ``i`` of ``network`` is node ``nodes[i]`` of
    ``whole`` and edge ``b`` is edge ``edges[b]`` (both increasing). A LAMMPS session of
    ``whole`` continues with ``network`` by turning off the springs it lost, instead of reading
    a new data file (:meth:`lmpnet.engines.lammps.session.Session.narrow`)."""
    found = _PARTS.get(network)
    if found is None:
        return None
    whole = found[0]()
    return None if whole is None else (whole, found[1], found[2])
