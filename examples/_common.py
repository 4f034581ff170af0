"""Boilerplate shared by the figure scripts: arguments, sizes, saving figures and verdicts.

Every script takes ``--quick`` (2 realizations of smaller networks, for tests), ``--realizations``
(default 10, the paper's ensemble), ``--out`` (default ``figures/`` at the repository root),
``--processes`` (default: every local core) and ``--seed`` (the first seed; realization ``i`` has
seed ``seed + i``). The physics lives in lmpnet; this file only wires scripts to it.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from lmpnet.analysis import Ranking, rank, spread_problem
from lmpnet.ensemble import relax_ensemble
from lmpnet.generate import make_network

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
    """The relaxed realizations of class ``kind``, on the LAMMPS engine."""
    return relax_ensemble(
        kind, args.seeds if seeds is None else seeds, law=law, engine="lammps",
        processes=args.processes, progress=True, **params(args, kind, **overrides),
    )  # fmt: skip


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
