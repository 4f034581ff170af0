"""Figure 6: shear modulus against length disorder (class II) and against deletion (class III).

``mu / mu0`` (``mu0 = sqrt(3) k / 4``) from the central difference of the virial shear stress at
``gamma = +-1e-3`` (lmpnet.shear.shear_modulus, LAMMPS), ensemble mean and standard deviation
over the realizations of the bundled scenes ``fig6_modulus_class2`` (class II with 100 %
stiffness disorder for ``dl`` from 0 to 0.5) and ``fig6b_modulus_class3`` (class III for
deletion fractions from 0 to 25 %), and class IV (in both scenes, computed once) marked on both
panels; linear (harmonic) and nonlinear (quartic) springs. ``fig6_shear_modulus.md`` has the
numbers, with the largest solver error bound of each point.

    python examples/fig6_shear_modulus.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot
from lmpnet.sweep import ModulusSweep

SCENES = ("fig6_modulus_class2", "fig6b_modulus_class3")
SWEPT = {"II": "dl", "III": "delete_fraction", "IV": None}
LAWS = {"harmonic": ("harmonic (linear)", "-", "o"), "quartic": ("quartic (nonlinear)", "--", "s")}


def moduli(points: list, kind: str, law: str, seeds) -> ModulusSweep:
    """The moduli of the points of class ``kind`` and ``law``, over the swept parameter."""
    chosen = [p for p in points if p.kind == kind and p.law == law]
    parameter = SWEPT[kind]
    values = [p.setting[f"network.{parameter}"] if parameter else None for p in chosen]
    mu, mu0, bound = (
        np.array([p.values("shear_modulus", name) for p in chosen])
        for name in ("mu", "mu0", "error_bound")
    )
    return ModulusSweep(
        kind=kind,
        parameter=parameter,
        values=np.array(values, dtype=object if parameter is None else float),
        law=law,
        engine=chosen[0].scene.engine.name,
        seeds=np.array(seeds),
        mu=mu,
        mu0=mu0,
        error_bound=bound,
        params={},
    )


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    # Both scenes have the class IV points: the same scenes and seeds, run once, drawn once.
    points = {
        p.scene.to_toml(): p for scene in _common.study(args, *SCENES).values() for p in scene
    }
    points = list(points.values())
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    tables = []
    for law, (name, line, marker) in LAWS.items():
        sweeps = {kind: moduli(points, kind, law, args.seeds) for kind in SWEPT}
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
