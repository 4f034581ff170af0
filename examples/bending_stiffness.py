"""Bending stiffness: relaxed bond lengths and the shear modulus of a semi-flexible class I network.

Class I networks (the paper's 50 x 58 lattice by default) get bending rigidity ``kb`` on every
pair of consecutive springs around each node (``Network.with_bending(kb)``: LAMMPS
``angle_style harmonic``, rest angle = the initial angle), for ``kb`` in KB; ``kb = 0`` is the
plain spring network (no angles at all). Each is relaxed and sheared on LAMMPS
(``lmpnet.shear.shear_modulus``, central difference at ``gamma = +-1e-3``, virial stress with
the angles' virial), linear (harmonic) and nonlinear (quartic) springs. Left: the relaxed
bond-length distribution of the linear networks per ``kb``, pooled over the realizations;
right: ``mu / mu0`` against ``kb``. ``bending_stiffness.md`` has the numbers.

    python examples/bending_stiffness.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet.bending import Bending
from lmpnet.shear import shear_modulus

KB = (0.0, 1e-3, 1e-2, 1e-1, 1.0)
LAWS = {"harmonic": ("linear", "-", "o"), "quartic": ("nonlinear", "--", "s")}


def _measure(net, law):
    """Modulus ratio, relaxed lengths, bending share of the energy, mean |theta - theta0|."""
    modulus = shear_modulus(net, law, "lammps", ftol=1e-10)
    relaxed = modulus.relaxed
    bending = Bending.of(net)
    if bending is None:
        share = turn = 0.0
    else:
        share = bending.energy(relaxed.positions) / relaxed.energy
        turn = float(np.abs(bending.theta(relaxed.positions) - bending.theta0).mean())
    return modulus.ratio, relaxed.bond_lengths, share, turn


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    results = {}  # (law, kb) -> list of (ratio, lengths, share, turn)
    for seed in args.seeds:
        base = _common.network(args, "I", seed=seed)
        for kb in KB:
            net = base.with_bending(kb)
            for law in LAWS:
                results.setdefault((law, kb), []).append(_measure(net, law))
        print(f"seed {seed}: done", flush=True)

    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(KB)))
    for kb, color in zip(KB, colors, strict=True):
        lengths = np.concatenate([r[1] for r in results["harmonic", kb]])
        left.hist(lengths, bins=120, range=(0.4, 1.6), density=True, histtype="step", color=color,
                  lw=1.4, label=f"kb = {kb:g}")  # fmt: skip
    left.set_xlabel("relaxed bond length l1 / l_tri (linear springs)")
    left.set_ylabel("density")
    left.legend(fontsize=8)
    positive = [kb for kb in KB if kb > 0]
    for law, (name, line, marker) in LAWS.items():
        ratios = np.array([[r[0] for r in results[law, kb]] for kb in positive])
        right.errorbar(positive, ratios.mean(axis=1), yerr=ratios.std(axis=1), ls=line,
                       marker=marker, capsize=3, label=f"{name}, with bending")  # fmt: skip
        zero = np.array([r[0] for r in results[law, 0.0]])
        right.axhline(zero.mean(), ls=line, color="0.5", lw=1,
                      label=f"{name}, kb = 0: {zero.mean():.3f}")  # fmt: skip
    right.set_xscale("log")
    right.set_xlabel("bending stiffness kb (energy / rad^2, k = 1)")
    right.set_ylabel("shear modulus mu / mu0")
    right.legend(fontsize=8)
    fig.suptitle(f"Class I with bending (consecutive pairs), {args.realizations} realization(s), "
                 "LAMMPS")  # fmt: skip
    _common.save(fig, args, "bending_stiffness")

    mode = "quick" if args.quick else "default"
    size = _common.params(args, "I") or {"nx": 50, "ny": 58}
    lines = [
        "# Bending stiffness: class I with angle_style harmonic on consecutive pairs",
        "",
        f"{args.realizations} realization(s) (seeds {args.seeds[0]}..{args.seeds[-1]}), {mode} "
        f"size ({size}), LAMMPS engine, ftol 1e-10; mu from the virial stress (springs + "
        "angles) at gamma = +-1e-3, mu0 = sqrt(3) k / 4; rest angle = initial angle. mean "
        "|dtheta| is the mean |theta - theta0| of the relaxed network (rad); E_bend / E the "
        "bending share of the relaxed energy. Solver error bounds are not available with "
        "bending (no strong convexity); tests/test_shear.py checks LAMMPS against Newton within "
        "a linearized bound.",
        "",
        "| law | kb | mu / mu0 (mean ± std) | mean l1 | std l1 | E_bend / E | mean abs dtheta |",
        "|---|---|---|---|---|---|---|",
    ]
    for law, (name, _, _) in LAWS.items():
        for kb in KB:
            rows = results[law, kb]
            ratio = np.array([r[0] for r in rows])
            lengths = np.concatenate([r[1] for r in rows])
            share = np.mean([r[2] for r in rows])
            turn = np.mean([r[3] for r in rows])
            lines.append(
                f"| {name} | {kb:g} | {ratio.mean():.6g} ± {ratio.std():.2g} | "
                f"{lengths.mean():.5g} | {lengths.std():.5g} | {share:.3g} | {turn:.3g} |"
            )
    (args.out / "bending_stiffness.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[-2 * len(KB) :]))
    _common.finish(args)


if __name__ == "__main__":
    main()
