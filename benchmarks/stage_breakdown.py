# ruff: noqa: E402  (imports follow the one-thread environment set-up)
"""Where the time of one realization goes: generate, relax (by stage), shear, analysis.

Class II networks (seed 1) of the paper's size (50 x 58 = 2900 nodes) and a larger one
(160 x 160 = 25600 nodes), both laws, the LAMMPS engine with its defaults (cg, ftol 1e-10,
harmonic/class2 bonds, one session per network). Class II, not class I: with zero rest lengths
and one stiffness, class I relaxes to the lattice (every length equal: nothing to rank).
Stages, each the median of ``--repeats`` runs (wall clock):

- ``generate``: ``lmpnet.make_network``;
- ``write``: the data file and deck (``Relaxed.timings["write"]``, the session's set-up);
- ``LAMMPS set-up + output``: ``timings["lammps"]`` minus the minimization loop, i.e. the
  instance, ``read_data`` (its own ``read_data CPU`` line is shown too), ``init`` and the
  per-bond computes read back after the minimization;
- ``minimize``: LAMMPS's own ``Loop time of ...`` lines of the log (the ``minimize`` loop).
  Cross-check: a ``maxiter=1`` run measures set-up +
  one iteration + output directly; its ``lammps`` time is in the table;
- ``parse``: the positions, per-bond rows and log read back (``timings["parse"]``);
- ``check``: what ``lmpnet.relax`` does after the engine returns (springs.py forces at the
  returned positions for the residual, bond vectors, the ``Relaxed``): the call's wall time minus
  ``timings["total"]``;
- ``shear``: ``lmpnet.shear.shear_modulus`` of the relaxed state (two sheared relaxations and
  their stresses; a session of its own, so it pays one set-up);
- ``pores``: ``lmpnet.analysis.pore_areas`` (shapely faces);
- ``ranking``: ``lmpnet.analysis.rank`` of the bond lengths and of the pore areas.

Timed alongside, for comparison: the same relaxation with ``per_bond=False`` (no per-bond
computes and local dump; the bond forces then come from springs.py), and the reference engine's
relaxation of the same network. The ``maxiter=1`` run is made with ``recover=False`` (one
LAMMPS run); everything else uses lmpnet's defaults (``recover=True``, ``per_bond=True``).
Writes ``results/stage_breakdown.md``, ``.json`` and ``.png``; ``--quick`` (~20 s) writes into
``results/quick/``.

    python benchmarks/stage_breakdown.py          # ~2 minutes on one core
    python benchmarks/stage_breakdown.py --quick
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
import time

import _common
from _common import fmt, loop_time, markdown_table, median, read_data_time, save_json
from _common import timed as _timed

import lmpnet
from lmpnet.analysis import bond_lengths, pore_areas, rank
from lmpnet.shear import shear_modulus

SEED = 1
FTOL = 1e-10
SIZES = {"full": ((50, 58), (160, 160)), "quick": ((20, 22), (50, 58))}
STAGES = (
    "generate",
    "write",
    "LAMMPS set-up + output",
    "minimize",
    "parse",
    "check",
    "shear",
    "pores",
    "ranking",
)
COLORS = dict(
    zip(
        STAGES,
        ("#8c564b", "#9467bd", "#ff7f0e", "#1f77b4", "#e377c2", "#7f7f7f", "#2ca02c", "#bcbd22",
         "#17becf"),
        strict=True,
    )
)  # fmt: skip


def timed(function, *args, **kwargs):
    out, wall, _ = _timed(function, *args, **kwargs)
    return out, wall


def one_round(nx: int, ny: int, law: str) -> dict:
    """Every stage once, in the order of a realization."""
    net, t_gen = timed(lmpnet.make_network, "II", seed=SEED, nx=nx, ny=ny)
    relaxed, t_relax, c_relax = _timed(lmpnet.relax, net, law, ftol=FTOL, strict=False)
    tim = relaxed.timings
    loop = loop_time(relaxed.log)
    first, _ = timed(lmpnet.relax, net, law, ftol=FTOL, strict=False, maxiter=1, recover=False)
    lean, t_lean = timed(lmpnet.relax, net, law, ftol=FTOL, strict=False, per_bond=False)
    modulus, t_shear = timed(shear_modulus, relaxed, ftol=FTOL, strict=False)
    pores, t_pores = timed(pore_areas, relaxed)
    _, t_rank = timed(lambda: (rank(bond_lengths(relaxed)), rank(pores)))
    _, t_ref = timed(lmpnet.relax, net, law, "reference", ftol=FTOL, strict=False)
    return {
        "n_nodes": net.n_nodes,
        "n_edges": net.n_edges,
        "stages": {
            "generate": t_gen,
            "write": tim["write"],
            "LAMMPS set-up + output": tim["lammps"] - loop,
            "minimize": loop,
            "parse": tim["parse"],
            "check": t_relax - tim["total"],
            "shear": t_shear,
            "pores": t_pores,
            "ranking": t_rank,
        },
        "relax_wall": t_relax,
        "relax_cpu": c_relax,
        "read_data": read_data_time(relaxed.log),
        "maxiter1_lammps": first.timings["lammps"],
        "maxiter1_loop": loop_time(first.log),
        "lean_relax": t_lean,
        "lean_parse": lean.timings["parse"],
        "lean_lammps": lean.timings["lammps"] - loop_time(lean.log),
        "attempts": len(relaxed.options.get("attempts", ())),
        "reference": t_ref,
        "iterations": relaxed.iterations,
        "shear_iterations": [s.iterations for s in modulus.sheared],
        "converged": relaxed.converged and all(s.converged for s in modulus.sheared),
        "force_norm": relaxed.force_norm,
        "n_pores": len(pores),
    }


def measure(sizes, repeats: int) -> list[dict]:
    out = []
    for nx, ny in sizes:
        for law in ("harmonic", "quartic"):
            rounds = []
            for _ in range(repeats):
                rounds.append(one_round(nx, ny, law))
                print(f"  {nx} x {ny} {law}: round {len(rounds)}/{repeats}", flush=True)
            med = {
                key: median(r[key] for r in rounds)
                for key in ("relax_wall", "relax_cpu", "read_data", "maxiter1_lammps",
                            "maxiter1_loop", "reference", "lean_relax", "lean_parse",
                            "lean_lammps")
            }  # fmt: skip
            med["stages"] = {s: median(r["stages"][s] for r in rounds) for s in STAGES}
            med["stage_runs"] = {s: [r["stages"][s] for r in rounds] for s in STAGES}
            first = rounds[0]
            out.append(
                {
                    "nx": nx,
                    "ny": ny,
                    "law": law,
                    **{k: first[k] for k in ("n_nodes", "n_edges", "iterations", "attempts",
                                             "shear_iterations", "force_norm", "n_pores")},
                    "converged": all(r["converged"] for r in rounds),
                    **med,
                }
            )  # fmt: skip
    return out


def write_markdown(path: Path, rows: list[dict], meta: dict) -> None:
    header = ["stage", *(f"{r['n_nodes']} nodes, {r['law']}" for r in rows)]
    body = []
    for stage in STAGES:
        cells = [stage]
        for r in rows:
            total = sum(r["stages"].values())
            cells.append(f"{r['stages'][stage]:.3f} ({100 * r['stages'][stage] / total:.0f} %)")
        body.append(cells)
    body.append(["**total**", *(f"**{sum(r['stages'].values()):.3f}**" for r in rows)])
    extra = [
        ("relax: whole call, wall (CPU)", lambda r: f"{r['relax_wall']:.3f} "
                                                     f"({r['relax_cpu']:.3f})"),
        ("of which read_data (LAMMPS's CPU line)", lambda r: fmt(r["read_data"], ".3f")),
        ("maxiter=1 run: lammps (its loop)", lambda r: f"{r['maxiter1_lammps']:.3f} "
                                                        f"({r['maxiter1_loop']:.4f})"),
        ("minimize iterations (sheared)", lambda r: f"{r['iterations']} ("
                                                     + ", ".join(map(str, r["shear_iterations"]))
                                                     + ")"),
        ("relax with per_bond=False: whole call (set-up + output, parse)",
         lambda r: f"{r['lean_relax']:.3f} ({r['lean_lammps']:.3f}, {r['lean_parse']:.3f})"),
        ("reference engine relax, for comparison", lambda r: f"{r['reference']:.3f}"),
        ("LAMMPS attempts (recovery)", lambda r: str(r["attempts"])),
        ("springs, pores", lambda r: f"{r['n_edges']}, {r['n_pores']}"),
        ("converged (relax and sheared)", lambda r: "yes" if r["converged"] else "**no**"),
    ]  # fmt: skip
    body += [[name, *(f(r) for r in rows)] for name, f in extra]
    text = [
        "# Per-stage time of one realization",
        "",
        f"Written by `benchmarks/stage_breakdown.py{' --quick' if meta['quick'] else ''}` on "
        f"{meta['date']} ({meta['machine']}; load average at the end {meta['load_end']:.2f}). "
        f"Class II, seed {SEED}, LAMMPS defaults (cg, ftol {FTOL:g}, harmonic / class2 bonds); "
        f"seconds of wall time, median of {meta['repeats']} runs (percent of the column's total). "
        f"The whole run took {meta['seconds']:.0f} s. " + _common.calibration_text(meta),
        "",
        "*LAMMPS set-up + output* is `timings['lammps']` minus LAMMPS's `Loop time` (the "
        "minimization loop, *minimize*): the session's instance, `read_data` and `init`, and the "
        "per-bond computes read back after the minimization. The `maxiter=1` row cross-checks "
        "it: its "
        "`lammps` time is set-up + one iteration + output. *check*: `lmpnet.relax` after the "
        "engine returned (residual from springs.py, bond vectors, building the result).",
        "",
        markdown_table(header, body, "l" + "r" * len(rows)),
        "",
    ]
    path.write_text("\n".join(text))


def plot(path: Path, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({r["n_nodes"] for r in rows})
    fig, axes = plt.subplots(1, len(sizes), figsize=(7 * len(sizes), 3.4), squeeze=False)
    for ax, n in zip(axes[0], sizes, strict=True):
        group = [r for r in rows if r["n_nodes"] == n]
        for y, r in enumerate(group):
            left = 0.0
            total = sum(r["stages"].values())
            for stage in STAGES:
                w = r["stages"][stage]
                ax.barh(y, w, left=left, color=COLORS[stage], edgecolor="white",
                        label=stage if y == 0 else None)  # fmt: skip
                if w > 0.06 * total:
                    ax.text(left + w / 2, y, f"{w:.2f}", ha="center", va="center", fontsize=7)
                left += w
            ax.text(left, y, f" {total:.2f} s", va="center", fontsize=8)
        ax.set_yticks(range(len(group)), [r["law"] for r in group])
        ax.set_xlim(0, 1.15 * max(sum(r["stages"].values()) for r in group))
        ax.set_xlabel("wall time (s), median")
        ax.set_title(f"class II, {n} nodes, {group[0]['n_edges']} springs", fontsize=10)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(STAGES), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="small networks, one run (~20 s)")
    p.add_argument("--repeats", type=int, default=None, help="runs per stage (default 3)")
    _common.add_output_arguments(p)
    args = p.parse_args(argv)
    out = _common.output_folder(args)
    if args.from_json:
        data = json.loads(args.from_json.read_text())
        rows, meta = data["rows"], data["meta"]
    else:
        repeats = args.repeats or (1 if args.quick else 3)
        meta = {
            "quick": args.quick,
            "repeats": repeats,
            "machine": _common.machine(),
            "date": time.strftime("%Y-%m-%d %H:%M"),
        }
        meta["calibration_start"] = _common.calibrate()
        t0 = time.perf_counter()
        rows = measure(SIZES["quick" if args.quick else "full"], repeats)
        meta["seconds"] = time.perf_counter() - t0
        meta["load_end"] = _common.load_average()
        meta["calibration_end"] = _common.calibrate()
        save_json(out / "stage_breakdown.json", {"meta": meta, "rows": rows})
    write_markdown(out / "stage_breakdown.md", rows, meta)
    plot(out / "stage_breakdown.png", rows)
    print(f"wrote {out / 'stage_breakdown.md'} and .png ({meta['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
