"""What running only the stages a scene asks for saves: one realization per scene, timed.

For a class I realization of the paper's size (2900 nodes), each scene's plan is run with
:func:`lmpnet.scene.run_realization` and timed (median of repeats), side by side with the same
scene run as if everything were asked for: per-bond LAMMPS output forced on, and the shear
stages a modulus would need. Writes ``results/scene_savings.md``.

    python benchmarks/scene_savings.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from pathlib import Path

from lmpnet.scene import load_scene, plan, run_realization

RESULTS = Path(__file__).resolve().parent / "results"

SCENE = """
[network]
kind = "I"
seed = 0
realizations = 1
[law]
name = "{law}"
[engine]
name = "lammps"
[measure]
quantities = {quantities}
"""

CASES = [
    ("degrees only", "harmonic", ["degrees"]),
    ("statistics (relaxed lengths)", "harmonic", ["statistics"]),
    ("lengths + pores", "quartic", ["lengths", "pores"]),
    ("modulus", "quartic", ["modulus"]),
]
EVERYTHING = ["lengths", "stretches", "pores", "degrees", "modulus", "statistics"]


def timed(scene, the_plan, repeats: int) -> tuple[float, tuple[str, ...]]:
    times, stages = [], ()
    for _ in range(repeats):
        t = time.perf_counter()
        out = run_realization(scene, the_plan, 0)
        times.append(time.perf_counter() - t)
        stages = tuple(out["stages_run"])
    return statistics.median(times), stages


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    rows = [
        "| scene asks for | its stages | s (its plan) | s (per-bond output on) "
        "| s (every measure) |",
        "|---|---|---:|---:|---:|",
    ]
    for label, law, quantities in CASES:
        scene = load_scene(SCENE.format(law=law, quantities=quantities))
        own = plan(scene)
        forced = dataclasses.replace(own, relax_options={**own.relax_options, "per_bond": True})
        full_scene = load_scene(SCENE.format(law=law, quantities=EVERYTHING))
        t_own, stages = timed(scene, own, args.repeats)
        t_forced, _ = timed(scene, forced, args.repeats) if own.needs_relaxation else (t_own, ())
        t_full, _ = timed(full_scene, plan(full_scene), args.repeats)
        rows.append(
            f"| {label} ({law}) | {', '.join(stages)} | {t_own:.3f} | {t_forced:.3f} "
            f"| {t_full:.3f} |"
        )
        print(rows[-1], flush=True)
    RESULTS.mkdir(exist_ok=True)
    text = "\n".join(
        [
            "# What a scene saves by running only what it asks for",
            "",
            f"One class I realization (2900 nodes, 8485 bonds), LAMMPS engine, median of "
            f"{args.repeats} runs of `lmpnet.scene.run_realization`, measured side by side in "
            "one run. 'per-bond output on' is the same plan with LAMMPS's per-bond computes and "
            "local dump forced on; 'every measure' is the scene asking for everything.",
            "",
            *rows,
            "",
        ]
    )
    (RESULTS / "scene_savings.md").write_text(text)
    print(f"wrote {RESULTS / 'scene_savings.md'}")


if __name__ == "__main__":
    main()
