"""Reproduction report: every number of the paper's appendix table and every claim, beside lmpnet's.

Each realization (:func:`lmpnet.reproduction.realization`, LAMMPS, 10 seeds by default) is
relaxed, sheared by ``gamma = +-1e-3`` and measured: the appendix statistics, every reading of
the shear modulus, and the relaxed lengths, stretches and pores that are ranked against the
four laws. Classes I-III are held at their lattice sites (lmpnet's reading of the paper); the
old reading (held where the perturbation put them) and class III with ``protect_boundary`` are
measured beside it. Writes ``REPRODUCTION.md`` (verdicts) and ``reproduction.json`` (every
realization's numbers, which the test ``tests/test_reproduction.py`` checks against a rerun).

    python examples/reproduction.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import json

import _common
import numpy as np
from _reproduction_text import claims_section, modulus_section, table_section

from lmpnet.ensemble import map_tasks
from lmpnet.reproduction import realization

LAWS = ("harmonic", "quartic")
STIFFNESS = (0.25, 0.5, 0.75)  # class II sweep; 0 is class I, 1 class II
DELETION = (0.05, 0.10, 0.15, 0.20)  # class III sweep; 0.25 is class III
DL = (0.0, 0.1, 0.2, 0.3, 0.5)  # class II at 100 %, the modulus; 0.35 is class II
ALL = ("lengths", "stretches", "pores")


def entries(args) -> dict[str, tuple]:
    """``key -> (kind, law, samples, params)`` of every ensemble the report measures."""
    out = {}
    for law in LAWS:
        for kind in ("I", "II", "III", "IV"):
            samples = ALL if law == "harmonic" else ()
            out[f"{kind} {law}"] = (kind, law, samples, {})
        for kind in ("I", "II", "III"):
            samples = ("lengths",) if law == "harmonic" else ()
            out[f"{kind} {law} perturbed"] = (kind, law, samples, {"boundary_at": "perturbed"})
        out[f"III {law} protected"] = ("III", law, (), {"protect_boundary": True})
        out[f"lattice {law}"] = ("I", law, (), {"dl": 0.0})  # the regular lattice (one seed)
        for dl in DL:
            out[f"II {law} dl={dl:g}"] = ("II", law, (), {"dl": dl})
        for f in DELETION:
            samples = ("lengths",) if law == "harmonic" else ()
            out[f"III {law} f={f:g}"] = ("III", law, samples, {"delete_fraction": f})
    for p in STIFFNESS:
        out[f"II harmonic p={p:g}"] = ("II", "harmonic", ("lengths",), {"stiffness_fraction": p})
    return {key: (kind, law, samples, _common.params(args, kind, **params))
            for key, (kind, law, samples, params) in out.items()}  # fmt: skip


def measure(args) -> tuple[dict, dict]:
    """``(scalars, samples)``: per entry, each scalar's values over the seeds, and the pooled
    samples."""
    plan = entries(args)
    tasks, owners = [], []
    for key, (kind, law, samples, params) in plan.items():
        seeds = args.seeds[:1] if key.startswith("lattice") else args.seeds  # deterministic
        for seed in seeds:
            tasks.append((kind, seed, law, samples, params))
            owners.append(key)
    results = map_tasks(realization, tasks, processes=args.processes, desc="realizations")
    scalars: dict[str, dict[str, list]] = {}
    samples: dict[str, dict[str, list]] = {}
    for key, result in zip(owners, results, strict=True):
        for name, values in result.pop("samples", {}).items():
            samples.setdefault(key, {}).setdefault(name, []).append(values)
        for name, value in result.items():
            scalars.setdefault(key, {}).setdefault(name, []).append(value)
    pooled = {key: {name: np.concatenate(v) for name, v in s.items()} for key, s in samples.items()}
    return scalars, pooled


def rankings(samples: dict) -> dict:
    """label -> Ranking (or why not ranked) of every pooled sample, collapsed values left out
    in a second ranking where there are any (as in the figure scripts)."""
    out: dict = {}
    for key, pooled in samples.items():
        for name, sample in pooled.items():
            _common.rank_with_collapsed(out, f"{key}: {name}", sample)
    return out


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    scalars, samples = measure(args)
    ranked = rankings(samples)
    verdict = {}
    for label, ranking in ranked.items():  # the last ranking of a sample (without collapsed)
        verdict[label.split(", without")[0]] = ranking
    mode = "quick" if args.quick else "default"
    head = [
        "# Reproduction report: the paper's numbers and claims beside lmpnet's",
        "",
        f"{args.realizations} realization(s) per ensemble (seeds {args.seeds[0]}.."
        f"{args.seeds[-1]}), {mode} size, LAMMPS engine, zero rest length, mean ± std "
        "(ddof = 1) over the realizations; samples pooled. Made by "
        "`examples/reproduction.py`; every realization's numbers are in `reproduction.json`, "
        "and `tests/test_reproduction.py` checks them against a rerun of the first seeds.",
    ]
    text = [
        *head,
        *table_section(scalars, args),
        *claims_section(scalars, verdict, ranked, args),
        *modulus_section(scalars),
    ]
    path = args.out / "REPRODUCTION.md"
    path.write_text("\n".join(text) + "\n")
    record = {
        "realizations": args.realizations,
        "seeds": args.seeds,
        "quick": args.quick,
        "engine": "lammps",
        "entries": {
            key: {"kind": kind, "law": law, "params": params}
            for key, (kind, law, _, params) in entries(args).items()
        },
        "scalars": scalars,
        "rankings": {
            label: {"unranked": r} if isinstance(r, str) else _common.ranking_record(r)
            for label, r in ranked.items()
        },
    }
    (args.out / "reproduction.json").write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {path} and reproduction.json")
    _common.finish(args)


if __name__ == "__main__":
    main()
