"""The LAMMPS engine: data file, tables and deck, run through ``lammps``.

:func:`relax` runs every attempt in the network's
:class:`~lmpnet.engines.lammps.session.Session` (data file read once, starts set in memory,
results read without files). With a ``workdir`` it writes
``network.data`` (the start positions), ``springs.table`` (table styles only) and ``relax.lmp``
into a working folder per attempt and runs the deck through the Python module with ``lmp.file``:
exactly the deck that ``lmp -in relax.lmp`` runs in that folder; the results are read back from
the dumps the deck writes (``relax.atoms``, ``relax.bonds``) and from the log. Both paths give
the same positions, tensions and energies, bit for bit (a periodic cell's sheared states to
round-off: :mod:`~lmpnet.engines.lammps.session`).

Per-bond stiffness becomes bond types. With ``harmonic`` and ``class2`` the coefficients live in
the data file and 8485 distinct types cost 0.025 s to read and nothing per iteration; with
``table`` each type is a table section (reading T sections costs O(T^2): 223 took 8.7 s), so
more than :data:`~lmpnet.engines.lammps.tables.MAX_TABLE_TYPES` need ``stiffness_bins`` (M
log-spaced bins: relative coefficient error ``(c_max/c_min)^(1/M) - 1``, displacement error
about ``1/M`` l_tri). The quartic law's default is ``class2``, which is exact (relative error
3e-16) and fastest; ``table`` is there for the tabulated form and any law springs.py defines.

**Recovery** (``recover=True``, the default). LAMMPS's stop reason is not proof of convergence:
with half the bonds 1e6 times stiffer, cg stops with "linesearch alpha is zero" at a force norm
of 3 (the energy, 1e9, is too large for its line search to rank steps of that size); with stiff
quartic bonds (``D = 1``, ``l0 = 1e-8``: ``c4 = 1e24``) it spends its whole evaluation budget
and gets nowhere. So after every attempt lmpnet computes the residual itself (springs.py) and,
if it is above ``ftol``, runs LAMMPS again from the best positions reached, with the same deck
machinery (the atoms moved back to those positions in the session, or a data file of them; the
boundary exactly where it was; the same tables):

1. the same ``min_style`` again while an attempt lowers the force norm tenfold, and once after a
   line-search failure (a restart resets cg's conjugacy), then with ``line forcezero``: the
   energy-based line searches fail once the energy changes of a step fall below the round-off
   of the total energy (measured: "linesearch alpha is zero" at |F| ~ 1e-4 for a 1e5-node
   quartic and ~1e-3 for a 1e6-node harmonic network), forcezero needs forces only;
2. then ``hftn``;
3. then ``fire`` with the time step of :func:`stable_timestep`, ``0.1 / sqrt(lambda)`` with
   ``lambda`` a Gershgorin bound of the Hessian's largest eigenvalue (measured at contrast 1e6:
   0.2 / sqrt(lambda) diverges, 0.05 / sqrt(lambda) is twice as slow, and
   ``0.1 / sqrt(max c2)`` is 7 times too large). Fire uses forces only, so it also finishes
   where splined energies (tables with very stiff bonds) derail the line searches.

(The measured sequences on stiff networks are in docs/lammps-notes.md.)

Each attempt is capped at ``attempt_maxeval`` force evaluations (the paper's networks need fewer
than 2000); ``maxiter``, ``maxeval`` and ``timeout`` are budgets for all attempts together, and
nothing is retried once the budget is spent, the residual is at the round-off floor
(:func:`lmpnet.springs.force_floor`), or 8 attempts were made. Attempts after the first run
with ``etol = 0`` (they aim at ``ftol``). A LAMMPS error in the first attempt is raised; in a
later one it is recorded and ends the recovery. Every attempt is recorded
(``options["attempts"]``: min_style, why, iterations, evaluations, force_norm, stop_reason,
timestep for fire), ``stop_reason`` lists them, iterations and evaluations add up, and the
result is the attempt with the smallest residual. With a ``workdir``, attempt ``n >= 2`` runs
in the subfolder ``attempt-n``; each folder runs unchanged with ``lmp -in relax.lmp``.
"""

from __future__ import annotations

import dataclasses
import logging
import shutil
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from lmpnet.engines.lammps import parallel, session
from lmpnet.engines.lammps.library import lammps_class
from lmpnet.engines.lammps.options import (
    DAMPED,
    LINE_SEARCH_FAILURES,
    LINE_SEARCHES,
    MAX_ATTEMPTS,
    MIN_STYLES,
    PROGRESS,
    RECOVERY_STYLES,
    TIMESTEP_FACTOR,
    LammpsOptions,
    first_attempt,
)
from lmpnet.engines.lammps.output import read_atoms, read_bonds, read_minimize_stats
from lmpnet.engines.lammps.relax_deck import LOG_FILE, write_relax_deck
from lmpnet.engines.result import EngineResult
from lmpnet.errors import LammpsError
from lmpnet.network import Network
from lmpnet.springs import Springs, force_floor, interior_force

__all__ = [
    "LINE_SEARCHES",
    "MIN_STYLES",
    "LammpsOptions",
    "evaluate",
    "first_attempt",
    "relax",
    "run_deck",
    "stable_timestep",
    "write_relax_deck",
]

logger = logging.getLogger(__name__)
"""Recovery attempts are logged as they start (INFO) and every attempt's outcome (DEBUG):
``lmpnet -v`` / ``-vv``, or ``logging.basicConfig(level=logging.INFO)`` in a script."""


def run_deck(folder: str | Path, deck: str | Path) -> tuple[dict, str]:
    """Run ``deck`` through the Python module with ``dir`` set to ``folder``.

    Returns the last thermo output (``PotEng`` not normalized, the virial pressure components
    ``c_virial[1]``, ``c_virial[2]``, ``c_virial[4]`` (xx, yy, xy), ``Lx``, ``Ly``) and the log
    text. A LAMMPS error becomes a :class:`~lmpnet.errors.LammpsError` with LAMMPS's message and
    the log path. Under ``mpiexec`` every rank calls this with rank 0's folder
    (:mod:`~lmpnet.engines.lammps.parallel`); LAMMPS reads the deck on rank 0 and writes the log
    there, and every rank gets the thermo values and the log text.
    """
    folder = Path(folder)
    log = folder / LOG_FILE
    lmp = lammps_class()(
        comm=parallel.world(),
        cmdargs=["-screen", "none", "-log", str(log), "-nocite", "-var", "dir", str(folder)],
    )
    try:
        lmp.file(str(deck))
        thermo = {name: float(value) for name, value in lmp.last_thermo().items()}
    except Exception as error:
        raise LammpsError(f"LAMMPS failed: {error}", log=str(log)) from error
    finally:
        lmp.close()
    return thermo, parallel.on_root(log.read_text)


def _read_outputs(
    folder: Path, network: Network, written: dict, log: Path, per_bond: bool = True
) -> tuple[dict, dict | None]:
    """The atoms dump and (``per_bond``) the bond dump; non-finite values or a table overrun
    (lengths from the dumped positions) are errors."""
    atoms = read_atoms(folder / "relax.atoms", network.n_nodes, network.dim)
    bonds = read_bonds(folder / "relax.bonds", network.edges, network.dim) if per_bond else None
    checks = [("positions", atoms["positions"])]
    if bonds is not None:
        checks.append(("bond forces", bonds["tensions"]))
    for name, value in checks:
        if not np.isfinite(value).all():
            raise LammpsError(f"LAMMPS returned non-finite {name}", log=str(log))
    longest = network.lengths(atoms["positions"]).max()
    if written["table_max"] is not None and longest >= written["table_max"]:
        raise LammpsError(
            f"a bond reached {longest:.6g} >= table_max {written['table_max']:.6g}"
            ": LAMMPS read past its table; raise table_max",
            log=str(log),
        )
    return atoms, bonds


def evaluate(network: Network, springs: Springs, positions: np.ndarray, **options) -> dict:
    """LAMMPS's energy, node forces and per-bond data at ``positions``, without minimizing.

    Returns ``energy``, ``forces (N, 2)`` (held nodes read 0: ``fix setforce``), and the per-bond
    ``lengths``, ``vectors``, ``tensions``, ``energies`` of :func:`output.read_bonds`.
    """
    opts = LammpsOptions.from_kwargs({**options, "per_bond": True})  # per-bond data is the point
    folder = _working_folder(opts)
    try:
        written = parallel.on_root(
            write_relax_deck, folder, network, springs, positions, 1.0, opts, minimize=False
        )
        thermo, _ = run_deck(folder, written["deck"])
        atoms, bonds = parallel.on_root(_read_outputs, folder, network, written, folder / LOG_FILE)
    finally:
        if opts.workdir is None:
            parallel.on_root(shutil.rmtree, folder, ignore_errors=True)
    return {
        "energy": thermo["PotEng"],
        "forces": atoms["forces"],
        **bonds,
        "lammps": _lammps_extras(thermo),
        "options": written,
    }


def _working_folder(opts: LammpsOptions) -> Path:
    """``opts.workdir``, or a new temporary folder (made on rank 0, its name on every rank)."""
    if opts.workdir is not None:
        return Path(opts.workdir)
    return Path(parallel.on_root(tempfile.mkdtemp, prefix="lmpnet-"))


def _read_if_there(path: Path) -> str:
    return path.read_text() if path.exists() else ""


def _lammps_extras(thermo: dict) -> dict:
    """LAMMPS's own virial pressure tensor and box, for the stress cross-check."""
    p = {i: thermo.get(f"c_virial[{i}]") for i in range(1, 7)}
    if "Lz" not in thermo:  # 2D: xx, yy, xy
        pressure = np.array([[p[1], p[4]], [p[4], p[2]]])
        return {"pressure": pressure, "box": (thermo["Lx"], thermo["Ly"])}
    pressure = np.array([[p[1], p[4], p[5]], [p[4], p[2], p[6]], [p[5], p[6], p[3]]])
    return {"pressure": pressure, "box": (thermo["Lx"], thermo["Ly"], thermo["Lz"])}


def stable_timestep(springs: Springs, network: Network, positions: np.ndarray) -> float:
    r"""A fire/quickmin time step for unit masses: ``0.1 / sqrt(lambda)``.

    ``lambda`` is :meth:`~lmpnet.springs.Springs.hessian_bound` at ``positions`` (Gershgorin).
    Velocity Verlet is stable for ``dt sqrt(lambda_max) < 2``, and LAMMPS's fire grows ``dt`` up
    to ten times (``tmax 10``), hence the factor 0.1 (measured: 0.2 diverges at stiffness
    contrast 1e6). ``network`` is kept for the callers; the springs carry its edges.
    """
    return float(TIMESTEP_FACTOR / np.sqrt(springs.hessian_bound(positions)))


def _attempt(folder: Path, network, springs, start, ftol, opts) -> dict:
    """One LAMMPS minimization from ``start`` in ``folder``: files written, run, read back."""
    timings = {}
    t = time.perf_counter()
    written = parallel.on_root(write_relax_deck, folder, network, springs, start, ftol, opts)
    timings["write"] = time.perf_counter() - t
    t = time.perf_counter()
    thermo, log_text = run_deck(folder, written["deck"])
    timings["lammps"] = time.perf_counter() - t
    t = time.perf_counter()
    log = folder / LOG_FILE
    stats = read_minimize_stats(log_text)
    if not stats:
        raise LammpsError("the LAMMPS log has no minimization statistics", log=str(log))
    atoms, bonds = parallel.on_root(_read_outputs, folder, network, written, log, opts.per_bond)
    bad = sorted(name for name, value in thermo.items() if not np.isfinite(value))
    if bad:
        raise LammpsError(f"LAMMPS returned non-finite {', '.join(bad)}", log=str(log))
    timings["parse"] = time.perf_counter() - t
    return {
        "written": written,
        "thermo": thermo,
        "log": log_text,
        "stats": stats[-1],
        "atoms": atoms,
        "bonds": bonds,
        "timings": timings,
    }


def _damped_hint(error: LammpsError, opts, springs, network, start) -> LammpsError:
    """Add the stable time step to a LAMMPS error of fire/quickmin whose step was too large."""
    if opts.min_style not in DAMPED:
        return error
    stable = stable_timestep(springs, network, start)
    if opts.timestep <= 2 * stable:
        return error
    text = str(error).split("\n(LAMMPS log kept at", 1)[0]
    return LammpsError(
        f"{text}\n{opts.min_style} with timestep {opts.timestep:g} is likely unstable for the "
        f"stiffest springs here: {stable:.3g} (0.1 / sqrt(largest Hessian eigenvalue bound)) "
        "is stable",
        log=error.log,
    )


def _next_style(attempts: list[dict], style: str, stop: str, progress: float) -> tuple:
    """The min_style of the next attempt and why, or (None, reason) to stop."""
    if progress >= PROGRESS:
        return style, "restart (progress)"
    restarted = any(a["min_style"] == style and a["why"].startswith("restart") for a in attempts)
    if stop in LINE_SEARCH_FAILURES and not restarted:
        return style, "restart (line search)"
    tried = {a["min_style"] for a in attempts}
    for candidate in RECOVERY_STYLES:
        if candidate not in tried:
            return candidate, "switch"
    return None, "every recovery style was tried"


def relax(
    network: Network, springs: Springs, start: np.ndarray, *, ftol: float, **options
) -> EngineResult:
    """Relax with LAMMPS ``minimize``; the engine half of :func:`lmpnet.relax`.

    Options are the fields of :class:`LammpsOptions`. With ``recover=True`` an attempt that stops
    with the residual above ``ftol`` is followed by others (module docstring). Returns the
    :class:`~lmpnet.engines.EngineResult` of the attempt with the smallest residual;
    ``options["attempts"]`` lists every attempt. Without a ``workdir`` every attempt runs in
    the network's
    :class:`~lmpnet.engines.lammps.session.Session` (the one of the current
    :func:`~lmpnet.engines.lammps.session.scope`, or one of its own).
    """
    opts = LammpsOptions.from_kwargs(options)
    if session.usable(network, opts):
        live, owned = session.session_for(network, springs, start, opts)
        try:
            return _attempts(network, springs, start, ftol, opts,
                             lambda n, x, o: live.minimize(x, ftol, o), None)  # fmt: skip
        finally:
            if owned:
                live.close()
    own_folder = opts.workdir is None
    folder = _working_folder(opts)

    def run(n: int, x: np.ndarray, run_opts: LammpsOptions) -> dict:
        sub = folder if n == 1 else folder / f"attempt-{n}"
        return _attempt(sub, network, springs, x, ftol, run_opts)

    out = _attempts(network, springs, start, ftol, opts, run, None if own_folder else folder)
    if own_folder:  # kept (its path in the error) when an exception left the loop
        parallel.on_root(shutil.rmtree, folder, ignore_errors=True)
    return out


def _run_options(opts: LammpsOptions, n: int, style: str, line: str, used: dict, table_max):
    """The options of attempt ``n``: what is left of the budgets, capped per attempt."""
    remaining_eval = opts.maxeval - used["evaluations"]
    cap = min(remaining_eval, opts.attempt_maxeval) if opts.recover else remaining_eval
    maxiter = opts.maxiter - used["iterations"]
    if style in DAMPED:
        maxiter = min(maxiter, cap)  # LAMMPS's fire and quickmin ignore maxeval
    return dataclasses.replace(
        opts,
        min_style=style,
        line=line,
        maxiter=maxiter,
        maxeval=cap,
        etol=opts.etol if n == 1 else 0.0,  # recovery aims at ftol alone
        table_max=opts.table_max if n == 1 else table_max,  # the same tables throughout
        timeout=None if opts.timeout is None else opts.timeout - used["seconds"],
    )


def _attempts(network, springs, start, ftol, opts, run, workdir) -> dict:
    """The attempt loop: ``run(n, x, run_opts)`` minimizes once (in the session or in files);
    the recovery policy (:func:`_after`) says whether and how to try again."""
    attempts: list[dict] = []
    logs: list[str] = []
    timings = {"write": 0.0, "lammps": 0.0, "parse": 0.0}
    used = {"iterations": 0, "evaluations": 0, "seconds": 0.0}
    best = judged = table_max = previous = None
    x, style, line, why, note = start, opts.min_style, opts.line, "requested", ""
    while True:
        n = len(attempts) + 1
        run_opts = _run_options(opts, n, style, line, used, table_max)
        if n > 1 and style in DAMPED:
            run_opts = dataclasses.replace(run_opts, timestep=stable_timestep(judged, network, x))
        if n > 1:
            logger.info("LAMMPS recovery attempt %d (%d nodes): %s, line %s, %s; from |F|_2 = "
                        "%.3g (ftol %.3g), maxeval %d", n, network.n_nodes, style, line, why,
                        best["force_norm"], ftol, run_opts.maxeval)  # fmt: skip
        try:
            out = run(n, x, run_opts)
        except LammpsError as error:
            if n == 1:
                raise _damped_hint(error, opts, springs, network, x) from error
            message = str(error).split("\n(LAMMPS log kept at", 1)[0].splitlines()[0]
            attempts.append(_record(n, run_opts, why, 0, 0, f"LAMMPS error: {message}", None))
            logger.warning("LAMMPS recovery attempt %d failed: %s", n, message)
            logs.append(parallel.on_root(_read_if_there, Path(error.log)) if error.log else "")
            note = "a recovery attempt failed"
            break
        for stage, seconds in out["timings"].items():
            timings[stage] += seconds
        used["seconds"] += out["timings"]["lammps"]
        logs.append(out["log"])
        if judged is None:
            types = out["written"]["types"]
            judged = types.springs(network) if types.max_relative_error > 0 else springs
            table_max = out["written"]["table_max"]
        stats = out["stats"]
        _, out["residual"], force_norm = interior_force(judged, network, out["atoms"]["positions"])
        out["force_norm"] = force_norm
        used["iterations"] += stats.iterations
        used["evaluations"] += stats.evaluations
        sub = None if workdir is None else str(workdir if n == 1 else workdir / f"attempt-{n}")
        attempts.append(_record(n, run_opts, why, stats.iterations, stats.evaluations,
                                stats.stop_reason, force_norm, folder=sub))  # fmt: skip
        logger.debug("LAMMPS attempt %d: %s, %d iterations, %d evaluations, |F|_2 = %.3g "
                     "(ftol %.3g): %s", n, style, stats.iterations, stats.evaluations,
                     force_norm, ftol, stats.stop_reason)  # fmt: skip
        if best is None or force_norm < best["force_norm"]:
            best = out
        if force_norm <= ftol or not opts.recover:
            break
        if previous is None:  # the start's residual: only needed to judge progress
            previous = interior_force(judged, network, start)[2]
        style, line, why, note = _after(attempts, opts, used, best, judged, network, previous, line)
        if style is None:
            break
        previous = min(previous, force_norm)
        x = best["atoms"]["positions"]  # never restart from a worse point
    return _result(network, opts, best, attempts, logs, note, ftol, timings, used, workdir)


def _after(attempts, opts, used, best, judged, network, previous, line) -> tuple:
    """The recovery policy after an attempt above ``ftol``: ``(style, line, why, note)`` of the
    next attempt, or ``(None, line, "", note)`` to stop (module docstring)."""
    last = attempts[-1]
    stop, force_norm = last["stop_reason"], last["force_norm"]
    if used["iterations"] >= opts.maxiter or used["evaluations"] >= opts.maxeval:
        return None, line, "", ""  # the caller's budget is spent: reported as it is
    if stop == "walltime limit reached" or (
        opts.timeout is not None and used["seconds"] >= opts.timeout
    ):
        return None, line, "", ""
    floor = force_floor(judged, network, best["atoms"]["positions"])
    if best["force_norm"] <= floor:
        return None, line, "", (f"the residual is at the round-off floor (~{floor:.2g}): no "
                                "further attempt")  # fmt: skip
    if len(attempts) >= MAX_ATTEMPTS:
        return None, line, "", f"{MAX_ATTEMPTS} attempts made"
    progress = previous / force_norm if force_norm > 0 else np.inf
    style, why = _next_style(attempts, last["min_style"], stop, progress)
    if style is None:
        return None, line, "", why
    if line != "forcezero" and stop in LINE_SEARCH_FAILURES and style == last["min_style"]:
        # The energy-based searches fail once the energy change of a step is below the
        # round-off of the total energy (large networks: 1e5 nodes quartic, 1e6 harmonic,
        # measured); forcezero looks for the zero of the force instead.
        line, why = "forcezero", f"{why}, line search forcezero"
    return style, line, why, ""


def _result(
    network, opts, best, attempts, logs, note, ftol, timings, used, workdir
) -> EngineResult:
    """The engine's result: the best attempt (the residual's smallest), with every attempt."""
    written, thermo, bonds = best["written"], best["thermo"], best["bonds"]
    types = written["types"]
    options = asdict(opts) | {"bond_style": written["style"], "n_bond_types": types.n_types}
    options["stiffness_binning_error"] = types.max_relative_error
    options["workdir"] = None if workdir is None else str(workdir)
    if written["table_max"] is not None:
        options["table_max"] = written["table_max"]
        options["table_energy_error_bound"] = float(written["table_error"].sum())
    options["attempts"] = attempts
    return EngineResult(
        simulated=types.springs(network) if types.max_relative_error > 0 else None,
        positions=best["atoms"]["positions"],
        energy=thermo["PotEng"],
        # Without per-bond output, relaxation.relax takes the tensions from springs.py.
        bond_forces=None if bonds is None else bonds["tensions"],
        extras={"lammps": _lammps_extras(thermo)}
        | ({} if bonds is None else {"force_vectors": bonds["force_vectors"]}),
        residuals=(best["residual"], best["force_norm"]),  # springs.py's, at positions
        iterations=used["iterations"],
        evaluations=used["evaluations"],
        stop_reason=_stop_reason(attempts, note, options, best["force_norm"] <= ftol),
        timings=timings,
        options=options,
        log=logs[0] if len(logs) == 1 else "\n".join(
            f"# ===== lmpnet attempt {a['attempt']}: {a['min_style']} ({a['why']}) =====\n{text}"
            for a, text in zip(attempts, logs, strict=True)
        ),
    )  # fmt: skip


def _record(n, opts, why, iterations, evaluations, stop, force_norm, folder=None) -> dict:
    record = {
        "attempt": n,
        "min_style": opts.min_style,
        "line": opts.line,
        "why": why,
        "iterations": int(iterations),
        "evaluations": int(evaluations),
        "force_norm": None if force_norm is None else float(force_norm),
        "stop_reason": stop,
        "maxeval": opts.maxeval,
        "folder": folder,
    }
    if opts.min_style in DAMPED:
        record["timestep"] = float(opts.timestep)
    return record


def _stop_reason(attempts: list[dict], note: str, used: dict, converged: bool) -> str:
    """LAMMPS's stop reason; with several attempts, each one's, in order; and what may help."""
    if len(attempts) == 1:
        text = attempts[0]["stop_reason"]
    else:
        text = "; ".join(
            f"{a['min_style']} ({a['why']}): {a['stop_reason']}"
            + (f", {a['iterations']} iterations, |F|_2 {a['force_norm']:.3g}"
               if a["force_norm"] is not None else "")
            for a in attempts
        )  # fmt: skip
    if note:
        text += f"; {note}"
    if "table_energy_error_bound" in used and not converged:
        # Splined energies that disagree with the (exact) forces derail line searches.
        text += (
            f"; bond_style table: energy spline error up to {used['table_energy_error_bound']:.3g}"
            " (class2 and harmonic are exact)"
        )
    return text
