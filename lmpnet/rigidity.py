r"""Rigidity of a held network: Maxwell count, floppy modes, rigid clusters, the linear modulus.

**Which networks can be floppy.** With zero rest length (lmpnet's default) every spring is under
tension and the Hessian of the held network is the ``c2`` graph Laplacian ``L (x) I_2`` plus
positive semi-definite terms (:meth:`lmpnet.springs.Springs.convexity`): positive definite
whenever every piece touches the boundary, which :class:`~lmpnet.network.Network` guarantees.
Such networks are never floppy: no zero modes, and their shear modulus is always positive
(the tension alone gives ``mu = (1/A) sum_b c2 r_{y,b}^2`` for the harmonic law).

Floppy modes and the central-force rigidity transition at mean degree ``z = 2d = 4``
(Maxwell) concern networks whose springs are at rest in the initial state, ``rest_length = l0``
(``network.replace(rest_length=network.l0)``, the *unstressed* networks; a lattice class is at
rest only where it is held at its initial positions too: build it with
``boundary_at="perturbed"``, since the default holds its ring at the lattice sites and so
stresses it). At that state the Hessian is
``R^T C R`` (:mod:`lmpnet.linear_response`), ``R`` the rigidity matrix (:mod:`lmpnet.maxwell`).

What this module offers, from the modules of each concept:

- :func:`maxwell_count`, :func:`rigidity_matrix`, :func:`floppy_modes` (:mod:`lmpnet.maxwell`):
  dofs against constraints; ``dim null(R_I)`` from a dense SVD (exact up to a stated rank
  tolerance; up to a few thousand dofs).
- :func:`lmpnet.pebble.pebble_game` (:mod:`lmpnet.pebble`): the 2D pebble game (Jacobs &
  Thorpe 1995, Jacobs & Hendrickson 1997), combinatorial, exact for generic positions, any size:
  floppy modes, states of self-stress and the rigid-cluster decomposition (a label per edge),
  with the held boundary as one rigid ground.
- :func:`linear_modulus`, :func:`strain_limit` (:mod:`lmpnet.linear_response`): the linear
  shear modulus of the unstressed network, a sparse least squares problem, and the strain up to
  which it holds.
- defined here: :func:`rigidity`, all of the above as one :class:`Rigidity` report, and
  :func:`classify_modulus`, the floppy / rigid verdict on a measured modulus.

Their run times on the paper's networks: docs/api/analysis.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lmpnet.linear_response import LinearModulus, linear_modulus, strain_limit
from lmpnet.maxwell import (
    DENSE_MAX_DOFS,
    MaxwellCount,
    NullSpace,
    at_positions,
    floppy_modes,
    maxwell_count,
    rigidity_matrix,
)
from lmpnet.network import Network
from lmpnet.pebble import PebbleGame, beyond_the_count, check_countable, pebble_game

__all__ = [
    "DENSE_MAX_DOFS",
    "LinearModulus",
    "MaxwellCount",
    "ModulusVerdict",
    "NullSpace",
    "Rigidity",
    "classify_modulus",
    "floppy_modes",
    "linear_modulus",
    "maxwell_count",
    "rigidity",
    "rigidity_matrix",
    "strain_limit",
]

UNSTRESSED_RTOL = 1e-8
"""A state is unstressed when every ``|l - lt| <= UNSTRESSED_RTOL * max(l, lt)``."""



# -- the report -----------------------------------------------------------------------------------


def _spanning_cluster(network: Network, game: PebbleGame) -> int:
    """Label of the largest rigid cluster with a node in both held rows, else -1."""
    bottom, top = network.held_faces()
    ends = network.edges
    best, best_size = -1, 0
    sizes = game.cluster_sizes()
    touches_bottom = np.zeros(game.n_clusters, dtype=bool)
    touches_top = np.zeros(game.n_clusters, dtype=bool)
    for side, mask in ((touches_bottom, bottom), (touches_top, top)):
        side[game.cluster[mask[ends].any(axis=1)]] = True
    for c in np.flatnonzero(touches_bottom & touches_top):
        if sizes[c] > best_size:
            best, best_size = int(c), int(sizes[c])
    return best


@dataclass(frozen=True, eq=False)
class Rigidity:
    """Rigidity report of a network (see :func:`rigidity`).

    Attributes:
        maxwell: Maxwell's count.
        held: the pebble game with the boundary held (floppy modes, self-stresses, the ground's
            cluster).
        free: the pebble game on the free network (rigid clusters for percolation).
        spanning: label (in ``free.cluster``) of the largest rigid cluster holding a node of the
            bottom and of the top held row, or -1.
        tensed: every spring longer than its rest length at the positions (zero rest length:
            always): the Hessian is then positive definite, nothing is floppy.
        unstressed: every spring at its rest length at the positions.
        linear: the linear modulus of the unstressed network, if asked for.
    """

    maxwell: MaxwellCount
    held: PebbleGame
    free: PebbleGame
    spanning: int
    tensed: bool
    unstressed: bool
    linear: LinearModulus | None = None

    @property
    def floppy_modes(self) -> int:
        """Floppy modes of the unstressed held network (pebble game, generic positions)."""
        return self.held.floppy

    @property
    def self_stresses(self) -> int:
        return self.held.self_stress

    @property
    def spans(self) -> bool:
        """A rigid cluster connects the bottom and the top held rows."""
        return self.spanning >= 0

    @property
    def spanning_fraction(self) -> float:
        """Fraction of the edges in the spanning rigid cluster (0 without one)."""
        if self.spanning < 0:
            return 0.0
        return float(self.free.cluster_sizes()[self.spanning]) / len(self.free.cluster)

    @property
    def ground_fraction(self) -> float:
        """Fraction of the edges rigidly connected to the held boundary (held game)."""
        return float(np.mean(self.held.cluster == self.held.ground))

    @property
    def rigid(self) -> bool:
        """Rigid against shear: tensed (prestress) or, unstressed, a spanning rigid cluster."""
        return self.tensed or self.spans

    def record(self) -> dict:
        """The report's numbers as plain values (as a results store keeps them); the linear
        modulus's (``mu``, ``mu_network``, ``mu_held``, ``mu_affine``, ``ratio``) are NaN when it
        was not computed."""
        m, lin = self.maxwell, self.linear
        out = {"mean_degree": m.mean_degree, "maxwell_floppy": m.floppy_bound,
               "floppy_modes": self.floppy_modes, "self_stresses": self.self_stresses,
               "largest_cluster": self.free.largest_cluster_fraction(), "spans": self.spans,
               "spanning_fraction": self.spanning_fraction,
               "ground_fraction": self.ground_fraction, "tensed": self.tensed,
               "unstressed": self.unstressed, "rigid": self.rigid,
               "summary": self.summary()}  # fmt: skip
        for name in ("mu", "mu_network", "mu_held", "mu_affine", "ratio"):
            out[f"linear_{name}"] = float("nan") if lin is None else float(getattr(lin, name))
        return out

    def summary(self) -> str:
        m = self.maxwell
        text = (
            f"z = {m.mean_degree:.4f}, Maxwell floppy >= {m.floppy_bound}, pebble game: "
            f"{self.floppy_modes} floppy mode(s), {self.self_stresses} self-stress(es), "
            f"largest rigid cluster {self.free.largest_cluster_fraction():.3f} of the edges, "
            f"{'spanning' if self.spans else 'no spanning'} rigid cluster, ground cluster "
            f"{self.ground_fraction:.3f}"
        )
        if self.tensed:
            text += "; every spring is in tension: rigid whatever the count"
        if self.linear is not None:
            text += f"; {self.linear!r}"
        return text


def _rest_state(network: Network, x: np.ndarray) -> tuple[bool, bool]:
    """(tensed, unstressed) at positions ``x``."""
    l = network.lengths(x)
    lt = network.rest_length
    tensed = bool(np.all((lt == 0) | (l > lt)))
    unstressed = bool(np.all(np.abs(l - lt) <= UNSTRESSED_RTOL * np.maximum(l, lt)))
    return tensed, unstressed


def rigidity(
    network: Network, positions: np.ndarray | None = None, *, modulus: bool = True
) -> Rigidity:
    """Maxwell count, pebble games (held and free) and, optionally, the linear modulus.

    The combinatorial parts hold for the unstressed version of the network (springs at rest
    at ``positions``) at generic positions; ``tensed`` says whether the network's own rest
    lengths make it rigid regardless (zero rest length: always).

    Args:
        network: the network.
        positions: ``(N, 2)`` (default: the initial positions).
        modulus: also compute :func:`linear_modulus` (the slowest part).

    Example:
        >>> from lmpnet.generate import topological_disorder
        >>> net = topological_disorder(0, nx=12, ny=12, delete_fraction=0.45, min_degree=2)
        >>> rigidity(net, modulus=False).rigid  # zero rest length: tension holds it
        True
        >>> report = rigidity(net.replace(rest_length=net.l0))  # springs at rest
        >>> report.floppy_modes, report.spans, report.rigid
        (25, False, False)
    """
    check_countable(network, "rigidity")
    x = at_positions(network, positions)
    tensed, unstressed = _rest_state(network, x)
    free = pebble_game(network, held=False)
    return Rigidity(
        maxwell=maxwell_count(network),
        held=pebble_game(network, held=True),
        free=free,
        spanning=_spanning_cluster(network, free),
        tensed=tensed,
        unstressed=unstressed,
        linear=linear_modulus(network, x) if modulus else None,
    )


# -- floppy or rigid: the verdict on a measured modulus -------------------------------------------


@dataclass(frozen=True, eq=False)
class ModulusVerdict:
    """Whether a shear modulus is that of a rigid network, from :func:`classify_modulus`.

    Attributes:
        verdict: ``"rigid"``, ``"floppy"`` or ``"undetermined"``.
        reason: one sentence saying why, with the numbers.
        mu: the measured modulus that was classified (NaN if none was given).
        report: the :class:`Rigidity` report it rests on (None when tension decided).
    """

    verdict: str
    reason: str
    mu: float
    report: Rigidity | None = None

    @property
    def floppy(self) -> bool:
        return self.verdict == "floppy"

    def __repr__(self) -> str:
        return f"ModulusVerdict({self.verdict}: {self.reason})"


def classify_modulus(state, mu: float | None = None, *, report: Rigidity | None = None):
    r"""Classify the shear modulus of ``state`` (a Network or a relaxed state) as rigid or floppy.

    - **Tensed** (every spring longer than its rest length at the state's positions; zero rest
      length always): ``"rigid"``. Each spring's Hessian block is ``g I + h n n^T`` with
      ``g = t / l > 0`` and ``g + h l^2 = e'' >= g``, so the Hessian is at least the
      ``g``-weighted Laplacian ``(x) I_2``: positive definite with every piece held, no zero
      mode, ``mu > 0``.
    - **Unstressed** (every spring at rest): ``"floppy"`` when the linear modulus of the
      network's free part vanishes (:attr:`LinearModulus.floppy`: the boundary's affine shear
      extends to a zero-energy motion) or when no rigid cluster connects the bottom and top
      held rows (the bulk is floppy; what modulus is left is the held-held springs' own
      ``mu_held`` and the boundary layer that holding the boundary rigidifies, a surface term
      that falls as ``1 / L``), else ``"rigid"``.
    - Otherwise (some springs compressed or at rest, others stretched), or at rest with
      bending angles (which the count leaves out): ``"undetermined"``.

    Args:
        state: a :class:`~lmpnet.network.Network` (its initial positions) or a
            :class:`~lmpnet.relaxation.Relaxed` (its network at its positions).
        mu: the measured modulus, quoted in ``reason``.
        report: a :func:`rigidity` report of the same network and positions, to reuse.
    """
    network = state if isinstance(state, Network) else state.network
    x = network.positions if isinstance(state, Network) else np.asarray(state.positions)
    measured = float("nan") if mu is None else float(mu)
    quoted = "" if mu is None else f"measured mu = {measured:.6g}; "
    tensed, unstressed = _rest_state(network, x)
    if tensed:
        return ModulusVerdict(
            "rigid",
            quoted + "every spring is in tension: the Hessian is positive definite (>= the "
            "tension-weighted Laplacian (x) I_2), no floppy mode",
            measured,
        )
    if not unstressed:
        return ModulusVerdict(
            "undetermined",
            quoted + "springs neither all in tension nor all at rest: the count does not apply",
            measured,
        )
    why = beyond_the_count(network)
    if why is not None:
        return ModulusVerdict(
            "undetermined", quoted + f"springs not all in tension, and {why}", measured
        )
    if report is None or report.linear is None:
        report = rigidity(network, x, modulus=True)
    lin = report.linear
    numbers = (
        f"linear mu = {lin.mu:.6g} = {lin.ratio:.4g} mu_affine (held-held springs "
        f"{lin.mu_held:.3g}, network {lin.mu_network:.3g}), {report.floppy_modes} floppy "
        f"mode(s), z = {report.maxwell.mean_degree:.4f}"
    )
    if lin.floppy:
        why = "the boundary's shear extends to a zero-energy motion (network part 0)"
        return ModulusVerdict("floppy", f"{quoted}{why}; {numbers}", measured, report)
    if not report.spans:
        why = (
            "no rigid cluster connects the bottom and top held rows: the bulk is floppy and the "
            "modulus is the held boundary's and its boundary layer's (a surface term)"
        )
        return ModulusVerdict("floppy", f"{quoted}{why}; {numbers}", measured, report)
    why = (
        f"a rigid cluster of {report.spanning_fraction:.3f} of the edges connects the bottom "
        "and top held rows"
    )
    return ModulusVerdict("rigid", f"{quoted}{why}; {numbers}", measured, report)
