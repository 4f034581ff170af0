"""Figure 5: the relaxed bond lengths of each class against the four laws, the best marked.

The bundled scene ``fig5_laws_class3``: for each class, the pooled relaxed lengths (harmonic,
LAMMPS) against the normal, lognormal, exponential and uniform laws fitted by maximum
likelihood: one QQ series per law, the best (smallest Anderson-Darling excess over its 5 %
critical value) starred and drawn on top, every law's A², KS D and QQ r in the legend. Where
bonds have collapsed to length ~0 (class IV, a few in class III) the panel shows the ranking of
the other bonds and says how many were left out; ``fig5_laws_per_class.md/.json`` has the
rankings with and without them.

    python examples/fig5_laws_per_class.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot

KINDS = ("I", "II", "III", "IV")
SCENE = "fig5_laws_class3"


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    rankings: dict = {}
    points = _common.by_kind(_common.study(args, SCENE)[SCENE])
    fig, axes = plt.subplots(2, 2, figsize=(13, 11), layout="constrained")
    for ax, kind in zip(axes.flat, KINDS, strict=True):
        sample = points[kind].pooled("lengths")
        ranking = _common.rank_with_collapsed(rankings, _common.LABELS[kind], sample)
        if ranking is None:  # class I: the regular lattice, every length l_tri
            spread = float(np.abs(sample - 1.0).max())
            _common.constant_panel(ax, f"class {_common.LABELS[kind]}: n = {sample.size}",
                                   "held at its lattice sites, class I relaxes to the regular "
                                   f"lattice: every length is l_tri to within {spread:.0e}: "
                                   "no law with a spread to fit")  # fmt: skip
            continue
        collapsed = sample.size - ranking.n
        note = f", {collapsed} collapsed bonds left out" if collapsed else ""
        plot.law_panel(ax, ranking, unit=" / l_tri",
                       title=f"class {_common.LABELS[kind]}: n = {ranking.n}{note}")  # fmt: skip
    fig.suptitle(
        f"Relaxed bond lengths against four laws ({args.realizations} realizations pooled, "
        "harmonic, LAMMPS); ★ best by Anderson-Darling"
    )
    _common.save(fig, args, "fig5_laws_per_class")
    _common.write_verdicts(
        args, "fig5_laws_per_class", "Figure 5: relaxed bond lengths against four laws",
        rankings, notes=["Measure: relaxed bond length l1 / l_tri, harmonic law."],
    )  # fmt: skip
    _common.finish(args)


if __name__ == "__main__":
    main()
