"""Figure 4: QQ plots of the relaxed bond lengths as disorder grows.

The bundled scenes ``fig4a_qq_lengths_class2`` and ``fig4b_qq_lengths_class3``. (a) Class II
with a fraction p = 0, 25, 50, 75, 100 % of the bonds of stiffness ``k / l0``, against the
normal law (p = 0 is class I). (b) Class III with 5, 10, 15, 20, 25 % of the bonds deleted,
against the lognormal law. Each QQ: the pooled relaxed lengths (harmonic, LAMMPS) of the
ensemble, sorted, against the quantiles of the law fitted by maximum likelihood; a perfect fit
lies on ``y = x``. The figures of merit (QQ r, KS, Anderson-Darling against its 5 % critical
value) and the full four-law ranking of each sample go to ``fig4_qq_lengths.md/.json``.

    python examples/fig4_qq_lengths.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt

from lmpnet import plot
from lmpnet.analysis import goodness_of_fit

SCENES = ("fig4a_qq_lengths_class2", "fig4b_qq_lengths_class3")


def panel(ax, points, name, law, rankings: dict) -> None:
    """The QQ of each point of a sweep over ``network.<name>`` against ``law``."""
    palette = plt.get_cmap("viridis")([0.0, 0.25, 0.5, 0.72, 0.9])
    fits, labels, colours = [], [], []
    for point, colour in zip(points, palette, strict=True):
        kind, fraction = point.kind, point.setting[f"network.{name}"]
        sample = point.pooled("lengths")
        ranking = _common.rank_with_collapsed(rankings, f"{kind}, {name} = {fraction:.0%}", sample)
        if ranking is None:  # p = 0 is class I: the regular lattice, every length l_tri
            print(f"  {fraction:.0%}: not drawn, every relaxed length = {sample.mean():.12g}")
            continue
        # Collapsed bonds (length ~0, a few in class III) are no part of a lognormal: the QQ is
        # drawn on the others, and says so (the rankings are made with and without them).
        kept, collapsed = _common.split_collapsed(sample)
        fit = goodness_of_fit(kept, law)
        fits.append(fit)
        colours.append(colour)
        labels.append(
            f"{fraction:.0%}: r = {fit.qq_correlation:.4f}, A² = {fit.ad_statistic:.3g} "
            f"(5 %: {fit.ad_critical:.2f}); best {ranking.best}"
            + (f"; {collapsed} collapsed left out" if collapsed else "")
        )
    plot.qq(ax, fits, labels=labels, colors=colours,
            legend_below=True,
            xlabel=f"{law} quantile / l_tri", ylabel="relaxed bond length / l_tri")  # fmt: skip


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    rankings: dict = {}
    notes = [
        "Measure: relaxed bond length l1 / l_tri, harmonic law. The QQ curves of the figure "
        f"leave out collapsed bonds (l1 <= {_common.COLLAPSED:g} l_tri); the rankings are made "
        "with them and, where there are any, without them."
    ]
    stiffness, deletion = _common.study(args, *SCENES).values()
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 6.4), layout="constrained")
    panel(left, stiffness, "stiffness_fraction", "normal", rankings)
    left.set_title("(a) class II, stiffness disorder p, against normal")
    panel(right, deletion, "delete_fraction", "lognormal", rankings)
    right.set_title("(b) class III, deleted bonds, against lognormal")
    fig.suptitle(f"Relaxed bond lengths, {args.realizations} realizations pooled (LAMMPS)")
    _common.save(fig, args, "fig4_qq_lengths")
    _common.write_verdicts(
        args, "fig4_qq_lengths", "Figure 4: relaxed bond lengths, QQ against normal / lognormal",
        rankings, notes=notes,
    )  # fmt: skip
    _common.finish(args)


if __name__ == "__main__":
    main()
