"""Appendix: class IV against the lognormal and the exponential law.

Nearest-neighbour networks relaxed with the harmonic law (LAMMPS) coarsen: groups of nodes
collapse onto points and long strands between them bound large pores. Rows: the pooled relaxed
bond lengths (over l_tri) and pore areas (over A0); columns: QQ against the lognormal and the
exponential law fitted by maximum likelihood. Collapsed bonds (``l1 <= 1e-6 l_tri``) and sliver
pores (``<= 1e-6 A0``) are left out of all four panels: exact zeros exclude the lognormal, and
ties at the minimum make the exponential's Anderson-Darling statistic infinite. Both rankings
(with and without them) are in ``appendix_class4_laws.md/.json``.

    python examples/appendix_class4_laws.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt

from lmpnet import plot
from lmpnet.analysis import bond_lengths, pooled, pore_areas

LAWS = ("lognormal", "exponential")


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    runs = _common.ensemble(args, "IV")
    rankings: dict = {}
    fig, axes = plt.subplots(2, 2, figsize=(12, 11), layout="constrained")
    measures = (("relaxed bond length", "l_tri", bond_lengths, False),
                ("relaxed pore area", "A0", pore_areas, True))  # fmt: skip
    for row, (name, unit, measure, log) in enumerate(measures):
        sample = pooled(measure, runs)
        ranking = _common.rank_with_collapsed(rankings, f"IV, {name}", sample)
        left_out = sample.size - ranking.n
        for column, law in enumerate(LAWS):
            fit = ranking[law]
            ax = axes[row, column]
            plot.qq(ax, fit, labels=[f"{law}: {plot.fit_text(fit)}"], log=log,
                    colors=[plot.LAW_COLORS[law]], legend_below=True,
                    xlabel=f"{law} quantile / {unit}", ylabel=f"{name} / {unit}")  # fmt: skip
            rank_of = ranking.laws.index(law) + 1
            ax.set_title(f"{name} vs {law}: rank {rank_of} of {len(ranking.fits)}\n"
                         f"(n = {ranking.n}, {left_out} collapsed left out)")  # fmt: skip
    fig.suptitle(
        f"Class IV against lognormal and exponential ({args.realizations} realizations pooled, "
        "harmonic, LAMMPS)"
    )
    _common.save(fig, args, "appendix_class4_laws")
    _common.write_verdicts(
        args, "appendix_class4_laws", "Appendix: class IV against four laws", rankings,
        notes=["Measures: relaxed bond length / l_tri and pore area / A0, harmonic law."],
    )  # fmt: skip
    _common.finish(args)


if __name__ == "__main__":
    main()
