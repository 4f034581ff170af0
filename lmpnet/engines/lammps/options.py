"""The LAMMPS engine's declared options (:class:`LammpsOptions`) and the constants of its
recovery policy (:mod:`lmpnet.engines.lammps.engine`'s docstring says what recovery does)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from lmpnet.budget import table_points_check
from lmpnet.checks import check_choice, check_integer, check_number
from lmpnet.errors import ParameterError
from lmpnet.springs import LAMMPS_STYLES

__all__ = ["DAMPED", "LINE_SEARCHES", "MIN_STYLES", "LammpsOptions", "first_attempt"]

MIN_STYLES = ("cg", "hftn", "sd", "fire", "quickmin")
LINE_SEARCHES = ("quadratic", "backtrack", "forcezero")
DAMPED = ("fire", "quickmin")
RECOVERY_STYLES = ("hftn", "fire")
"""What recovery switches to, in order, after the requested min_style (module docstring)."""
LINE_SEARCH_FAILURES = (
    "linesearch alpha is zero",
    "quadratic factors are zero",
    "search direction is not downhill",
)
PROGRESS = 10.0  # an attempt that lowers the force norm this much is repeated
MAX_ATTEMPTS = 8
TIMESTEP_FACTOR = 0.1  # fire: dt = 0.1 / sqrt(lambda); 0.2 diverged (contrast 1e6), 0.05 slower


@dataclass(frozen=True)
class LammpsOptions:
    """The declared options of the LAMMPS engine (all validated in ``__post_init__``).

    Attributes:
        min_style: LAMMPS ``min_style``: cg (default, fastest here), hftn, sd, fire, quickmin.
        etol: ``minimize`` energy tolerance (0: off; a poor criterion, docs/lammps-notes.md).
        maxiter: ``minimize`` iteration limit.
        maxeval: ``minimize`` force-evaluation limit (LAMMPS's fire and quickmin ignore it, so
            lmpnet caps their iterations at it: one evaluation per iteration).
        line: line search of cg/sd (``min_modify line``).
        dmax: largest move of any atom in one line-search step (``min_modify dmax``).
        timestep: time step of the damped-dynamics styles fire and quickmin.
        bond_style: harmonic law: ``harmonic`` (default) or ``table``; quartic law: ``class2``
            (default) or ``table``.
        table_points: rows per table section (``bond_style table spline N``), at most
            :data:`lmpnet.budget.MAX_TABLE_POINTS` (100 000: more buys no accuracy).
        table_max: table end ``r_max``; default :func:`~lmpnet.engines.lammps.tables.table_range`.
        stiffness_bins: bin the per-bond stiffness into at most this many types per coefficient.
        workdir: folder for the files and the log; default a temporary folder, removed after a
            successful run and kept (its path in the error) after a failed one.
        per_bond: write and read LAMMPS's per-bond output (``compute bond/local`` and a local
            dump: lengths, forces, force vectors, energies). False leaves those commands out of
            the deck; ``Relaxed.bond_forces`` then come from springs.py at LAMMPS's positions.
        recover: when an attempt stops with the residual (springs.py) above ``ftol``, try again
            from the positions reached (module docstring); False: one LAMMPS run, as asked.
        attempt_maxeval: force evaluations one attempt may use before the next is tried
            (``recover=True`` only; ``maxeval`` stays the budget of all attempts together).
        timeout: wall-time limit in seconds for all minimizations together (LAMMPS
            ``timer timeout``; stop reason "walltime limit reached"); None: no limit. It cannot
            interrupt a line search that loops on NaN (the timer is read between iterations).
    """

    min_style: str = "cg"
    etol: float = 0.0
    maxiter: int = 100_000
    maxeval: int = 1_000_000
    line: str = "quadratic"
    dmax: float = 0.1
    timestep: float = 0.005
    bond_style: str | None = None
    table_points: int = 2000
    table_max: float | None = None
    stiffness_bins: int | None = None
    workdir: str | Path | None = None
    per_bond: bool = True
    recover: bool = True
    attempt_maxeval: int = 20_000
    timeout: float | None = None

    def __post_init__(self) -> None:
        check_choice("min_style", self.min_style, MIN_STYLES, quote=True)
        check_choice("line", self.line, LINE_SEARCHES, quote=True)
        check_number("etol", self.etol, lo=0.0)
        check_number("dmax", self.dmax, lo=0.0, lo_open=True)
        check_number("timestep", self.timestep, lo=0.0, lo_open=True)
        check_integer("maxiter", self.maxiter, lo=1)
        check_integer("maxeval", self.maxeval, lo=1)
        check_integer("table_points", self.table_points, lo=2)
        table_points_check(self.table_points)
        if self.table_max is not None:
            check_number("table_max", self.table_max, lo=0.0, lo_open=True)
        if self.stiffness_bins is not None:
            check_integer("stiffness_bins", self.stiffness_bins, lo=1)
        for name in ("per_bond", "recover"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParameterError(f"{name} = {getattr(self, name)!r}; expected True or False")
        check_integer("attempt_maxeval", self.attempt_maxeval, lo=1)
        if self.timeout is not None:
            check_number("timeout", self.timeout, lo=0.0, lo_open=True)

    @classmethod
    def from_kwargs(cls, options: dict) -> LammpsOptions:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ParameterError(
                f"unknown LAMMPS engine option(s) {', '.join(unknown)}; known: "
                f"{', '.join(sorted(known))}"
            )
        return cls(**options)

    def style_for(self, law: str) -> str:
        allowed = LAMMPS_STYLES[law]
        if self.bond_style is None:
            return allowed[0]
        return check_choice(f"bond_style (for the {law} law)", self.bond_style, allowed, quote=True)


def first_attempt(opts: LammpsOptions) -> LammpsOptions:
    """The options of :func:`relax`'s first LAMMPS run: with ``recover`` its ``maxeval`` is
    capped at ``attempt_maxeval`` (and fire's and quickmin's ``maxiter`` at that cap), as a
    deck written to reproduce it must be (:func:`lmpnet.run.write_decks`)."""
    cap = min(opts.maxeval, opts.attempt_maxeval) if opts.recover else opts.maxeval
    maxiter = min(opts.maxiter, cap) if opts.min_style in DAMPED else opts.maxiter
    return dataclasses.replace(opts, maxeval=cap, maxiter=maxiter)
