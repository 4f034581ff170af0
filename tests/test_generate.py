"""Tests of lmpnet.generate: the paper's four network classes."""

from __future__ import annotations

import re

import numpy as np
import pytest

from lmpnet import Network, ParameterError, make_network
from lmpnet.generate import (
    CLASSES,
    length_disorder,
    nearest_neighbour,
    stiffness_disorder,
    topological_disorder,
    triangular_lattice,
)

ROW = np.sqrt(3) / 2
KINDS = ("I", "II", "III", "IV")
SEED_ARRAYS = ("positions", "edges", "boundary", "k", "l0", "rest_length", "stiffness_disorder")


@pytest.fixture(scope="module")
def class_i() -> Network:
    return make_network("I", seed=11)


def mean_degree(net: Network) -> float:
    return 2 * net.n_edges / net.n_nodes


def edge_set(net: Network) -> set[tuple[int, int]]:
    return set(map(tuple, np.sort(net.edges, axis=1).tolist()))


# -- reproducibility --------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_same_seed_same_network_bit_for_bit(kind):
    a, b = make_network(kind, seed=5), make_network(kind, seed=5)
    for name in SEED_ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.kind, a.seed, dict(a.params), a.cell) == (kind, 5, dict(b.params), b.cell)


@pytest.mark.parametrize("kind", KINDS)
def test_other_seed_other_network(kind):
    # Class II at its default p = 1 switches every edge whatever the seed: use p = 1/2.
    params = {"stiffness_fraction": 0.5} if kind == "II" else {}
    a, b = make_network(kind, seed=5, **params), make_network(kind, seed=6, **params)
    assert not np.array_equal(a.positions, b.positions)
    if kind in ("II", "III"):
        changed = "stiffness_disorder" if kind == "II" else "edges"
        assert not np.array_equal(getattr(a, changed), getattr(b, changed))


def test_numpy_integer_seed_is_accepted():
    a, b = make_network("I", seed=np.int64(4)), make_network("I", seed=4)
    assert np.array_equal(a.positions, b.positions) and a.seed == 4 and type(a.seed) is int


def test_generators_are_the_classes():
    assert list(CLASSES.items()) == [
        ("I", length_disorder),
        ("II", stiffness_disorder),
        ("III", topological_disorder),
        ("IV", nearest_neighbour),
    ]
    for kind, generator in CLASSES.items():
        a, b = make_network(kind, seed=2), generator(2)
        assert np.array_equal(a.positions, b.positions) and np.array_equal(a.edges, b.edges)


# -- class I and the lattice ------------------------------------------------------------------


def test_class_i_counts(class_i):
    assert (class_i.n_nodes, class_i.n_edges) == (2900, 8485)
    assert round(mean_degree(class_i), 2) == 5.85
    assert class_i.kind == "I"
    assert dict(class_i.params) == {"nx": 50, "ny": 58, "dl": 0.35, "boundary_at": "lattice"}


def test_lattice_boundary_is_first_and_last_row_and_column(class_i):
    rows, cols = np.divmod(np.arange(2900), 50)
    expected = (rows == 0) | (rows == 57) | (cols == 0) | (cols == 49)
    assert np.array_equal(class_i.boundary, expected)
    assert class_i.boundary.sum() == 212 == 2 * 50 + 2 * 56


def test_default_cell(class_i):
    assert class_i.cell == pytest.approx((0.0, 0.0, 49.5, 57 * ROW), rel=1e-15)
    assert (49.5, round(57 * ROW, 2)) == (49.5, 49.36)
    assert class_i.area == pytest.approx(49.5 * 57 * ROW, rel=1e-15)


def test_displacements_are_within_dl(class_i):
    regular, edges, boundary = triangular_lattice()
    moved = class_i.positions - regular
    assert np.abs(moved).max() <= 0.35
    assert np.abs(moved).max() > 0.34  # 5800 uniform draws fill [-dl, dl]
    assert np.array_equal(class_i.edges, edges) and np.array_equal(class_i.boundary, boundary)
    np.testing.assert_allclose(class_i.l0, class_i.lengths(), rtol=0)


def test_dl_zero_is_the_regular_lattice():
    net = make_network("I", seed=0, dl=0.0)
    positions, _, _ = triangular_lattice()
    assert np.array_equal(net.positions, positions)
    np.testing.assert_allclose(net.lengths(), 1.0, rtol=1e-13)
    x, y = net.positions.T
    rows, cols = np.divmod(np.arange(2900), 50)
    np.testing.assert_array_equal(x, cols + 0.5 * (rows % 2))
    np.testing.assert_array_equal(y, rows * ROW)
    degree = net.degree
    assert (degree[~net.boundary] == 6).all()
    assert sorted(np.unique(degree).tolist()) == [2, 3, 4, 5, 6]


@pytest.mark.parametrize(("nx", "ny"), [(2, 2), (3, 4), (7, 5)])
def test_small_lattices(nx, ny):
    positions, edges, boundary = triangular_lattice(nx, ny)
    assert positions.shape == (nx * ny, 2)
    assert len(edges) == ny * (nx - 1) + (ny - 1) * (2 * nx - 1)
    lengths = np.linalg.norm(positions[edges[:, 1]] - positions[edges[:, 0]], axis=1)
    np.testing.assert_allclose(lengths, 1.0, rtol=1e-13)
    # Every pair at unit distance is an edge: the lattice is complete.
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    assert len(edges) == int(np.isclose(d, 1.0).sum()) // 2
    assert boundary.sum() == (nx * ny if min(nx, ny) <= 2 else 2 * nx + 2 * (ny - 2))


# -- class II ---------------------------------------------------------------------------------


@pytest.mark.parametrize("p", [0.0, 0.1, 0.25, 0.5, 1.0])
def test_class_ii_switched_count(p):
    net = make_network("II", seed=3, stiffness_fraction=p)
    assert net.stiffness_disorder.sum() == round(p * 8485)
    assert net.params["stiffness_fraction"] == p


def test_class_ii_at_zero_is_class_i(class_i):
    net = make_network("II", seed=11, stiffness_fraction=0.0)
    for name in SEED_ARRAYS:
        assert np.array_equal(getattr(net, name), getattr(class_i, name)), name
    assert not net.stiffness_disorder.any()


def test_class_ii_default_is_full_stiffness_disorder():
    assert make_network("II", seed=3).stiffness_disorder.all()


def test_classes_ii_and_iii_share_class_i_positions(class_i):
    ii = make_network("II", seed=11, stiffness_fraction=0.3)
    iii = make_network("III", seed=11)
    for net in (ii, iii):
        assert np.array_equal(net.positions, class_i.positions)
        assert np.array_equal(net.boundary, class_i.boundary)
        assert net.cell == class_i.cell
    assert np.array_equal(ii.edges, class_i.edges) and np.array_equal(ii.l0, class_i.l0)
    assert edge_set(iii) < edge_set(class_i)


def test_class_ii_switched_edges_are_nested_in_p():
    # The same permutation is cut at round(p E): a larger p switches a superset of edges.
    low = make_network("II", seed=3, stiffness_fraction=0.2).stiffness_disorder
    high = make_network("II", seed=3, stiffness_fraction=0.6).stiffness_disorder
    assert (high | ~low).all()


# -- class III --------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_class_iii_counts(seed, class_i):
    net = make_network("III", seed=seed)
    assert net.n_edges == 8485 - round(0.25 * 8485) == 6364
    assert round(mean_degree(net), 2) == 4.39
    assert net.kind == "III" and net.params["delete_fraction"] == 0.25


def test_class_iii_degree_rule(class_i):
    net = make_network("III", seed=11)
    before, after = class_i.degree, net.degree
    # Deletion needs both nodes above 3, so nothing is pushed below 3 ...
    assert after[before >= 3].min() == 3
    assert after[net.interior].min() >= 3
    # ... and nodes that start at 2 or 3 (corners and the short sides of odd rows) keep all.
    assert np.array_equal(after[before <= 3], before[before <= 3])
    assert sorted(set(before[before <= 3].tolist())) == [2, 3]
    assert (after <= before).all()


def test_class_iii_per_edge_arrays_follow_the_kept_edges(class_i):
    net = make_network("III", seed=11)
    np.testing.assert_allclose(net.l0, net.lengths(), rtol=0)
    assert not net.stiffness_disorder.any()


def test_class_iii_zero_fraction_is_class_i(class_i):
    net = make_network("III", seed=11, delete_fraction=0.0)
    assert np.array_equal(net.edges, class_i.edges)


def test_unreachable_deletion_fraction():
    with pytest.raises(ParameterError) as info:
        make_network("III", seed=1, delete_fraction=0.6)
    message = str(info.value)
    assert "delete_fraction = 0.6" in message
    assert f"asks for {round(0.6 * 8485)} deleted edges" in message
    found = re.search(r"only (\d+) \((0\.\d+) of 8485\)", message)
    assert found, message
    reached, fraction = int(found[1]), float(found[2])
    assert 0.25 < fraction < 0.6
    assert fraction == pytest.approx(reached / 8485, abs=1e-4)


def test_class_iii_min_degree_3_is_the_default():
    a = make_network("III", seed=5, delete_fraction=0.3)
    b = make_network("III", seed=5, delete_fraction=0.3, min_degree=3)
    assert np.array_equal(a.edges, b.edges) and dict(a.params) == dict(b.params)
    assert "min_degree" not in a.params  # the paper's networks keep their params


@pytest.mark.parametrize("min_degree", [1, 2])
def test_class_iii_below_degree_3(class_i, min_degree):
    net = make_network("III", seed=11, delete_fraction=0.45, min_degree=min_degree)
    assert net.params["min_degree"] == min_degree
    assert net.n_edges == 8485 - round(0.45 * 8485)
    assert mean_degree(net) < 3.5  # well below Maxwell's 4
    before, after = class_i.degree, net.degree
    assert (after >= np.minimum(before, min_degree)).all()
    assert after.min() <= 2  # the rule did let degrees fall below 3
    # The same seed and fraction at min_degree 3 fail: it cannot go that far.
    with pytest.raises(ParameterError, match=r"keeps degree >= 3 \(min_degree = 3"):
        make_network("III", seed=11, delete_fraction=0.48)


def test_class_iii_deletion_never_cuts_a_piece_off():
    """At min_degree 1 most deletions would strand a node or a chain; each is refused."""
    with pytest.raises(ParameterError) as info:
        make_network("III", seed=2, nx=12, ny=12, delete_fraction=0.8, min_degree=1)
    assert re.search(r"min_degree = 1 and \d+ deletion\(s\) refused", str(info.value))
    # Without the connectivity rule this one strands a piece (NetworkError: checked by hand);
    # with it, Network's own check that every piece touches the boundary passes.
    net = make_network("III", seed=1, nx=12, ny=12, delete_fraction=0.6, min_degree=1)
    assert (net.degree[net.interior] >= 1).all()


def test_still_held_on_a_path():
    from lmpnet.generate.steps import _still_held

    # held 0 - 1 - 2 - 3 held, and 1 - 4 (a dangling end)
    held = np.array([True, False, False, True, False])
    neighbours = [{1}, {0, 2, 4}, {1, 3}, {2}, {1}]
    neighbours[1].discard(2), neighbours[2].discard(1)
    assert _still_held(neighbours, held, 1, 2)  # both sides reach the ground
    neighbours[1].add(2), neighbours[2].add(1)
    neighbours[1].discard(4), neighbours[4].discard(1)
    assert not _still_held(neighbours, held, 1, 4)  # node 4 would be cut off


# -- class IV ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def class_iv_ensemble() -> list[Network]:
    return [make_network("IV", seed=s) for s in range(10)]


def test_class_iv_ensemble_counts(class_iv_ensemble):
    # Paper: 6537 edges and mean degree 4.85 over 10 realizations. Tolerance 1 % (the
    # realization-to-realization spread of the edge count is about 0.4 %).
    edges = np.mean([net.n_edges for net in class_iv_ensemble])
    degree = np.mean([mean_degree(net) for net in class_iv_ensemble])
    assert edges == pytest.approx(6537, rel=0.01)
    assert degree == pytest.approx(4.85, rel=0.01)


def test_class_iv_structure(class_iv_ensemble):
    for net in class_iv_ensemble:
        assert net.kind == "IV"
        assert net.cell == (0.0, 0.0, 49.0, 49.0)
        # The largest component of 2696 nodes: almost all of them.
        assert 0.99 * 2696 <= net.n_nodes <= 2696
        assert net.degree.min() >= 1
        assert net.n_edges <= 4 * 2696  # each node proposes 4, mutual pairs merged
        x = net.positions
        assert ((x >= 0) & (x <= 49.0)).all()
        np.testing.assert_allclose(net.l0, net.lengths(), rtol=0)


def test_class_iv_is_connected(class_iv_ensemble):
    import networkx as nx

    assert nx.is_connected(class_iv_ensemble[0].to_networkx())


@pytest.mark.parametrize("layer", [1.0, 2.5])
def test_class_iv_boundary_layer(layer):
    net = make_network("IV", seed=4, boundary_layer=layer)
    x = net.positions
    distance = np.minimum(x, 49.0 - x).min(axis=1)
    assert np.array_equal(net.boundary, distance <= layer)
    # A uniform density fills the layer: about N (1 - (1 - 2 layer / side)^2) boundary nodes.
    expected = net.n_nodes * (1 - (1 - 2 * layer / 49.0) ** 2)
    assert net.boundary.sum() == pytest.approx(expected, rel=0.15)


def test_class_iv_parameters():
    net = make_network("IV", seed=1, n_nodes=500, side=20.0, neighbors=6)
    assert net.n_nodes <= 500 and net.cell == (0.0, 0.0, 20.0, 20.0)
    assert net.degree.min() >= 6  # each node joined to its own 6 nearest, at least
    assert dict(net.params) == {
        "n_nodes": 500,
        "side": 20.0,
        "neighbors": 6,
        "boundary_layer": 1.0,
    }


# -- bad parameters ---------------------------------------------------------------------------


def test_unknown_kind():
    with pytest.raises(ParameterError, match=r"kind = 'V'; expected one of I, II, III, IV"):
        make_network("V", seed=1)


def test_unknown_parameter_lists_the_known_ones():
    with pytest.raises(ParameterError) as info:
        make_network("I", seed=1, delete_fraction=0.2, foo=1)
    message = str(info.value)
    assert "unknown parameter(s) delete_fraction, foo for class I" in message
    assert "known: nx, ny, dl" in message


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", [None, -1, 1.0, "1", True])
def test_bad_seed(kind, seed):
    with pytest.raises(ParameterError, match=re.escape(f"seed = {seed!r}")):
        make_network(kind, seed=seed)


def test_missing_seed():
    # Omitting the seed altogether is Python's own TypeError (it is a required argument).
    with pytest.raises((TypeError, ParameterError), match="seed"):
        make_network("I")  # type: ignore[call-arg]


@pytest.mark.parametrize(
    ("kind", "params", "message"),
    [
        ("I", {"dl": -0.1}, "dl = -0.1; expected >= 0.0"),
        ("I", {"dl": np.nan}, "dl = nan; expected a finite number"),
        ("I", {"dl": "0.3"}, "dl = '0.3'; expected a number"),
        ("I", {"nx": 1}, "nx = 1; expected >= 2"),
        ("I", {"ny": 10.0}, "ny = 10.0; expected an integer"),
        ("I", {"nx": True}, "nx = True; expected an integer"),
        ("II", {"stiffness_fraction": 1.5}, "stiffness_fraction = 1.5; expected <= 1.0"),
        ("II", {"stiffness_fraction": -0.1}, "stiffness_fraction = -0.1; expected >= 0.0"),
        ("III", {"delete_fraction": 1.2}, "delete_fraction = 1.2; expected <= 1.0"),
        ("III", {"delete_fraction": None}, "delete_fraction = None; expected a number"),
        ("III", {"min_degree": 0}, "min_degree = 0; expected >= 1"),
        ("III", {"min_degree": 4}, "min_degree = 4; expected <= 3"),
        ("III", {"min_degree": 2.0}, "min_degree = 2.0; expected an integer"),
        ("IV", {"n_nodes": 4}, "n_nodes = 4; expected >= 5"),
        ("IV", {"n_nodes": 100.0}, "n_nodes = 100.0; expected an integer"),
        ("IV", {"side": 0.0}, "side = 0.0; expected > 0.0"),
        ("IV", {"neighbors": 0}, "neighbors = 0; expected >= 1"),
        ("IV", {"neighbors": 2.5}, "neighbors = 2.5; expected an integer"),
        ("IV", {"neighbors": "4"}, "neighbors = '4'; expected an integer"),
        ("IV", {"neighbors": None}, "neighbors = None; expected an integer"),
        ("IV", {"boundary_layer": 0.0}, "boundary_layer = 0.0; expected > 0.0"),
        ("IV", {"boundary_layer": 30.0}, "boundary_layer = 30.0; expected <= 24.5"),
    ],
)
def test_out_of_range_parameters(kind, params, message):
    with pytest.raises(ParameterError, match=re.escape(message)):
        make_network(kind, seed=1, **params)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kind", ["I", "II", "III"])
def test_dl_is_bounded_by_half_the_spacing(kind, dim):
    # dl = 10 was accepted: nodes far outside the cell make the stress (over its area)
    # meaningless. The bound is half the spacing; the paper's sweeps reach it (fig 6).
    size = {"nx": 6, "ny": 6} | ({"nz": 6} if dim == 3 else {})
    with pytest.raises(ParameterError, match=r"dl = 10; expected <= 0.5 \(half the lattice"):
        make_network(kind, seed=0, dim=dim, dl=10, **size)
    with pytest.raises(ParameterError, match=r"dl = 0\.5000001"):
        make_network(kind, seed=0, dim=dim, dl=0.5000001, **size)
    net = make_network(kind, seed=0, dim=dim, dl=0.5, **size)
    inside = net.positions[net.interior]
    lo, hi = np.array(net.cell[:dim]), np.array(net.cell[dim:])
    assert np.all((inside > lo) & (inside < hi))  # the bound's reason, checked
