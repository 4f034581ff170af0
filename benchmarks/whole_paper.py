"""The whole paper, timed: every figure and table script of ``examples/`` at its defaults.

Each script runs in a process of its own (``python examples/NAME.py --out DIR``, its defaults:
10 realizations, the paper's sizes, every local core), one after the other; its wall time and the
CPU time of it and its workers (``resource.getrusage(RUSAGE_CHILDREN)``) are recorded, and the
load average before and after. The scripts share their relaxations through :mod:`lmpnet.cache`
(``LMPNET_RELAX_CACHE`` set to a folder that is empty when the run starts and deleted after it:
a network relaxed by one script with the same law and options is not relaxed again by the
next, and every relaxation the paper needs is computed once within the time measured);
``--no-cache`` runs every script on its own. The paper's stages are the groups below; the
totals per group and overall go to ``results/whole_paper.{md,json}`` and a bar chart of every
script's wall time to ``results/whole_paper.png``.

Usage::

    python benchmarks/whole_paper.py                 # the paper (figures and appendix)
    python benchmarks/whole_paper.py --extra         # and the other figure scripts
    python benchmarks/whole_paper.py --quick         # every script with --quick (a smoke run)
    python benchmarks/whole_paper.py --only fig6_shear_modulus failure_shear
    python benchmarks/whole_paper.py --no-cache      # no relaxation shared between scripts
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
RESULTS = Path(__file__).resolve().parent / "results"

STAGES = {
    "figures": (
        "fig1_initial_networks", "fig2_relaxed_networks", "fig3_length_histograms",
        "fig4_qq_lengths", "fig5_laws_per_class", "fig6_shear_modulus", "fig7_pore_sizes",
        "fig8_pore_qq",
    ),
    "appendix": (
        "appendix_stretch_qq", "appendix_degrees", "appendix_linear_vs_nonlinear",
        "appendix_class4_laws", "appendix_table",
    ),
}  # fmt: skip
"""The paper's figure and table scripts, by stage."""
EXTRA = {
    "beyond the paper": (
        "failure_shear", "bending_stiffness", "rigidity_threshold", "periodic_vs_fixed",
        "three_d_classes",
    ),
}  # fmt: skip


def run_script(name: str, out: Path, quick: bool, cache: Path | None = None) -> dict:
    """Run ``examples/NAME.py`` once (sharing relaxations through ``cache`` if given); its wall
    and CPU seconds and return code."""
    command = [sys.executable, str(EXAMPLES / f"{name}.py"), "--out", str(out)]
    if quick:
        command.append("--quick")
    env = {k: v for k, v in os.environ.items() if k != "LMPNET_RELAX_CACHE"}
    if cache is not None:
        env["LMPNET_RELAX_CACHE"] = str(cache)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    record = {"script": name, "wall": wall, "cpu": cpu, "returncode": done.returncode}
    if done.returncode:
        record["error"] = (done.stderr or done.stdout)[-2000:]
    return record


def report(records: list[dict], stages: dict, load: dict, cache: bool = False) -> str:
    """The markdown summary: one row per script, then the stage totals."""
    by_name = {r["script"]: r for r in records}
    shared = ("relaxations shared between the scripts (lmpnet.cache, empty at the start)"
              if cache else "no relaxation shared between the scripts")  # fmt: skip
    lines = [
        "# The whole paper, timed (benchmarks/whole_paper.py)",
        "",
        f"Load average (1, 5, 15 min) before {load['start']}, after {load['end']}; "
        f"{os.cpu_count()} cores; {shared}.",
        "",
        "| stage | script | wall (s) | CPU (s) | ok |",
        "| --- | --- | ---: | ---: | --- |",
    ]
    totals = {}
    for stage, names in stages.items():
        ran = [by_name[n] for n in names if n in by_name]
        for r in ran:
            ok = "yes" if r["returncode"] == 0 else f"exit {r['returncode']}"
            lines.append(f"| {stage} | {r['script']} | {r['wall']:.1f} | {r['cpu']:.1f} | {ok} |")
        totals[stage] = (sum(r["wall"] for r in ran), sum(r["cpu"] for r in ran))
    lines += ["", "| stage | wall (s) | CPU (s) |", "| --- | ---: | ---: |"]
    for stage, (wall, cpu) in totals.items():
        lines.append(f"| {stage} | {wall:.1f} | {cpu:.1f} |")
    wall, cpu = (sum(t[i] for t in totals.values()) for i in (0, 1))
    lines.append(f"| **all** | **{wall:.1f}** | **{cpu:.1f}** |")
    return "\n".join(lines) + "\n"


def figure(records: list[dict], stages: dict, path: Path) -> None:
    """A horizontal bar per script (wall time), coloured by stage."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_name = {r["script"]: r for r in records}
    rows = [(stage, n) for stage, names in stages.items() for n in names if n in by_name]
    fig, ax = plt.subplots(figsize=(8, 0.3 * len(rows) + 1.2), layout="constrained")
    colours = dict(zip(stages, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))
    for i, (stage, name) in enumerate(rows):
        ax.barh(i, by_name[name]["wall"], color=colours[stage],
                label=stage if all(s != stage for s, _ in rows[:i]) else None)  # fmt: skip
    ax.set_yticks(range(len(rows)), [name for _, name in rows])
    ax.invert_yaxis()
    total = sum(by_name[n]["wall"] for _, n in rows)
    ax.set_xlabel(f"wall time (s); total {total:.0f} s")
    ax.legend(loc="lower right")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--extra", action="store_true", help="also the other figure scripts")
    parser.add_argument("--quick", action="store_true", help="every script with --quick")
    parser.add_argument("--only", nargs="+", default=None, help="these scripts only")
    parser.add_argument("--no-cache", action="store_true",
                        help="share no relaxation between the scripts")  # fmt: skip
    parser.add_argument("--out", type=Path, default=None, help="results folder")
    parser.add_argument("--figures", type=Path, default=None,
                        help="where the scripts write (default: a temporary folder)")  # fmt: skip
    args = parser.parse_args(argv)
    stages = {**STAGES, **(EXTRA if args.extra or args.only else {})}
    if args.only:
        stages = {s: tuple(n for n in names if n in args.only) for s, names in stages.items()}
    out = args.out or (RESULTS / "quick" if args.quick else RESULTS)
    out.mkdir(parents=True, exist_ok=True)
    figures = args.figures or Path(tempfile.mkdtemp(prefix="whole-paper-"))
    load = {"start": [round(v, 2) for v in os.getloadavg()]}
    records = []
    cache = None if args.no_cache else Path(tempfile.mkdtemp(prefix="whole-paper-cache-"))
    for names in stages.values():
        for name in names:
            records.append(run_script(name, figures, args.quick, cache))
            print(f"{name}: {records[-1]['wall']:.1f} s wall, {records[-1]['cpu']:.1f} s CPU"
                  + ("" if records[-1]["returncode"] == 0 else " FAILED"), flush=True)  # fmt: skip
    load["end"] = [round(v, 2) for v in os.getloadavg()]
    if cache is not None:
        shutil.rmtree(cache, ignore_errors=True)
    (out / "whole_paper.json").write_text(json.dumps(
        {"load": load, "quick": args.quick, "cache": cache is not None, "records": records},
        indent=1))  # fmt: skip
    text = report(records, stages, load, cache is not None)
    (out / "whole_paper.md").write_text(text)
    figure(records, stages, out / "whole_paper.png")
    print(text)


if __name__ == "__main__":
    main()
