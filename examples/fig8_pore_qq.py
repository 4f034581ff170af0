"""Figure 8: relaxed pore areas of class II (100 %), III (25 %) and IV against the four laws.

The bundled scene ``fig8_pore_qq_class4``: QQ of the pooled relaxed pore areas (over ``A0 =
sqrt(3)/4 l_tri^2``; harmonic, LAMMPS) against the normal, lognormal, exponential and uniform
laws fitted by maximum likelihood, the best (smallest Anderson-Darling excess) starred. Sliver
pores (area <= 1e-6 A0, between collapsed nodes of class IV) are left out of the panels and
ranked both ways in ``fig8_pore_qq.md/.json``, which also has class I (not drawn: its pores are
those of a near-regular lattice). Axes are logarithmic for III and IV, whose pores span decades.

    python examples/fig8_pore_qq.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt

from lmpnet import plot

DRAWN = ("II", "III", "IV")
SCENE = "fig8_pore_qq_class4"


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    rankings: dict = {}
    fig, axes = plt.subplots(1, 3, figsize=(17, 7.2), layout="constrained")
    panels = dict(zip(DRAWN, axes, strict=True))
    points = _common.by_kind(_common.study(args, SCENE)[SCENE])
    for kind in ("I", *DRAWN):
        sample = points[kind].pooled("pores")
        ranking = _common.rank_with_collapsed(rankings, _common.LABELS[kind], sample)
        if kind in panels:
            collapsed = sample.size - ranking.n
            note = f", {collapsed} slivers left out" if collapsed else ""
            title = f"class {_common.LABELS[kind]}: {ranking.n} pores{note}"
            # Classes III and IV have pores spanning decades: log axes.
            log = kind != "II"
            plot.law_panel(panels[kind], ranking, unit=" / A0", title=title, log=log)
    fig.suptitle(
        f"Relaxed pore areas against four laws ({args.realizations} realizations pooled, "
        "harmonic, LAMMPS); ★ best by Anderson-Darling"
    )
    _common.save(fig, args, "fig8_pore_qq")
    _common.write_verdicts(
        args, "fig8_pore_qq", "Figure 8: relaxed pore areas against four laws", rankings,
        notes=["Measure: relaxed pore area / A0, A0 = sqrt(3)/4 l_tri^2, harmonic law."],
    )  # fmt: skip
    _common.finish(args)


if __name__ == "__main__":
    main()
