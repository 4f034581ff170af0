"""Appendix: linear (harmonic) against nonlinear (quartic) springs, classes II, III and IV.

The same realizations relaxed with the harmonic law ``e = 1/2 c2 r^2`` ("linear") and with the
quartic law ``e = 1/2 c2 r^2 + 1/4 c4 r^4`` ("nonlinear"), zero rest length, on LAMMPS. Top: the
pooled relaxed bond lengths of both laws (and the initial ones, dotted). Bottom: each law's
lengths against its own best-fitting law (smallest Anderson-Darling excess; collapsed bonds,
``l1 <= 1e-6 l_tri``, left out). All rankings are in ``appendix_linear_vs_nonlinear.md/.json``.

    python examples/appendix_linear_vs_nonlinear.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot
from lmpnet.analysis import bond_lengths, pooled

KINDS = ("II", "III", "IV")
NAMES = {"harmonic": "linear (harmonic)", "quartic": "nonlinear (quartic)"}


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    rankings: dict = {}
    fig, axes = plt.subplots(2, 3, figsize=(16, 9.5), layout="constrained")
    for column, kind in enumerate(KINDS):
        label = _common.LABELS[kind]
        samples, best = {}, []
        for law in ("harmonic", "quartic"):
            runs = _common.ensemble(args, kind, law=law)
            if not samples:
                samples["initial"] = pooled(bond_lengths, [r.network for r in runs])
            samples[NAMES[law]] = sample = pooled(bond_lengths, runs)
            ranking = _common.rank_with_collapsed(rankings, f"{label}, {NAMES[law]}", sample)
            best.append(ranking.best_fit)
            print(f"class {kind} {law}: mean l1 {sample.mean():.4f}, std {sample.std():.4f}")
        colour = plot.CLASS_COLORS[kind]
        plot.histogram(
            axes[0, column], samples, bins=np.linspace(0, 3, 76), xlabel="bond length / l_tri",
            colors=["0.5", colour, "k"], linestyles=[":", "-", "--"],
        )  # fmt: skip
        axes[0, column].set_title(f"class {label}")
        labels = [f"{NAMES[law]} vs {fit.law}: {plot.fit_text(fit)}"
                  for law, fit in zip(NAMES, best, strict=True)]  # fmt: skip
        plot.qq(
            axes[1, column], best, labels=labels, colors=[colour, "k"], legend_below=True,
            xlabel="quantile of the best law / l_tri", ylabel="relaxed length / l_tri",
        )  # fmt: skip
    fig.suptitle(
        f"Linear against nonlinear springs ({args.realizations} realizations pooled, LAMMPS)"
    )
    _common.save(fig, args, "appendix_linear_vs_nonlinear")
    _common.write_verdicts(
        args, "appendix_linear_vs_nonlinear", "Appendix: relaxed lengths, linear vs nonlinear",
        rankings, notes=["Measure: relaxed bond length l1 / l_tri, harmonic and quartic laws."],
    )  # fmt: skip
    _common.finish(args)


if __name__ == "__main__":
    main()
