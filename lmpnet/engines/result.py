"""What an engine returns from one relaxation: the contract between the engines and
:func:`lmpnet.relax`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["EngineResult"]


@dataclass
class EngineResult:
    """One relaxation as an engine reports it (``N`` nodes, ``E`` springs, dimension ``d``).

    Attributes:
        positions: ``(N, d)`` the positions it stopped at.
        energy: the total energy there, as the engine computed it (``k l_tri^2``).
        iterations: minimizer iterations (Newton steps for the reference engine).
        evaluations: force evaluations.
        stop_reason: what the engine said when it stopped.
        timings: seconds per stage.
        options: the options it ran with.
        bond_forces: ``(E,)`` tensions ``de/dl`` from the engine's own per-bond output, or None
            (then :func:`lmpnet.relax` takes them from springs.py at ``positions``).
        residuals: ``(max_i |f_i|, |F|_2)`` over the interior at ``positions`` by springs.py,
            if the engine computed them (otherwise :func:`lmpnet.relax` does, once).
        simulated: the springs the engine really minimized when they differ from the law's
            (LAMMPS with binned stiffness), else None.
        extras: engine-specific diagnostics (LAMMPS: ``lammps`` pressure and box,
            ``force_vectors``).
        log: the engine's log text, or None.
    """

    positions: np.ndarray
    energy: float
    iterations: int
    evaluations: int
    stop_reason: str
    timings: dict[str, float] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    bond_forces: np.ndarray | None = None
    residuals: tuple[float, float] | None = None
    simulated: Any = None
    extras: dict[str, Any] = field(default_factory=dict)
    log: str | None = None
