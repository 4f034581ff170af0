"""Issue 15's targets, side by side in one run: the LAMMPS session against the exact solve.

For class II (seed 1) at the paper's size (2900 nodes) and, with ``--nodes``, larger ones, the
settings below run interleaved (each once, then each again, ``--repeats`` times), timed by the
wall clock and the CPU clock, one process on one core; the load average is recorded at the start
and the end. Reported: medians, and the ratios the issue names.

- ``exact``: the exact sparse solve (reference engine, harmonic);
- ``harmonic start``: ``lmpnet.relax(net, "harmonic", start="harmonic")`` on LAMMPS (its
  session: one iteration from the exact minimum);
- ``harmonic start, files``: the same through the files path (``workdir``: a data file, a
  fresh instance and dumps per relaxation: what every relaxation paid before the session);
- ``modulus reference`` / ``modulus lammps`` / ``modulus lammps, files``: relax +
  ``shear_modulus`` of the network (the whole call, error bounds included; ``rigidity=False``,
  the same for every engine; LAMMPS with ``start="harmonic"``, its fast path, for the
  relaxation and both shears).

Every timed call starts with the per-network caches empty (:func:`cold`; ``--warm`` keeps
them: then the exact solve reuses its LU factor and is ~3x faster at 1e5 nodes).

With ``--profile``, the stages of one session's life at the exact start are also timed one by
one (:func:`stages`: bond types, data file, instance, ``read_data``, the other set-up commands,
``minimize``, read-back, ``clear``) against the whole harmonic-start call.

Usage: ``python benchmarks/session.py [--nodes 2900 99856] [--repeats 3] [--laws harmonic]
[--profile]``.
Writes ``results/session.{json,md}``.
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import markdown_table, median, save_json, timed  # noqa: E402

import lmpnet  # noqa: E402
from lmpnet.shear import shear_modulus  # noqa: E402

LATTICE_NODES = 2900  # the paper's class II size (nx = ny = 49 at the default spacing)


def network(nodes: int) -> lmpnet.Network:
    """Class II, seed 1: the paper's (2900 nodes), else ``side x side`` sites with
    ``side = round(sqrt(nodes))`` (99 856 = 316^2, the issue's large case)."""
    if nodes == LATTICE_NODES:
        return lmpnet.make_network("II", seed=1)
    side = round(np.sqrt(nodes))
    return lmpnet.make_network("II", seed=1, nx=side, ny=side)


def settings(net: lmpnet.Network, law: str) -> dict:
    """Name -> a call with no argument (every setting of the module docstring)."""

    def files(**more):
        return {"workdir": tempfile.mkdtemp(prefix="bench-"), **more}

    out = {
        "exact": lambda: lmpnet.relax(net, "harmonic", "reference", strict=False),
        "harmonic start": lambda: lmpnet.relax(net, law, start="harmonic", strict=False),
        "harmonic start, files": lambda: lmpnet.relax(
            net, law, start="harmonic", strict=False, **files()
        ),
        "modulus reference": lambda: shear_modulus(
            net, law, "reference", rigidity=False, strict=False
        ),
        "modulus lammps": lambda: shear_modulus(
            net, law, rigidity=False, strict=False, start="harmonic"
        ),
        "modulus lammps, files": lambda: shear_modulus(
            net, law, rigidity=False, strict=False, start="harmonic", **files()
        ),
    }
    return out


def cold() -> None:
    """Forget the per-network caches (the reference's LU factor of ``L_II``, the error-bound
    eigenvalue): every timed call sees its network for the first time, as each realization of a
    scene does."""
    from lmpnet import springs
    from lmpnet.engines import reference

    reference._LU.clear()
    springs._CONVEXITY.clear()


def measure(nodes: int, law: str, repeats: int, warm: bool = False) -> dict:
    net = network(nodes)
    calls = settings(net, law)
    for call in calls.values():  # warm-up: imports, LAMMPS's first instance
        timed(call)
    runs: dict[str, list] = {name: [] for name in calls}
    for _ in range(repeats):
        for name, call in calls.items():
            if not warm:
                cold()
            _, wall, cpu = timed(call)
            runs[name].append((wall, cpu))
    return {
        "nodes": net.n_nodes, "edges": net.n_edges, "law": law,
        "caches": "warm" if warm else "cold",
        "median": {name: {"wall": median(w for w, _ in r), "cpu": median(c for _, c in r)}
                   for name, r in runs.items()},
        "runs": runs,
    }  # fmt: skip


def stages(nodes: int, repeats: int) -> dict[str, float]:
    """CPU medians (s) of the stages of one session's life at the exact start, each run alone
    (the session's own steps, one LAMMPS command block at a time), and of the whole call; the
    rest of the call (the exact start itself, the checks, the per-bond rows) is the difference."""
    from lmpnet.engines.lammps import instances
    from lmpnet.engines.lammps.datafile import bond_types, write_data
    from lmpnet.engines.lammps.deck import Deck
    from lmpnet.engines.lammps.options import LammpsOptions
    from lmpnet.engines.lammps.relax_deck import DATA_FILE, minimize_blocks, setup_deck
    from lmpnet.springs import Springs

    net = network(nodes)
    springs, opts = Springs.of(net, "harmonic"), LammpsOptions.from_kwargs({})
    start = lmpnet.relax(net, "harmonic", "reference", strict=False).positions
    runs: dict[str, list[float]] = {}

    def tick(name: str, since: float) -> float:
        runs.setdefault(name, []).append(time.process_time() - since)
        return time.process_time()

    for _ in range(repeats + 1):  # the first builds the instance that the others reuse
        folder = Path(tempfile.mkdtemp(prefix="bench-"))
        t = time.process_time()
        types = bond_types(springs, "harmonic")
        t = tick("bond types", t)
        write_data(folder / DATA_FILE, net, start, types)
        t = tick("data file (format, write)", t)
        deck, _ = setup_deck(folder, net, springs, start, opts)
        head, tail = deck.text.split("\nread_data ", 1)
        read, rest = ("read_data " + tail).split("\n", 1)
        t = time.process_time()
        lmp = instances.instance(folder)
        t = tick("instance (the idle one, reused)", t)
        for name, text in (("styles before read_data", head), ("read_data", read),
                           ("groups, fixes, thermo", rest),
                           ("minimize (one cg iteration)",
                            minimize_blocks(Deck(), "relax", 1e-10, opts).text)):  # fmt: skip
            lmp.commands_string(text)
            t = tick(name, t)
        lmp.gather_atoms("x", 1, 3)
        t = tick("positions (gather_atoms)", t)
        instances.release(lmp, True)
        tick("clear (kept for the next session)", t)
    whole = []
    for _ in range(repeats):
        cold()
        whole.append(timed(settings(net, "harmonic")["harmonic start"])[2])
    out = {name: median(values[1:]) for name, values in runs.items()}
    out["whole call (harmonic start)"] = median(whole)
    return out


def stages_text(nodes: int, medians: dict[str, float]) -> str:
    whole = medians["whole call (harmonic start)"]
    rest = whole - sum(v for k, v in medians.items() if k != "whole call (harmonic start)")
    rows = [
        [name, f"{1e3 * value:.1f}", f"{100 * value / whole:.0f} %"]
        for name, value in {**medians, "rest (exact start, checks, rows)": rest}.items()
    ]
    return (f"\n### Where a harmonic start's CPU time goes, {nodes} nodes (`--profile`)\n\n"
            + markdown_table(["stage", "CPU ms", "of the call"], rows) + "\n")  # fmt: skip


RATIOS = [
    ("harmonic start / exact", "harmonic start", "exact"),
    ("harmonic start, files / exact", "harmonic start, files", "exact"),
    ("modulus lammps / reference", "modulus lammps", "modulus reference"),
    ("modulus lammps, files / reference", "modulus lammps, files", "modulus reference"),
]


def report(records: list[dict], load: dict) -> str:
    rows = []
    for record in records:
        m = record["median"]
        for label, a, b in RATIOS:
            rows.append([
                str(record["nodes"]), record["law"], label,
                f"{m[a]['cpu'] / m[b]['cpu']:.2f}", f"{m[a]['wall'] / m[b]['wall']:.2f}",
                f"{m[a]['cpu']:.4f} / {m[b]['cpu']:.4f}",
            ])  # fmt: skip
    table = markdown_table(["nodes", "law", "ratio", "CPU", "wall", "CPU seconds (a / b)"], rows)
    return (
        "# The LAMMPS session against the exact solve (benchmarks/session.py)\n\n"
        f"Load average (1, 5, 15 min) at the start {load['start']}, at the end {load['end']}. "
        f"Medians of interleaved repeats, one process on one core; caches {records[0]['caches']} "
        "(the reference's LU factor and the error-bound eigenvalue).\n\n" + table + "\n"
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, nargs="+", default=[LATTICE_NODES])
    parser.add_argument("--laws", nargs="+", default=["harmonic"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--warm", action="store_true", help="keep the per-network caches (default: cold)"
    )
    parser.add_argument(
        "--profile", action="store_true", help="also time the stages of a session (harmonic)"
    )
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = parser.parse_args(argv)
    load = {"start": [round(v, 2) for v in os.getloadavg()]}
    records = [measure(n, law, args.repeats, args.warm) for n in args.nodes for law in args.laws]
    profiles = {n: stages(n, args.repeats) for n in args.nodes} if args.profile else {}
    load["end"] = [round(v, 2) for v in os.getloadavg()]
    args.out.mkdir(parents=True, exist_ok=True)
    save_json(args.out / "session.json", {"load": load, "records": records, "stages": profiles})
    text = report(records, load) + "".join(stages_text(n, m) for n, m in profiles.items())
    (args.out / "session.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
