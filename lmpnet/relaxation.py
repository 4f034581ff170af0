"""Relaxation: one entry point, two engines, one result type.

:func:`relax` moves the interior nodes of a network to the energy minimum of a spring law while
the boundary nodes are held where the starting positions put them. The engines are

- ``"lammps"`` (:mod:`lmpnet.engines.lammps`): LAMMPS ``minimize`` through its Python module;
- ``"reference"`` (:mod:`lmpnet.engines.reference`): an exact sparse solve (harmonic, zero rest
  length) or Newton's method on the sparse Hessian, in numpy/scipy.

Both return a :class:`Relaxed`. Whatever the engine says about why it stopped, convergence is
decided here, from :mod:`lmpnet.springs`'s own forces at the returned positions: the 2-norm of
the interior force vector must be at most ``ftol`` (LAMMPS's own ``ftol`` criterion).
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from lmpnet.errors import ConvergenceError, ParameterError
from lmpnet.network import Network
from lmpnet.springs import Springs, check_law

__all__ = ["ENGINES", "Relaxed", "relax"]

ENGINES = ("lammps", "reference")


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
        """Rigorous bound on ``||x - x*||_2`` (so on every node's error): ``force_norm / mu``.

        ``mu`` is the strong-convexity modulus of :meth:`lmpnet.springs.Springs.convexity`
        (one sparse eigenvalue; NaN when rest lengths are non-zero).
        """
        return self.force_norm / self.springs.convexity(self.network.interior)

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


def interior_force(springs: Springs, network: Network, positions: np.ndarray):
    """The interior node forces ``(M, 2)``, their largest norm and their 2-norm."""
    f = springs.forces(positions)[network.interior]
    norms = np.linalg.norm(f, axis=1)
    return f, float(norms.max(initial=0.0)), float(np.linalg.norm(f))


def sheared_positions(network: Network, positions: np.ndarray, gamma: float) -> np.ndarray:
    """``positions`` under the simple shear ``x += gamma (y - y_c)``, ``y_c`` the cell's centre."""
    y_c = 0.5 * (network.cell[1] + network.cell[3])
    out = np.array(positions, dtype=float)
    out[:, 0] += gamma * (out[:, 1] - y_c)
    return out


def relax(
    network: Network,
    law: str = "harmonic",
    engine: str = "lammps",
    *,
    positions: np.ndarray | None = None,
    gamma: float = 0.0,
    ftol: float = 1e-10,
    strict: bool = True,
    **options,
) -> Relaxed:
    """Relax ``network`` under ``law`` with the boundary nodes held.

    Args:
        network: the network; its ``positions`` define the initial lengths.
        law: ``"harmonic"`` or ``"quartic"``.
        engine: ``"lammps"`` or ``"reference"``.
        positions: ``(N, 2)`` starting positions; the boundary is held at these. Default: the
            network's initial positions.
        gamma: simple-shear strain applied to ``positions`` before relaxing (see
            :func:`sheared_positions`); the boundary is held at its sheared place.
        ftol: tolerance on the 2-norm of the interior force vector (force units, as LAMMPS's
            ``minimize`` ``ftol``). Decides ``converged``.
        strict: raise :class:`~lmpnet.errors.ConvergenceError` (carrying the result) when not
            converged; with ``strict=False`` a warning is issued and the result returned.
        **options: engine options, see :func:`lmpnet.engines.lammps.relax` and
            :func:`lmpnet.engines.reference.relax`.

    Returns:
        A :class:`Relaxed`.
    """
    check_law(law)
    if engine not in ENGINES:
        raise ParameterError(f"engine = {engine!r}; expected one of {', '.join(ENGINES)}")
    if not (np.isfinite(ftol) and ftol > 0):
        raise ParameterError(f"ftol = {ftol!r}; expected a finite tolerance > 0")
    if not np.isfinite(gamma):
        raise ParameterError(f"gamma = {gamma!r}; expected a finite strain")
    start = network.positions if positions is None else network.check_positions(positions)
    start = sheared_positions(network, start, gamma) if gamma else np.array(start)
    springs = Springs.of(network, law)

    if engine == "lammps":
        from lmpnet.engines.lammps import relax as run
    else:
        from lmpnet.engines.reference import relax as run
    t0 = time.perf_counter()
    out = run(network, springs, start, ftol=ftol, **options)
    out["timings"] = {**out.get("timings", {}), "total": time.perf_counter() - t0}

    springs = out.get("simulated") or springs
    x = out.pop("positions")
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ConvergenceError(
            f"{engine} returned non-finite positions (node {i}: {x[i].tolist()}); "
            f"stop reason: {out.get('stop_reason')}"
        )
    _, residual, force_norm = interior_force(springs, network, x)
    d = springs.bond_vectors(x)
    lengths = np.linalg.norm(d, axis=1)
    bond_forces = out.pop("bond_forces", None)
    if bond_forces is None:
        bond_forces = springs.bond_tension(lengths)
    result = Relaxed(
        network=network,
        law=law,
        engine=engine,
        positions=x,
        bond_vectors=d,
        bond_lengths=lengths,
        bond_forces=bond_forces,
        converged=bool(force_norm <= ftol),
        residual=residual,
        force_norm=force_norm,
        ftol=ftol,
        gamma=float(gamma),
        **out,
    )
    if not result.converged:
        message = f"relaxation did not converge: {result.summary()}"
        if strict:
            raise ConvergenceError(message, result)
        warnings.warn(message, RuntimeWarning, stacklevel=2)
    return result
