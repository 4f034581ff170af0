"""The four classes in three dimensions: relaxed bond lengths and shear moduli.

The 3D analogues of the paper's classes (lmpnet.generate.space: a perturbed fcc lattice of 2048
nodes with its faces held, 100 % stiffness disorder, 25 % of the edges deleted keeping degree
>= 4, and 1700 random nodes joined to their 6 nearest neighbours), relaxed on LAMMPS with
linear (harmonic) and nonlinear (quartic) springs of zero rest length. Left: the pooled relaxed
bond lengths (linear springs) per class, with the law that fits best; right: the shear modulus
``mu / mu0`` (``mu0 = k / sqrt(2)``, the unstressed fcc lattice's) per class and law, mean and
standard deviation over the realizations. Pores have no 3D counterpart here (out of scope).
``three_d_classes.md`` has the numbers.

    python examples/three_d_classes.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import analysis, plot
from lmpnet.sweep import modulus_sweep

KINDS = ("I", "II", "III", "IV")
QUICK = {"I": {"nx": 8, "ny": 8, "nz": 8}, "II": {"nx": 8, "ny": 8, "nz": 8},
         "III": {"nx": 8, "ny": 8, "nz": 8}, "IV": {"n_nodes": 256, "side": 5.7}}  # fmt: skip
LAWS = {"harmonic": "linear", "quartic": "nonlinear"}


def size(args, kind: str) -> dict:
    """The class's 3D parameters: its defaults, or the quick size."""
    return {"dim": 3, **(QUICK[kind] if args.quick else {})}


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    rows = []
    for i, kind in enumerate(KINDS):
        states = _common.ensemble(args, kind, **size(args, kind))
        lengths = np.concatenate([analysis.bond_lengths(s) for s in states])
        constant = analysis.spread_problem(lengths)  # class I: the regular fcc lattice
        ranking = None if constant else analysis.rank(lengths)
        ratio = np.mean([s.bond_lengths.mean() / s.network.lengths().mean() for s in states])
        moduli = {
            law: modulus_sweep(
                kind, seeds=args.seeds, law=law, processes=args.processes, **size(args, kind)
            )
            for law in LAWS
        }
        color = plot.CLASS_COLORS[kind]
        best = "every length 1 (the lattice)" if constant else f"best {ranking.best}"
        left.hist(lengths, bins=80, histtype="step", density=True, color=color,
                  label=f"{kind}: {best}")  # fmt: skip
        for j, (law, sweep) in enumerate(moduli.items()):
            right.errorbar(i + (j - 0.5) * 0.2, sweep.mean[0], yerr=sweep.std[0], color=color,
                           fmt="o" if j == 0 else "s", mfc=color if j == 0 else "white",
                           capsize=3, label=LAWS[law] if i == 0 else None)  # fmt: skip
        net = states[0].network
        rows.append(
            f"| {kind} | {net.n_nodes} | {net.n_edges} | {2 * net.n_edges / net.n_nodes:.2f} "
            f"| {ratio:.4f} | {moduli['harmonic'].mean[0]:.3f} ± {moduli['harmonic'].std[0]:.3f} "
            f"| {moduli['quartic'].mean[0]:.3f} ± {moduli['quartic'].std[0]:.3f} "
            + (f"| none: every length {lengths.mean():.12g} (max deviation "
               f"{np.abs(lengths - 1).max():.1e}) |" if constant else
               f"| {ranking.best} (A² {ranking.best_fit.ad_statistic:.4g}, QQ r "
               f"{ranking.best_fit.qq_correlation:.4f}; next {ranking.laws[1]}) |")
        )  # fmt: skip
    left.set_xlabel("relaxed bond length / l (linear springs)")
    left.set_ylabel("density")
    left.legend(fontsize=8, frameon=False)
    right.set_xticks(range(len(KINDS)), [f"class {k}" for k in KINDS])
    right.set_ylabel("shear modulus mu / mu0 (mu0 = k / sqrt 2)")
    right.legend(fontsize=8, frameon=False)
    fig.suptitle(f"Three dimensions, {args.realizations} realizations per class (LAMMPS)")
    _common.save(fig, args, "three_d_classes")
    table = [
        "| class | nodes | edges | mean degree | relaxed / initial mean length "
        "| mu/mu0 linear | mu/mu0 nonlinear | relaxed lengths: best law |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
        *rows,
    ]
    lines = [
        "# Three dimensions: the four classes",
        "",
        f"{args.realizations} realization(s) per class (seeds {args.seeds[0]}.."
        f"{args.seeds[-1]}), {'quick' if args.quick else 'default'} size, LAMMPS engine, zero "
        "rest length; mu from the virial stress at gamma = +-1e-3 (mean ± std over the "
        "realizations), mu0 = k / sqrt(2); the best law by the Anderson-Darling excess over "
        "its 5 % critical value (lmpnet.analysis.rank; every law is rejected at these sizes, "
        "read best as closest).",
        "",
        *table,
        "",
    ]
    (args.out / "three_d_classes.md").write_text("\n".join(lines))
    print("\n".join(table))
    _common.finish(args)


if __name__ == "__main__":
    main()
