"""Issue 15, periodic cells: relax + ``shear_modulus`` of a periodic cell, files path vs session.

Before, a periodic cell ran every minimization through the files path (a data file, a fresh
``lammps`` instance, ``read_data`` and dumps per minimization); now it runs in the network's
session, each shear tilting the cell in memory (``change_box``). For class II (seed 1,
``periodic=True``) at the paper's size (2900 nodes) the three settings below run interleaved
(each once, then each again, ``--repeats`` times), timed by the wall clock and the CPU clock, one
process pinned to one core; the load average is recorded at the start and the end. Reported:
medians, and the ratios.

- ``modulus reference``: ``shear_modulus(net, law, "reference")`` (relax + two sheared relaxations
  and the error bounds; ``rigidity=False`` for every setting);
- ``modulus lammps``: the same on LAMMPS, in one session (``start="harmonic"``, the fast path);
- ``modulus lammps, files``: the same through the files path (a ``workdir``: what a periodic
  cell paid before).

Every timed call starts with the per-network caches empty (``session.cold``).

Usage: ``python benchmarks/periodic_session.py [--nodes 2900] [--repeats 3] [--laws harmonic
quartic]``. Writes ``results/periodic_session.{json,md}``.
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import markdown_table, median, pin_to_one_core, save_json, timed  # noqa: E402
from session import LATTICE_NODES, cold  # noqa: E402

import lmpnet  # noqa: E402
from lmpnet.shear import shear_modulus  # noqa: E402


def network(nodes: int) -> lmpnet.Network:
    """Class II, seed 1, periodic: the paper's size (2900 nodes), else ``side x side`` sites
    (``side`` even: the periodic lattice needs an even number of rows)."""
    if nodes == LATTICE_NODES:
        return lmpnet.make_network("II", seed=1, periodic=True)
    side = 2 * round(np.sqrt(nodes) / 2)
    return lmpnet.make_network("II", seed=1, nx=side, ny=side, periodic=True)


def settings(net: lmpnet.Network, law: str) -> dict:
    """Name -> a call with no argument (the settings of the module docstring)."""
    lammps = {"rigidity": False, "strict": False, "start": "harmonic"}
    return {
        "modulus reference": lambda: shear_modulus(
            net, law, "reference", rigidity=False, strict=False
        ),
        "modulus lammps": lambda: shear_modulus(net, law, **lammps),
        "modulus lammps, files": lambda: shear_modulus(
            net, law, workdir=tempfile.mkdtemp(prefix="bench-"), **lammps
        ),
    }


def measure(nodes: int, law: str, repeats: int) -> dict:
    net = network(nodes)
    calls = settings(net, law)
    for call in calls.values():  # warm-up: imports, LAMMPS's first instance
        timed(call)
    runs: dict[str, list] = {name: [] for name in calls}
    agree = {}
    for _ in range(repeats):
        for name, call in calls.items():
            cold()
            out, wall, cpu = timed(call)
            runs[name].append((wall, cpu))
            agree[name] = (out.mu, out.error_bound)
    return {
        "nodes": net.n_nodes, "edges": net.n_edges, "law": law, "mu": agree,
        "median": {name: {"wall": median(w for w, _ in r), "cpu": median(c for _, c in r)}
                   for name, r in runs.items()},
        "runs": runs,
    }  # fmt: skip


SETTINGS = ("modulus lammps", "modulus lammps, files", "modulus reference")


def report(records: list[dict], load: dict) -> str:
    """One row per network and law: each setting's CPU and wall medians, and the ratios."""
    rows = []
    for record in records:
        cpu = [record["median"][name]["cpu"] for name in SETTINGS]
        wall = [record["median"][name]["wall"] for name in SETTINGS]
        rows.append([
            str(record["nodes"]), record["law"],
            *(f"{c:.3f} / {w:.3f}" for c, w in zip(cpu, wall, strict=True)),
            f"{cpu[1] / cpu[0]:.2f} / {wall[1] / wall[0]:.2f}",
            f"{cpu[0] / cpu[2]:.2f} / {wall[0] / wall[2]:.2f}",
        ])  # fmt: skip
    header = ["nodes", "law", "session s", "files s", "reference s", "files / session",
              "session / reference"]  # fmt: skip
    mus = markdown_table(
        ["nodes", "law", "setting", "mu", "error bound"],
        [[str(r["nodes"]), r["law"], name, f"{mu:.12g}", f"{bound:.2g}"]
         for r in records for name, (mu, bound) in r["mu"].items()],
    )  # fmt: skip
    return (
        "# A periodic cell's relax + shear_modulus: files path vs session "
        "(benchmarks/periodic_session.py)\n\n"
        f"Load average (1, 5, 15 min) at the start {load['start']}, at the end {load['end']}. "
        "Medians of interleaved repeats, one process pinned to one core, caches cold; every "
        "cell is CPU / wall.\n\n" + markdown_table(header, rows)
        + "\n\nThe moduli (last repeat):\n\n" + mus + "\n"
    )  # fmt: skip


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, nargs="+", default=[LATTICE_NODES])
    parser.add_argument("--laws", nargs="+", default=["harmonic", "quartic"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = parser.parse_args(argv)
    pin_to_one_core()
    load = {"start": [round(v, 2) for v in os.getloadavg()]}
    records = [measure(n, law, args.repeats) for n in args.nodes for law in args.laws]
    load["end"] = [round(v, 2) for v in os.getloadavg()]
    save_json(args.out / "periodic_session.json", {"load": load, "records": records})
    text = report(records, load)
    (args.out / "periodic_session.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
