# ruff: noqa: E402  (imports follow the one-thread environment set-up)
"""Accuracy against wall time of every way lmpnet relaxes the paper's networks.

For each network class (I-IV, the paper's sizes, one seed) and both spring laws, every setting
below relaxes the network with ``lmpnet.relax(..., strict=False)`` and measures its shear
modulus with ``lmpnet.shear.shear_modulus`` (same engine, same options, ``gamma = 1e-3``):

- LAMMPS ``min_style`` cg, hftn, fire (``timestep 0.01``) and sd over a range of ``ftol``;
- cg with an energy tolerance ``etol`` (which then stops the minimizer before ``ftol``), as
  one LAMMPS run and with lmpnet's recovery (``recover=True``, the default: further attempts
  with ``etol = 0`` until ``ftol`` is met);
- fire's ``timestep`` (0.005-0.2, ftol 1e-10, relaxation only);
- ``bond_style table`` with 100 to 10000 points, against the exact ``harmonic``/``class2``;
- stiffness binning of class II (8485 distinct stiffnesses) with exact and table styles;
- the reference engine (exact sparse solve; Newton on the sparse Hessian) over ``ftol``.

Every other LAMMPS setting runs with ``recover=False``: one LAMMPS run, the style as asked.

Errors are measured against the reference engine at its tightest setting (``ftol = 1e-11``;
its round-off floor is ~2e-12 on 2900 nodes):

- ``disp``: the largest node displacement from the reference, over ``l_tri``;
- ``energy``: ``|E - E_ref| / E_ref`` with ``E`` the energy the engine reports;
- ``modulus``: ``|mu - mu_ref| / mu_ref`` (central difference at ``gamma = 1e-3`` in both);
- ``qq``: ``|r - r_ref|``, ``r`` the QQ correlation of the relaxed bond lengths against the law
  that fits the reference lengths best (``lmpnet.analysis.rank``); the table also gives the
  relative change of the Anderson-Darling statistic of that law.

Times are wall-clock seconds of the whole ``lmpnet.relax`` call (and, for the modulus, of
``relax`` plus ``shear_modulus``, which relaxes twice more), the median of ``--repeats`` runs.
The repeats are interleaved (all settings once, then all again), so that ratios between
settings are measured side by side under the same machine load.

Writes ``results/accuracy_vs_time.md`` (tables), ``.json`` (raw records), ``.png`` (worst error
over the four classes against mean time, one row per law, one panel per error measure, Pareto
front highlighted) and ``accuracy_vs_time_cases.png`` (every case separately). ``--quick``
runs a one-minute smoke test on small networks into ``results/quick/``.

    python benchmarks/accuracy_vs_time.py            # ~8 minutes on an idle core
    python benchmarks/accuracy_vs_time.py --quick    # ~1 minute
    python benchmarks/accuracy_vs_time.py --from-json results/accuracy_vs_time.json  # replot
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

# One process on one core: numpy/scipy's BLAS and LAMMPS's OpenMP on one thread (set before
# numpy is imported), so that CPU and wall time agree on an idle core.
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import argparse
import json
import math
import time
from dataclasses import asdict, dataclass, field

import _common
import numpy as np
from _common import fmt, markdown_table, median, pareto, save_json, timed

import lmpnet
from lmpnet.analysis import bond_lengths, goodness_of_fit, rank
from lmpnet.errors import ConvergenceError, LammpsError, NetworkError, ParameterError
from lmpnet.shear import shear_modulus
from lmpnet.springs import Springs

CLASSES = ("I", "II", "III", "IV")
LAWS = ("harmonic", "quartic")
SEED = 1
REFERENCE_FTOL = 1e-11
GAMMA = 1e-3
THRESHOLD = 1e-6
"""The accuracy asked of distributions (QQ r change) and of the modulus (relative error)."""
FLOOR = 1e-17
"""Where an error of exactly 0 is drawn on the log axes."""
MEASURES = {
    "disp": "max node displacement error / l_tri",
    "energy": "relative energy error",
    "modulus": "relative shear-modulus error",
    "qq": "QQ correlation change (bond lengths)",
}

FULL = {
    "size": {},
    "ftols": (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10),
    "sd_ftols": (1e-2, 1e-4, 1e-6),
    "etols": (1e-4, 1e-8, 1e-12),
    "fire_timesteps": (0.005, 0.01, 0.02, 0.05, 0.1, 0.2),
    "table_points": (100, 1000, 2000, 10000),
    "bins": (16, 64, 256, 1024, 4096),
    "table_bins": (16, 64),
    "reference_ftols": (1e-2, 1e-4, 1e-6, 1e-8, 1e-10),
    "repeats": 3,
}
QUICK = {
    "size": {
        "I": {"nx": 20, "ny": 22},
        "II": {"nx": 20, "ny": 22},
        "III": {"nx": 20, "ny": 22},
        "IV": {"n_nodes": 405, "side": 19.0},  # the default node density
    },
    "ftols": (1e-3, 1e-6, 1e-10),
    "sd_ftols": (1e-3, 1e-6),
    "etols": (1e-8,),
    "fire_timesteps": (0.01, 0.1),
    "table_points": (100, 2000),
    "bins": (16, 256),
    "table_bins": (16,),
    "reference_ftols": (1e-4, 1e-10),
    "repeats": 1,
}
CLOCKS = ("wall", "cpu")
FIRE_TIMESTEP = 0.01
"""fire's timestep: 0.005-0.01 converge fastest on every case; >= 0.02-0.05 is 5-14x slower."""

SERIES_STYLE = {
    "cg": ("tab:blue", "o"),
    "hftn": ("tab:orange", "s"),
    "fire": ("tab:green", "^"),
    "sd": ("tab:red", "v"),
    "cg + etol": ("tab:purple", "D"),
    "cg + etol, recover": ("tab:cyan", "d"),
    "fire timestep": ("tab:olive", "<"),
    "table": ("tab:brown", "P"),
    "binned": ("tab:pink", "X"),
    "binned table": ("tab:gray", "h"),
    "reference": ("black", "*"),
}


@dataclass
class Config:
    """One setting to measure: ``series`` is the plotted line, ``setting`` its point."""

    series: str
    setting: str
    engine: str
    ftol: float
    options: dict = field(default_factory=dict)
    with_modulus: bool = True
    x: float = 0.0
    repeats: int | None = None  # None: the grid's

    @property
    def key(self) -> str:
        return f"{self.series} | {self.setting}"


def plan(kind: str, law: str, grid: dict) -> list[Config]:
    """Every setting measured on one case."""
    out = []
    for ftol in grid["ftols"]:
        out.append(Config("cg", f"ftol {ftol:g}", "lammps", ftol, {"min_style": "cg"}, x=ftol))
        out.append(Config("hftn", f"ftol {ftol:g}", "lammps", ftol, {"min_style": "hftn"}, x=ftol))
        fire = {"min_style": "fire", "timestep": FIRE_TIMESTEP}
        out.append(Config("fire", f"ftol {ftol:g}", "lammps", ftol, fire, x=ftol))
    for ftol in grid["sd_ftols"]:
        out.append(Config("sd", f"ftol {ftol:g}", "lammps", ftol, {"min_style": "sd"}, x=ftol))
    for etol in grid["etols"]:
        opts = {"min_style": "cg", "etol": etol}
        out.append(Config("cg + etol", f"etol {etol:g}, ftol 1e-10", "lammps", 1e-10, opts, x=etol))
        # lmpnet's default recovery: attempts after the first run with etol = 0, aiming at ftol.
        opts = {**opts, "recover": True}
        out.append(
            Config("cg + etol, recover", f"etol {etol:g}, ftol 1e-10", "lammps", 1e-10, opts,
                   x=etol)
        )  # fmt: skip
    for dt in grid["fire_timesteps"]:
        # A capped maxiter: too large a timestep can run away (seen: 100000 steps, 20 s).
        opts = {"min_style": "fire", "timestep": dt, "maxiter": 30_000}
        # Relaxation only, one run each: a scan of iterations, not a point of the front.
        out.append(
            Config("fire timestep", f"dt {dt:g}, ftol 1e-10", "lammps", 1e-10, opts, False, dt, 1)
        )
    table = {"min_style": "cg", "bond_style": "table"}
    if kind == "II":
        # 8485 distinct stiffnesses: tables need binning (and are refused without it).
        out.append(Config("table", "2000 points, unbinned", "lammps", 1e-10, table, x=2000))
        for bins in grid["table_bins"]:
            opts = {**table, "stiffness_bins": bins}
            out.append(Config("binned table", f"{bins} bins", "lammps", 1e-10, opts, x=bins))
        for bins in grid["bins"]:
            opts = {"min_style": "cg", "stiffness_bins": bins}
            out.append(Config("binned", f"{bins} bins", "lammps", 1e-10, opts, x=bins))
    else:
        for n in grid["table_points"]:
            opts = {**table, "table_points": n}
            out.append(Config("table", f"{n} points", "lammps", 1e-10, opts, x=n))
    if law == "harmonic":
        out.append(Config("reference", "exact sparse solve", "reference", 1e-10, x=1e-10))
    else:
        for ftol in grid["reference_ftols"]:
            out.append(Config("reference", f"Newton, ftol {ftol:g}", "reference", ftol, x=ftol))
    for c in out:
        if c.engine == "lammps":
            # One LAMMPS run, as asked: lmpnet's recovery (re-running, then hftn, then fire, when
            # the residual is above ftol) would measure a mixture of styles.
            c.options.setdefault("recover", False)
    return out


def _relative(a: float, b: float) -> float:
    return abs(a - b) / abs(b) if b else abs(a - b)


def _failure(error: Exception) -> str:
    """LAMMPS's message and lmpnet's hint, without the links and the kept log's path."""
    lines = [
        line for line in str(error).splitlines()
        if line and not line.startswith(("For more information", "(LAMMPS log kept"))
    ]  # fmt: skip
    return " ".join(lines)[:300]


def _refusal(error: Exception) -> str:
    """The gist of lmpnet's refusal: its first clause."""
    return str(error).split(";")[0].split(":")[0].split(" (")[0][:150]


def measure_case(kind: str, law: str, grid: dict, log=print) -> dict:
    """All settings of one case, ``grid["repeats"]`` interleaved rounds."""
    size = grid["size"].get(kind, {})
    net = lmpnet.make_network(kind, seed=SEED, **size)
    ref, ref_time, _ = timed(lmpnet.relax, net, law, "reference", ftol=REFERENCE_FTOL, strict=False)
    ref_mu, ref_mu_time, _ = timed(
        shear_modulus, ref, gamma=GAMMA, ftol=REFERENCE_FTOL, strict=False
    )
    law_springs = Springs.of(net, law)
    ref_lengths = bond_lengths(ref)
    try:
        best = rank(ref_lengths).best
    except ParameterError:  # every length equal (class I, harmonic: the lattice): no QQ
        best = None
    ref_fit = None if best is None else goodness_of_fit(ref_lengths, best)
    case = {
        "kind": kind,
        "law": law,
        "seed": SEED,
        "params": dict(net.params),
        "n_nodes": net.n_nodes,
        "n_edges": net.n_edges,
        "reference": {
            "ftol": REFERENCE_FTOL,
            "force_norm": ref.force_norm,
            "error_bound": ref.error_bound,
            "converged": ref.converged,
            "stop_reason": ref.stop_reason,
            "energy": ref.energy,
            "mu": ref_mu.mu,
            "mu_error_bound": ref_mu.error_bound,
            "best_law": best,
            "qq_r": None if ref_fit is None else ref_fit.qq_correlation,
            "ad": None if ref_fit is None else ref_fit.ad_statistic,
            "time": ref_time,
            "modulus_time": ref_mu_time,
        },
    }
    configs = plan(kind, law, grid)
    records = [
        {
            **asdict(c),
            "key": c.key,
            "status": "ok",
            "message": "",
            "wall_times": [],
            "cpu_times": [],
            "modulus_wall_times": [],
            "modulus_cpu_times": [],
            "loop_times": [],
        }
        for c in configs
    ]
    t_case = time.perf_counter()
    for repeat in range(grid["repeats"]):
        for c, rec in zip(configs, records, strict=True):
            if rec["status"] != "ok" or repeat >= (c.repeats or grid["repeats"]):
                continue
            try:
                r, t, cpu = timed(
                    lmpnet.relax, net, law, c.engine, ftol=c.ftol, strict=False, **c.options
                )
            except (NetworkError, ParameterError) as error:
                rec.update(status="refused", message=_refusal(error))
                continue
            except (LammpsError, ConvergenceError) as error:
                rec.update(status="failed", message=_failure(error))
                continue
            rec["wall_times"].append(t)
            rec["cpu_times"].append(cpu)
            rec["loop_times"].append(_common.loop_time(r.log))
            if repeat == 0:
                fit = None if best is None else goodness_of_fit(bond_lengths(r), best)
                rec.update(
                    converged=r.converged,
                    force_norm=r.force_norm,
                    stop_reason=r.stop_reason,
                    iterations=r.iterations,
                    evaluations=r.evaluations,
                    n_bond_types=r.options.get("n_bond_types"),
                    attempts=[
                        f"{a['min_style']}: {a['stop_reason']}"
                        for a in r.options.get("attempts", ())
                    ],
                    disp=float(np.linalg.norm(r.positions - ref.positions, axis=1).max())
                    / net.l_tri,
                    disp2=float(np.linalg.norm(r.positions - ref.positions)),
                    error_bound=r.error_bound,
                    binned=r.simulated is not None,
                    energy=_relative(r.energy, ref.energy),
                    energy_law=_relative(law_springs.energy(r.positions), ref.energy),
                    timings=dict(r.timings),
                    table_energy_error_bound=r.options.get("table_energy_error_bound"),
                    stiffness_binning_error=r.options.get("stiffness_binning_error"),
                    # NaN without a fit: left out of the worst over the classes (aggregate)
                    qq=math.nan if fit is None
                    else abs(fit.qq_correlation - ref_fit.qq_correlation),
                    ad=math.nan if fit is None
                    else _relative(fit.ad_statistic, ref_fit.ad_statistic),
                )
            if not c.with_modulus:
                continue
            try:
                m, tm, cpu_m = timed(
                    shear_modulus, r, gamma=GAMMA, ftol=c.ftol, strict=False, **c.options
                )
            except (LammpsError, ConvergenceError) as error:
                rec.update(modulus_message=_failure(error))
                continue
            rec["modulus_wall_times"].append(t + tm)
            rec["modulus_cpu_times"].append(cpu + cpu_m)
            if repeat == 0:
                rec.update(
                    modulus=_relative(m.mu, ref_mu.mu),
                    modulus_bound=m.error_bound / abs(ref_mu.mu),
                    modulus_converged=all(s.converged for s in m.sheared),
                    modulus_iterations=[s.iterations for s in m.sheared],
                )
        log(f"  {kind} {law}: round {repeat + 1}/{grid['repeats']} done "
            f"({time.perf_counter() - t_case:.0f} s)")  # fmt: skip
    for rec in records:
        for clock in CLOCKS:
            rec[f"{clock}_time"] = median(rec[f"{clock}_times"])
            rec[f"modulus_{clock}_time"] = median(rec[f"modulus_{clock}_times"])
    case["records"] = records
    return case


# --- summaries ---------------------------------------------------------------------------------

AGGREGATED_SERIES = ("cg", "hftn", "fire", "sd", "cg + etol", "cg + etol, recover", "reference")
FRONT_COLUMNS = (("all", "wall"), ("LAMMPS", "wall"), ("LAMMPS", "cpu"))
"""The fronts marked in the tables: (which settings, which clock)."""


def time_of(row: dict, measure: str, clock: str) -> float:
    """The time a point costs: relax alone, or relax + shear_modulus for the modulus."""
    return row[f"modulus_{clock}_time"] if measure == "modulus" else row[f"{clock}_time"]


def usable(row: dict, measure: str) -> bool:
    """Converged (and for the modulus, the sheared relaxations too); scan points are not."""
    if row["series"] == "fire timestep" or row.get("status", "ok") != "ok":
        return False
    if measure == "modulus":
        return bool(row.get("converged") and row.get("modulus_converged"))
    return bool(row.get("converged"))


def fronts(rows: list[dict], clock: str, lammps_only: bool = False) -> dict[str, list[int]]:
    """Pareto front (indices into ``rows``) of each error measure, converged settings only.

    ``lammps_only``: the front of the LAMMPS settings alone (the reference engine left out),
    from which the LAMMPS engine's defaults are chosen.
    """
    return {
        m: pareto(
            [time_of(r, m, clock) for r in rows],
            [max(r.get(m, math.nan), FLOOR) for r in rows],
            [usable(r, m) and (r["engine"] == "lammps" or not lammps_only) for r in rows],
        ).tolist()
        for m in MEASURES
    }


def _marks(front: dict[str, list[int]], i: int) -> str:
    return "".join(letter for letter, m in zip("DEMQ", MEASURES, strict=True) if i in front[m])


def _front_cells(rows: list[dict]) -> list[list[str]]:
    """Per row, one cell per FRONT_COLUMNS."""
    found = [fronts(rows, clock, lammps_only=(which == "LAMMPS")) for which, clock in FRONT_COLUMNS]
    return [[_marks(f, i) for f in found] for i in range(len(rows))]


def aggregate(cases: list[dict], law: str) -> list[dict]:
    """Per setting: the worst error over the classes and the mean time (settings run on all)."""
    by_key: dict[str, list[dict]] = {}
    law_cases = [c for c in cases if c["law"] == law]
    for case in law_cases:
        no_qq = case["reference"]["best_law"] is None  # one length: QQ undefined, not failed
        for rec in case["records"]:
            if rec["series"] in AGGREGATED_SERIES and rec["status"] == "ok":
                rec = {**rec, **({"qq": None, "ad": None} if no_qq else {})}
                by_key.setdefault(rec["key"], []).append(rec)
    out = []
    for recs in by_key.values():
        if len(recs) != len(law_cases):
            continue
        first = recs[0]
        row = {k: first[k] for k in ("key", "series", "setting", "x", "engine", "ftol")}
        row["n_cases"] = len(recs)
        row["converged"] = all(r.get("converged", False) for r in recs)
        row["modulus_converged"] = all(r.get("modulus_converged", False) for r in recs)
        for clock in CLOCKS:
            for name in (f"{clock}_time", f"modulus_{clock}_time"):
                row[name] = float(np.mean([r.get(name, math.nan) for r in recs]))
        for m in (*MEASURES, "ad"):
            # None: undefined for that class (no QQ of equal lengths), left out of the worst
            values = [v for v in (r.get(m, math.nan) for r in recs) if v is not None]
            finite = values and all(math.isfinite(v) for v in values)
            row[m] = float(np.max(values)) if finite else math.nan
        row["worst_force_norm"] = float(max(r.get("force_norm", math.nan) for r in recs))
        out.append(row)
    return out


def loosest_enough(rows: list[dict], series: str, measure: str) -> dict | None:
    """The loosest ftol of ``series`` at which it and every tighter ftol meet THRESHOLD."""
    pts = sorted((r for r in rows if r["series"] == series), key=lambda r: r["ftol"])
    chosen = None
    for r in pts:  # tightest first
        if usable(r, measure) and r[measure] < THRESHOLD:
            chosen = r
        else:
            break
    return chosen


def spread(cases: list[dict], clock: str) -> float:
    """Median over settings of (max - min) / median of the repeated times."""
    values = [
        (max(t) - min(t)) / np.median(t)
        for case in cases
        for rec in case["records"]
        if len(t := rec[f"{clock}_times"]) > 1
    ]
    return float(np.median(values)) if values else math.nan


# --- markdown ----------------------------------------------------------------------------------


def _status(rec: dict) -> str:
    if rec["status"] != "ok":
        return f"**{rec['status']}**: {rec['message']}"
    if rec.get("converged"):
        text = "converged"
        if len(rec.get("attempts", ())) > 1:
            text += f" after {len(rec['attempts'])} attempts ({'; '.join(rec['attempts'])})"
    else:
        text = f"**NOT converged**: \\|F\\|₂ = {rec['force_norm']:.2e}, stop: {rec['stop_reason']}"
    if rec.get("modulus_converged") is False:
        text += "; a sheared relaxation did not converge"
    if rec.get("modulus_message"):
        text += f"; modulus failed: {rec['modulus_message']}"
    return text


TIME_HEADER = ["wall (s)", "CPU (s)", "+ μ wall (s)", "+ μ CPU (s)"]
FRONT_HEADER = ["front: all, wall", "LAMMPS, wall", "LAMMPS, CPU"]


def _times(r: dict) -> list[str]:
    return [
        fmt(r.get(k), ".3f")
        for k in ("wall_time", "cpu_time", "modulus_wall_time", "modulus_cpu_time")
    ]


def case_table(case: dict) -> str:
    recs = case["records"]
    marks = _front_cells(recs)
    header = [
        "series", "setting", *TIME_HEADER, "iter.", "disp / l_tri", "rel. E", "rel. μ",
        "Δ QQ r", "rel. Δ A²", *FRONT_HEADER, "status",
    ]  # fmt: skip
    rows = []
    for i, r in enumerate(recs):
        it = r.get("iterations")
        rows.append([
            r["series"], r["setting"], *_times(r), "—" if it is None else str(it),
            fmt(r.get("disp")), fmt(r.get("energy")), fmt(r.get("modulus")), fmt(r.get("qq")),
            fmt(r.get("ad")), *marks[i], _status(r),
        ])  # fmt: skip
    ref = case["reference"]
    title = (
        f"### Class {case['kind']}, {case['law']} ({case['n_nodes']} nodes, "
        f"{case['n_edges']} springs, seed {case['seed']})\n\n"
        f"Reference (ftol {ref['ftol']:g}): |F|₂ = {ref['force_norm']:.2e} ({ref['stop_reason']}), "
        f"{ref['time']:.3f} s wall; E = {ref['energy']:.15g}; μ = {ref['mu']:.12g} "
        f"(solver bound {ref['mu_error_bound']:.1e}; relax + modulus "
        f"{ref['time'] + ref['modulus_time']:.3f} s wall); bond lengths "
        + (f"best fitted by the {ref['best_law']} law, QQ r = {ref['qq_r']:.8f}, "
           f"A² = {ref['ad']:.5g}.\n" if ref["best_law"] else "all of one length (no QQ).\n")
    )
    return title + "\n" + markdown_table(header, rows, "ll" + "r" * 11 + "llll")


def aggregate_table(rows: list[dict], law: str) -> str:
    marks = _front_cells(rows)
    header = [
        "series", "setting", *TIME_HEADER, "disp / l_tri", "rel. E", "rel. μ", "Δ QQ r",
        "converged", *FRONT_HEADER,
    ]  # fmt: skip
    order = sorted(range(len(rows)), key=lambda i: (AGGREGATED_SERIES.index(rows[i]["series"]),
                                                     -rows[i]["x"]))  # fmt: skip
    body = []
    for i in order:
        r = rows[i]
        conv = "all" if r["converged"] else f"**no** (worst \\|F\\|₂ {r['worst_force_norm']:.1e})"
        if r["converged"] and not r["modulus_converged"]:
            conv += "; sheared: **no**"
        body.append([
            r["series"], r["setting"], *_times(r), fmt(r["disp"]), fmt(r["energy"]),
            fmt(r["modulus"]), fmt(r["qq"]), conv, *marks[i],
        ])  # fmt: skip
    return f"### {law}: worst error over classes I-IV, mean time\n\n" + markdown_table(
        header, body, "ll" + "r" * 8 + "llll"
    )


def _cost(r: dict, measure: str, default: dict | None) -> str:
    wall, cpu = time_of(r, measure, "wall"), time_of(r, measure, "cpu")
    text = f"{wall:.3f} s wall, {cpu:.3f} s CPU"
    if default is not None:
        ratio = cpu / time_of(default, measure, "cpu")
        text += f" ({ratio:.2f} x the default's CPU time)"
    return text


def conclusions(aggregated: dict[str, list[dict]]) -> str:
    lines = ["## Conclusions (computed from the summary tables: worst class, mean time)", ""]
    for law, rows in aggregated.items():
        by_key = {r["key"]: r for r in rows}
        default = by_key.get("cg | ftol 1e-10")
        lines += [f"**{law}**", ""]
        for measure, what in (("qq", "distributions (Δ QQ r"), ("modulus", "modulus (rel. μ")):
            for series in ("cg", "hftn", "fire", "sd"):
                r = loosest_enough(rows, series, measure)
                if r is None:
                    lines.append(f"- {what} < {THRESHOLD:g}), {series}: no ftol of the grid")
                    continue
                lines.append(
                    f"- {what} < {THRESHOLD:g}), {series}: ftol {r['ftol']:g} and tighter "
                    f"(worst {r[measure]:.1e}); {_cost(r, measure, default)}"
                )
        for clock in CLOCKS:
            front = fronts(rows, clock, lammps_only=True)
            if default is not None:
                i = rows.index(default)
                on = [m for m in MEASURES if i in front[m]]
                lines.append(
                    f"- default (cg, ftol 1e-10), {clock} time: on the LAMMPS front of "
                    f"{', '.join(on) or 'no measure'}; relax {time_of(default, 'disp', clock):.3f}"
                    f" s, with the modulus {time_of(default, 'modulus', clock):.3f} s"
                )
            for m in MEASURES:
                pts = ", ".join(
                    f"{rows[i]['series']} {rows[i]['setting']} ({time_of(rows[i], m, clock):.3f} "
                    f"s, {rows[i][m]:.1e})"
                    for i in front[m]
                )
                lines.append(f"- LAMMPS front, {clock} time, {m}: {pts}")
        lines.append("")
    return "\n".join(lines)


def bound_check(cases: list[dict]) -> str:
    """Are lmpnet's error bounds bounds? Against the reference, within its own bound."""
    n = bad = 0
    tight = []
    worst_mu = []
    for case in cases:
        ref = case["reference"]
        ref_bound = ref.get("error_bound", 0.0)
        ref_mu = ref["mu_error_bound"] / abs(ref["mu"])
        for r in case["records"]:
            if r["status"] != "ok" or r.get("binned") or "disp2" not in r:
                continue
            n += 1
            bad += r["disp2"] > r["error_bound"] + ref_bound
            tight.append(r["disp2"] / r["error_bound"] if r["error_bound"] > 0 else 0.0)
            if r.get("modulus_bound") is not None and math.isfinite(r.get("modulus", math.nan)):
                worst_mu.append((r["modulus"] - r["modulus_bound"] - ref_mu, case, r))
    over = [w for w in worst_mu if w[0] > 0]
    lines = [
        "## Are the error bounds bounds?",
        "",
        f"- positions: `|x - x_ref|_2 <= error_bound + error_bound(reference)` holds in "
        f"{n - bad} of {n} unbinned runs; `|x - x_ref|_2 / error_bound` has median "
        f"{np.median(tight):.2g} and maximum {max(tight):.4f} (FIRE's residual lies in the "
        "softest mode, where the bound is attained).",
        f"- modulus: `rel. μ <= (ShearModulus.error_bound + reference's) / μ` fails in "
        f"{len(over)} of {len(worst_mu)} runs, all of them harmonic: the bound is first order "
        "in the solver error, which for the harmonic law vanishes (its sensitivity is the "
        "residual force itself), so it reads ~1e-20 while the central difference carries "
        "floating-point error; largest excess "
        + (f"{max(w[0] for w in over):.1e}" if over else "none")
        + " (relative).",
    ]
    laws = sorted({w[1]["law"] for w in over})
    if over:
        lines.append(f"  Laws among the failures: {', '.join(laws)}.")
    return "\n".join(lines)


def scan_table(cases: list[dict]) -> str:
    """fire's timestep scan: iterations (wall s) per case."""
    dts = sorted({r["x"] for c in cases for r in c["records"] if r["series"] == "fire timestep"})
    header = ["dt", *(f"{c['kind']} {c['law']}" for c in cases)]
    body = []
    for dt in dts:
        cells = [f"{dt:g}"]
        for case in cases:
            rec = next(
                (r for r in case["records"] if r["series"] == "fire timestep" and r["x"] == dt),
                None,
            )
            if rec is None:
                cells.append("—")
            elif rec["status"] != "ok":
                cells.append(f"**{rec['status']}**")
            else:
                flag = "" if rec.get("converged") else " **NOT conv.**"
                cells.append(f"{rec['iterations']} ({rec['wall_time']:.2f} s){flag}")
        body.append(cells)
    return (
        "## fire: timestep scan (ftol 1e-10, iterations and wall time of one run)\n\n"
        + markdown_table(header, body, "l" + "r" * len(cases))
    )


def styles_table(cases: list[dict]) -> str:
    """Bond styles at cg, ftol 1e-10: exact, tables, binning."""
    series = ("table", "binned", "binned table")
    header = ["case", "setting", "types", "wall (s)", "disp / l_tri", "rel. E (reported)",
              "rel. E (law at x)", "rel. μ", "Δ QQ r", "status"]  # fmt: skip
    body = []
    for case in cases:
        exact = next(r for r in case["records"] if r["key"] == "cg | ftol 1e-10")
        for r in [exact, *(r for r in case["records"] if r["series"] in series)]:
            label = "exact (harmonic / class2)" if r is exact else f"{r['series']} {r['setting']}"
            body.append([
                f"{case['kind']} {case['law']}", label, str(r.get("n_bond_types", "—")),
                fmt(r.get("wall_time"), ".3f"), fmt(r.get("disp")), fmt(r.get("energy")),
                fmt(r.get("energy_law")), fmt(r.get("modulus")), fmt(r.get("qq")),
                "ok" if r["status"] == "ok" and r.get("converged") else _status(r),
            ])  # fmt: skip
    return (
        "## Bond styles (cg, ftol 1e-10): exact styles, tables, stiffness binning\n\n"
        "*rel. E (reported)*: the energy LAMMPS reports (the table's or the binned springs'); "
        "*rel. E (law at x)*: springs.py's energy of the law at LAMMPS's positions.\n\n"
        + markdown_table(header, body, "llrrrrrrrl")
    )


def write_markdown(path: Path, cases: list[dict], meta: dict) -> dict[str, list[dict]]:
    aggregated = {law: aggregate(cases, law) for law in LAWS if any(c["law"] == law for c in cases)}
    parts = [
        "# Accuracy against time",
        "",
        f"Written by `benchmarks/accuracy_vs_time.py{' --quick' if meta['quick'] else ''}` "
        f"on {meta['date']} ({meta['machine']}; load average at the end "
        f"{meta.get('load_end', math.nan):.2f}). {meta['repeats']} interleaved repeats per "
        f"setting (the fire timestep scan: 1), times are medians; the whole run took "
        f"{meta['seconds']:.0f} s wall, {meta.get('cpu_seconds', math.nan):.0f} s CPU. "
        f"Spread of the repeats, (max - min) / median, median over settings: "
        f"{spread(cases, 'wall'):.0%} (wall), {spread(cases, 'cpu'):.0%} (CPU). "
        + _common.calibration_text(meta),
        "",
        "Errors against the reference engine at ftol 1e-11. *wall*, *CPU*: one `lmpnet.relax` "
        "call (CPU: this process's CPU time, LAMMPS included; on an idle core it is the wall "
        "time, on a shared one it is far less noisy); *+ μ*: `relax` + `shear_modulus` (two more "
        "relaxations at gamma = ±1e-3, same options). *disp*: largest node displacement from "
        "the reference over l_tri; *rel. E*: the energy the engine reports; *rel. μ*: the shear "
        "modulus; *Δ QQ r*: change of the QQ correlation of the bond lengths against the law "
        "that fits the reference's best; *rel. Δ A²*: relative change of that law's "
        "Anderson-Darling statistic. An error of exactly 0 is printed 0 (and drawn at 1e-17). "
        "*front*: on the Pareto front (converged settings only) of D(isplacement), E(nergy), "
        "M(odulus), Q(Q) among all settings by wall time, or among the LAMMPS settings alone "
        "by wall or CPU time. Unconverged runs (lmpnet's own criterion: |F|₂ <= ftol) are marked "
        "with their force norm and LAMMPS's stop reason; `refused`: lmpnet refused the setting "
        "before running LAMMPS; `failed`: LAMMPS stopped with an error.",
        "",
        "## Summary over the classes (worst error, mean time)",
        "",
    ]
    for law, rows in aggregated.items():
        parts += [aggregate_table(rows, law), ""]
    parts += [conclusions(aggregated), "", bound_check(cases), "", scan_table(cases), ""]
    parts += [styles_table(cases), "", "## Every case", ""]
    for case in cases:
        parts += [case_table(case), ""]
    path.write_text("\n".join(parts))
    return aggregated


# --- figures -----------------------------------------------------------------------------------


def _draw(ax, rows: list[dict], measure: str, clock: str, legend: bool) -> None:
    rows = [
        r for r in rows
        if r.get("status", "ok") == "ok" and r["series"] != "fire timestep"
        and math.isfinite(time_of(r, measure, clock))
    ]  # fmt: skip
    for s in (s for s in SERIES_STYLE if any(r["series"] == s for r in rows)):
        pts = sorted((r for r in rows if r["series"] == s), key=lambda r: -r["x"])
        pts = [r for r in pts if math.isfinite(r.get(measure, math.nan))]
        if not pts:
            continue
        color, marker = SERIES_STYLE[s]
        t = np.array([time_of(r, measure, clock) for r in pts])
        e = np.array([max(r[measure], FLOOR) for r in pts])
        ax.plot(t, e, "-", color=color, lw=0.8, alpha=0.6)
        ok = np.array([usable(r, measure) for r in pts], dtype=bool)
        ax.scatter(t[ok], e[ok], color=color, marker=marker, s=28, label=s, zorder=3)
        ax.scatter(
            t[~ok], e[~ok], facecolors="none", edgecolors=color, marker=marker, s=28, zorder=3
        )
    front = fronts(rows, clock, lammps_only=True)[measure]
    if len(front):
        t = [time_of(rows[i], measure, clock) for i in front]
        e = [max(rows[i][measure], FLOOR) for i in front]
        ax.step(t, e, where="post", color="k", lw=2.2, alpha=0.35, zorder=2,
                label="Pareto front (LAMMPS)")  # fmt: skip
        ax.scatter(t, e, s=110, facecolors="none", edgecolors="k", lw=1.2, zorder=4)
    if measure in ("qq", "modulus"):
        ax.axhline(THRESHOLD, color="k", ls="--", lw=0.8)
    ax.axhline(FLOOR, color="gray", ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="major", alpha=0.3)
    _time_ticks(ax)
    if legend:
        ax.legend(fontsize=7, loc="best")


def _time_ticks(ax) -> None:
    """Label the time axis at 1-2-5 steps as plain numbers (log minor labels overlap)."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    lo, hi = ax.get_xlim()
    steps = [(m, m * 10.0**e) for e in range(-4, 4) for m in (1, 2, 5) if lo <= m * 10.0**e <= hi]
    if len(steps) > 7:
        steps = [(m, t) for m, t in steps if m != 2]
    ticks = [t for _, t in steps]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(_plain_formatter())
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())


def _plain_formatter():
    from matplotlib.ticker import FuncFormatter

    return FuncFormatter(lambda v, _: f"{v:g}")


def _figure_legend(fig, series: list[str], top: float) -> None:
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=SERIES_STYLE[s][0], marker=SERIES_STYLE[s][1], ls="-", lw=0.8,
               label=s)
        for s in series
    ]  # fmt: skip
    handles.append(Line2D([], [], color="k", alpha=0.35, lw=2.2, marker="o", mfc="none",
                          mec="k", ms=9, label="Pareto front (LAMMPS)"))  # fmt: skip
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=9,
               bbox_to_anchor=(0.5, top), frameon=False)  # fmt: skip


def _xlabel(measure: str, clock: str, prefix: str = "mean ") -> str:
    what = "relax + shear_modulus" if measure == "modulus" else "one relax"
    return f"{prefix}{'wall' if clock == 'wall' else 'CPU'} time of {what} (s)"


def plot_summary(path: Path, aggregated: dict[str, list[dict]], clock: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    laws = list(aggregated)
    fig, axes = plt.subplots(len(laws), 4, figsize=(19, 4.6 * len(laws)), squeeze=False)
    for row, law in enumerate(laws):
        for col, measure in enumerate(MEASURES):
            ax = axes[row, col]
            _draw(ax, aggregated[law], measure, clock, legend=False)
            ax.set_title(f"{law}: {MEASURES[measure]}", fontsize=10)
            ax.set_xlabel(_xlabel(measure, clock))
            ax.set_ylabel("worst over classes I-IV")
    fig.suptitle(
        f"Error against {'wall' if clock == 'wall' else 'CPU'} time, worst over the four classes "
        "(filled: converged everywhere; hollow: not; circled + grey steps: Pareto front of the "
        "LAMMPS settings; dotted: exact 0; dashed: 1e-6)",
        fontsize=11,
        y=0.998,
    )
    present = {r["series"] for rows in aggregated.values() for r in rows}
    _figure_legend(fig, [s for s in SERIES_STYLE if s in present], top=0.975)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_cases(path: Path, cases: list[dict], clock: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(cases), 4, figsize=(19, 3.6 * len(cases)), squeeze=False)
    for row, case in enumerate(cases):
        for col, measure in enumerate(MEASURES):
            ax = axes[row, col]
            _draw(ax, case["records"], measure, clock, legend=False)
            ax.set_title(f"class {case['kind']} {case['law']}: {MEASURES[measure]}", fontsize=9)
            if row == len(cases) - 1:
                ax.set_xlabel(_xlabel(measure, clock, prefix=""))
    present = {r["series"] for c in cases for r in c["records"] if r["status"] == "ok"}
    _figure_legend(fig, [s for s in SERIES_STYLE if s in present and s != "fire timestep"], 1.0)
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    fig.savefig(path, dpi=70)
    plt.close(fig)


# --- main --------------------------------------------------------------------------------------


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="small networks, few points (~1 minute)")
    p.add_argument("--repeats", type=int, default=None, help="repeats per setting (default 3)")
    p.add_argument("--classes", nargs="+", default=list(CLASSES), choices=CLASSES)
    p.add_argument("--laws", nargs="+", default=list(LAWS), choices=LAWS)
    _common.add_output_arguments(p)
    args = p.parse_args(argv)
    out = _common.output_folder(args)
    if args.from_json:
        data = json.loads(args.from_json.read_text())
        cases, meta = data["cases"], data["meta"]
    else:
        grid = dict(QUICK if args.quick else FULL)
        if args.repeats is not None:
            grid["repeats"] = args.repeats
        meta = {
            "quick": args.quick,
            "repeats": grid["repeats"],
            "machine": _common.machine(),
            "date": time.strftime("%Y-%m-%d %H:%M"),
            "grid": grid,
        }
        meta["calibration_start"] = _common.calibrate()
        t0, c0 = time.perf_counter(), time.process_time()
        cases = []
        for kind in args.classes:
            for law in args.laws:
                print(f"class {kind}, {law}", flush=True)
                cases.append(measure_case(kind, law, grid, log=lambda s: print(s, flush=True)))
        meta["seconds"] = time.perf_counter() - t0
        meta["cpu_seconds"] = time.process_time() - c0
        meta["load_end"] = _common.load_average()
        meta["calibration_end"] = _common.calibrate()
        save_json(out / "accuracy_vs_time.json", {"meta": meta, "cases": cases})
    aggregated = write_markdown(out / "accuracy_vs_time.md", cases, meta)
    plot_summary(out / "accuracy_vs_time.png", aggregated, "wall")
    plot_summary(out / "accuracy_vs_time_cpu.png", aggregated, "cpu")
    plot_cases(out / "accuracy_vs_time_cases.png", cases, "wall")
    print(f"wrote {out / 'accuracy_vs_time.md'} and the figures ({meta['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
