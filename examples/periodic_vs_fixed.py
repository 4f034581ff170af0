"""Periodic against fixed boundaries: the shear modulus of classes III and IV as the cell grows.

For cells of side L = 10 to 80 l_tri, the modulus ``mu / mu0`` (harmonic springs, zero rest
length, LAMMPS, central difference at gamma = +-1e-3) of networks held at their boundary
(the paper's setting) and of the same class generated in a periodic cell and sheared by tilting
it (lmpnet's ``periodic=True``), mean and standard error over the realizations, against 1 / L.
The held boundary adds a layer of affinely moved nodes whose weight falls like 1 / L; the two
should meet as L grows. ``periodic_vs_fixed.md`` has the numbers.

    python examples/periodic_vs_fixed.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot
from lmpnet.sweep import modulus_sweep

SIDES = (10, 20, 40, 80)
QUICK_SIDES = (10, 20)
DENSITY = 2696 / 49.0**2  # class IV's default node density


def size(kind: str, side: int) -> dict:
    """Class parameters of a cell of about ``side`` l_tri (an even number of rows for III)."""
    if kind == "IV":
        return {"n_nodes": round(DENSITY * side**2), "side": float(side)}
    rows = 2 * round(side / np.sqrt(3.0))  # rows sqrt(3)/2 apart: ~side tall, and even
    return {"nx": side, "ny": rows}


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    sides = QUICK_SIDES if args.quick else SIDES
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    tables = []
    for ax, kind in zip(axes, ("III", "IV"), strict=True):
        rows = [f"### class {_common.LABELS[kind]}", "",
                "| L / l_tri | nodes (fixed) | mu/mu0 fixed | mu/mu0 periodic | difference "
                "| max error bound |", "| ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
        means = {False: [], True: []}
        errors = {False: [], True: []}
        for side in sides:
            sweep = modulus_sweep(kind, "periodic", [False, True], seeds=args.seeds,
                                  processes=args.processes, **size(kind, side))  # fmt: skip
            se = sweep.std / np.sqrt(len(sweep.seeds))
            for i, periodic in enumerate((False, True)):
                means[periodic].append(sweep.mean[i])
                errors[periodic].append(se[i])
            nodes = _common.network(args, kind, **size(kind, side)).n_nodes
            rows.append(f"| {side} | {nodes} | {sweep.mean[0]:.4f} ± {se[0]:.4f} "
                        f"| {sweep.mean[1]:.4f} ± {se[1]:.4f} "
                        f"| {sweep.mean[0] - sweep.mean[1]:+.4f} "
                        f"| {sweep.error_bound.max():.1e} |")  # fmt: skip
        x = 1.0 / np.array(sides, dtype=float)
        color = plot.CLASS_COLORS[kind]
        for periodic, (style, name) in {False: ("o-", "held boundary"),
                                        True: ("s--", "periodic")}.items():  # fmt: skip
            ax.errorbar(x, means[periodic], yerr=errors[periodic], fmt=style, color=color,
                        mfc="white" if periodic else color, capsize=3, label=name)  # fmt: skip
        ax.set_xlabel("1 / L (L the cell side in l_tri)")
        ax.set_ylabel("shear modulus mu / mu0")
        ax.set_title(f"class {_common.LABELS[kind]}", fontsize="medium")
        ax.set_xlim(0, x.max() * 1.1)
        ax.legend(frameon=False)
        tables += [*rows, ""]
    fig.suptitle(f"Held against periodic boundaries, mean ± standard error over "
                 f"{args.realizations} realizations (LAMMPS, harmonic, gamma = 1e-3)")  # fmt: skip
    _common.save(fig, args, "periodic_vs_fixed")
    lines = [
        "# Periodic against fixed boundaries",
        "",
        f"{args.realizations} realization(s) per point (seeds {args.seeds[0]}.."
        f"{args.seeds[-1]}), {'quick' if args.quick else 'default'} sizes, LAMMPS engine, "
        "harmonic springs of zero rest length, mu0 = sqrt(3) k / 4; ± is the standard error of "
        "the mean. Class III deletes 25 % of the edges (degree >= 3), class IV has the paper's "
        "node density. The error bound is the solvers' (from the sheared states' residuals).",
        "",
        *tables,
    ]
    (args.out / "periodic_vs_fixed.md").write_text("\n".join(lines))
    print("\n".join(tables))
    _common.finish(args)


if __name__ == "__main__":
    main()
