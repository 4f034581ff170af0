r"""Simple shear, the network's stress, and its shear modulus.

Simple shear of a relaxed network moves every node by ``x += gamma (y - y_c)`` (``y_c`` the
centre of the cell), holds the boundary at its sheared place and relaxes the interior again
(:func:`shear`). The stress is the virial of the spring forces over the cell area ``A``:

.. math::

    \sigma = \frac{1}{A} \sum_b t_b \frac{r_b \otimes r_b}{l_b}
           = \frac{1}{A} \sum_b f_b \otimes r_b

with ``r_b = x_j - x_i``, ``l_b = |r_b|``, ``t_b = de/dl`` the tension (tension positive) and
``f_b = t_b r_b / l_b`` the force of spring ``b`` on node ``i``. ``A`` is the cell that the
boundary outlines (:attr:`lmpnet.network.Network.area`), not LAMMPS's shrink-wrapped box, so
LAMMPS's own virial pressure ``P`` (``compute pressure NULL virial``) relates to it as

.. math:: \sigma = -P \, L_x L_y / A

(:func:`lammps_stress`). Angles (bending, :mod:`lmpnet.bending`) add their virial: with
``a = x_i - x_c``, ``b = x_j - x_c`` and ``f_i``, ``f_j`` the angle's forces on its end nodes,

.. math:: \sigma_\text{bend} = -\frac{1}{A} \sum_\text{angles} (a \otimes f_i + b \otimes f_j)

(:meth:`lmpnet.bending.Bending.virial`, at the state's positions), which LAMMPS's virial
pressure includes too. The paper's length-weighted average treats each spring as a bar of unit
cross-section carrying the axial stress ``t_b``, averaged over the bars' volume ``sum_b l_b``:
``sigma_lw = sum_b l_b t_b n_b n_b^T / sum_b l_b = (A / sum_b l_b) sigma`` (with bending,
the angles' virial is scaled the same way: there is no bar picture for it).

The shear modulus is the central difference ``mu = (sigma_xy(+g) - sigma_xy(-g)) / (2 g)``
(:func:`shear_modulus`). For the harmonic law with zero rest length the sheared equilibria are
exactly linear in ``g`` and the stress quadratic, so the central difference is exact for any
``g``; an affinely sheared equilibrium is again an equilibrium, whence
``mu = (1/A) sum_b c2_b r_{y,b}^2``. For the quartic law the difference has an ``O(g^2)``
truncation error, while the solver's error enters as ``delta sigma / g``: the default
``g = 1e-3`` balances the two at ``ftol = 1e-10`` (truncation ~1e-6 relative, solver term
bounded by :attr:`ShearModulus.error_bound`, ~1e-6 relative on the paper's networks).
``mu0 = sqrt(3) k / 4`` is the modulus of a regular triangular lattice of springs stress-free at
their initial length; zero-rest-length springs give ``sqrt(3) k``, four times ``mu0``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lmpnet.bending import Bending
from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed, relax, sessions, step_options
from lmpnet.rigidity import ModulusVerdict, classify_modulus
from lmpnet.springs import over_length
from lmpnet.units import reference_modulus

__all__ = [
    "AVERAGES",
    "ShearModulus",
    "StressStrain",
    "affine_modulus",
    "lammps_stress",
    "shear",
    "shear_modulus",
    "stress",
    "stress_error",
    "stress_strain",
    "tension_modulus",
]

AVERAGES = ("virial", "length_weighted")


def shear(relaxed: Relaxed, gamma: float, *, engine: str | None = None, **options) -> Relaxed:
    """Shear ``relaxed`` by ``gamma`` more and relax the interior again.

    Args:
        relaxed: a relaxed (possibly already sheared) state.
        gamma: the additional simple-shear strain.
        engine: default: the engine that produced ``relaxed``.
        **options: :func:`lmpnet.relax` options (``ftol`` defaults to ``relaxed.ftol``).

    Returns:
        A :class:`~lmpnet.relaxation.Relaxed` with ``gamma = relaxed.gamma + gamma``.
    """
    options.setdefault("ftol", relaxed.ftol)
    result = relax(
        relaxed.network,
        relaxed.law,
        engine or relaxed.engine,
        positions=relaxed.positions,
        gamma=gamma,
        **options,
    )
    return dataclasses.replace(result, gamma=relaxed.gamma + gamma)


def stress(state: Relaxed, average: str = "virial") -> np.ndarray:
    """``(2, 2)`` stress tensor of ``state`` (tension positive), see the module docstring.

    Args:
        state: a relaxed or sheared state (uses its ``bond_vectors`` and ``bond_forces``, and,
            with bending, the angle forces of :mod:`lmpnet.bending` at its ``positions``).
        average: ``"virial"`` (over the cell area ``A``) or ``"length_weighted"``.
    """
    norm = _normalization(state.network, state.bond_lengths, average)
    r = state.bond_vectors
    sigma = np.einsum("b,bi,bj->ij", over_length(state.bond_forces, state.bond_lengths), r, r)
    bending = Bending.of(state.network)
    if bending is not None:
        sigma = sigma - bending.virial(state.positions)
    return sigma / norm


def lammps_stress(state: Relaxed) -> np.ndarray:
    """``(2, 2)`` stress from LAMMPS's own virial pressure: ``-P Lx Ly / A`` (LAMMPS engine)."""
    if "lammps" not in state.extras:
        raise ParameterError(f"lammps_stress needs a LAMMPS result; this one is {state.engine!r}")
    box = np.prod(state.extras["lammps"]["box"])  # Lx Ly (Lz in 3D)
    return -state.extras["lammps"]["pressure"] * box / state.network.area


def stress_error(state: Relaxed, component: tuple[int, int] = (0, 1)) -> float:
    r"""Bound on ``|sigma_ab(state) - sigma_ab(exact equilibrium)|`` for zero rest lengths.

    ``component`` is ``(a, b)``, by default ``xy``. With ``delta = state.error_bound`` (the
    positions' rigorous bound) the sum of

    - first order, ``|d sigma_ab / d x_interior|_2 delta``: with ``t/l = c2 + c4 l^2``,
      ``d(t/l r_a r_b)/dr = (t/l) (r_b e_a + r_a e_b) + 2 c4 r_a r_b r``;
    - second order of the ``c2`` part, exact for the harmonic law:
      ``|sum_b c2 dr_x dr_y| / A <= max(c2) d_max delta^2 / A`` (``d_max`` the largest degree,
      from ``sum_b |dr_b|^2 <= 2 d_max delta^2``; twice that for ``a = b``; it matters where
      the first order vanishes, as in an affinely sheared harmonic network);
    - the round-off of the stress sum, ``E eps sum_b |t_b r_a r_b / l_b| / A``.

    NaN if any rest length is non-zero or with bending (the relaxed energy is then not
    strongly convex, and no bound on the positions' error is derived).
    """
    springs, network = state.springs, state.network
    if np.any(springs.lt != 0) or springs.bending is not None:
        return float("nan")
    a, b = component
    r = state.bond_vectors
    g = springs.c2 + springs.c4 * state.bond_lengths**2
    v = (2.0 * springs.c4 * r[:, a] * r[:, b])[:, None] * r
    v[:, a] += g * r[:, b]
    v[:, b] += g * r[:, a]
    grad = np.zeros((network.n_nodes, network.dim))
    np.add.at(grad, network.edges[:, 1], v)
    np.add.at(grad, network.edges[:, 0], -v)
    delta = state.error_bound
    first = np.linalg.norm(grad[network.interior]) * delta
    second = (1 + (a == b)) * springs.c2.max() * network.degree.max() * delta**2
    roundoff = network.n_edges * np.finfo(float).eps * np.abs(g * r[:, a] * r[:, b]).sum()
    return float((first + second + roundoff) / network.area)


@dataclass(frozen=True, eq=False)
class ShearModulus:
    """A shear modulus from a central difference.

    Attributes:
        mu: ``d sigma_xy / d gamma`` (force per length, 2D).
        mu0: ``sqrt(3) k / 4`` with ``k`` the network's mean spring constant (3D: ``k / sqrt(2)``,
            :func:`lmpnet.units.reference_modulus`).
        gamma: the strain step ``g`` of the central difference.
        average: the stress definition (``"virial"`` or ``"length_weighted"``).
        stress_plus, stress_minus: ``(2, 2)`` stresses at ``+g`` and ``-g``.
        relaxed: the unsheared relaxed state.
        sheared: the two sheared states ``(+g, -g)``.
        error_bound: bound on ``|mu - mu_exact-difference|``: the two sheared stresses' error
            bounds (``stress_error``: each state's
            :attr:`~lmpnet.relaxation.Relaxed.error_bound` propagated to first order, plus the
            second order of the ``c2`` part and the round-off of the stress sum) over ``2 g``.
            NaN if ``lt != 0`` or with bending. For the harmonic law the round-off term
            dominates (the sheared states are affine equilibria, so the first order vanishes).
        verdict: whether ``mu`` is a rigid network's (:func:`lmpnet.rigidity.classify_modulus`
            on the relaxed state: springs in tension are always rigid; springs at rest are
            floppy when no rigid cluster spans the held rows), or None if not asked for.
    """

    mu: float
    mu0: float
    gamma: float
    average: str
    stress_plus: np.ndarray
    stress_minus: np.ndarray
    relaxed: Relaxed
    sheared: tuple[Relaxed, Relaxed]
    error_bound: float
    verdict: ModulusVerdict | None = None

    @property
    def ratio(self) -> float:
        """``mu / mu0``."""
        return self.mu / self.mu0

    def difference(self, average: str) -> float:
        """The central difference of ``sigma_xy`` of the same sheared states under another
        stress definition (``"virial"`` or ``"length_weighted"``); ``difference(self.average)``
        is ``mu``."""
        plus, minus = (stress(state, average)[0, 1] for state in self.sheared)
        return float((plus - minus) / (2 * self.gamma))

    @property
    def floppy(self) -> bool:
        """The network is floppy: ``mu`` is what the held boundary carries, not a bulk modulus."""
        return self.verdict is not None and self.verdict.floppy

    def __repr__(self) -> str:
        if self.floppy:
            return f"ShearModulus(FLOPPY, mu={self.mu:.6g}: {self.verdict.reason})"
        return (
            f"ShearModulus(mu={self.mu:.10g}, mu/mu0={self.ratio:.6g}, gamma={self.gamma:g}, "
            f"{self.average}, error <= {self.error_bound:.2g})"
        )


def _relaxed(state, law, engine, options) -> Relaxed:
    if isinstance(state, Relaxed):
        return state
    if isinstance(state, Network):
        return relax(state, law, engine, **options)
    raise ParameterError(f"state = {type(state).__name__}; expected a Network or a Relaxed")


def shear_modulus(
    state: Network | Relaxed,
    law: str = "harmonic",
    engine: str = "lammps",
    *,
    gamma: float = 1e-3,
    average: str = "virial",
    rigidity: bool = True,
    **options,
) -> ShearModulus:
    """Shear modulus ``mu = (sigma_xy(+gamma) - sigma_xy(-gamma)) / (2 gamma)``.

    Args:
        state: a network (relaxed first with ``law`` and ``engine``) or a relaxed state (its
            law and engine are used).
        law, engine: used when ``state`` is a network.
        gamma: the strain step (default 1e-3, see the module docstring).
        average: ``"virial"`` or ``"length_weighted"`` stress.
        rigidity: classify the modulus as rigid or floppy (``verdict``; instant for springs in
            tension, 1-20 s at the paper's size for springs at rest near z = 4).
        **options: :func:`lmpnet.relax` options, for every relaxation. A ``workdir`` keeps
            each one's files in its own subfolder: ``relax`` (a network given), ``shear-plus``,
            ``shear-minus``.
    """
    if not (np.isfinite(gamma) and gamma > 0):
        raise ParameterError(f"gamma = {gamma!r}; expected a finite strain step > 0")
    with sessions(state.engine if isinstance(state, Relaxed) else engine):
        relaxed = _relaxed(state, law, engine, step_options(options, "relax"))
        plus = shear(relaxed, gamma, **step_options(options, "shear-plus"))
        minus = shear(relaxed, -gamma, **step_options(options, "shear-minus"))
    s_plus, s_minus = stress(plus, average), stress(minus, average)
    mu = (s_plus[0, 1] - s_minus[0, 1]) / (2.0 * gamma)
    scale = relaxed.network.area / relaxed.bond_lengths.sum() if average != "virial" else 1.0
    error = sum(stress_error(s) for s in (plus, minus)) * scale / (2 * gamma)
    mu0 = reference_modulus(relaxed.network)
    return ShearModulus(
        mu=float(mu),
        mu0=mu0,
        gamma=float(gamma),
        average=average,
        stress_plus=s_plus,
        stress_minus=s_minus,
        relaxed=relaxed,
        sheared=(plus, minus),
        error_bound=float(error),
        verdict=classify_modulus(relaxed, mu) if rigidity else None,
    )


def _normalization(network: Network, lengths: np.ndarray, average: str) -> float:
    """The stress's denominator: the cell area ``A`` (virial) or ``sum_b l_b``."""
    if average not in AVERAGES:
        raise ParameterError(f"average = {average!r}; expected one of {', '.join(AVERAGES)}")
    return network.area if average == "virial" else float(lengths.sum())


def _springs_only(network: Network, what: str) -> None:
    if network.n_angles:
        raise ParameterError(f"{what}: a bent network's angles carry no tension; this reading "
                             "is of the springs alone")  # fmt: skip


def affine_modulus(
    network: Network,
    law: str = "harmonic",
    positions: np.ndarray | None = None,
    average: str = "virial",
) -> float:
    r"""The affine shear modulus at ``positions`` (default: the initial, unrelaxed network).

    Every node follows the simple shear ``x += gamma y`` and nothing relaxes; with
    ``sigma_xy = (1/A) sum_b (t_b/l_b) r_x r_y``, ``dr_x/dgamma = r_y`` and
    ``dl/dgamma = r_x r_y / l``,

    .. math::

        \mu_	ext{aff} = rac{1}{A} \sum_b \Big[rac{t_b}{l_b} r_{y,b}^2
            + \Big(e''(l_b) - rac{t_b}{l_b}\Big) rac{(r_{x,b} r_{y,b})^2}{l_b^2}\Big]

    (``A`` replaced by ``sum_b l_b`` for ``average = "length_weighted"``). Zero-rest-length
    harmonic springs: ``(1/A) sum_b c2_b r_{y,b}^2``. 2D springs only (no angles).
    """
    from lmpnet.springs import Springs

    _springs_only(network, "affine_modulus")
    x = network.positions if positions is None else network.check_positions(positions)
    springs = Springs.of(network, law)
    r = network.bond_vectors(x)
    l = np.linalg.norm(r, axis=1)
    g = springs.tension_over_length(l)
    xy2 = over_length((r[:, 0] * r[:, 1]) ** 2, l * l)
    total = np.sum(g * r[:, 1] ** 2 + (springs.bond_curvature(l) - g) * xy2)
    return float(total / _normalization(network, l, average))


def tension_modulus(modulus: ShearModulus, average: str | None = None) -> float:
    r"""The part of ``modulus.mu`` from the change of the tensions alone (prestress removed).

    ``sigma_xy = (1/A) sum_b t_b (r_x r_y / l)_b``: its derivative is the change of the
    tensions at fixed geometry plus the tensions times the change of geometry (the prestress
    term). The first is

    .. math::

        \mu_t = rac{1}{A} \sum_b rac{t_b(+g) - t_b(-g)}{2 g}
            \Big(rac{r_x r_y}{l}\Big)_b \Big|_	ext{relaxed}

    over the normalization of ``average`` (default ``modulus.average``: ``A``, or ``sum_b l_b``
    of the relaxed state); ``modulus.mu - mu_t`` is the prestress part. A regular triangular
    lattice of zero-rest-length springs has ``mu_t = sqrt(3) k / 4 = mu0`` (the modulus of
    springs stress-free at their length) and a prestress part ``3 mu0``. Springs only.
    """
    relaxed, (plus, minus) = modulus.relaxed, modulus.sheared
    _springs_only(relaxed.network, "tension_modulus")
    dt = (plus.bond_forces - minus.bond_forces) / (2.0 * modulus.gamma)
    r, l = relaxed.bond_vectors, relaxed.bond_lengths
    geometry = over_length(r[:, 0] * r[:, 1], l)
    norm = _normalization(relaxed.network, l, average or modulus.average)
    return float(np.sum(dt * geometry) / norm)


@dataclass(frozen=True, eq=False)
class StressStrain:
    """A quasi-static stress-strain curve.

    Attributes:
        gammas: ``(n,)`` strains.
        stresses: ``(n, 2, 2)`` stress tensors.
        energies: ``(n,)`` total spring energies.
        states: the ``n`` sheared states.
    """

    gammas: np.ndarray
    stresses: np.ndarray
    energies: np.ndarray
    states: tuple[Relaxed, ...]

    @property
    def shear_stress(self) -> np.ndarray:
        """``(n,)`` ``sigma_xy``."""
        return self.stresses[:, 0, 1]


def stress_strain(
    state: Network | Relaxed,
    gammas: Sequence[float],
    law: str = "quartic",
    engine: str = "lammps",
    *,
    average: str = "virial",
    **options,
) -> StressStrain:
    """Stress against strain, each strain reached from the previous one (continuation).

    ``gammas`` are total strains from the relaxed state, visited in the order given; each
    state starts from the previous relaxed one, sheared by the difference. With a ``workdir``
    option every relaxation keeps its files in its own subfolder: ``relax`` (when ``state`` is
    a network) and ``strain-001``, ``strain-002``, ... in the order of ``gammas`` (each with
    its deck, data file, dumps and log: the whole curve can be replayed or viewed).
    """
    gammas = np.asarray(gammas, dtype=float)
    if gammas.ndim != 1 or len(gammas) == 0 or not np.isfinite(gammas).all():
        raise ParameterError(f"gammas = {gammas!r}; expected a non-empty 1D list of finite strains")
    states = []
    with sessions(state.engine if isinstance(state, Relaxed) else engine):
        current = _relaxed(state, law, engine, step_options(options, "relax"))
        for n, gamma in enumerate(gammas, 1):
            step = step_options(options, f"strain-{n:03d}")
            current = shear(current, gamma - current.gamma, **step)
            states.append(current)
    return StressStrain(
        gammas=gammas,
        stresses=np.array([stress(s, average) for s in states]),
        energies=np.array([s.energy for s in states]),
        states=tuple(states),
    )
