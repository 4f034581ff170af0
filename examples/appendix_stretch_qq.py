"""Appendix: relaxed bond stretches of each class against the four laws.

The stretch of a bond is ``l1 / l0``, its relaxed over its initial length (harmonic law,
LAMMPS). For each class the stretches of every bond of every realization, pooled, against the
normal, lognormal, exponential and uniform laws fitted by maximum likelihood, the best (smallest
Anderson-Darling excess) starred. Collapsed bonds (``l1 <= 1e-6 l_tri``, class IV and a few in
III) are left out of the panels and ranked both ways in ``appendix_stretch_qq.md/.json``.
Axes are logarithmic for III and IV, whose stretches span decades.

    python examples/appendix_stretch_qq.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot
from lmpnet.analysis import bond_lengths, pooled, rank, stretches

KINDS = ("I", "II", "III", "IV")


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    rankings: dict = {}
    fig, axes = plt.subplots(2, 2, figsize=(13, 11), layout="constrained")
    for ax, kind in zip(axes.flat, KINDS, strict=True):
        runs = _common.ensemble(args, kind)
        sample = pooled(stretches, runs)
        # Collapsed means l1 ~ 0, whatever l0: select on the length, not on the stretch.
        collapsed = pooled(bond_lengths, runs) <= _common.COLLAPSED
        label = _common.LABELS[kind]
        ranking = rankings[label] = rank(sample)
        if collapsed.any():
            key = f"{label}, without the {int(collapsed.sum())} collapsed (l1 <= 1e-06 l_tri)"
            ranking = rankings[key] = rank(sample[~collapsed])
        note = f", {int(collapsed.sum())} collapsed bonds left out" if collapsed.any() else ""
        plot.law_panel(ax, ranking, title=f"class {label}: n = {ranking.n}{note}",
                       log=kind in ("III", "IV"))  # fmt: skip
        print(f"class {kind}: stretch median {np.median(sample):.3f}, max {sample.max():.2f}")
    for ax in axes.flat:
        ax.set_xlabel("quantile of the fitted law (stretch l1 / l0)")
        ax.set_ylabel("sample quantile (stretch l1 / l0)")
    fig.suptitle(
        f"Relaxed bond stretches l1 / l0 against four laws ({args.realizations} realizations "
        "pooled, harmonic, LAMMPS); ★ best by Anderson-Darling"
    )
    _common.save(fig, args, "appendix_stretch_qq")
    _common.write_verdicts(
        args, "appendix_stretch_qq", "Appendix: relaxed bond stretches against four laws",
        rankings, notes=["Measure: stretch l1 / l0, harmonic law."],
    )  # fmt: skip
    _common.finish(args)


if __name__ == "__main__":
    main()
