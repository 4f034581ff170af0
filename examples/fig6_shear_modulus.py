"""Figure 6: shear modulus against length disorder (class II) and against deletion (class III).

``mu / mu0`` (``mu0 = sqrt(3) k / 4``) from the central difference of the virial shear stress at
``gamma = +-1e-3`` (lmpnet.shear.shear_modulus, LAMMPS), ensemble mean and standard deviation
over the realizations: class II with 100 % stiffness disorder for ``dl`` from 0 to 0.5, class
III for deletion fractions from 0 to 25 %, and class IV marked on both panels; linear
(harmonic) and nonlinear (quartic) springs. ``fig6_shear_modulus.md`` has the numbers, with the
largest solver error bound of each point.

    python examples/fig6_shear_modulus.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt

from lmpnet import plot
from lmpnet.sweep import modulus_sweep

DL = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
DELETED = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25)
LAWS = {"harmonic": ("harmonic (linear)", "-", "o"), "quartic": ("quartic (nonlinear)", "--", "s")}


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    common = {"seeds": args.seeds, "processes": args.processes}
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    tables = []
    for law, (name, line, marker) in LAWS.items():
        sweeps = {
            "II": modulus_sweep("II", "dl", DL, law=law, **common, **_common.params(args, "II")),
            "III": modulus_sweep(
                "III",
                "delete_fraction",
                DELETED,
                law=law,
                **common,
                **_common.params(args, "III"),
            ),
            "IV": modulus_sweep("IV", law=law, **common, **_common.params(args, "IV")),
        }
        for ax, kind, scale in ((axes[0], "II", 1.0), (axes[1], "III", 100.0)):
            sweep = sweeps[kind]
            # Hollow markers under the error bars (std over the realizations), which stay visible.
            ax.errorbar(
                sweep.values * scale, sweep.mean, yerr=sweep.std, color=plot.CLASS_COLORS[kind],
                linestyle=line, marker=marker, ms=5, mfc="white", capsize=4, elinewidth=1.2,
                label=f"class {kind}, {name}",
            )  # fmt: skip
            four = sweeps["IV"]
            label = (f"class IV (no such parameter: one value), {name}: {four.mean[0]:.2f} ± "
                     f"{four.std[0]:.2f}")  # fmt: skip
            ax.axhspan(four.mean[0] - four.std[0], four.mean[0] + four.std[0],
                       color=plot.CLASS_COLORS["IV"], alpha=0.15, lw=0)  # fmt: skip
            ax.axhline(four.mean[0], color=plot.CLASS_COLORS["IV"], ls=line, lw=1.2, label=label)
        tables += [f"### {name} springs ({law})", ""]
        tables += [sweeps[k].table() + "\n" for k in ("II", "III", "IV")]
    axes[0].set_xlabel("length disorder dl / l_tri (class II, 100 % stiffness disorder)")
    axes[1].set_xlabel("edges deleted (%) (class III)")
    for ax in axes:
        ax.set_ylabel("shear modulus mu / mu0")
        ax.axhline(4.0, color="0.6", lw=0.8, linestyle=":")
        ax.legend(fontsize=8)
    axes[0].annotate("regular lattice: sqrt(3) k = 4 mu0", (0.0, 4.0), (0.02, 4.08), fontsize=8)
    fig.suptitle(
        f"Shear modulus, mean ± std over {args.realizations} realizations (LAMMPS, gamma = 1e-3)"
    )
    _common.save(fig, args, "fig6_shear_modulus")
    lines = [
        "# Figure 6: shear modulus",
        "",
        f"{args.realizations} realization(s) (seeds {args.seeds[0]}..{args.seeds[-1]}), "
        f"{'quick' if args.quick else 'default'} size, LAMMPS engine, virial stress, central "
        "difference at gamma = +-1e-3; mu0 = sqrt(3) k / 4. The error bound is the solvers' "
        "(from each sheared state's residual force), not the ensemble spread.",
        "",
        *tables,
    ]
    (args.out / "fig6_shear_modulus.md").write_text("\n".join(lines))
    print("\n".join(tables))
    _common.finish(args)


if __name__ == "__main__":
    main()
