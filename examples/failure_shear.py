"""Failure under shear: networks of classes I, III and IV sheared quasi-statically to failure.

Each realization is relaxed (harmonic springs, zero rest length, LAMMPS), then sheared in steps
of 0.02; after every step each spring stretched past ``l1 / l0 = 2.5`` breaks and the network
relaxes again, until none is past (lmpnet.failure.load_to_failure, run through a scene's
``failure`` measure; the three classes' realizations share one pool of workers). The loading
stops once the interior no longer joins the held bottom row to the held top row: the strain at
which the network loses rigidity. Left: the shear stress
against strain of every realization (dotted: rigidity lost); right: the fraction of springs
broken. ``failure_shear.md`` has the numbers, with each run's certification margin (> 1: every
break decision is farther from the threshold than the solver's error can reach).

    python examples/failure_shear.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot
from lmpnet.ensemble import map_tasks
from lmpnet.run.realization import realization_of
from lmpnet.scene import load_scene

KINDS = ("I", "III", "IV")
FAILURE = {"threshold": 2.5, "step": 0.02, "max_strain": 3.0, "mode": "shear"}


def scene(args, kind: str):
    """The scene of class ``kind``: the failure measure on the LAMMPS engine."""
    network = {"kind": kind, "seed": args.seed, "realizations": args.realizations,
               **_common.params(args, kind)}  # fmt: skip
    lines = ["[network]", *(f"{k} = {v!r}" for k, v in network.items()), "[failure]"]
    lines += [f"{k} = {v!r}" for k, v in FAILURE.items()]
    # Harmonic springs: every relaxation starts at the exact minimum (one sparse LU) and LAMMPS
    # confirms it, instead of hundreds of cg iterations from the last state.
    lines += ["[engine]", 'start = "harmonic"', "[measure]", 'quantities = ["failure"]']
    return load_scene("\n".join(lines).replace("'", '"'))


def realizations(args) -> dict[str, list[dict]]:
    """Each class's realizations (``run_realization`` dicts, in seed order), all in one pool,
    the costliest class (IV) first: no core idles while a class's last realization finishes."""
    texts = {kind: scene(args, kind).to_toml() for kind in KINDS}
    tasks = [(texts[kind], seed) for kind in ("IV", "III", "I") for seed in args.seeds]
    done = dict(zip(tasks, map_tasks(realization_of, tasks, args.processes, desc="failure"),
                    strict=True))  # fmt: skip
    return {kind: [done[texts[kind], seed] for seed in args.seeds] for kind in KINDS}


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    rows = []
    for kind, results in realizations(args).items():
        runs = [r["failure"] for r in results]
        n_edges = [r["generate"]["n_edges"] for r in results]
        color = plot.CLASS_COLORS[kind]
        for i, (run, e) in enumerate(zip(runs, n_edges, strict=True)):
            label = _common.LABELS[kind] if i == 0 else None
            left.plot(run["strains"], run["curve"], color=color, lw=0.9, label=label)
            left.axvline(run["rigidity_lost_at"], color=color, ls=":", lw=0.6)
            broken = np.searchsorted(np.sort(run["broken_strain"]), run["strains"], "right")
            right.plot(run["strains"], broken / e, color=color, lw=0.9, label=label)
        lost = np.array([r["rigidity_lost_at"] for r in runs])
        broken = np.array([len(r["broken"]) / e for r, e in zip(runs, n_edges, strict=True)])
        rows.append(
            f"| {_common.LABELS[kind]} | {len(runs)} "
            f"| {lost.mean():.3f} ± {lost.std(ddof=1):.3f} "
            f"| {100 * broken.mean():.1f} ± {100 * broken.std(ddof=1):.1f} "
            f"| {np.mean([r['relaxations'] for r in runs]):.0f} "
            f"| {min(r['margin'] for r in runs):.3g} |"
        )
    left.set_xlabel("shear strain gamma")
    left.set_ylabel("shear stress sigma_xy (virial, k)")  # 2D: force per length, in k
    left.plot([], [], color="0.4", ls=":", lw=0.8, label="rigidity lost (one per realization)")
    right.set_xlabel("shear strain gamma")
    right.set_ylabel("fraction of springs broken")
    for ax in (left, right):
        ax.legend(fontsize=8, frameon=False)
    fig.suptitle(
        f"Shear to failure, {args.realizations} realizations per class (LAMMPS, harmonic, "
        f"break at l1/l0 > {FAILURE['threshold']}, steps of {FAILURE['step']})"
    )
    _common.save(fig, args, "failure_shear")
    table = [
        "| class | realizations | rigidity lost at gamma (mean ± std) | springs broken (%) "
        "| relaxations (mean) | smallest margin |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
        *rows,
    ]
    lines = [
        "# Failure under shear",
        "",
        f"{args.realizations} realization(s) per class (seeds {args.seeds[0]}.."
        f"{args.seeds[-1]}), {'quick' if args.quick else 'default'} size, LAMMPS engine, "
        f"harmonic springs of zero rest length; shear steps of {FAILURE['step']}, a spring "
        f"breaks past stretch {FAILURE['threshold']}, avalanches relaxed to the end at each "
        "step; stopped once the interior no longer spans bottom to top. The margin is the "
        "smallest distance of any spring's stretch to the threshold over its error bound, over "
        "every relaxation: > 1 means every decision is certified (an exact solver breaks the "
        "same springs). Strain 0 is the relaxed state: zero-rest-length networks are "
        "prestressed, and the springs already past the threshold there break first (a rigidity "
        "lost at gamma = 0 is such an avalanche cutting the network through).",
        "",
        *table,
        "",
    ]
    (args.out / "failure_shear.md").write_text("\n".join(lines))
    print("\n".join(table))
    _common.finish(args)


if __name__ == "__main__":
    main()
