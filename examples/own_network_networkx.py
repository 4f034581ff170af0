"""Your own network from networkx: a honeycomb and a random geometric graph, relaxed and sheared.

Two graphs built by networkx, not by lmpnet: the honeycomb lattice
(``networkx.hexagonal_lattice_graph``, nodes labelled by tuples, positions in the ``pos``
attribute, every node moved uniformly in ``[-0.2, 0.2]^2`` by the realization's seed) and the
random geometric graph (``networkx.random_geometric_graph``: nodes uniform in the unit square,
joined closer than ``r``, scaled here to a square of side ``L``). ``Network.from_networkx``
converts each (held: a layer of width 1 at the cell's sides; nodes no held node reaches are
dropped and counted), LAMMPS relaxes it (harmonic law, zero rest length, boundary held), the
reference engine checks it within the error bounds, both laws' shear moduli are measured and
the pooled relaxed lengths ranked. The numbers are in ``own_network_networkx.md``.

    python examples/own_network_networkx.py [--quick] [--realizations N] [--out DIR]
"""

from __future__ import annotations

import warnings

import _common
import matplotlib.pyplot as plt
import networkx as nx
import numpy as np

import lmpnet
from lmpnet import plot
from lmpnet.analysis import bond_lengths
from lmpnet.errors import DroppedWarning
from lmpnet.shear import shear_modulus

SIZE = {"honeycomb": (24, 28), "geometric": (2696, 49.0, 1.2)}
QUICK = {"honeycomb": (8, 10), "geometric": (405, 19.0, 1.2)}


def honeycomb(rows: int, columns: int, seed: int) -> nx.Graph:
    graph = nx.hexagonal_lattice_graph(rows, columns, with_positions=True)
    rng = np.random.default_rng(seed)
    for node in graph.nodes:  # networkx's own node order: the draws follow it
        graph.nodes[node]["pos"] = tuple(np.array(graph.nodes[node]["pos"])
                                         + rng.uniform(-0.2, 0.2, 2))  # fmt: skip
    return graph


def geometric(n: int, side: float, radius: float, seed: int) -> nx.Graph:
    graph = nx.random_geometric_graph(n, radius / side, seed=seed)
    for node in graph.nodes:
        graph.nodes[node]["pos"] = tuple(side * np.array(graph.nodes[node]["pos"]))
    return graph


def measure(graph: nx.Graph) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedWarning)  # counted in the table instead
        net = lmpnet.Network.from_networkx(graph, boundary=lmpnet.Boundary.layer(1.0))
    relaxed = lmpnet.relax(net, "harmonic", engine="lammps")
    exact = lmpnet.relax(net, "harmonic", engine="reference", ftol=1e-11)
    distance = float(np.linalg.norm(relaxed.positions - exact.positions))
    assert distance <= relaxed.error_bound + exact.error_bound, "the engines disagree"
    return {"graph": graph, "network": net, "relaxed": relaxed, "distance": distance,
            "bound": relaxed.error_bound + exact.error_bound,
            "dropped": graph.number_of_nodes() - net.n_nodes,
            "moduli": {law: shear_modulus(net, law, "lammps").ratio
                       for law in ("harmonic", "quartic")}}  # fmt: skip


def main(argv=None) -> None:
    args = _common.parse(__doc__.splitlines()[0], argv)
    size = QUICK if args.quick else SIZE
    runs = {"honeycomb": [measure(honeycomb(*size["honeycomb"], seed)) for seed in args.seeds],
            "geometric": [measure(geometric(*size["geometric"], seed)) for seed in args.seeds]}
    rows = ["", "| graph | seed | graph nodes / edges | kept nodes / edges | dropped nodes "
            "| mean degree | mu/mu0 harmonic | mu/mu0 quartic | LAMMPS - reference (bound) |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    rankings: dict = {}
    for name, results in runs.items():
        for seed, r in zip(args.seeds, results, strict=True):
            g, net = r["graph"], r["network"]
            rows.append(f"| {name} | {seed} | {g.number_of_nodes()} / {g.number_of_edges()} | "
                        f"{net.n_nodes} / {net.n_edges} | {r['dropped']} | "
                        f"{net.degree.mean():.3f} | {r['moduli']['harmonic']:.4f} | "
                        f"{r['moduli']['quartic']:.4f} | {r['distance']:.1e} "
                        f"({r['bound']:.1e}) |")  # fmt: skip
        lengths = np.concatenate([bond_lengths(r["relaxed"]) for r in results])
        _common.rank_with_collapsed(rankings, f"{name}, relaxed bond length", lengths)
    notes = ["networkx graphs converted by Network.from_networkx, held in a layer of width 1 "
             "at the cell's sides; harmonic law, zero rest length, k = 1; LAMMPS, checked "
             f"against the reference. Sizes: {size}.", *rows]  # fmt: skip
    _common.write_verdicts(args, "own_network_networkx", "Your own network, from networkx",
                           rankings, notes)  # fmt: skip

    fig, axes = plt.subplots(1, 2, figsize=(12, 5.6), layout="constrained")
    for ax, (name, results) in zip(axes, runs.items(), strict=True):
        first = results[0]["relaxed"]
        plot.network(ax, first, color_by=first.stretches, colorbar="stretch l1 / l0",
                     linewidth=0.4)  # fmt: skip
        ax.set_title(f"{name} (networkx), relaxed: mu/mu0 = "
                     f"{results[0]['moduli']['harmonic']:.3f}")  # fmt: skip
        ax.set_aspect("equal")
        ax.set_axis_off()
    _common.save(fig, args, "own_network_networkx")
    _common.finish(args)


if __name__ == "__main__":
    main()
