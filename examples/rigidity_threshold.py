"""Rigidity threshold: class III networks of springs at rest across mean degree z = 4.5 -> 3.5.

Class III networks with ``rest_length = l0`` (unstressed: with lmpnet's default zero rest
length every spring is in tension and nothing is ever floppy) at deletion fractions spanning
``z = 4.5 -> 3.5``, ``min_degree = 3`` (deletion reaches ``z ~ 3.2`` with it; lower it for
more). Per realization (lmpnet.rigidity): the linear shear modulus ``mu / mu_affine`` (sparse
least squares), split into the part of the springs joining two held nodes and the network's;
the floppy modes per node (pebble game, held boundary) and Maxwell's lower bound
``max(0, 2 M - E_free) / N``; the fraction of the edges in the largest rigid cluster of the free
network and in the held boundary's cluster. For the first seed, LAMMPS shears three of the
networks (``gamma = 1e-3``) and its modulus is set against the linear one, with
:func:`lmpnet.rigidity.classify_modulus`'s verdict. ``rigidity_threshold.md`` has the numbers.
Default: 3 realizations (``--realizations`` to change) at the paper's size.

    python examples/rigidity_threshold.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import sys
import time
import warnings

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import rigidity as rg
from lmpnet.shear import shear_modulus

FRACTIONS = (0.23, 0.26, 0.28, 0.30, 0.31, 0.32, 0.33, 0.34, 0.36, 0.38, 0.40)
"""Deletion fractions: z = 5.85 (1 - f) from 4.50 to 3.51 on the 50 x 58 lattice."""
LAMMPS_FRACTIONS = (0.26, 0.32, 0.38)
MIN_DEGREE = 3
GAMMA = 1e-3
AT_REST = "perturbed"  # springs at rest where they are: the boundary is held there too


def measure(net) -> dict:
    t0 = time.perf_counter()
    report = rg.rigidity(net)
    lin = report.linear
    n = net.n_nodes
    return {
        "z": report.maxwell.mean_degree,
        "mu_ratio": lin.ratio,
        "network_ratio": lin.mu_network / lin.mu_affine,
        "held_ratio": lin.mu_held / lin.mu_affine,
        "floppy_per_node": report.floppy_modes / n,
        "maxwell_per_node": report.maxwell.floppy_bound / n,
        "largest_cluster": report.free.largest_cluster_fraction(),
        "ground_cluster": report.ground_fraction,
        "spans": report.spans,
        "verdict": rg.classify_modulus(net, report=report).verdict,
        "seconds": time.perf_counter() - t0,
        "pebble_seconds": report.held.seconds["game"] + report.held.seconds["clusters"],
        "lsmr_seconds": lin.seconds,
        "report": report,
    }


def main(argv=None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--quick" not in argv and not any(a.startswith("--realizations") for a in argv):
        argv += ["--realizations", "3"]
    args = _common.parse(__doc__.splitlines()[0], argv)
    rows = []
    for f in FRACTIONS:
        results = []
        for seed in args.seeds:
            net = _common.network(args, "III", seed=seed, delete_fraction=f,
                                  min_degree=MIN_DEGREE, boundary_at=AT_REST)  # fmt: skip
            results.append(measure(net.replace(rest_length=net.l0)))
        rows.append((f, results))
        z = np.mean([r["z"] for r in results])
        print(f"f = {f:.2f}, z = {z:.3f}: mu/mu_aff "
              f"{np.mean([r['mu_ratio'] for r in results]):.4f}, floppy/N "
              f"{np.mean([r['floppy_per_node'] for r in results]):.4f}, largest cluster "
              f"{np.mean([r['largest_cluster'] for r in results]):.3f}", flush=True)  # fmt: skip

    checks = []
    for f in LAMMPS_FRACTIONS:
        net = _common.network(args, "III", delete_fraction=f, min_degree=MIN_DEGREE,
                              boundary_at=AT_REST)
        net = net.replace(rest_length=net.l0)
        lin = rg.linear_modulus(net)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            lammps = shear_modulus(net, "harmonic", "lammps", gamma=GAMMA, strict=False)
        seconds = time.perf_counter() - t0
        verdict = rg.classify_modulus(lammps.relaxed, lammps.mu)
        checks.append((f, net, lin, lammps, verdict, seconds, rg.strain_limit(net, lin)))
        print(f"LAMMPS f = {f}: mu = {lammps.mu:.6g}, linear {lin.mu:.6g}: {verdict.verdict}")

    def column(key):
        return np.array([[r[key] for r in results] for _, results in rows])

    z = column("z").mean(axis=1)

    def errorbars(ax, series, style="marker"):
        """Mean and std over the realizations of each ``(key, label, marker)`` against z."""
        for key, label, marker in series:
            values = column(key)
            ax.errorbar(z, values.mean(axis=1), yerr=values.std(axis=1), capsize=3,
                        label=label, **{style: marker})  # fmt: skip

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), layout="constrained")
    ax = axes[0]
    errorbars(ax, (("mu_ratio", "mu (linear, all springs)", "o"),
                   ("network_ratio", "network part (edges with a free node)", "s"),
                   ("held_ratio", "held-held springs", "^")))  # fmt: skip
    lam = [(c[1], c[3].mu / c[2].mu_affine) for c in checks]
    ax.plot([2 * n.n_edges / n.n_nodes for n, _ in lam], [v for _, v in lam], "kx", ms=9,
            label=f"LAMMPS, gamma = {GAMMA:g} (seed {args.seeds[0]})")  # fmt: skip
    ax.set_yscale("log")
    ax.set_ylabel("shear modulus / affine modulus")
    ax.set_title("linear modulus of the unstressed network")
    ax = axes[1]
    errorbars(ax, (("floppy_per_node", "floppy modes (pebbles)", "o"),
                   ("maxwell_per_node", "Maxwell bound", "--")), style="fmt")  # fmt: skip
    ax.set_ylabel("per node")
    ax.set_title("floppy modes, boundary held")
    ax = axes[2]
    errorbars(ax, (("largest_cluster", "largest rigid cluster (free)", "o"),
                   ("ground_cluster", "held boundary's cluster", "s")))  # fmt: skip
    ax.set_ylabel("fraction of the edges")
    ax.set_title("rigid clusters")
    for ax in axes:
        ax.axvline(4.0, color="0.5", ls=":", lw=1)
        ax.set_xlabel("mean degree z")
        ax.invert_xaxis()
        ax.legend(fontsize=8)
    size = "quick size" if args.quick else "50 x 58"
    fig.suptitle(f"Class III at rest (rest_length = l0, min_degree = {MIN_DEGREE}), {size}, "
                 f"mean ± std over {args.realizations} realizations")  # fmt: skip
    _common.save(fig, args, "rigidity_threshold")

    header = ("| f | z | mu/mu_aff | network/mu_aff | held/mu_aff | floppy/N | Maxwell/N | "
              "largest cluster | ground cluster | spanning | verdicts | s/network |")  # fmt: skip
    lines = [
        "# Rigidity threshold: class III networks at rest",
        "",
        f"{args.realizations} realization(s) (seeds {args.seeds[0]}..{args.seeds[-1]}), "
        f"{'quick' if args.quick else 'default'} size, rest_length = l0, "
        f"min_degree = {MIN_DEGREE}; mean (± std) per deletion fraction f. mu_aff = (1/A) "
        "sum c2 (n_x r_y)^2; network = edges with a free node; held = edges joining two held "
        "nodes; floppy modes from the pebble game with the boundary held; largest cluster: "
        "fraction of the edges in the largest rigid cluster of the free network; ground: in "
        "the held boundary's cluster; spanning: realizations with a rigid cluster joining the "
        "bottom and top held rows.",
        "",
        header,
        "|" + "---|" * (header.count("|") - 1),
    ]
    for f, results in rows:

        def ms(key, digits=4, results=results):
            v = np.array([r[key] for r in results], dtype=float)
            return f"{v.mean():.{digits}f} ± {v.std():.{digits}f}"

        verdicts = [r["verdict"] for r in results]
        lines.append(
            f"| {f:.2f} | {ms('z', 3)} | {ms('mu_ratio')} | {ms('network_ratio')} | "
            f"{ms('held_ratio')} | {ms('floppy_per_node')} | {ms('maxwell_per_node')} | "
            f"{ms('largest_cluster', 3)} | {ms('ground_cluster', 3)} | "
            f"{sum(r['spans'] for r in results)}/{len(results)} | "
            f"{verdicts.count('rigid')} rigid, {verdicts.count('floppy')} floppy | "
            f"{ms('seconds', 1)} |"
        )
    timing = [(r["pebble_seconds"], r["lsmr_seconds"]) for _, rs in rows for r in rs]
    pebble, lsmr = np.array(timing).T
    lines += [
        "",
        f"Timings per network ({'quick' if args.quick else '2900 nodes'}): pebble game with "
        f"clusters {pebble.mean():.2f} s (max {pebble.max():.2f}), free-network game about the "
        f"same, LSMR {lsmr.mean():.2f} s (max {lsmr.max():.2f}).",
        "",
        f"## LAMMPS against the linear modulus (seed {args.seeds[0]}, gamma = {GAMMA:g}, "
        "ftol = 1e-10, harmonic law, virial stress)",
        "",
        "gamma* = lambda_min / |d lambda_min / d gamma| (lmpnet.rigidity.strain_limit): the "
        "linear response holds for gamma << gamma*, the relative truncation is ~(gamma / "
        "gamma*)^2; gamma* = 0 with a floppy mode (no linear regime).",
        "",
        "| f | z | LAMMPS mu | linear mu | relative difference | gamma* | cg iterations (+, -) | "
        "seconds | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for f, net, lin, lammps, verdict, seconds, limit in checks:
        its = ", ".join(str(s.iterations) for s in lammps.sheared)
        lines.append(
            f"| {f:.2f} | {2 * net.n_edges / net.n_nodes:.3f} | {lammps.mu:.6g} | {lin.mu:.6g} | "
            f"{(lammps.mu - lin.mu) / lin.mu:.2e} | {limit:.2g} | {its} | {seconds:.1f} | "
            f"{verdict.verdict} |"
        )
    lines += ["", "Verdicts:", ""] + [f"- f = {c[0]:.2f}: {c[4].reason}" for c in checks]
    (args.out / "rigidity_threshold.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out / 'rigidity_threshold.md'}")
    _common.finish(args)


if __name__ == "__main__":
    main()
