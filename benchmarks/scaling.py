# ruff: noqa: E402  (imports follow the one-thread environment set-up)
"""Time and peak memory of every stage against the network size, 1e3 to 1e6 nodes.

For each class (I-IV), law (harmonic, quartic) and size, one realization (seed 1) runs in a
fresh process (``--case``), so that the peak resident memory (``ru_maxrss``) belongs to that case
alone; with ``--ranks 2`` the case runs under ``mpiexec -n 2`` (the Python driver on both ranks,
:mod:`lmpnet.engines.lammps.parallel`) and the memory is the sum over the ranks. Stages (wall
clock, rank 0):

- ``generate``: ``lmpnet.make_network`` (lattices ``n x n``; class IV at the paper's density);
- ``start (exact solve)``: with ``--start harmonic`` (default), ``relax(..., start="harmonic")``
  first solves the harmonic (``c2``) problem exactly (one sparse LU, scipy's SuperLU): the
  answer for the harmonic law, which LAMMPS then confirms, and a start for the quartic law;
- ``session set-up``: ``timings["total"]`` minus ``write``, ``lammps`` and ``parse``: the
  engine's own residual check, and, in the committed records (measured before the engine
  counted it), the LAMMPS session's construction (data file, instance, ``read_data``); since
  then the first minimization's ``write`` and ``lammps`` hold the session's set-up; absent
  (``—``) in records from before sessions;
- ``write``: the data file (once per session), the deck and the start set in memory
  (``Relaxed.timings["write"]``);
- ``LAMMPS set-up + output``: ``timings["lammps"]`` minus the minimization loop (the instance,
  ``read_data``, ``init`` and the read-back; before sessions the dumps);
- ``minimize``: LAMMPS's own ``Loop time`` lines;
- ``parse``: the dumps and the log read back;
- ``check``: springs.py's residual and the ``Relaxed`` (``relax`` wall minus ``timings["total"]``);
- ``shear``: one sheared relaxation (``lmpnet.shear.shear``, ``gamma = 1e-3``): the unit step of
  a modulus (two of them) or of a stress-strain curve;
- ``analysis``: relaxed bond lengths, degrees, pore areas (``lmpnet.analysis.pore_areas``), the
  ranking of the bond lengths (``lmpnet.analysis.rank``; not for a sample constant to
  round-off, ``spread_problem``: class I relaxes to the regular lattice); the pore areas alone
  are also reported (``pores``, wall and CPU seconds: a loaded machine inflates the wall time,
  not the CPU time), with the 1-minute load average at the end of the case (``load``).

The relaxation uses lmpnet's LAMMPS defaults except ``ftol`` (``--ftol``, default 1e-7; the
paper-scale default 1e-10 is tighter than 1e-6 l_tri needs), ``per_bond=False`` (bond forces
from springs.py; ``--per-bond`` keeps LAMMPS's per-bond output), ``start`` (``--start``) and a
LAMMPS ``timeout`` per relaxation (``--timeout``, 600 s). Quartic cases stop at ``--max-
quartic`` nodes (1e5): cg's line search stops at an energy-precision floor there (|F| ~ 1e-4,
measured), so the recovery attempts make 1e6 quartic runs take far longer. Accuracy is measured,
not assumed: after the timed stages (and after the peak memory is read) the same process runs
the reference engine (exact sparse LU for the harmonic law, Newton for the quartic law, up to
``--reference-max`` nodes) and reports the largest node displacement between the two, in units
of ``l_tri``. Python-side stages are generate, write, parse, check and analysis.

Writes ``results/scaling.md``, ``.json`` and ``.png`` (log-log time and memory per stage against
N, with the fitted growth exponent of each stage over the sizes >= 1e4); ``--quick`` (~1 min)
writes into ``results/quick/``.

    python benchmarks/scaling.py                     # every class and law, 1e3..1e6 nodes
    python benchmarks/scaling.py --classes II --laws harmonic --sizes 1000 --ranks 1 2
    python benchmarks/scaling.py --from-json benchmarks/results/scaling.json   # replot
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import argparse
import json
import resource
import subprocess
import tempfile
import time

import _common
import numpy as np
from _common import fmt, loop_time, machine, markdown_table, save_json

STAGES = (
    "generate",
    "start (exact solve)",
    "session set-up",
    "write",
    "LAMMPS set-up + output",
    "minimize",
    "parse",
    "check",
    "shear",
    "analysis",
)
PYTHON_STAGES = ("generate", "write", "parse", "check", "analysis")
SIDES = {1_000: 32, 10_000: 100, 100_000: 316, 1_000_000: 1000}
PAPER_IV = (2696, 49.0)  # class IV: n_nodes in a square of this side (the paper's density)


def network_for(kind: str, n: int):
    import lmpnet

    if kind == "IV":
        count, side = PAPER_IV
        return lmpnet.make_network("IV", 1, n_nodes=n, side=side * np.sqrt(n / count))
    side = SIDES.get(n, round(np.sqrt(n)))
    return lmpnet.make_network(kind, 1, nx=side, ny=side)


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_case(kind: str, law: str, n: int, args) -> dict:
    """One realization, every stage timed; returns the record (the same on every rank)."""
    import lmpnet
    from lmpnet.analysis import bond_lengths, degrees, pore_areas, rank, spread_problem
    from lmpnet.engines.lammps import parallel
    from lmpnet.shear import shear

    stages = {}
    t = time.perf_counter()
    net = network_for(kind, n)
    stages["generate"] = time.perf_counter() - t
    t = time.perf_counter()
    ftol, line, per_bond = args.ftol, args.line, args.per_bond
    options = {
        "ftol": ftol,
        "strict": False,
        "per_bond": per_bond,
        "line": line,
        "start": args.start,
        "timeout": args.timeout,
    }
    relaxed = lmpnet.relax(net, law, **options)
    wall = time.perf_counter() - t
    tim = relaxed.timings
    loop = loop_time(relaxed.log)
    relaxed_peak = _peak_mb()  # this rank's peak up to here: generate + relax
    stages |= {
        "start (exact solve)": tim.get("start", 0.0),
        "session set-up": tim["total"] - tim["write"] - tim["lammps"] - tim["parse"],
        "write": tim["write"],
        "LAMMPS set-up + output": tim["lammps"] - loop,
        "minimize": loop,
        "parse": tim["parse"],
        "check": wall - tim["total"] - tim.get("start", 0.0),
    }
    t = time.perf_counter()
    sheared = shear(relaxed, 1e-3, **options)
    stages["shear"] = time.perf_counter() - t
    after = {"relax": relaxed_peak, "shear": _peak_mb()}
    t = time.perf_counter()
    lengths = bond_lengths(relaxed)
    degrees(relaxed)
    t_pores, cpu = time.perf_counter(), time.process_time()
    pores = pore_areas(relaxed)
    pores_wall, pores_cpu = time.perf_counter() - t_pores, time.process_time() - cpu
    ranked = spread_problem(lengths) is None  # class I relaxes to the regular lattice
    if ranked:
        rank(lengths)
    stages["analysis"] = time.perf_counter() - t
    after["analysis"] = _peak_mb()
    comm = parallel.world()
    peaks = [_peak_mb()] if comm is None else comm.allgather(_peak_mb())
    record = {
        "class": kind,
        "law": law,
        "n_target": n,
        "n_nodes": net.n_nodes,
        "n_edges": net.n_edges,
        "ranks": parallel.size(),
        "ftol": ftol,
        "per_bond": per_bond,
        "stages": stages,
        "total": sum(stages.values()),
        "python": sum(stages[s] for s in PYTHON_STAGES),
        "peak_mb": float(sum(peaks)),
        "peak_mb_ranks": peaks,
        "peak_mb_rank0_after": after,
        "iterations": relaxed.iterations,
        "attempts": [a["min_style"] + " " + a["stop_reason"] for a in relaxed.options["attempts"]],
        "line": line,
        "start": args.start,
        "shear_iterations": sheared.iterations,
        "converged": bool(relaxed.converged and sheared.converged),
        "force_norm": relaxed.force_norm,
        "n_pores": len(pores),
        "ranked": ranked,
        "pores_seconds": pores_wall,
        "pores_cpu_seconds": pores_cpu,
        "load_average": os.getloadavg()[0],
        "error": None,
        "reference_seconds": None,
    }
    if net.n_nodes <= args.reference_max:
        t = time.perf_counter()
        exact = lmpnet.relax(net, law, "reference", ftol=1e-11, strict=False)
        record["reference_seconds"] = time.perf_counter() - t
        record["error"] = float(np.linalg.norm(relaxed.positions - exact.positions, axis=1).max())
        record["peak_mb_with_reference"] = parallel.on_root(_peak_mb)
    return record


def spawn(kind, law, n, ranks, args) -> dict:
    """Run one case in a fresh process (under mpiexec for ranks > 1); its record."""
    from lmpnet.engines.lammps import library

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "case.json"
        command = [
            sys.executable,
            __file__,
            "--case",
            kind,
            law,
            str(n),
            "--case-out",
            str(out),
            "--ftol",
            str(args.ftol),
            "--reference-max",
            str(args.reference_max),
            "--line",
            args.line,
            "--start",
            args.start,
            "--timeout",
            str(args.timeout),
        ]
        if args.per_bond:
            command.append("--per-bond")
        if ranks > 1:
            command = [*library.mpiexec_command(ranks), *command]
        t = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True)
        wall = time.perf_counter() - t
        if done.returncode != 0:
            return {
                "class": kind,
                "law": law,
                "n_target": n,
                "ranks": ranks,
                "failed": done.stderr[-2000:],
                "process_wall": wall,
            }
        record = json.loads(out.read_text())
        record["process_wall"] = wall
        return record


def _exponent(records, key) -> float:
    """Least-squares slope of log(time) against log(N) over the sizes >= 1e4."""
    points = [(r["n_nodes"], key(r)) for r in records if r["n_nodes"] >= 5_000 and key(r) > 0]
    if len(points) < 2:
        return float("nan")
    n, y = np.log(np.array(points)).T
    return float(np.polyfit(n, y, 1)[0])


def _stage(r: dict, stage: str) -> float:
    """A record's seconds in ``stage``; 0 for a stage it predates (``session set-up``)."""
    return r["stages"].get(stage, 0.0)


def _case(r: dict) -> tuple:
    """(class, law, start, ranks): the series a record belongs to."""
    return (r["class"], r["law"], r.get("start", "harmonic"), r["ranks"])


def report(records: list[dict], meta: dict, out: Path) -> None:
    latest = {}  # a case measured again (--append) replaces its earlier record
    for r in records:
        latest[(*_case(r), r["n_target"])] = r
    records = list(latest.values())
    ok = [r for r in records if "failed" not in r]
    rows = []
    for r in ok:
        s = r["stages"]
        rows.append(
            [
                *_case(r),
                r["n_nodes"],
                r["n_edges"],
                *(fmt(s.get(k), ".3g") for k in STAGES),
                fmt(r["total"], ".3g"),
                f"{100 * r['python'] / r['total']:.1f}",
                f"{r['peak_mb']:.0f}",
                fmt(r.get("pores_seconds"), ".3g"),
                fmt(r.get("pores_cpu_seconds"), ".3g"),
                fmt(r.get("load_average"), ".1f"),
                fmt(r.get("peak_mb_rank0_after", {}).get("relax"), ".0f"),
                r["iterations"],
                fmt(r["error"], ".1e"),
                "yes" if r["converged"] else "no",
            ]
        )
    header = [
        "class",
        "law",
        "start",
        "ranks",
        "N",
        "E",
        *(f"{k} (s)" for k in STAGES),
        "total (s)",
        "Python %",
        "peak MB",
        "pores (s)",
        "pores CPU (s)",
        "load",
        "peak MB after relax (rank 0)",
        "iterations",
        "max error",
        "converged",
    ]
    groups = sorted({_case(r) for r in ok})
    fits = []
    for g in groups:
        sub = sorted((r for r in ok if _case(r) == g), key=lambda r: r["n_nodes"])
        fits.append(
            [
                *g,
                *(
                    fmt(_exponent(sub, lambda r, k=k: r["stages"].get(k, 0.0)), ".2f")
                    for k in STAGES
                ),
                fmt(_exponent(sub, lambda r: r["total"]), ".2f"),
                fmt(_exponent(sub, lambda r: r["peak_mb"]), ".2f"),
            ]
        )
    ratio_rows = []
    for r in ok:
        if r["ranks"] == 1:
            twin = [
                q
                for q in ok
                if q["ranks"] == 2
                and (*_case(q)[:3], q["n_nodes"]) == (*_case(r)[:3], r["n_nodes"])
            ]
            if twin:
                q = twin[0]
                ratio_rows.append(
                    [
                        *_case(r)[:3],
                        r["n_nodes"],
                        fmt(r["stages"]["minimize"], ".3g"),
                        fmt(q["stages"]["minimize"], ".3g"),
                        fmt(r["stages"]["minimize"] / q["stages"]["minimize"], ".2f"),
                        fmt(r["total"], ".3g"),
                        fmt(q["total"], ".3g"),
                        fmt(r["total"] / q["total"], ".2f"),
                    ]
                )
    failed = [r for r in records if "failed" in r]
    text = [
        "# Scaling: time and memory per stage against N",
        "",
        f"{meta['machine']}. Run {meta['date']}, {meta['wall']:.0f} s in all. LAMMPS cg, "
        f"ftol {meta['ftol']:g}, line {meta.get('line')}, start {meta.get('start')}, "
        f"per_bond {meta['per_bond']}; seed 1; one realization per case, "
        "each in a fresh process. Times are wall seconds on rank 0; peak MB is the sum of the "
        "ranks' peak resident memory before the reference check; max error is the largest node "
        "displacement from the reference engine (l_tri units).",
        "",
        markdown_table(header, rows, "llllrr" + "r" * (len(header) - 6)),
        "",
        "## Growth exponents (slope of log time against log N, sizes >= 5e3)",
        "",
        markdown_table(
            ["class", "law", "start", "ranks", *STAGES, "total", "peak MB"],
            fits,
            "llll" + "r" * (len(STAGES) + 2),
        ),
    ]
    if ratio_rows:
        text += [
            "",
            "## 1 rank against 2 ranks (mpiexec -n 2, the Python driver)",
            "",
            markdown_table(
                [
                    "class",
                    "law",
                    "start",
                    "N",
                    "minimize 1 rank",
                    "minimize 2 ranks",
                    "ratio",
                    "total 1 rank",
                    "total 2 ranks",
                    "ratio",
                ],
                ratio_rows,
                "llllrrrrrr",
            ),
        ]
    if failed:
        text += ["", "## Failed cases", ""]
        text += [
            f"- {r['class']} {r['law']} N~{r['n_target']} ranks {r['ranks']}: "
            f"`{r['failed'].strip().splitlines()[-1] if r['failed'].strip() else '?'}`"
            for r in failed
        ]
    out.mkdir(parents=True, exist_ok=True)
    (out / "scaling.md").write_text("\n".join(text) + "\n")
    plot(ok, out / "scaling.png")


def plot(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(12, 4.8))
    cases = sorted({_case(r) for r in records})
    target = [c for c in cases if c[:3] == ("II", "harmonic", "harmonic")] or cases[:1]
    for case in target:
        sub = sorted((r for r in records if _case(r) == case), key=lambda r: r["n_nodes"])
        n = [r["n_nodes"] for r in sub]
        for stage in STAGES:
            have = [r for r in sub if stage in r["stages"]]  # older records lack new stages
            if not have:
                continue
            ax_t.loglog(
                [r["n_nodes"] for r in have],
                [max(r["stages"][stage], 1e-4) for r in have],
                "o-" if case[3] == 1 else "s--",
                ms=3,
                label=f"{stage} ({case[3]} rank{'s' * (case[3] > 1)})",
            )
        ax_t.loglog(
            n,
            [r["total"] for r in sub],
            "k-" if case[3] == 1 else "k--",
            lw=2,
            label=f"total ({case[3]} rank{'s' * (case[3] > 1)})",
        )
    ax_t.axhline(300, color="r", lw=0.8, ls=":")
    ax_t.set(
        xlabel="nodes N",
        ylabel="wall seconds",
        title="class II, harmonic, start=harmonic: time per stage (5 min dotted)",
    )
    ax_t.legend(fontsize=6, ncol=2)
    for case in cases:
        sub = sorted((r for r in records if _case(r) == case), key=lambda r: r["n_nodes"])
        if len(sub) < 2:
            continue
        ax_m.loglog(
            [r["n_nodes"] for r in sub],
            [r["peak_mb"] for r in sub],
            "o-",
            ms=3,
            label=f"{case[0]} {case[1]}, start {case[2]}, {case[3]} rank(s)",
        )
    ax_m.axhline(4096, color="r", lw=0.8, ls=":")
    ax_m.set(
        xlabel="nodes N",
        ylabel="peak resident MB (sum over ranks)",
        title="peak memory (4 GiB target dotted)",
    )
    ax_m.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--classes", nargs="+", default=["I", "II", "III", "IV"])
    parser.add_argument("--laws", nargs="+", default=["harmonic", "quartic"])
    parser.add_argument("--sizes", nargs="+", type=int, default=sorted(SIDES))
    parser.add_argument("--ranks", nargs="+", type=int, default=[1])
    parser.add_argument("--ftol", type=float, default=1e-7)
    parser.add_argument("--per-bond", action="store_true")
    parser.add_argument("--line", default="quadratic", help="LAMMPS min_modify line search")
    parser.add_argument("--start", default="harmonic", choices=("positions", "harmonic"))
    parser.add_argument("--timeout", type=float, default=600.0, help="LAMMPS seconds per relax")
    parser.add_argument("--max-quartic", type=int, default=100_000, help="largest quartic N")
    parser.add_argument("--reference-max", type=int, default=1_100_000)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument(
        "--append", action="store_true", help="keep scaling.json's cases; re-measured ones replace"
    )
    _common.add_output_arguments(parser)
    parser.add_argument("--case", nargs=3, metavar=("CLASS", "LAW", "N"), help=argparse.SUPPRESS)
    parser.add_argument("--case-out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    if args.case:
        from lmpnet.engines.lammps import parallel

        kind, law, n = args.case
        record = run_case(kind, law, int(n), args)
        if parallel.rank() == 0:
            args.case_out.write_text(json.dumps(record, default=float))
        return
    out = _common.output_folder(args)
    if args.from_json:
        data = json.loads(args.from_json.read_text())
        report(data["records"], data["meta"], out)
        return
    sizes = [1_000, 10_000] if args.quick else args.sizes
    meta = {
        "machine": machine(),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "ftol": args.ftol,
        "per_bond": args.per_bond,
        "start": args.start,
        "line": args.line,
        "timeout": args.timeout,
    }
    t0 = time.perf_counter()
    records = []
    path = out / "scaling.json"
    if args.append and path.exists():  # add cases (e.g. 2 ranks) to an earlier run's table
        earlier = json.loads(path.read_text())
        records, meta["wall_before"] = earlier["records"], earlier["meta"]["wall"]
    for n in sizes:  # every case of one size before the next, so an interrupted run has a table
        for kind in args.classes:
            for law in args.laws:
                if law == "quartic" and n > args.max_quartic:
                    continue
                for ranks in args.ranks:
                    record = spawn(kind, law, n, ranks, args)
                    records.append(record)
                    total = record.get("total")
                    print(
                        f"{kind} {law} N~{n} ranks {ranks}: "
                        + (
                            "FAILED"
                            if total is None
                            else f"{total:.1f} s, "
                            f"{record['peak_mb']:.0f} MB, error {record['error']}"
                        ),
                        flush=True,
                    )
                    meta["wall"] = time.perf_counter() - t0 + meta.get("wall_before", 0.0)
                    save_json(path, {"meta": meta, "records": records})
                    report(records, meta, out)
    print(f"wrote {out / 'scaling.md'}")


if __name__ == "__main__":
    main()
