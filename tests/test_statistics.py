"""Tests of lmpnet.statistics: the appendix statistics and their markdown table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lmpnet import Network, ParameterError, Relaxed, make_network
from lmpnet.statistics import (
    SCALARS,
    TABLE_COLUMNS,
    ensemble_statistics,
    network_statistics,
    statistics_table,
)


def chain() -> Network:
    """Two held ends at (0, 0), (2, 0) and a free middle node at (1, 1/2): l0 = sqrt(5)/2."""
    return Network(
        positions=[[0.0, 0.0], [2.0, 0.0], [1.0, 0.5]],
        edges=[[0, 2], [2, 1]],
        boundary=np.array([True, True, False]),
    )


def relaxed_state(network: Network, positions) -> Relaxed:
    """A hand-made Relaxed at ``positions`` (no engine involved)."""
    x = np.asarray(positions, dtype=float)
    d = network.bond_vectors(x)
    lengths = np.linalg.norm(d, axis=1)
    return Relaxed(
        network=network,
        law="harmonic",
        engine="reference",
        positions=x,
        energy=float(0.5 * np.sum(network.k * lengths**2)),
        bond_vectors=d,
        bond_lengths=lengths,
        bond_forces=network.k * lengths,
        converged=True,
        residual=0.0,
        force_norm=0.0,
        ftol=1e-10,
        iterations=1,
        evaluations=1,
        stop_reason="hand-made",
    )


# -- network_statistics -----------------------------------------------------------------------


def test_network_statistics_by_hand():
    net = chain()
    stats = network_statistics(net)
    assert set(stats) == {*SCALARS, "degree_histogram"}
    assert stats["n_nodes"] == 3
    assert stats["n_edges"] == 2
    assert stats["mean_initial_length"] == pytest.approx(math.sqrt(5) / 2, rel=1e-15)
    assert stats["mean_degree"] == pytest.approx(4 / 3)
    assert stats["degree_histogram"] == {1: 2, 2: 1}
    assert math.isnan(stats["mean_relaxed_over_initial"])


def test_relaxed_ratio_by_hand():
    # Middle node relaxed to (1, 0) (the harmonic zero-rest-length answer): l1 = 1 for both.
    net = chain()
    stats = network_statistics(net, relaxed_state(net, [[0, 0], [2, 0], [1, 0]]))
    assert stats["mean_relaxed_over_initial"] == pytest.approx(2 / math.sqrt(5), rel=1e-15)


def test_relaxed_ratio_is_a_ratio_of_means_not_a_mean_of_stretches():
    # Unequal initial lengths: l0 = (1, 3); relaxed middle at (2, 0) gives l1 = (2, 2).
    net = Network(
        positions=[[0.0, 0.0], [4.0, 0.0], [1.0, 0.0]],
        edges=[[0, 2], [2, 1]],
        boundary=np.array([True, True, False]),
        cell=(0.0, -1.0, 4.0, 1.0),
    )
    relaxed = relaxed_state(net, [[0, 0], [4, 0], [2, 0]])
    stats = network_statistics(net, relaxed)
    assert stats["mean_initial_length"] == pytest.approx(2.0)
    assert stats["mean_relaxed_over_initial"] == pytest.approx(1.0)
    assert np.mean(relaxed.stretches) == pytest.approx((2 + 2 / 3) / 2)  # not what we report


def test_initial_length_is_in_units_of_l_tri():
    net = chain().replace(l_tri=0.5)
    assert network_statistics(net)["mean_initial_length"] == pytest.approx(math.sqrt(5))


def test_relaxed_of_another_network_is_refused():
    other = Network(
        positions=[[0.0, 0.0], [2.0, 0.0], [1.0, 0.7]],
        edges=[[0, 2], [2, 1]],
        boundary=np.array([True, True, False]),
    )
    with pytest.raises(ParameterError, match="not of"):
        network_statistics(chain(), relaxed_state(other, other.positions))
    with pytest.raises(ParameterError, match="relaxed"):
        network_statistics(chain(), relaxed="state")
    with pytest.raises(ParameterError, match="network"):
        network_statistics("I")


def test_relaxed_of_an_identical_copy_is_accepted():
    net = chain()
    copy = net.replace()
    stats = network_statistics(copy, relaxed_state(net, [[0, 0], [2, 0], [1, 0]]))
    assert stats["mean_relaxed_over_initial"] == pytest.approx(2 / math.sqrt(5))


def test_class_i_statistics_match_the_paper():
    stats = network_statistics(make_network("I", seed=3))
    assert (stats["n_nodes"], stats["n_edges"]) == (2900, 8485)
    assert round(stats["mean_degree"], 2) == 5.85
    assert sum(stats["degree_histogram"].values()) == 2900
    assert sum(d * c for d, c in stats["degree_histogram"].items()) == 2 * 8485
    assert list(stats["degree_histogram"]) == sorted(stats["degree_histogram"])


def test_with_the_reference_engine():
    from lmpnet import relax

    net = chain()
    stats = network_statistics(net, relax(net, engine="reference"))
    assert stats["mean_relaxed_over_initial"] == pytest.approx(2 / math.sqrt(5), rel=1e-9)


# -- ensemble_statistics ----------------------------------------------------------------------


def test_ensemble_mean_std_and_pooled_histogram():
    nets = [make_network("IV", seed=s, n_nodes=300, side=17.0) for s in range(4)]
    singles = [network_statistics(n) for n in nets]
    stats = ensemble_statistics(nets)
    assert stats["n_realizations"] == 4
    for key in ("n_nodes", "n_edges", "mean_initial_length", "mean_degree"):
        values = [s[key] for s in singles]
        assert stats[key] == pytest.approx(np.mean(values))
        assert stats[key + "_std"] == pytest.approx(np.std(values, ddof=1))
    assert math.isnan(stats["mean_relaxed_over_initial"])
    assert math.isnan(stats["mean_relaxed_over_initial_std"])
    pooled = stats["degree_histogram"]
    assert sum(pooled.values()) == sum(n.n_nodes for n in nets)
    for degree in pooled:
        assert pooled[degree] == sum(s["degree_histogram"].get(degree, 0) for s in singles)
    assert list(pooled) == sorted(pooled)


def test_ensemble_ddof():
    nets = [make_network("IV", seed=s, n_nodes=300, side=17.0) for s in range(3)]
    edges = [n.n_edges for n in nets]
    assert ensemble_statistics(nets, ddof=0)["n_edges_std"] == pytest.approx(np.std(edges))
    single = ensemble_statistics(nets[:1])
    assert single["n_edges"] == nets[0].n_edges
    assert math.isnan(single["n_edges_std"])
    assert ensemble_statistics(nets[:1], ddof=0)["n_edges_std"] == 0.0
    for bad in (-1, 1.0, True):
        with pytest.raises(ParameterError, match="ddof"):
            ensemble_statistics(nets, ddof=bad)


def test_ensemble_item_forms_agree():
    net = chain()
    relaxed = relaxed_state(net, [[0, 0], [2, 0], [1, 0]])
    from_relaxed = ensemble_statistics([relaxed, relaxed])
    from_pairs = ensemble_statistics([(net, relaxed), (net, relaxed)])
    assert from_relaxed == from_pairs
    assert from_relaxed["mean_relaxed_over_initial"] == pytest.approx(2 / math.sqrt(5))
    assert from_relaxed["mean_relaxed_over_initial_std"] == 0.0
    assert from_relaxed["degree_histogram"] == {1: 4, 2: 2}
    no_state = ensemble_statistics([(net, None), net])
    assert math.isnan(no_state["mean_relaxed_over_initial"])


def test_ensemble_accepts_a_generator():
    stats = ensemble_statistics(chain() for _ in range(2))
    assert stats["n_realizations"] == 2


def test_ensemble_bad_items():
    net = chain()
    relaxed = relaxed_state(net, [[0, 0], [2, 0], [1, 0]])
    with pytest.raises(ParameterError, match="empty"):
        ensemble_statistics([])
    with pytest.raises(ParameterError, match=r"items\[1\]"):
        ensemble_statistics([net, "II"])
    with pytest.raises(ParameterError, match=r"items\[0\]"):
        ensemble_statistics([(net, relaxed, None)])
    with pytest.raises(ParameterError, match="1 of 2 items have a relaxed state"):
        ensemble_statistics([relaxed, net])


# -- statistics_table -------------------------------------------------------------------------


def table_cells(table: str) -> list[list[str]]:
    return [[c.strip() for c in line.strip().strip("|").split("|")] for line in table.split("\n")]


def test_table_shape():
    rows = {
        "I": network_statistics(make_network("I", seed=1)),
        "III": network_statistics(make_network("III", seed=1)),
        "IV": ensemble_statistics(
            [make_network("IV", seed=s, n_nodes=300, side=17.0) for s in range(3)]
        ),
    }
    table = statistics_table(rows)
    assert not table.endswith("\n")
    cells = table_cells(table)
    assert len(cells) == 2 + len(rows)
    assert all(len(line) == 1 + len(TABLE_COLUMNS) for line in cells)
    assert cells[0] == [
        "class",
        "edges",
        "initial mean length / l_tri",
        "relaxed / initial mean length",
        "mean degree",
    ]
    assert cells[1] == ["---"] + ["---:"] * len(TABLE_COLUMNS)
    assert [line[0] for line in cells[2:]] == ["I", "III", "IV"]
    assert cells[2][1] == "8485"
    assert cells[2][3] == "n/a"
    assert cells[2][4] == "5.85"
    assert cells[3][1:2] + cells[3][4:] == ["6364", "4.39"]
    iv = cells[4]
    assert all(" ± " in c for c in (iv[1], iv[2], iv[4]))
    assert iv[3] == "n/a"
    mean, std = iv[1].split(" ± ")
    assert float(mean) == pytest.approx(rows["IV"]["n_edges"], abs=0.5)
    assert float(std) == pytest.approx(rows["IV"]["n_edges_std"], abs=0.5)


def test_table_values_and_formats():
    net = chain()
    relaxed = relaxed_state(net, [[0, 0], [2, 0], [1, 0]])
    cells = table_cells(statistics_table({"a|b": network_statistics(net, relaxed)}, label="net"))
    assert cells[0][0] == "net"
    # The label's pipe is escaped, so splitting on "|" sees "a\" and "b": check the raw line.
    line = statistics_table({"a|b": network_statistics(net, relaxed)}).split("\n")[2]
    assert line == r"| a\|b | 2 | 1.1180 | 0.8944 | 1.33 |"
    assert table_cells(statistics_table({}))[1:] == [["---"] + ["---:"] * 4]


def test_table_nan_std_is_left_out():
    row = {"n_edges": 10.0, "n_edges_std": math.nan, "mean_degree": 3.0, "mean_degree_std": 0.5}
    cells = table_cells(statistics_table({"x": row}))[2]
    assert cells == ["x", "10", "n/a", "n/a", "3.00 ± 0.50"]
