"""Figure 2: the relaxed networks of the four classes, bonds coloured by their stretch.

The bundled scene ``fig2_stretches_class4``: the first realization of each class, relaxed with
the harmonic law (zero rest length) on the LAMMPS engine with the boundary held, drawn whole
(top) and in a 12 x 12 l_tri window at the centre (bottom). Colour: the stretch ``l1 / l0``
(relaxed over initial length) on a logarithmic scale centred on 1 (yellow), blue shortened, red
lengthened. In class IV whole groups of nodes collapse onto points (zero-length bonds) and the
network coarsens into strands.

    python examples/fig2_relaxed_networks.py [--quick] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
from matplotlib.colors import LogNorm

from lmpnet import plot

KINDS = ("I", "II", "III", "IV")
SCENE = "fig2_stretches_class4"


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    norm = LogNorm(1 / 3, 3)
    cmap = plt.get_cmap("RdYlBu_r").with_extremes(bad="#313695")  # l1 = 0: stretch 0
    points = _common.by_kind(_common.study(args, SCENE)[SCENE])
    fig, axes = plt.subplots(2, 4, figsize=(16, 8.4), layout="constrained")
    for column, kind in enumerate(KINDS):
        relaxed = points[kind].relaxed()[0]
        stretch = points[kind].results[0]["stretches"]["relaxed"]
        net = relaxed.network
        xlo, ylo, xhi, yhi = net.cell
        cx, cy = (xlo + xhi) / 2, (ylo + yhi) / 2
        window = (cx - 6, cy - 6, cx + 6, cy + 6)
        style = {"color_by": stretch, "cmap": cmap, "norm": norm, "colorbar": False}
        plot.network(axes[0, column], relaxed, linewidth=0.45, **style)
        axes[0, column].add_patch(
            plt.Rectangle(window[:2], 12, 12, fill=False, ec="k", lw=1.0, ls="--", zorder=3)
        )
        axes[0, column].set_title(f"class {_common.LABELS[kind]}, relaxed (harmonic)")
        plot.network(axes[1, column], relaxed, linewidth=1.2, window=window, **style)
        axes[1, column].set_title("centre, 12 x 12 l_tri")
        print(f"class {kind}: {relaxed.summary()}")
    bar = fig.colorbar(axes[0, 0].collections[0], ax=axes, shrink=0.6, extend="both")
    ticks = [1 / 3, 0.5, 0.75, 1, 1.5, 2, 3]
    bar.set_ticks(ticks, labels=[f"{t:.3g}" for t in ticks])
    bar.minorticks_off()
    bar.set_label("stretch l1 / l0")
    fig.suptitle(f"Relaxed networks (seed {args.seed}, LAMMPS, harmonic); held nodes in black")
    _common.save(fig, args, "fig2_relaxed_networks")
    _common.finish(args)


if __name__ == "__main__":
    main()
