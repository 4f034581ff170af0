"""Your own network, made by LAMMPS: a random crosslinked network read, relaxed, sheared, ranked.

No one here builds these networks by hand. LAMMPS itself (the wheel, loaded through lmpnet: no
LD_LIBRARY_PATH) puts ``n`` atoms at random in a square box of side ``L`` (``create_atoms
random``, no two closer than 0.4), crosslinks every pair closer than 0.9 with a bond of type 1
and every pair between 0.9 and 1.2 with a bond of type 2 (``create_bonds many``), both
``bond_style harmonic`` with ``r0 = 0`` and ``K = 0.5`` and ``1.5``, sets the atoms within 1 of
the box's sides to type 2 and writes its data file (``write_data``). lmpnet reads the file with
the held boundary given by the atom type (``Boundary.types(2)``; the isolated atoms and small
pieces no held atom reaches are dropped and counted), so every spring has the stiffness LAMMPS
gave it, ``k = 2K`` (1 and 3). Each network is relaxed by LAMMPS with the boundary held (the
harmonic law, LAMMPS's own ``K (r - r0)^2``), checked against the reference engine (exact
sparse solve) within the two error bounds, sheared (``mu / mu0`` for the harmonic and the
quartic law, ``mu0 = sqrt(3)/4 <k>``), and its relaxed bond lengths are pooled over the
realizations and ranked against the four laws. The numbers are in ``own_network_lammps.md``.

    python examples/own_network_lammps.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

import _common
import matplotlib.pyplot as plt
import numpy as np

import lmpnet
from lmpnet import plot, readers
from lmpnet.analysis import bond_lengths
from lmpnet.engines.lammps.library import lammps_class
from lmpnet.errors import DroppedWarning
from lmpnet.shear import shear_modulus

SIZE = {"n_atoms": 2696, "side": 49.0}  # class IV's density: 1.12 nodes per l_tri^2
QUICK = {"n_atoms": 405, "side": 19.0}
CUTOFFS = (0.9, 1.2)  # bond type 1 below the first, type 2 up to the second
K = (0.5, 1.5)  # LAMMPS harmonic K of the two types: k = 2K = 1 and 3


def crosslinked_network(path: Path, n_atoms: int, side: float, seed: int) -> dict:
    """LAMMPS builds the network and writes ``path``; returns what LAMMPS reports of it."""
    lmp = lammps_class()(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    commands = [
        "units lj", "dimension 2", "atom_style bond", "boundary f f p",
        f"region box block 0 {side} 0 {side} -0.5 0.5",
        "create_box 2 box bond/types 2 extra/bond/per/atom 24",
        "mass * 1.0",
        f"create_atoms 1 random {n_atoms} {seed} NULL overlap 0.4 maxtry 1000",
        f"pair_style zero {CUTOFFS[1] + 0.3}", "pair_coeff * *",
        "bond_style harmonic", f"bond_coeff 1 {K[0]} 0.0", f"bond_coeff 2 {K[1]} 0.0",
        # Keep 1-3 and 1-4 pairs in the neighbour list: with the default special_bonds (0 0 0)
        # the second create_bonds skips every pair the first left with a common neighbour
        # (measured: 723 bonds instead of 1123 at 405 atoms). 1-2 must stay 0 (create_bonds).
        "special_bonds lj 0.0 1.0 1.0",
        f"create_bonds many all all 1 0.0 {CUTOFFS[0]}",
        f"create_bonds many all all 2 {CUTOFFS[0]} {CUTOFFS[1]}",
        f"region inside block 1 {side - 1} 1 {side - 1} INF INF side out",
        "set region inside type 2",
        f"write_data {path}",
    ]  # fmt: skip
    try:
        for command in commands:
            lmp.command(command)
        return {"atoms": lmp.get_natoms(), "bonds": int(lmp.get_thermo("bonds"))}
    finally:
        lmp.close()


def one_network(folder: Path, size: dict, seed: int) -> dict:
    """Make, read, relax on both engines, shear: one realization's numbers."""
    path = folder / f"crosslinked_{seed}.data"
    t0 = time.perf_counter()
    made = crosslinked_network(path, seed=1000 + seed, **size)
    t1 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedWarning)  # counted in the reading instead
        reading = readers.read(path, boundary=readers.Boundary.types(2))
    net = reading.network
    t2 = time.perf_counter()
    relaxed = lmpnet.relax(net, "harmonic", engine="lammps")
    exact = lmpnet.relax(net, "harmonic", engine="reference", ftol=1e-11)
    t3 = time.perf_counter()
    moduli = {law: shear_modulus(net, law, "lammps") for law in ("harmonic", "quartic")}
    check = shear_modulus(exact)
    t4 = time.perf_counter()
    return {
        "seed": seed, "made": made, "reading": reading, "relaxed": relaxed,
        "distance": float(np.linalg.norm(relaxed.positions - exact.positions)),
        "bound": relaxed.error_bound + exact.error_bound, "moduli": moduli,
        "modulus_gap": abs(moduli["harmonic"].mu - check.mu),
        "modulus_bound": moduli["harmonic"].error_bound + check.error_bound,
        "timings": {"make": t1 - t0, "read": t2 - t1, "relax": t3 - t2, "shear": t4 - t3},
    }  # fmt: skip


def table(runs: list[dict]) -> list[str]:
    rows = ["", "| seed | LAMMPS atoms / bonds | kept nodes / edges | held | dropped nodes "
            "(pieces) | mean degree | mu/mu0 harmonic | mu/mu0 quartic | LAMMPS - reference "
            "(bound) | make, read, relax, shear (s) |",
            "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for r in runs:
        net, reading, m = r["reading"].network, r["reading"], r["moduli"]
        t = r["timings"]
        rows.append(
            f"| {r['seed']} | {r['made']['atoms']} / {r['made']['bonds']} | {net.n_nodes} / "
            f"{net.n_edges} | {int(net.boundary.sum())} | {reading.dropped_nodes} "
            f"({reading.dropped_pieces}) | {net.degree.mean():.3f} | "
            f"{m['harmonic'].ratio:.4f} | {m['quartic'].ratio:.4f} | {r['distance']:.1e} "
            f"({r['bound']:.1e}) | {t['make']:.2f}, {t['read']:.2f}, {t['relax']:.2f}, "
            f"{t['shear']:.2f} |"
        )
    ratios = {law: np.array([r["moduli"][law].ratio for r in runs]) for law in ("harmonic",
                                                                                 "quartic")}
    rows += ["", "mu/mu0 (mean ± std over realizations): "
             + ", ".join(f"{law} {v.mean():.4f} ± {v.std():.4f}" for law, v in ratios.items()),
             "", "Engines: every LAMMPS relaxation is within the sum of the two error bounds of "
             "the exact reference solve (column 'LAMMPS - reference', 2-norm over all nodes); "
             "harmonic moduli differ by at most "
             f"{max(r['modulus_gap'] for r in runs):.1e} (bounds up to "
             f"{max(r['modulus_bound'] for r in runs):.1e})."]  # fmt: skip
    return rows


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    size = QUICK if args.quick else SIZE
    with tempfile.TemporaryDirectory() as folder:
        runs = [one_network(Path(folder), size, seed) for seed in args.seeds]
    for r in runs:
        assert r["distance"] <= r["bound"], "LAMMPS and the reference disagree"
    lengths = np.concatenate([bond_lengths(r["relaxed"]) for r in runs])
    rankings: dict = {}
    ranking = _common.rank_with_collapsed(rankings, "relaxed bond length", lengths)
    notes = [f"LAMMPS-made networks of {size['n_atoms']} random atoms in a square of side "
             f"{size['side']:g}, create_bonds many below {CUTOFFS[0]} (K = {K[0]}) and up to "
             f"{CUTOFFS[1]} (K = {K[1]}), held: atom type 2 (within 1 of the sides); "
             "harmonic law, zero rest length, read with k = 2K.", *table(runs)]  # fmt: skip
    _common.write_verdicts(args, "own_network_lammps", "Your own network, made by LAMMPS",
                           rankings, notes)  # fmt: skip

    first = runs[0]["relaxed"]
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.4), layout="constrained")
    plot.network(axes[0], runs[0]["reading"].network, linewidth=0.3)
    axes[0].set_title(f"as LAMMPS made it (seed {args.seeds[0]}): "
                      f"{first.network.n_nodes} nodes, {first.network.n_edges} springs")
    plot.network(axes[1], first, color_by=first.stretches, colorbar="stretch l1 / l0",
                 linewidth=0.4)  # fmt: skip
    axes[1].set_title("relaxed by LAMMPS, boundary held")
    plot.law_panel(axes[2], ranking, unit=" / l_tri",
                   title=f"relaxed lengths, {len(runs)} realization(s): best {ranking.best}")
    for ax in axes[:2]:
        ax.set_aspect("equal")
        ax.set_axis_off()
    _common.save(fig, args, "own_network_lammps")
    _common.finish(args)


if __name__ == "__main__":
    main()
