"""Boilerplate shared by the figure scripts: arguments, sizes, scenes, figures and verdicts.

Every script takes ``--quick`` (2 realizations of smaller networks, for tests), ``--realizations``
(default: its bundled scene's, else 10, the paper's ensemble), ``--out`` (default ``figures/`` at
the repository root), ``--processes`` (default: every local core) and ``--seed`` (the first seed;
realization ``i`` has seed ``seed + i``). The physics lives in lmpnet; this file only wires
scripts to it.

A paper figure is defined once, by its bundled scene (``lmpnet/scenes/fig*.toml``): the figure
script runs it with :func:`study`, which applies only the command-line options (sizes,
realizations, seed) to each point of the scene and runs every realization through the scene's
own realization function (:func:`lmpnet.scene.run_realization`), so the script's numbers are
those ``lmpnet run <scene>`` computes for the same seeds.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import _workers  # noqa: F401  (first: starts the workers' server, whose imports overlap ours)
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from lmpnet.analysis import Ranking, rank, spread_problem
from lmpnet.ensemble import map_tasks, relax_ensemble
from lmpnet.generate import make_network
from lmpnet.network import Network
from lmpnet.records import Realization, mapping_to_record, stage_network
from lmpnet.relaxation import Relaxed
from lmpnet.run.realization import realization_of
from lmpnet.scene import Scene, load_scene

ROOT = Path(__file__).resolve().parents[1]

QUICK_SIZE = {
    "I": {"nx": 20, "ny": 22},
    "II": {"nx": 20, "ny": 22},
    "III": {"nx": 20, "ny": 22},
    # The same node density as the default 2696 nodes in a square of side 49 l_tri.
    "IV": {"n_nodes": 405, "side": 19.0},
}
"""Smaller networks of ``--quick``; default mode uses the generators' (the paper's) sizes."""

LABELS = {"I": "I", "II": "II (100 %)", "III": "III (25 %)", "IV": "IV"}
"""The class labels of the figures: the defaults of II and III are 100 % and 25 %."""


def parser(description: str) -> argparse.ArgumentParser:
    """The arguments every figure script takes."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--quick", action="store_true", help="2 realizations of smaller networks")
    p.add_argument("--realizations", type=int, default=None, help="ensemble size (default 10)")
    p.add_argument("--out", type=Path, default=ROOT / "figures", help="output folder")
    p.add_argument("--processes", type=int, default=None, help="worker processes (default: all)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first realization")
    return p


def parse(description: str, argv=None) -> argparse.Namespace:
    """Parse the arguments, create the output folder and start the clock."""
    args = parser(description).parse_args(argv)
    args.realizations_given = args.realizations is not None
    if args.realizations is None:
        args.realizations = 2 if args.quick else 10
    if args.realizations < 1:
        raise SystemExit(f"--realizations {args.realizations}: expected >= 1")
    args.seeds = list(range(args.seed, args.seed + args.realizations))
    args.out.mkdir(parents=True, exist_ok=True)
    args.start = time.perf_counter()
    return args


def params(args: argparse.Namespace, kind: str, **overrides) -> dict:
    """Generator parameters of class ``kind``: the quick size if asked, then ``overrides``."""
    return {**(QUICK_SIZE[kind] if args.quick else {}), **overrides}


def network(args: argparse.Namespace, kind: str, seed: int | None = None, **overrides):
    """One initial network of class ``kind`` (seed: the first of the ensemble)."""
    return make_network(
        kind, seed=args.seed if seed is None else seed, **params(args, kind, **overrides)
    )


def ensemble(args: argparse.Namespace, kind: str, law: str = "harmonic", seeds=None, **overrides):
    """The relaxed realizations of class ``kind``, on the LAMMPS engine.

    The scripts read the relaxed positions only (lengths, stretches), so LAMMPS's per-bond
    output is not asked for (``per_bond = False``: the tensions are the law's at the relaxed
    lengths; the positions are the same bits): the relaxations are then the very calls of the
    scenes that measure lengths, stretches or pores, which :mod:`lmpnet.cache` can share.
    """
    return relax_ensemble(
        kind, args.seeds if seeds is None else seeds, law=law, engine="lammps",
        processes=args.processes, progress=True, relax_options={"per_bond": False},
        **params(args, kind, **overrides),
    )  # fmt: skip


# -- a figure's study: its bundled scene, run -----------------------------------------------------


@dataclass(frozen=True)
class Point:
    """One point of a bundled scene, run: its scene (the script's options applied), its swept
    setting and one :func:`lmpnet.scene.run_realization` dict per seed.

    Attributes:
        scene: the point's scene (no sweep), as run.
        setting: ``{dotted key: value}`` of the keys swept at this point (``{}``: no sweep).
        results: ``run_realization(scene, plan(scene), seed)`` for each seed, in seed order.
    """

    scene: Scene
    setting: Mapping[str, Any]
    results: tuple[dict[str, Any], ...]

    @property
    def kind(self) -> str:
        return self.scene.network.kind

    @property
    def law(self) -> str:
        return self.scene.law.name

    def networks(self) -> list[Network]:
        """Each realization's network (its ``generate`` stage)."""
        return [stage_network(r["generate"]) for r in self.results]

    def relaxed(self) -> list[Relaxed]:
        """Each realization's relaxed state (``generate`` + ``relax``), as the store reads it."""
        return [relaxed_state(r) for r in self.results]

    def pooled(self, stage: str, which: str = "relaxed") -> np.ndarray:
        """The sample ``result[stage][which]`` (``lengths``, ``stretches``, ``pores``:
        ``relaxed`` or ``initial``) concatenated over the realizations."""
        return np.concatenate([np.asarray(r[stage][which], dtype=float) for r in self.results])

    def values(self, stage: str, name: str) -> np.ndarray:
        """``(R,)`` the scalar ``result[stage][name]`` of each realization (e.g. the modulus
        ``("shear_modulus", "ratio")``)."""
        return np.array([r[stage][name] for r in self.results], dtype=float)


def relaxed_state(result: Mapping[str, Any]) -> Relaxed:
    """The :class:`Relaxed` of a ``run_realization`` dict: the network of its ``generate``
    stage at the positions of its ``relax`` stage (the store's own reading of a realization,
    :meth:`lmpnet.records.Realization.relaxed`)."""
    arrays, attrs = mapping_to_record(result)
    return Realization(f"seed {result['seed']}", "ok", arrays, attrs, {}).relaxed()


def with_options(args: argparse.Namespace, scene: Scene) -> Scene:
    """``scene`` (one point, no sweep) with the command-line options: ``network.seed``,
    ``network.realizations`` and, with ``--quick``, the class's :data:`QUICK_SIZE`."""
    settings = {"network.seed": args.seed, "network.realizations": args.realizations}
    if args.quick:
        settings.update({f"network.{k}": v for k, v in QUICK_SIZE[scene.network.kind].items()})
    return scene.with_settings(settings)


def study(args: argparse.Namespace, *names: str) -> dict[str, list[Point]]:
    """Run the bundled scenes ``names``: every point, every seed, in worker processes.

    Without ``--realizations`` (and ``--quick``) the ensemble is the first scene's
    ``network.realizations``; ``args.realizations`` and ``args.seeds`` are set to what runs.
    A realization two scenes share (the same point scene and seed) is computed once.

    Returns:
        ``{name: [Point, ...]}``, the points in the scene's order (one for a scene without
        ``[sweep]``).
    """
    scenes = {name: load_scene(name) for name in names}
    if not (args.realizations_given or args.quick):
        args.realizations = scenes[names[0]].network.realizations
        args.seeds = list(range(args.seed, args.seed + args.realizations))
    points = {}
    for name, scene in scenes.items():
        swept = [(p.scene, dict(p.setting)) for p in scene.points] or [(scene, {})]
        points[name] = [(with_options(args, s), setting) for s, setting in swept]
    texts = [s.to_toml() for name in names for s, _ in points[name]]
    tasks = list(dict.fromkeys((text, seed) for text in texts for seed in args.seeds))
    outcomes = map_tasks(realization_of, tasks, args.processes, desc=" + ".join(names))
    done = dict(zip(tasks, outcomes, strict=True))
    return {
        name: [
            Point(s, setting, tuple(done[s.to_toml(), seed] for seed in args.seeds))
            for s, setting in points[name]
        ]
        for name in names
    }


def by_kind(points: list[Point]) -> dict[str, Point]:
    """The points of a sweep over ``network.kind``, by class."""
    return {point.kind: point for point in points}


def save(fig, args: argparse.Namespace, name: str) -> Path:
    """Save ``fig`` as ``<out>/<name>.png`` at 150 dpi and close it."""
    path = args.out / f"{name}.png"
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {path}")
    return path


COLLAPSED = 1e-6
"""Values below this (bond lengths over l_tri, pore areas over A0) are collapsed: two nodes
pulled onto one point by zero-rest-length springs, or a sliver pore between them."""


def split_collapsed(sample: np.ndarray, tol: float = COLLAPSED) -> tuple[np.ndarray, int]:
    """The values of ``sample`` above ``tol`` and how many are at or below it (collapsed)."""
    keep = sample > tol
    return sample[keep], int((~keep).sum())


def rank_with_collapsed(rankings: dict, label: str, sample: np.ndarray) -> Ranking | None:
    """Rank ``sample`` under ``label``; if some values are collapsed, rank them out as well.

    A constant sample (class I's relaxed lengths and pores: the regular lattice) is not ranked:
    ``rankings[label]`` is then the reason (:func:`lmpnet.analysis.spread_problem`), and None
    is returned.

    A point mass at (almost) 0 is no part of any of the four laws: exact zeros exclude the
    lognormal (lmpnet skips it), ties at the minimum make the exponential and uniform
    Anderson-Darling statistics infinite, and 1e-13 values wreck a lognormal fit. So a second
    ranking, ``"<label>, without the k collapsed"``, is made of the values above
    :data:`COLLAPSED`; both are reported. Returns the second when made, else the first.
    """
    why = spread_problem(sample, label)
    if why:
        rankings[label] = why
        return None
    ranking = rankings[label] = rank(sample)
    kept, collapsed = split_collapsed(sample)
    if collapsed:
        ranking = rankings[f"{label}, without the {collapsed} collapsed (<= {COLLAPSED:g})"] = rank(
            kept
        )
    return ranking


def constant_panel(ax, title: str, why: str) -> None:
    """An axes that says why its sample has no law to show (a constant sample)."""
    ax.set_title(title)
    ax.text(0.5, 0.5, why.replace(": ", ":\n"), ha="center", va="center", wrap=True,
            transform=ax.transAxes, fontsize=10)  # fmt: skip
    ax.set_xticks([])
    ax.set_yticks([])


def _number(value: float) -> float | str:
    return value if math.isfinite(value) else str(value)


def ranking_record(ranking: Ranking) -> dict:
    """A :class:`Ranking` as plain JSON data: the best law and every law's figures of merit."""
    return {
        "n": ranking.n,
        "best": ranking.best,
        "all_rejected": ranking.all_rejected,
        "best_by": ranking.best_by,
        "criterion": ranking.criterion,
        "skipped": dict(ranking.skipped),
        "fits": [
            {
                "law": f.law,
                "params": dict(f.params),
                "qq_r": f.qq_correlation,
                "ks_D": f.ks_statistic,
                "ks_p": f.ks_pvalue,
                "ad_A2": _number(f.ad_statistic),
                "ad_critical_5pct": f.ad_critical,
                "verdict": f.verdict,
            }
            for f in ranking.fits
        ],
    }


def write_verdicts(
    args: argparse.Namespace, name: str, title: str, rankings: dict, notes=()
) -> None:
    """Write ``<name>.md`` (each ranking's table) and ``<name>.json`` (the same numbers).

    Args:
        args: the parsed arguments (output folder, ensemble).
        name: file name without suffix.
        title: heading of the markdown file.
        rankings: label -> :class:`Ranking`, in the order to report.
        notes: extra lines below the heading (what was measured, caveats).
    """
    mode = "quick" if args.quick else "default"
    seeds = f"seeds {args.seeds[0]}..{args.seeds[-1]}"
    lines = [f"# {title}", "", f"{args.realizations} realization(s) ({seeds}), {mode} size, "
             "LAMMPS engine; samples pooled over realizations.", *notes]  # fmt: skip
    for label, ranking in rankings.items():
        if isinstance(ranking, str):  # a constant sample, not ranked
            lines += ["", f"## {label}: not ranked", "", ranking + "."]
            continue
        star = " (every law rejected: the best is only the least bad)" * ranking.all_rejected
        lines += ["", f"## {label}: best {ranking.best}{star}", "", ranking.table()]
    (args.out / f"{name}.md").write_text("\n".join(lines) + "\n")
    record = {
        "title": title,
        "realizations": args.realizations,
        "seeds": args.seeds,
        "quick": args.quick,
        "engine": "lammps",
        "notes": list(notes),
        "rankings": {
            label: {"unranked": r} if isinstance(r, str) else ranking_record(r)
            for label, r in rankings.items()
        },
    }
    (args.out / f"{name}.json").write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {args.out / name}.md and .json")
    for label, ranking in rankings.items():
        print(f"  {label}: {ranking if isinstance(ranking, str) else ranking.summary()}")


def finish(args: argparse.Namespace) -> float:
    """Print and return the run time since :func:`parse`."""
    seconds = time.perf_counter() - args.start
    print(f"run time {seconds:.1f} s ({args.realizations} realizations, "
          f"{'quick' if args.quick else 'default'} mode)")  # fmt: skip
    return seconds
