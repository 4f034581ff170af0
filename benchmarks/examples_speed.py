"""An example script's speed under two checkouts of lmpnet, side by side (interleaved).

Each repeat runs ``python examples/NAME.py --out DIR`` (the script at its defaults) under
checkout A, then under checkout B (A, B, A, B, ...), each a subprocess with the checkout's own
interpreter (``CHECKOUT/.venv/bin/python``) and working directory, so that both see the same
load. A run's wall time is the parent's clock around the subprocess; its CPU time is that of the
child and its workers (``resource.getrusage(RUSAGE_CHILDREN)``, user + system, after the child
has been waited for). The load average is recorded before and after every run. Reported: the
medians over the repeats and the ratios A / B (> 1: B is faster).

Usage::

    python benchmarks/examples_speed.py --old /work/wt-old --new . failure_shear fig6_shear_modulus
    python benchmarks/examples_speed.py --old ../old --repeats 3 fig6_shear_modulus
    python benchmarks/examples_speed.py --old ../old failure_shear:1 fig6_shear_modulus:3

Results go to ``results/examples_speed.{json,md}`` (``--out`` for another folder).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def load() -> list[float]:
    """The 1, 5 and 15 minute load averages, rounded."""
    return [round(v, 2) for v in os.getloadavg()]


def run_once(checkout: Path, script: str, out: Path, extra: list[str]) -> dict:
    """One run of ``examples/SCRIPT.py`` under ``checkout``: wall and CPU seconds, return code."""
    python = checkout / ".venv" / "bin" / "python"
    command = [str(python), str(checkout / "examples" / f"{script}.py"), "--out", str(out), *extra]
    before, load_before = resource.getrusage(resource.RUSAGE_CHILDREN), load()
    t = time.perf_counter()
    done = subprocess.run(command, cwd=checkout, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    record = {"wall": wall, "cpu": cpu, "returncode": done.returncode,
              "load_before": load_before, "load_after": load()}  # fmt: skip
    if done.returncode:
        record["error"] = (done.stderr or done.stdout)[-2000:]
    return record


def compare(checkouts: dict[str, Path], script: str, repeats: int, extra: list[str]) -> dict:
    """``repeats`` interleaved runs of ``script`` under each checkout; their medians and ratio."""
    runs = {label: [] for label in checkouts}
    for repeat in range(repeats):
        for label, checkout in checkouts.items():
            with tempfile.TemporaryDirectory(prefix=f"speed-{label}-") as out:
                runs[label].append(run_once(checkout, script, Path(out), extra))
            r = runs[label][-1]
            print(f"{script} [{label}] repeat {repeat + 1}: {r['wall']:.1f} s wall, "
                  f"{r['cpu']:.1f} s CPU, load {r['load_before'][0]}"
                  + ("" if r["returncode"] == 0 else " FAILED"), flush=True)  # fmt: skip
    median = {
        label: {k: statistics.median(r[k] for r in rs) for k in ("wall", "cpu")}
        for label, rs in runs.items()
    }
    a, b = checkouts
    ratio = {k: median[a][k] / median[b][k] for k in ("wall", "cpu")}
    return {"script": script, "runs": runs, "median": median, "ratio": ratio}


def report(results: list[dict], checkouts: dict[str, Path], extra: list[str]) -> str:
    """The markdown table: medians per checkout and the ratios A / B."""
    a, b = checkouts
    loads = [r["load_before"][0] for res in results for rs in res["runs"].values() for r in rs]
    lines = [
        "# Example scripts, two checkouts side by side (benchmarks/examples_speed.py)",
        "",
        f"A = `{a}` ({checkouts[a]}), B = `{b}` ({checkouts[b]}); each script at its defaults"
        + (f" with `{' '.join(extra)}`" if extra else "")
        + f", runs interleaved A, B, A, B; {os.cpu_count()} cores; 1-minute load average "
        f"before the runs {min(loads)}-{max(loads)}. CPU: the script and its workers.",
        "",
        f"| script | repeats | {a} wall (s) | {b} wall (s) | wall {a}/{b} "
        f"| {a} CPU (s) | {b} CPU (s) | CPU {a}/{b} | ok |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for res in results:
        m, ratio = res["median"], res["ratio"]
        ok = all(r["returncode"] == 0 for rs in res["runs"].values() for r in rs)
        lines.append(
            f"| {res['script']} | {len(res['runs'][a])} | {m[a]['wall']:.1f} | {m[b]['wall']:.1f} "
            f"| **{ratio['wall']:.2f}** | {m[a]['cpu']:.1f} | {m[b]['cpu']:.1f} "
            f"| **{ratio['cpu']:.2f}** | {'yes' if ok else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scripts", nargs="+",
                        help="example scripts (without .py; NAME:N: N repeats)")  # fmt: skip
    parser.add_argument("--old", type=Path, required=True, help="checkout A (the before)")
    parser.add_argument("--new", type=Path, default=Path(__file__).resolve().parents[1],
                        help="checkout B (default: this one)")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=2, help="runs per checkout (default 2)")
    parser.add_argument("--processes", type=int, default=None, help="passed to every script")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    args = parser.parse_args(argv)
    checkouts = {"old": args.old.resolve(), "new": args.new.resolve()}
    extra = [] if args.processes is None else ["--processes", str(args.processes)]
    runs = [(s.partition(":")[0], int(s.partition(":")[2] or args.repeats)) for s in args.scripts]
    results = [compare(checkouts, name, repeats, extra) for name, repeats in runs]
    args.out.mkdir(parents=True, exist_ok=True)
    record = {"checkouts": {k: str(v) for k, v in checkouts.items()}, "extra": extra,
              "cores": os.cpu_count(), "results": results}  # fmt: skip
    (args.out / "examples_speed.json").write_text(json.dumps(record, indent=1) + "\n")
    text = report(results, checkouts, extra)
    (args.out / "examples_speed.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
