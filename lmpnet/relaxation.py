"""Relaxation: one entry point, two engines, one result type.

:func:`relax` moves the interior nodes of a network to the energy minimum of a spring law while
the boundary nodes are held where the starting positions put them (by default the network's
``start_positions``: the held nodes at their ``held_positions``). The engines are

- ``"lammps"`` (:mod:`lmpnet.engines.lammps`): LAMMPS ``minimize`` through its Python module;
- ``"reference"`` (:mod:`lmpnet.engines.reference`): an exact sparse solve (harmonic, zero rest
  length) or Newton's method on the sparse Hessian, in numpy/scipy.

Both return a :class:`Relaxed`. Whatever the engine says about why it stopped, convergence is
decided here, from :mod:`lmpnet.springs`'s own forces at the returned positions: the 2-norm of
the interior force vector must be at most ``ftol`` (LAMMPS's own ``ftol`` criterion).

``ftol`` is absolute, in force units. No engine gets below the round-off floor of the forces,
which grows with the stiffness *and* with the coordinates' magnitude (:func:`force_floor`:
~2e-12 on the paper's networks, ~1e-6 with stiffness contrast 1e6 or bonds of initial length
1e-8 at ``D = 1``, 35x higher when the same network sits 1000 l_tri from the origin). The
tolerance is decided before the run (``_tolerance``): just below the floor (down to a tenth of
it) it is raised to the floor with a warning, so that a start already there (the exact harmonic
start) is the answer instead of a spent budget; further below, a warning is issued and the
result is reported as not converged, with the residual reached and the floor.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from lmpnet.engines.lammps.session import scope
from lmpnet.engines.result import EngineResult
from lmpnet.errors import ConvergenceError, ParameterError
from lmpnet.geometry import sheared_positions, sheared_tilt
from lmpnet.network import Network
from lmpnet.springs import Springs, check_law, force_floor, interior_force

__all__ = [
    "ENGINES", "STARTS", "Relaxed", "force_floor", "interior_force", "relax", "sessions",
    "sheared_positions", "step_options",
]  # fmt: skip

STARTS = ("positions", "harmonic")
"""Where :func:`relax` starts the engine from (see its ``start`` argument)."""
ENGINES = ("lammps", "reference")

FLOOR_WARNING = 0.1
"""relax() warns before the run when ``ftol`` is below this fraction of the start's floor."""


@dataclass(frozen=True, eq=False)
class Relaxed:
    """A relaxed (or sheared and relaxed) network.

    Attributes:
        network: the network, in its initial configuration.
        law: the spring law (``"harmonic"`` or ``"quartic"``).
        engine: ``"lammps"`` or ``"reference"``.
        positions: ``(N, 2)`` relaxed node positions.
        energy: total spring energy at ``positions``, as the engine computed it.
        bond_vectors: ``(E, 2)`` ``x[j] - x[i]`` per edge at ``positions``.
        bond_lengths: ``(E,)`` lengths ``l1``.
        bond_forces: ``(E,)`` tensions ``de/dl`` (positive when stretched). From LAMMPS's
            ``compute bond/local`` on the LAMMPS engine (``-force``), from springs.py otherwise.
        converged: True when ``force_norm <= ftol``.
        residual: largest force on an interior node, ``max_i |f_i|`` (springs.py at ``positions``).
        force_norm: 2-norm of the interior force vector (springs.py at ``positions``).
        ftol: the tolerance asked for on ``force_norm``.
        iterations: minimizer iterations (Newton steps for the reference engine).
        evaluations: force evaluations.
        stop_reason: what the engine said when it stopped.
        gamma: the simple-shear strain applied to the boundary (0 for a plain relaxation).
        timings: seconds per stage.
        options: the engine options used.
        log: the text of the LAMMPS log (LAMMPS engine), else None.
        extras: engine-specific diagnostics. LAMMPS: ``lammps`` (its virial ``pressure`` tensor
            ``(2, 2)`` and ``box`` ``(Lx, Ly)``) and ``force_vectors`` ``(E, 2)``, the force of each
            spring on node ``i`` of its edge ``(i, j)`` as LAMMPS computed it.
        simulated: the springs the engine actually minimized when they differ from the law's
            own (LAMMPS with ``stiffness_bins``: binned coefficients), else None. ``residual``,
            ``force_norm``, ``converged`` and ``error_bound`` refer to these springs.
    """

    network: Network
    law: str
    engine: str
    positions: np.ndarray
    energy: float
    bond_vectors: np.ndarray
    bond_lengths: np.ndarray
    bond_forces: np.ndarray
    converged: bool
    residual: float
    force_norm: float
    ftol: float
    iterations: int
    evaluations: int
    stop_reason: str
    gamma: float = 0.0
    timings: Mapping[str, float] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)
    log: str | None = None
    extras: Mapping[str, Any] = field(default_factory=dict)
    simulated: Springs | None = None

    def __post_init__(self) -> None:
        for name in ("positions", "bond_vectors", "bond_lengths", "bond_forces"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "timings", MappingProxyType(dict(self.timings)))
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))
        object.__setattr__(self, "extras", MappingProxyType(dict(self.extras)))

    @property
    def springs(self) -> Springs:
        """The springs minimized: ``simulated`` if set, else the law's own."""
        if self.simulated is not None:
            return self.simulated
        return Springs.of(self.network, self.law)

    @property
    def error_bound(self) -> float:
        """Bound on ``||x - x*||_2`` (so on every node's error): ``(force_norm + floor) / mu``.

        ``mu`` is the strong-convexity modulus of :meth:`lmpnet.springs.Springs.convexity` (one
        sparse eigenvalue; NaN when rest lengths are non-zero or with bending). The measured force
        norm itself carries round-off, up to :attr:`force_floor`, which is added: without it the
        bound was exceeded by 0.06 % in 3 of 355 benchmark runs (FIRE, whose residual lies in
        the softest mode, where the bound is attained).
        """
        mu = self.springs.convexity(self.network.interior)
        return (self.force_norm + self.force_floor) / mu

    @property
    def force_floor(self) -> float:
        """Estimated round-off floor of ``force_norm`` at ``positions`` (:func:`force_floor`)."""
        return force_floor(self.springs, self.network, self.positions)

    @property
    def stretches(self) -> np.ndarray:
        """``(E,)`` stretches ``l1 / l0``."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.bond_lengths / self.network.l0

    @property
    def displacements(self) -> np.ndarray:
        """``(N, 2)`` displacements from the initial positions."""
        return self.positions - self.network.positions

    def summary(self) -> str:
        state = "converged" if self.converged else "NOT converged"
        binned = ""
        if self.simulated is not None:
            error = self.options.get("stiffness_binning_error", float("nan"))
            binned = f" (binned stiffness, coefficient error <= {error:.2g})"
        return (
            f"{self.engine}/{self.law}{binned} gamma={self.gamma:g}: {state}, "
            f"|F|_2={self.force_norm:.3g} (ftol {self.ftol:.3g}), "
            f"max|f_i|={self.residual:.3g}, E={self.energy:.12g}, "
            f"{self.iterations} iterations, {self.evaluations} force evaluations, "
            f"stop: {self.stop_reason}"
        )

    def __reduce__(self):
        # Pickle (for worker processes) with the read-only mappings as plain dicts.
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for name in ("timings", "options", "extras"):
            values[name] = _plain(values[name])
        return (_rebuild, (type(self), values))

    def __repr__(self) -> str:
        return f"Relaxed({self.network!r}, {self.summary()})"


def _plain(value):
    if isinstance(value, (MappingProxyType, dict)):
        return {key: _plain(item) for key, item in value.items()}
    return value


def _rebuild(cls, values):
    return cls(**values)


def sessions(engine: str = "lammps") -> contextlib.AbstractContextManager:
    """A block in which every LAMMPS relaxation of a network reuses one live instance
    (:class:`lmpnet.engines.lammps.session.Session`: ``read_data`` once, every later start set
    in memory; the same bits as a fresh data file each). Closed at the end of the block, also
    on an error. For ``engine="reference"`` it does nothing."""
    return scope() if engine == "lammps" else contextlib.nullcontext()


def step_options(options: Mapping[str, Any], name: str) -> dict[str, Any]:
    """``options`` for one relaxation of a sequence: a ``workdir`` becomes its subfolder
    ``name``, so that every step keeps its own files (deck, data file, dumps, log) instead of
    overwriting the previous step's. Without a ``workdir`` the options are returned as given."""
    options = dict(options)
    if options.get("workdir") is not None:
        from pathlib import Path

        options["workdir"] = Path(options["workdir"]) / name
    return options


def relax(
    network: Network,
    law: str = "harmonic",
    engine: str = "lammps",
    *,
    positions: np.ndarray | None = None,
    gamma: float = 0.0,
    ftol: float = 1e-10,
    strict: bool = True,
    start: str = "positions",
    **options,
) -> Relaxed:
    """Relax ``network`` under ``law`` with the boundary nodes held.

    Args:
        network: the network; its ``positions`` define the initial lengths.
        law: ``"harmonic"`` or ``"quartic"``.
        engine: ``"lammps"`` or ``"reference"``.
        positions: ``(N, 2)`` starting positions; the boundary is held at these. Default: the
            network's :attr:`~lmpnet.network.Network.start_positions` (its initial positions,
            the held nodes at their ``held_positions``: the lattice sites of classes I-III).
        gamma: simple-shear strain applied to ``positions`` before relaxing (see
            :func:`sheared_positions`); the boundary is held at its sheared place. A periodic
            network's cell is tilted by ``gamma Ly`` as well (the result's ``network`` is the
            tilted one).
        ftol: tolerance on the 2-norm of the interior force vector (force units, absolute, as
            LAMMPS's ``minimize`` ``ftol``). Decides ``converged``. Below the round-off floor
            ``F`` at the start (:func:`force_floor`; it scales with the stiffness) it cannot be
            met: between ``F / 10`` and ``F`` it is raised to ``F`` with a warning (the result's
            ``ftol``; ``options["ftol_requested"]`` keeps the value asked for); below ``F / 10``
            a warning is issued before the run, and the non-converged result says so.
        strict: raise :class:`~lmpnet.errors.ConvergenceError` (carrying the result) when not
            converged; with ``strict=False`` a warning is issued and the result returned.
        start: where the engine starts: ``"positions"`` (the positions above, default) or
            ``"harmonic"``: the interior moved to the exact minimum of the ``c2`` springs with
            zero rest length and the boundary held (one sparse LU,
            :func:`lmpnet.engines.reference.harmonic_solution`; its seconds are
            ``timings["start"]``; the choice is ``options["relax_start"]``). For the harmonic
            law that is the answer and LAMMPS confirms it in a few iterations: the fast path
            at scale, where cg needs O(sqrt(N)) iterations and its line search stops at an
            energy-precision floor (1e6 nodes: |F| ~ 1e-3, measured). For the quartic law it
            saves ~15 % of the iterations.
        **options: engine options, see :func:`lmpnet.engines.lammps.relax` and
            :func:`lmpnet.engines.reference.relax`.

    Returns:
        A :class:`Relaxed`.

    Raises:
        ParameterError: bad arguments, or a start where springs.py's energy or forces overflow.
        ConvergenceError: not converged (``strict``), or an engine returned non-finite values.
        LammpsError: LAMMPS stopped with an error (its message and the kept log's path).
    """
    _check_arguments(network, law, engine, ftol, gamma, strict, start)
    x0 = network.start_positions if positions is None else network.check_positions(positions)
    x0 = sheared_positions(network, x0, gamma) if gamma else np.array(x0)
    if gamma and network.periodic:  # a periodic cell is sheared by tilting it
        network = network.replace(tilt=sheared_tilt(network, gamma))
    springs = Springs.of(network, law)
    _check_start(springs, network, x0)
    start_seconds = {}
    if start == "harmonic":
        from lmpnet.engines.lammps import parallel
        from lmpnet.engines.reference import harmonic_solution

        t = time.perf_counter()  # under mpiexec: one LU on rank 0, not one per rank
        x0 = parallel.on_root(harmonic_solution, springs, network.interior, x0)
        start_seconds["start"] = time.perf_counter() - t
    asked = ftol
    ftol, judged, note = _tolerance(springs, network, x0, ftol)

    if engine == "lammps":
        from lmpnet.engines.lammps import relax as run
    else:
        from lmpnet.engines.reference import relax as run
    t0 = time.perf_counter()
    out = run(network, springs, x0, ftol=ftol, **options)
    out.timings = {**out.timings, "total": time.perf_counter() - t0, **start_seconds}
    out.options = {**out.options, "relax_start": start}
    if note:
        out.options["ftol_requested"] = asked
        out.stop_reason = f"{out.stop_reason}; {note}"
    result = _relaxed(network, law, engine, springs, out, judged, gamma)
    if not result.converged:
        message = f"relaxation did not converge: {result.summary()}" + _diagnosis(result)
        if strict:
            raise ConvergenceError(message, result)
        warnings.warn(message, RuntimeWarning, stacklevel=2)
    return result


def _check_arguments(network, law, engine, ftol, gamma, strict, start) -> None:
    if not isinstance(network, Network):
        raise ParameterError(
            f"network = {network!r}: expected a lmpnet.Network (e.g. lmpnet.make_network('I', "
            f"seed=0)), not a {type(network).__name__}"
        )
    check_law(law)
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ParameterError(f"engine = {engine!r}; expected one of {', '.join(ENGINES)}")
    if not (_is_real(ftol) and np.isfinite(ftol) and ftol > 0):
        raise ParameterError(f"ftol = {ftol!r}; expected a finite tolerance > 0 (a number)")
    if not (_is_real(gamma) and np.isfinite(gamma)):
        raise ParameterError(f"gamma = {gamma!r}; expected a finite strain (a number)")
    if not isinstance(strict, (bool, np.bool_)):
        raise ParameterError(f"strict = {strict!r}; expected True or False")
    if not isinstance(start, str) or start not in STARTS:
        raise ParameterError(f"start = {start!r}; expected one of {', '.join(STARTS)}")


def _tolerance(springs: Springs, network: Network, x0: np.ndarray, ftol: float) -> tuple:
    """``(engine_ftol, judged_ftol, note)``: the tolerance decided before the run.

    With ``F`` the round-off floor at the start (:func:`force_floor`): ``ftol >= F`` is kept;
    ``FLOOR_WARNING F <= ftol < F`` is raised to ``F`` with a warning (the engine's target and
    ``converged``'s: a start already at the floor, such as the exact harmonic start, is then
    the answer after one engine iteration instead of a spent budget); ``ftol`` further below
    is a request that cannot be met: it is kept, with a warning, and the result is reported
    not converged, with the residual reached (the LAMMPS engine's recovery stops at the
    floor).
    """
    floor = force_floor(springs, network, x0)
    if ftol >= floor:
        return ftol, ftol, ""
    if ftol < FLOOR_WARNING * floor:
        warnings.warn(
            f"ftol = {ftol:.3g} is far below the estimated round-off floor of the forces at the "
            f"start ({floor:.2g}, see lmpnet.springs.force_floor): no engine is expected to "
            "reach it, and LAMMPS may run to maxiter",
            RuntimeWarning,
            stacklevel=3,
        )
        return ftol, ftol, ""
    warnings.warn(
        f"ftol = {ftol:.3g} is below the estimated round-off floor of the forces at the start "
        f"({floor:.2g}, see lmpnet.springs.force_floor): raised to it",
        RuntimeWarning,
        stacklevel=3,
    )
    return floor, floor, f"ftol {ftol:.3g} raised to the round-off floor {floor:.3g}"


def _relaxed(network, law, engine, springs, out: EngineResult, ftol, gamma) -> Relaxed:
    """The :class:`Relaxed` of an engine's result (residual and tensions from springs.py where
    the engine did not give them)."""
    springs = out.simulated or springs
    x = out.positions
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ConvergenceError(
            f"{engine} returned non-finite positions (node {i}: {x[i].tolist()}); "
            f"stop reason: {out.stop_reason}"
        )
    norms = out.residuals  # (residual, force_norm) at x, if the engine has them
    residual, force_norm = norms if norms is not None else interior_force(springs, network, x)[1:]
    if not (np.isfinite(force_norm) and np.isfinite(out.energy)):
        raise ConvergenceError(
            f"{engine} returned positions where the energy ({out.energy!r}) or the force "
            f"norm ({force_norm!r}) is not finite; stop reason: {out.stop_reason}"
        )
    d = springs.bond_vectors(x)
    lengths = np.linalg.norm(d, axis=1)
    bond_forces = springs.bond_tension(lengths) if out.bond_forces is None else out.bond_forces
    return Relaxed(
        network=network, law=law, engine=engine, positions=x, bond_vectors=d,
        bond_lengths=lengths, bond_forces=bond_forces, converged=bool(force_norm <= ftol),
        residual=residual, force_norm=force_norm, ftol=ftol, gamma=float(gamma),
        energy=out.energy, iterations=out.iterations, evaluations=out.evaluations,
        stop_reason=out.stop_reason, timings=out.timings, options=out.options, log=out.log,
        extras=out.extras, simulated=out.simulated,
    )  # fmt: skip


def _is_real(value) -> bool:
    """A real number, not a bool nor a string (``"1e-10"`` reached numpy as a TypeError)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def _check_start(springs: Springs, network: Network, start: np.ndarray) -> None:
    """Refuse a start whose energy or forces overflow (finite but huge stiffness or lengths)."""
    with np.errstate(over="ignore", invalid="ignore"):
        energy = springs.energy(start)
        forces = springs.forces(start)
    if np.isfinite(energy) and np.isfinite(forces).all():
        return
    b = int(np.argmax(np.maximum(springs.c2, springs.c4)))
    raise ParameterError(
        f"the energy ({energy!r}) or the forces at the start are not finite in double "
        f"precision: the stiffness is too large (largest: edge {b}, c2 = {springs.c2[b]:.3g}, "
        f"c4 = {springs.c4[b]:.3g}) or the coordinates too large; rescale k or the lengths"
    )


def _diagnosis(result: Relaxed) -> str:
    """Why a relaxation may have stopped short: the round-off floor, or the LAMMPS attempts."""
    notes = []
    floor = result.force_floor
    if result.ftol < floor:
        notes.append(
            f"ftol {result.ftol:.3g} is below the estimated round-off floor of these forces "
            f"({floor:.2g}; it grows with stiffness and coordinate magnitude, see "
            f"lmpnet.springs.force_floor): ask for ftol >= {10 * floor:.1g}"
        )
    elif result.force_norm <= 3 * floor:
        notes.append(f"the residual reached is at the estimated round-off floor ({floor:.2g})")
    bending = result.springs.bending
    if result.engine == "lammps" and bending is not None:
        clamped = bending.lammps_clamped(result.positions)
        clamped &= ~result.network.boundary[bending.angles].all(axis=1)  # held: no harm done
        if clamped.any():
            a = int(np.flatnonzero(clamped)[0])
            notes.append(
                f"{int(clamped.sum())} angle(s) (e.g. angle {a}, {bending.angles[a].tolist()}) "
                "are within 1e-3 rad of straight, where LAMMPS's angle_style harmonic divides by "
                "max(sin(theta), 0.001): its forces there are too small, and its minimum is not "
                "lmpnet's; engine='reference' has the exact forces"
            )
    attempts = result.options.get("attempts", ())
    if result.engine == "lammps" and len(attempts) > 1 and result.ftol >= floor:
        styles = ", ".join(a["min_style"] for a in attempts)
        notes.append(
            f"LAMMPS made {len(attempts)} attempts ({styles}); the reference engine "
            "(engine='reference': Newton on the sparse Hessian) copes with stiffness "
            "contrasts that LAMMPS's minimizers do not"
        )
    return "".join(f"\n  {note}" for note in notes)
