"""Figure 3: initial and relaxed bond-length distributions of each class.

The bundled scene ``fig3_lengths``: for each class the initial lengths ``l0`` (dashed) and the
relaxed lengths ``l1`` (solid, harmonic law, LAMMPS) of every bond of every realization, pooled,
over ``l_tri``. The relaxed distributions are those of figures 4 and 5.

    python examples/fig3_length_histograms.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot

SCENE = "fig3_lengths"


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    points = _common.by_kind(_common.study(args, SCENE)[SCENE])
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8), layout="constrained")
    for ax, kind in zip(axes, ("I", "II", "III", "IV"), strict=True):
        point = points[kind]
        initial, relaxed = point.pooled("lengths", "initial"), point.pooled("lengths")
        colour = plot.CLASS_COLORS[kind]
        plot.histogram(
            ax, {"initial l0": initial, "relaxed l1": relaxed}, bins=np.linspace(0, 3, 76),
            colors=["0.4", colour], linestyles=["--", "-"], xlabel="bond length / l_tri",
        )  # fmt: skip
        ax.set_xlim(0, 3)
        ax.set_title(f"class {_common.LABELS[kind]} ({len(point.results)} realizations)")
        print(
            f"class {kind}: {relaxed.size} bonds; mean l0 = {initial.mean():.4f}, "
            f"mean l1 = {relaxed.mean():.4f}, std l0 = {initial.std():.4f}, "
            f"std l1 = {relaxed.std():.4f}, longest l1 = {relaxed.max():.3f}"
        )
    fig.suptitle("Bond lengths before and after relaxation (harmonic, LAMMPS), pooled")
    _common.save(fig, args, "fig3_length_histograms")
    _common.finish(args)


if __name__ == "__main__":
    main()
