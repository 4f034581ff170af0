"""Figure 7: pore-size distributions of class II (100 %), III (25 %) and IV.

A pore is a bounded face of the network drawn in the plane (class IV: crossing edges split at
their crossings), its area over ``A0 = sqrt(3)/4 l_tri^2``, one triangle of the regular lattice.
The bundled scene ``fig7_pores_class3``: for each class the areas of every pore of every
realization, pooled, before (dashed) and after relaxation (solid; harmonic, LAMMPS), on
logarithmic bins; pores smaller than 1e-3 A0 (slivers between collapsed nodes in class IV) are
counted in the legend, not drawn.

    python examples/fig7_pore_sizes.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt

from lmpnet import plot

KINDS = ("II", "III", "IV")
SCENE = "fig7_pores_class3"


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    points = _common.by_kind(_common.study(args, SCENE)[SCENE])
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), layout="constrained")
    for ax, kind in zip(axes, KINDS, strict=True):
        initial, relaxed = points[kind].pooled("pores", "initial"), points[kind].pooled("pores")
        plot.pore_distribution(
            ax, {"initial": initial, "relaxed": relaxed},
            colors=["0.4", plot.CLASS_COLORS[kind]], linestyles=["--", "-"],
        )  # fmt: skip
        ax.set_title(f"class {_common.LABELS[kind]}")
        print(
            f"class {kind}: {initial.size} -> {relaxed.size} pores; mean area / A0 "
            f"{initial.mean():.3f} -> {relaxed.mean():.3f}; largest {relaxed.max():.1f}"
        )
    fig.suptitle(
        f"Pore areas before and after relaxation ({args.realizations} realizations pooled, "
        "harmonic, LAMMPS)"
    )
    _common.save(fig, args, "fig7_pore_sizes")
    _common.finish(args)


if __name__ == "__main__":
    main()
