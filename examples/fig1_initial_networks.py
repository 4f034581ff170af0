"""Figure 1: the initial networks of the four classes.

The bundled scene ``fig1_degrees_class4`` (one realization per class, the first seed): each
class's network drawn whole (top) and in a window of 12 x 12 l_tri at the centre (bottom). Held
(boundary) nodes in black (class IV: the layer one l_tri deep); in class II the edges of
stiffness ``k / l0`` (``D = 1``) are orange, at the default 100 % all of them. Initial networks
need no relaxation: this figure does not run LAMMPS.

    python examples/fig1_initial_networks.py [--quick] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
from matplotlib.colors import Normalize

from lmpnet import plot

SCENE = "fig1_degrees_class4"


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    points = _common.by_kind(_common.study(args, SCENE)[SCENE])
    fig, axes = plt.subplots(2, 4, figsize=(16, 8.6), layout="constrained")
    for column, kind in enumerate(("I", "II", "III", "IV")):
        net = points[kind].networks()[0]
        style = {}
        if net.stiffness_disorder.all():
            style = {"color": "tab:orange"}
        elif net.stiffness_disorder.any():
            style = {"color_by": net.stiffness_disorder.astype(float), "cmap": "coolwarm",
                     "norm": Normalize(0, 1), "colorbar": False}  # fmt: skip
        xlo, ylo, xhi, yhi = net.cell
        cx, cy = (xlo + xhi) / 2, (ylo + yhi) / 2
        window = (cx - 6, cy - 6, cx + 6, cy + 6)
        plot.network(axes[0, column], net, **style)
        axes[0, column].set_title(
            f"class {_common.LABELS[kind]}: {net.n_nodes} nodes, {net.n_edges} edges"
        )
        axes[0, column].add_patch(
            plt.Rectangle(window[:2], 12, 12, fill=False, ec="tab:red", lw=1.2, zorder=3)
        )
        plot.network(axes[1, column], net, linewidth=0.9, window=window, **style)
        axes[1, column].set_title("centre, 12 x 12 l_tri")
        print(f"class {kind}: {net!r}, mean degree {2 * net.n_edges / net.n_nodes:.2f}")
    fig.suptitle(f"Initial networks (seed {args.seed}); held nodes in black")
    _common.save(fig, args, "fig1_initial_networks")
    _common.finish(args)


if __name__ == "__main__":
    main()
