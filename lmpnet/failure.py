r"""Quasi-static loading to failure: load in increments, break over-stretched springs, repeat.

:func:`load_to_failure` drives a relaxed network through strain increments ``step`` in one of
two modes, the boundary always held at the affine image of where it is held unloaded
(:attr:`lmpnet.network.Network.start_positions`: the lattice sites of classes I-III):

- ``"shear"``: simple shear, ``x = x0 + gamma (y0 - y_c)``
  (:func:`lmpnet.geometry.sheared_positions`);
- ``"stretch"``: uniaxial stretch along y, ``y = y_c + (1 + eps) (y0 - y_c)``.

After each increment the interior is relaxed (:func:`lmpnet.relax`, any engine and law), and
then, until no spring is over the threshold, every spring whose stretch ``l1 / l0`` exceeds
``threshold`` is removed and the interior relaxed again at the same strain (an avalanche of
rounds). Pieces that lose every path to the held boundary carry no load and would have no
equilibrium (zero-rest-length springs collapse them onto a point): their nodes and springs are
taken out of the network (``detached``), not counted as broken.

The stress after each increment is the virial of the remaining springs
(:func:`lmpnet.shear.stress`) over the current cell area: ``A`` in shear, ``(1 + eps) A`` in
stretch (Cauchy stress). ``peak_stresses`` are those of the loaded state before its avalanche.

The network *loses rigidity* at the first strain after which its interior no longer joins the
held bottom row to the held top row (:func:`spans`): no path of unbroken springs through free
nodes carries load between the two faces that the loading moves apart, so the load is carried
by the held frame alone. (With zero rest lengths every spring is under tension and a network
held at its boundary has a positive-definite Hessian while every piece touches the boundary:
there are no floppy modes, so "rigidity" is this connectivity, not a zero mode.)

Everything is deterministic: the loading path, the relaxations (serial LAMMPS and the
reference engine are deterministic) and the order of removal (by stretch, largest first, ties
by edge index). A decision is *certified* when every spring's stretch is farther from the
threshold than its error can reach: ``|s_b - threshold| l0_b > 2 delta`` with ``delta`` the
relaxed positions' rigorous error bound (:attr:`lmpnet.relaxation.Relaxed.error_bound`,
zero rest lengths; each end of a spring is within ``delta`` of the exact equilibrium, so its
length is within ``2 delta``). A certified run breaks exactly the springs an exact solver would.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from tqdm.auto import tqdm

from lmpnet.errors import ParameterError
from lmpnet.geometry import affine_positions
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed, relax, sessions, step_options
from lmpnet.shear import stress, stress_error

__all__ = [
    "COMPONENTS",
    "MODES",
    "UNTIL",
    "Failure",
    "affine_positions",
    "load_to_failure",
    "spans",
]

MODES = ("shear", "stretch")
"""The loading modes of :func:`load_to_failure`."""
UNTIL = ("rigidity", "max_strain")
"""When :func:`load_to_failure` stops (its ``until`` argument)."""
COMPONENTS = {"shear": (0, 1), "stretch": (1, 1)}
"""The stress component each mode loads."""


def spans(network: Network) -> bool:
    """True when a path of springs through free nodes joins the bottom face to the top face.

    The graph: free nodes, springs between them, and two terminals, one joined to every free
    node with a spring to a bottom-face node, one likewise for the top face. Held nodes are not
    passed through (they carry no load between their springs); springs between two held nodes
    are left out (the held frame).
    """
    n = network.n_nodes
    bottom, top = network.held_faces()
    i, j = network.edges[:, 0], network.edges[:, 1]
    free = network.interior
    rows, cols = [i[free[i] & free[j]]], [j[free[i] & free[j]]]
    for terminal, face in ((n, bottom), (n + 1, top)):
        for a, b in ((i, j), (j, i)):
            touch = free[a] & face[b]
            rows.append(a[touch])
            cols.append(np.full(int(touch.sum()), terminal))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n + 2, n + 2))
    _, labels = connected_components(graph, directed=False)
    return bool(labels[n] == labels[n + 1])


def _held_part(network: Network, keep: np.ndarray) -> tuple[Network, np.ndarray, np.ndarray]:
    """``network`` with the springs ``keep`` (mask), less the pieces that touch no held node.

    Returns the network and the indices (into ``network``) of its nodes and of its springs.
    """
    edges = network.edges[keep]
    n = network.n_nodes
    graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    n_pieces, labels = connected_components(graph, directed=False)
    held = np.zeros(n_pieces, dtype=bool)
    held[labels[network.boundary]] = True
    nodes = held[labels]  # a held node with no spring left stays: it is held
    springs = np.flatnonzero(keep & nodes[network.edges[:, 0]])
    return network.keep_nodes(nodes, keep), np.flatnonzero(nodes), springs


@dataclass(frozen=True, eq=False)
class Failure:
    """A loading to failure (:func:`load_to_failure`).

    Indices of nodes and springs are those of the intact ``network``.

    Attributes:
        network: the intact network.
        law, engine, mode: as loaded.
        threshold: the breaking stretch ``l1 / l0``.
        strains: ``(S,)`` strain after each increment: ``0, step, 2 step, ...`` (increment 0 is
            the relaxed state, whose springs past the threshold break first).
        stresses: ``(S, d, d)`` stress after each increment's avalanche (module docstring).
        peak_stresses: ``(S, d, d)`` stress of each loaded state before its avalanche.
        stress_error: ``(S,)`` bound on the error of the loaded component of ``stresses``
            against the exact equilibrium (:func:`lmpnet.shear.stress_error`; NaN for
            non-zero rest lengths).
        energies: ``(S,)`` energy after each avalanche.
        n_springs: ``(S,)`` springs left after each increment.
        spanning: ``(S,)`` whether the interior still joins bottom and top (:func:`spans`).
        broken: ``(B,)`` springs in the order they broke.
        broken_strain: ``(B,)`` the strain at which each broke.
        broken_round: ``(B,)`` its avalanche round within the increment (1 = right after the
            increment's relaxation).
        broken_stretch: ``(B,)`` its stretch when it was removed.
        detached: ``(D,)`` springs removed with a piece cut off from the boundary.
        detached_nodes: ``(M,)`` the nodes of those pieces.
        rigidity_lost_at: the first strain after which the network no longer spans, or None.
        margin: the smallest ``|s_b - threshold| l0_b / (2 delta)`` over every decision (every
            spring after every relaxation); ``> 1`` means certified (module docstring). NaN
            where ``delta`` is unknown (non-zero rest lengths).
        relaxations: the number of relaxations.
        final: the last relaxed state (on the reduced network; when every spring broke, the
            state whose springs then all broke: the last increment's row is then all zero).
    """

    network: Network
    law: str
    engine: str
    mode: str
    threshold: float
    strains: np.ndarray
    stresses: np.ndarray
    peak_stresses: np.ndarray
    stress_error: np.ndarray
    energies: np.ndarray
    n_springs: np.ndarray
    spanning: np.ndarray
    broken: np.ndarray
    broken_strain: np.ndarray
    broken_round: np.ndarray
    broken_stretch: np.ndarray
    detached: np.ndarray
    detached_nodes: np.ndarray
    rigidity_lost_at: float | None
    margin: float
    relaxations: int
    final: Relaxed

    @property
    def component(self) -> tuple[int, int]:
        """The stress component the mode loads: ``(0, 1)`` (shear) or ``(1, 1)`` (stretch)."""
        return COMPONENTS[self.mode]

    @property
    def curve(self) -> np.ndarray:
        """``(S,)`` the loaded stress component after each increment."""
        return self.stresses[:, self.component[0], self.component[1]]

    def record(self) -> dict:
        """The results as plain arrays and numbers (as a results store keeps them): every
        array attribute, ``curve``, ``rigidity_lost_at`` (NaN if not lost), ``margin`` and
        ``relaxations``."""
        names = ("strains", "stresses", "peak_stresses", "stress_error", "energies", "n_springs",
                 "spanning", "broken", "broken_strain", "broken_round", "broken_stretch",
                 "detached", "detached_nodes", "margin", "relaxations")  # fmt: skip
        lost = np.nan if self.rigidity_lost_at is None else self.rigidity_lost_at
        return {"curve": self.curve, "rigidity_lost_at": lost,
                **{name: getattr(self, name) for name in names}}  # fmt: skip

    @property
    def certified(self) -> bool:
        """Every break decision is farther from the threshold than the solver's error."""
        return bool(self.margin > 1.0)

    def __repr__(self) -> str:
        lost = "not lost" if self.rigidity_lost_at is None else f"lost at {self.rigidity_lost_at:g}"
        reached = f"{self.strains[-1]:g}" if len(self.strains) else "nothing"
        return (
            f"Failure({self.mode}, threshold {self.threshold:g}, {len(self.strains)} increments "
            f"to {reached}, {len(self.broken)} broken, {len(self.detached)} detached, "
            f"rigidity {lost}, margin {self.margin:.3g})"
        )


def _check(threshold, step, max_strain, mode):
    if mode not in MODES:
        raise ParameterError(f"mode = {mode!r}; expected one of {', '.join(map(repr, MODES))}")
    if not (np.isfinite(threshold) and threshold > 0):
        raise ParameterError(f"threshold = {threshold!r}; expected a finite stretch l1/l0 > 0")
    if not (np.isfinite(step) and step > 0):
        raise ParameterError(f"step = {step!r}; expected a finite strain increment > 0")
    if not (np.isfinite(max_strain) and max_strain >= step):
        raise ParameterError(f"max_strain = {max_strain!r}; expected a finite strain >= step")


def _margin(state: Relaxed, stretch: np.ndarray, threshold: float) -> float:
    gap = float(np.min(np.abs(stretch - threshold) * state.network.l0))
    delta = state.error_bound
    if not np.isfinite(delta):
        return float("nan")
    return gap / (2.0 * delta) if delta > 0 else float("inf")


def load_to_failure(
    relaxed: Relaxed,
    threshold: float,
    *,
    step: float = 0.01,
    max_strain: float = 1.0,
    mode: str = "shear",
    until: str = "rigidity",
    progress: bool = False,
    **options,
) -> Failure:
    """Load ``relaxed`` in increments, breaking springs stretched past ``threshold``.

    Args:
        relaxed: the relaxed, unloaded state (``gamma = 0``); its law and engine are used.
        threshold: the breaking stretch ``l1 / l0`` (> 0).
        step: the strain increment.
        max_strain: the largest strain loaded to.
        mode: ``"shear"`` or ``"stretch"`` (module docstring).
        until: ``"rigidity"`` stops after the increment at which the network stops spanning;
            ``"max_strain"`` goes on to ``max_strain`` (or until no spring is left).
        progress: a tqdm bar over the increments (stderr).
        **options: :func:`lmpnet.relax` options (``ftol`` defaults to ``relaxed.ftol``). A
            ``workdir`` keeps every relaxation's files in its own subfolder:
            ``increment-0001`` (the loaded state of increment 1), ``increment-0001-round-1``
            (relaxed again after the springs of round 1 broke), ...

    Returns:
        A :class:`Failure`.

    Raises:
        ParameterError: a bad argument, naming it.
        ConvergenceError: a relaxation did not converge (``strict``, the default).
    """
    _check(threshold, step, max_strain, mode)
    if until not in UNTIL:
        raise ParameterError(f"until = {until!r}; expected one of {', '.join(map(repr, UNTIL))}")
    if relaxed.network.periodic:
        raise ParameterError("load_to_failure: a periodic network has no held faces, so its "
                             "loss of rigidity (spans) is not defined; load a network held at "
                             "its boundary")  # fmt: skip
    if relaxed.network.n_angles:
        raise ParameterError("load_to_failure: a bent network (angles) cannot be broken here: a "
                             "broken spring leaves dangling arms that zero-rest-length springs "
                             "collapse, where the angle forces diverge")  # fmt: skip
    if relaxed.gamma != 0:
        raise ParameterError(f"relaxed.gamma = {relaxed.gamma!r}; expected an unsheared state")
    options.setdefault("ftol", relaxed.ftol)
    with sessions(relaxed.engine):  # one LAMMPS instance: each part narrows it (Session.narrow)
        return _load(relaxed, threshold, step, max_strain, mode, until, progress, options)


@dataclass
class _Loading:
    """What a loading to failure carries from one increment to the next: the part still held
    (``network``; None once every spring broke), its nodes and springs as indices of the intact
    network, its current ``state``, and what broke or came off so far."""

    network: Network | None
    nodes: np.ndarray
    springs: np.ndarray
    state: Relaxed
    margin: float = float("inf")
    relaxations: int = 0
    broken: dict = field(init=False, default_factory=lambda: {
        key: [] for key in ("edge", "strain", "round", "stretch")})  # fmt: skip
    detached: list = field(init=False, default_factory=list)
    detached_nodes: list = field(init=False, default_factory=list)

    def relax(self, network, positions, options, name: str) -> None:
        state = self.state
        self.state = relax(network, state.law, state.engine, positions=positions,
                           **step_options(options, name))  # fmt: skip
        self.relaxations += 1


def _increment(loading: _Loading, n: int, strain: float, step: float, mode: str, options):
    """Increment ``n`` to ``strain``: the interior from the last state deformed by the
    increment; the boundary at the affine image of where it is held (no drift from summed
    increments)."""
    network, before = loading.network, strain - step
    increment = step if mode == "shear" else step / (1.0 + before)
    x = affine_positions(network, loading.state.positions, mode, increment)
    held = network.boundary
    x[held] = affine_positions(network, network.start_positions[held], mode, strain)
    loading.relax(network, x, options, f"increment-{n:04d}")


def _avalanche(loading: _Loading, n: int, strain: float, threshold: float, options) -> None:
    """Break every spring past ``threshold``, keep the held part, relax; again until none is
    past it (or none is left: ``loading.network`` None)."""
    round_ = 0
    while True:
        network, state = loading.network, loading.state
        stretch = state.bond_lengths / network.l0
        decided = _margin(state, stretch, threshold)  # NaN (unknown bound) stays NaN
        margin = loading.margin
        loading.margin = decided if np.isnan(decided) or np.isnan(margin) else min(margin, decided)
        over = stretch > threshold
        if not over.any():
            return
        round_ += 1
        order = np.flatnonzero(over)
        order = order[np.lexsort((order, -stretch[order]))]
        for key, values in (("edge", loading.springs[order]), ("stretch", stretch[order]),
                            ("strain", np.full(len(order), strain)),
                            ("round", np.full(len(order), round_))):  # fmt: skip
            loading.broken[key].append(values)
        keep = ~over
        if not keep.any():
            loading.network = None
            return
        part, kept_nodes, kept_springs = _held_part(network, keep)
        loading.detached.append(loading.springs[np.setdiff1d(np.flatnonzero(keep), kept_springs)])
        lost_nodes = np.setdiff1d(np.arange(network.n_nodes), kept_nodes)
        loading.detached_nodes.append(loading.nodes[lost_nodes])
        loading.network = part
        loading.nodes, loading.springs = loading.nodes[kept_nodes], loading.springs[kept_springs]
        loading.relax(part, state.positions[kept_nodes], options,
                      f"increment-{n:04d}-round-{round_}")  # fmt: skip


def _load(relaxed, threshold, step, max_strain, mode, until, progress, options) -> Failure:
    """:func:`load_to_failure`'s increments and avalanche rounds (arguments checked)."""
    intact = relaxed.network
    loading = _Loading(intact, np.arange(intact.n_nodes), np.arange(intact.n_edges), relaxed)
    n_steps = int(np.floor(max_strain / step + 1e-9))
    rows: dict[str, list] = {key: [] for key in ("strain", "stress", "peak", "error", "energy",
                                                 "n_springs", "spanning")}  # fmt: skip
    lost, component = None, COMPONENTS[mode]

    def area_factor(strain):
        return 1.0 if mode == "shear" else 1.0 / (1.0 + strain)

    for n in tqdm(range(n_steps + 1), disable=not progress, desc="loading", unit="step"):
        strain = n * step
        if n:  # increment 0 is the relaxed state itself: springs already past break first
            _increment(loading, n, strain, step, mode, options)
        peak = stress(loading.state) * area_factor(strain)
        _avalanche(loading, n, strain, threshold, options)
        _row(rows, strain, peak, loading.state, loading.network, component, area_factor(strain))
        if loading.network is None:  # every spring broke: nothing is left, nothing is loaded
            lost = strain if lost is None else lost
            break
        if lost is None and not rows["spanning"][-1]:
            lost = strain
            if until == "rigidity":
                break

    gone = (loading.detached, loading.detached_nodes)
    return _failure(relaxed, mode, threshold, rows, loading.broken, gone, lost, loading.margin,
                    loading.relaxations, loading.state)  # fmt: skip


def _row(rows: dict, strain, peak, state, network, component, area_factor: float) -> None:
    """Record one increment's row (zeros when no spring is left: ``network`` None)."""
    rows["strain"].append(strain)
    rows["peak"].append(peak)
    if network is None:
        rows["stress"].append(np.zeros_like(peak))
        rows["error"].append(0.0)
        rows["energy"].append(0.0)
        rows["n_springs"].append(0)
        rows["spanning"].append(False)
        return
    rows["stress"].append(stress(state) * area_factor)
    rows["error"].append(stress_error(state, component) * area_factor)
    rows["energy"].append(state.energy)
    rows["n_springs"].append(network.n_edges)
    rows["spanning"].append(spans(network))


def _failure(relaxed, mode, threshold, rows, broken, gone, lost, margin, relaxations, state):
    """The :class:`Failure` of the recorded rows and breaks."""
    intact, law, engine = relaxed.network, relaxed.law, relaxed.engine
    detached, detached_nodes = gone
    d = intact.dim

    def cat(parts, dtype):
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)

    return Failure(
        network=intact, law=law, engine=engine, mode=mode, threshold=float(threshold),
        strains=np.array(rows["strain"]), stresses=np.array(rows["stress"]).reshape(-1, d, d),
        peak_stresses=np.array(rows["peak"]).reshape(-1, d, d),
        stress_error=np.array(rows["error"]),
        energies=np.array(rows["energy"]), n_springs=np.array(rows["n_springs"], dtype=int),
        spanning=np.array(rows["spanning"], dtype=bool),
        broken=cat(broken["edge"], int), broken_strain=cat(broken["strain"], float),
        broken_round=cat(broken["round"], int), broken_stretch=cat(broken["stretch"], float),
        detached=cat(detached, int), detached_nodes=cat(detached_nodes, int),
        rigidity_lost_at=lost, margin=float(margin), relaxations=relaxations, final=state,
    )  # fmt: skip
