"""Appendix: node-degree distributions of the four classes.

The degree of a node is its number of springs. Relaxation moves nodes but changes no spring, so
the distributions are those of the initial networks, pooled over the realizations (this script
does not run LAMMPS): (a) every node, (b) interior nodes only (the held boundary nodes have
fewer neighbours by construction). Classes I and II share the lattice's topology: every interior
node has degree 6. For III and IV the interior degrees are ranked against the four laws in
``appendix_degrees.md/.json``, with a caveat: degrees are small integers, and continuous laws
fitted to tied integer data are rejected by KS and Anderson-Darling whatever their shape.

    python examples/appendix_degrees.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import _common
import matplotlib.pyplot as plt
import numpy as np

from lmpnet import plot
from lmpnet.analysis import degrees, pooled, rank

KINDS = ("I", "III", "IV")  # II has the topology of I


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    everything, interior, rankings = {}, {}, {}
    for kind in KINDS:
        nets = [_common.network(args, kind, seed=s) for s in args.seeds]
        label = "I and II" if kind == "I" else _common.LABELS[kind]
        everything[label] = pooled(degrees, nets)
        interior[label] = pooled(degrees, nets, interior_only=True)
        if kind != "I":
            rankings[f"{label}, interior degrees"] = rank(interior[label].astype(float))
        for name, d in (("all", everything[label]), ("interior", interior[label])):
            print(f"class {label}, {name} nodes: mean degree {d.mean():.3f}, "
                  f"fractions {np.round(np.bincount(d) / d.size, 4).tolist()}")  # fmt: skip
    colours = [plot.CLASS_COLORS[k] for k in KINDS]
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.4), layout="constrained")
    plot.degree_distribution(left, everything, colors=colours)
    left.set_title("(a) all nodes")
    plot.degree_distribution(right, interior, colors=colours)
    right.set_title("(b) interior nodes")
    for ax in (left, right):
        ax.set_yscale("log")
        ax.set_ylim(1e-5, 1.5)
    fig.suptitle(f"Node degrees ({args.realizations} realizations pooled; topology only)")
    _common.save(fig, args, "appendix_degrees")
    _common.write_verdicts(
        args, "appendix_degrees", "Appendix: interior node degrees against four laws", rankings,
        notes=[
            "Measure: degree of the interior nodes (topology; relaxation does not change it). "
            "Classes I and II: every interior node has degree 6, no law to fit.",
            "Caveat: degrees are small integers; continuous laws fitted to tied integer data are "
            "rejected whatever their shape, so read the ranking as a comparison of shapes only.",
        ],
    )  # fmt: skip
    _common.finish(args)


if __name__ == "__main__":
    main()
