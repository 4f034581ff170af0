"""Where the resident memory of one relaxation goes, stage by stage.

Runs ``lmpnet.relax(lmpnet.make_network(KIND, seed=1, nx=n, ny=n), law, start=...)`` once in
this process and attributes the process's memory to the stages of the call. Stages are marked
by wrapping lmpnet's own functions (the code measured is unchanged):

- ``generate``: ``make_network``; ``springs``: ``Springs.of``;
- ``start: assemble + solve`` / ``start: LU factor``: ``reference.harmonic_solution`` and the
  sparse LU inside it (``reference._factor``; scipy's SuperLU);
- ``bond types``, ``write data file``: ``relax_deck.bond_types``, ``relax_deck.write_data``;
- ``LAMMPS instance``: the session's ``lammps`` object (the library loaded on first use);
- ``LAMMPS set-up (read_data)`` / ``LAMMPS minimize``: the session's ``commands_string`` of the
  set-up deck and of each ``minimize`` block; ``gather positions``, ``per-bond rows``;
- ``result``: ``relaxation._relaxed`` (springs.py's residual and the ``Relaxed``);
- everything else inside ``relax`` is ``relax (other)``.

Per stage (innermost stage wins): the resident memory at its entry and exit (``VmRSS``), the
largest resident memory sampled during it (a thread reading ``/proc/self/status`` every
``--interval`` s) and how much it raised the process's high-water mark (``VmHWM`` at exit minus
at entry, less what its inner stages raised it: exact, no sampling; the raises add up to the
peak, and the stages with the large ones are where the peak is made).
With ``--tracemalloc`` also the Python-side (tracemalloc: Python objects and numpy's buffers,
not LAMMPS's or SuperLU's C allocations) peak and net change per stage, and the largest blocks
still live after the relax.

``--drop-lu`` empties the reference engine's LU cache (``reference._LU``) as soon as the
harmonic start returns: what the relax's peak would be if the cache did not keep the factor
alive through LAMMPS (results unchanged: the factor is only reused by later sheared solves).

    python benchmarks/relax_memory.py --nodes 1000            # class II, 1e6 nodes (~4 GB)
    python benchmarks/relax_memory.py --nodes 316 --drop-lu   # 1e5, without the cached LU
    python benchmarks/relax_memory.py --nodes 1000 --ftol 1e-7 --no-per-bond   # scaling.py's
    python benchmarks/relax_memory.py --nodes 1000 --json results/relax_memory.json

Prints one table (MB); ``--json`` appends the record to a JSON list.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import os
import sys
import threading
import time
import tracemalloc
from pathlib import Path

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

MB = 2**20


def status_kb() -> dict[str, int]:
    """``VmRSS`` and ``VmHWM`` of this process, kB."""
    out = {}
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                key, value = line.split(":")
                out[key] = int(value.split()[0])
    return out


class Stages:
    """A stack of stage names, a sampling thread and the per-stage records."""

    def __init__(self, interval: float, python: bool) -> None:
        self.stack: list[str] = ["outside"]
        self.child_raise: list[int] = [0]  # per open stage, the high-water raises of its inner ones
        self.records: dict[str, dict] = {}
        self.order: list[str] = []
        self.interval, self.python = interval, python
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._sample, daemon=True)

    def _record(self, name: str) -> dict:
        if name not in self.records:
            self.order.append(name)
            self.records[name] = {"calls": 0, "max_rss": 0, "hwm_raise": 0, "entry_rss": None,
                                  "exit_rss": None, "py_peak": 0, "py_net": 0}  # fmt: skip
        return self.records[name]

    def _sample(self) -> None:
        while not self.done.wait(self.interval):
            rss = status_kb()["VmRSS"]
            rec = self._record(self.stack[-1])
            rec["max_rss"] = max(rec["max_rss"], rss)

    @contextlib.contextmanager
    def stage(self, name: str):
        rec = self._record(name)
        before = status_kb()
        py_before = tracemalloc.get_traced_memory()[0] if self.python else 0
        if self.python:  # the outer stage's peak so far is kept before the reset
            self._record(self.stack[-1])["py_peak"] = max(
                self._record(self.stack[-1])["py_peak"], tracemalloc.get_traced_memory()[1]
            )
            tracemalloc.reset_peak()
        self.stack.append(name)
        self.child_raise.append(0)
        try:
            yield
        finally:
            self.stack.pop()
            inner = self.child_raise.pop()
            after = status_kb()
            rec["calls"] += 1
            rec["entry_rss"] = rec["entry_rss"] or before["VmRSS"]
            rec["exit_rss"] = after["VmRSS"]
            rec["max_rss"] = max(rec["max_rss"], before["VmRSS"], after["VmRSS"])
            raised = after["VmHWM"] - before["VmHWM"]
            rec["hwm_raise"] += raised - inner  # its own, not its inner stages'
            self.child_raise[-1] += raised
            if self.python:
                current, peak = tracemalloc.get_traced_memory()
                rec["py_peak"] = max(rec["py_peak"], peak)
                rec["py_net"] += current - py_before
                tracemalloc.reset_peak()

    def wrap(self, owner, attribute: str, name, after=None) -> None:
        """Replace ``owner.attribute`` by a wrapper that runs it as stage ``name`` (a string, or
        a function of the call's arguments returning one); ``after()`` runs after it returns."""
        original = getattr(owner, attribute)

        @functools.wraps(original)
        def wrapper(*args, **kwargs):
            label = name if isinstance(name, str) else name(*args, **kwargs)
            with self.stage(label):
                out = original(*args, **kwargs)
            if after is not None:
                after()
            return out

        setattr(owner, attribute, wrapper)


def instrument(stages: Stages, drop_lu: bool) -> None:
    """Wrap the stages of ``lmpnet.relax`` (module docstring)."""
    import lmpnet
    from lmpnet import relaxation, springs
    from lmpnet.engines import reference
    from lmpnet.engines.lammps import relax_deck, session

    stages.wrap(reference, "_factor", "start: LU factor")
    stages.wrap(reference, "harmonic_solution", "start: assemble + solve",
                after=reference._LU.clear if drop_lu else None)  # fmt: skip
    # relax imports harmonic_solution at call time from the module, so the wrapper is seen.
    stages.wrap(relax_deck, "bond_types", "bond types")
    stages.wrap(relax_deck, "write_data", "write data file")

    def commands(self, text: str) -> str:
        if "read_data" in text:
            return "LAMMPS set-up (read_data)"
        return "LAMMPS minimize" if "minimize" in text else "LAMMPS other commands"

    stages.wrap(session, "_instance", "LAMMPS instance")
    stages.wrap(session.Session, "_commands", commands)
    stages.wrap(session.Session, "positions", "gather positions")
    stages.wrap(session.Session, "bonds", "per-bond rows")
    stages.wrap(relaxation, "_relaxed", "result")
    springs_of = springs.Springs.of.__func__

    def of(cls, *args, **kwargs):
        with stages.stage("springs"):
            return springs_of(cls, *args, **kwargs)

    springs.Springs.of = classmethod(of)
    stages.wrap(lmpnet, "make_network", "generate")
    stages.wrap(lmpnet, "relax", "relax (other)")


def table(stages: Stages) -> str:
    head = ["stage", "calls", "RSS in", "RSS out", "max RSS", "peak raised"]
    if stages.python:
        head += ["Python peak", "Python net"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" + " ---: |" * (len(head) - 1)]
    for name in stages.order:
        r = stages.records[name]
        if not r["calls"]:
            continue
        cells = [name, str(r["calls"])] + [
            f"{r[k] / 1024:.0f}" for k in ("entry_rss", "exit_rss", "max_rss", "hwm_raise")
        ]
        if stages.python:
            cells += [f"{r['py_peak'] / MB:.0f}", f"{r['py_net'] / MB:+.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--kind", default="II")
    p.add_argument("--nodes", type=int, default=1000, help="n of an n x n lattice")
    p.add_argument("--law", default="harmonic")
    p.add_argument("--start", default="harmonic")
    p.add_argument("--ftol", type=float, default=None, help="relax's ftol (default: its own)")
    p.add_argument("--no-per-bond", action="store_true", help="per_bond=False (scaling.py's)")
    p.add_argument("--drop-lu", action="store_true", help="empty the LU cache after the start")
    p.add_argument("--tracemalloc", action="store_true", help="Python-side peaks per stage")
    p.add_argument("--interval", type=float, default=0.005, help="RSS sampling period, s")
    p.add_argument("--json", type=Path, default=None, help="append the record to this file")
    args = p.parse_args(argv)

    stages = Stages(args.interval, args.tracemalloc)
    import lmpnet

    instrument(stages, args.drop_lu)
    if args.tracemalloc:
        tracemalloc.start(1)
    start_kb = status_kb()
    stages.thread.start()
    t0 = time.perf_counter()
    net = lmpnet.make_network(args.kind, seed=1, nx=args.nodes, ny=args.nodes)
    options = {} if args.ftol is None else {"ftol": args.ftol}
    if args.no_per_bond:
        options["per_bond"] = False
    result = lmpnet.relax(net, args.law, start=args.start, **options)
    wall = time.perf_counter() - t0
    stages.done.set()
    stages.thread.join()
    end_kb = status_kb()
    print(
        f"class {args.kind}, {net.n_nodes} nodes, {net.n_edges} springs, {args.law}, start="
        f"{args.start}, drop_lu={args.drop_lu}: {wall:.1f} s, converged {result.converged}, "
        f"|F| {result.force_norm:.2g}; RSS at import {start_kb['VmRSS'] / 1024:.0f} MB, "
        f"after {end_kb['VmRSS'] / 1024:.0f} MB, peak (VmHWM) {end_kb['VmHWM'] / 1024:.0f} MB;"
        f" load {os.getloadavg()[0]:.2f}"
    )
    print(table(stages))
    top = []
    if args.tracemalloc:
        snapshot = tracemalloc.take_snapshot()
        top = [(str(s.traceback[0]), s.size / MB) for s in snapshot.statistics("lineno")[:8]]
        print("largest Python blocks live after relax (MB):")
        for where, size in top:
            print(f"  {size:8.1f}  {where}")
    if args.json is not None:
        records = json.loads(args.json.read_text()) if args.json.exists() else []
        records.append({"args": {k: str(v) for k, v in vars(args).items()},
                        "n_nodes": net.n_nodes, "n_edges": net.n_edges, "wall": wall,
                        "load": os.getloadavg()[0], "import_rss_mb": start_kb["VmRSS"] / 1024,
                        "peak_mb": end_kb["VmHWM"] / 1024,
                        "stages": {k: stages.records[k] for k in stages.order},
                        "python_top": top})  # fmt: skip
        args.json.write_text(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
