"""Helpers shared by the benchmark scripts: clocks, medians, LAMMPS log times, Pareto fronts.

Benchmarks measure; they never assert. Every run is timed twice, by the wall clock
(``time.perf_counter``) and by this process's CPU time (``time.process_time``; LAMMPS runs
inside the process), one process on one core; every reported time is the median of the repeats.
"""

from __future__ import annotations

import json
import math
import os
import re
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np

ONE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 by the scripts before numpy is imported: one process on one core."""

RESULTS = Path(__file__).resolve().parent / "results"

LOOP_TIME = re.compile(r"^Loop time of (\S+) on", re.M)
READ_DATA_CPU = re.compile(r"^\s*read_data CPU = (\S+) seconds", re.M)


def timed(function: Callable, *args, **kwargs):
    """``(result, wall seconds, CPU seconds)`` of one call, RuntimeWarnings silenced.

    Unconverged runs are recorded by the benchmarks (``strict=False``), not warned about. The
    CPU time (``time.process_time``, this process only; LAMMPS runs inside it) is what the wall
    time would be on an idle core: on a shared machine the wall time also counts the time the
    process waited for a core.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        c0, t0 = time.process_time(), time.perf_counter()
        out = function(*args, **kwargs)
        return out, time.perf_counter() - t0, time.process_time() - c0


def median(values: Iterable[float]) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.median(values)) if values else float("nan")


def loop_time(log: str | None) -> float:
    """Seconds LAMMPS spent in its run/minimize loops, from the ``Loop time of ...`` lines.

    lmpnet's relax deck has one ``minimize`` and one ``run 0`` (whose loop time is ~1e-6 s):
    the sum is the minimization proper, without set-up (instance, ``read_data``, special bonds,
    ``init``) and without the ``write_dump`` output.
    """
    return float(sum(float(m) for m in LOOP_TIME.findall(log or ""))) if log else float("nan")


def read_data_time(log: str | None) -> float:
    """``read_data CPU = ... seconds`` of a LAMMPS log (NaN if absent)."""
    found = READ_DATA_CPU.findall(log or "")
    return float(sum(float(m) for m in found)) if found else float("nan")


def pareto(times: Sequence[float], errors: Sequence[float], usable: Sequence[bool]) -> np.ndarray:
    """Indices of the non-dominated ``usable`` points, by increasing time.

    A point is dominated when another usable point is at most as slow and at most as wrong,
    and strictly better in one of the two.
    """
    t = np.asarray(times, dtype=float)
    e = np.asarray(errors, dtype=float)
    ok = np.asarray(usable, dtype=bool) & np.isfinite(t) & np.isfinite(e)
    front = []
    for i in np.flatnonzero(ok):
        others = ok.copy()
        others[i] = False
        dominated = others & (t <= t[i]) & (e <= e[i]) & ((t < t[i]) | (e < e[i]))
        if not dominated.any():
            front.append(i)
    return np.array(sorted(front, key=lambda i: (t[i], e[i])), dtype=int)


def fmt(value, spec: str = ".2e", missing: str = "—") -> str:
    """A table cell: ``missing`` for None/NaN, ``0`` for an exact zero."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return missing
    if value == 0:
        return "0"
    return format(value, spec)


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]], align: str = "") -> str:
    """A markdown table; ``align`` gives one of ``l``/``r`` per column (default: left)."""
    align = align or "l" * len(header)
    rule = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def add_output_arguments(parser) -> None:
    """``--out`` and ``--from-json``, the options every benchmark script shares."""
    parser.add_argument("--out", type=Path, default=None, help="output folder (default results/)")
    parser.add_argument("--from-json", type=Path, default=None, help="re-write md/png from a json")


def output_folder(args) -> Path:
    """``--out``, else ``results/`` (``results/quick/`` with ``--quick``); made if missing."""
    out = args.out or (RESULTS / "quick" if args.quick else RESULTS)
    out.mkdir(parents=True, exist_ok=True)
    return out


def save_json(path: Path, data) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, default=_json_default))


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def calibrate(repeats: int = 5) -> dict:
    """A fixed workload, timed at the start and end of a run, to compare machines and loads.

    ``lmpnet.relax`` of the class I network (seed 1, 2900 nodes), harmonic law, LAMMPS cg,
    ftol 1e-10, one LAMMPS run: the median of ``repeats`` (wall and CPU seconds). Wall time on a
    shared (virtual) machine and even CPU time (steal) vary with the load; scale by this.
    """
    import lmpnet

    net = lmpnet.make_network("I", seed=1)
    runs = [timed(lmpnet.relax, net, "harmonic", ftol=1e-10, recover=False) for _ in range(repeats)]
    return {
        "wall": median(r[1] for r in runs),
        "cpu": median(r[2] for r in runs),
        "load": load_average(),
    }


def calibration_text(meta: dict) -> str:
    start, end = meta.get("calibration_start"), meta.get("calibration_end")
    if not start or not end:
        return ""
    return (
        "Calibration (class I harmonic, LAMMPS cg, ftol 1e-10, one relax, median of 5): "
        f"{start['wall']:.3f} s wall / {start['cpu']:.3f} s CPU at the start, "
        f"{end['wall']:.3f} s / {end['cpu']:.3f} s at the end."
    )


def pin_to_one_core() -> int | None:
    """Bind this process to one CPU (the highest it may use) and return it; None if unsupported.

    Threads and processes started afterwards inherit the binding, so no library (XLA's thread
    pool, a solver's OpenMP or BLAS threads) can run on two cores at once: the wall time of a
    multi-threaded peer then compares fairly with one-threaded LAMMPS. Call it before the
    libraries start their threads. The CPU time is unaffected.
    """
    if not hasattr(os, "sched_setaffinity"):
        return None
    cpu = max(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return cpu


def load_average() -> float:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def machine() -> str:
    """One line about where the numbers were measured."""
    import platform

    import lammps

    load = load_average()
    return (
        f"{platform.node()}: {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores (1 used), load average at start {load:.2f}; "
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"LAMMPS Python module {getattr(lammps, '__version__', '?')}"
    )
