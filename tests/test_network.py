"""Tests of lmpnet.network: validation, immutability, derived quantities, export."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from lmpnet import Network, NetworkError

# A wheel: node 0 at the centre (interior), nodes 1..6 on a unit hexagon (held).
ANGLES = np.arange(6) * np.pi / 3
POSITIONS = np.vstack([[0.0, 0.0], np.column_stack([np.cos(ANGLES), np.sin(ANGLES)])])
SPOKES = [[0, i] for i in range(1, 7)]
RIM = [[i, i % 6 + 1] for i in range(1, 7)]
EDGES = np.array(SPOKES + RIM)  # 12 edges, all of length 1
BOUNDARY = np.array([False] + [True] * 6)
E = len(EDGES)


def wheel(**changes) -> Network:
    fields = {"positions": POSITIONS, "edges": EDGES, "boundary": BOUNDARY, **changes}
    return Network(**fields)


def raises(match: str):
    """``pytest.raises(NetworkError)`` whose message contains ``match`` literally."""
    return pytest.raises(NetworkError, match=re.escape(match))


def test_the_wheel_is_valid_with_defaults():
    net = wheel()
    assert (net.n_nodes, net.n_edges) == (7, 12)
    assert net.positions.dtype == float and net.edges.dtype == np.int64
    np.testing.assert_array_equal(net.k, np.ones(E))
    np.testing.assert_allclose(net.l0, np.ones(E), rtol=1e-15)
    np.testing.assert_array_equal(net.rest_length, np.zeros(E))
    np.testing.assert_array_equal(net.stiffness_disorder, np.zeros(E, dtype=bool))
    assert net.cell == pytest.approx((-1.0, -np.sqrt(3) / 2, 1.0, np.sqrt(3) / 2))
    assert (net.kind, net.seed, net.l_tri, dict(net.params)) == ("custom", None, 1.0, {})
    np.testing.assert_array_equal(net.interior, ~BOUNDARY)
    assert repr(net) == "Network(kind='custom', seed=None, n_nodes=7, n_edges=12, n_boundary=6)"


def test_network_error_is_a_value_error():
    assert issubclass(NetworkError, ValueError)


# -- positions --------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_position(bad):
    x = POSITIONS.copy()
    x[3, 1] = bad
    with raises(f"positions[3] = [{float(x[3, 0])!r}, {bad!r}] is not finite (1 non-finite node"):
        wheel(positions=x)


def test_non_finite_positions_are_counted_and_the_first_named():
    x = POSITIONS.copy()
    x[[2, 5], 0] = np.nan
    with raises("positions[2]") as info:
        wheel(positions=x)
    assert "2 non-finite node(s)" in str(info.value)


@pytest.mark.parametrize(
    "shape", [(7, 4), (7,), (7, 2, 1), (14,)], ids=lambda s: "x".join(map(str, s))
)
def test_positions_shape(shape):
    with raises(f"positions.shape = {shape}; expected (N, 2)"):
        wheel(positions=np.zeros(shape))


# -- edges ------------------------------------------------------------------------------------


@pytest.mark.parametrize("shape", [(12, 3), (24,), (12, 2, 1)])
def test_edges_shape(shape):
    with raises(f"edges.shape = {shape}; expected (E, 2)"):
        wheel(edges=np.ones(shape, dtype=int))


def test_edges_empty():
    with raises("edges is empty"):
        wheel(edges=np.zeros((0, 2), dtype=int))
    # An empty list has numpy's default dtype float64, so it fails the dtype check first.
    with raises("edges"):
        wheel(edges=[])


def test_edge_index_out_of_range():
    edges = EDGES.copy()
    edges[5] = [0, 7]
    with raises("edges[5] = [0, 7] is out of range [0, 7)"):
        wheel(edges=edges)


def test_negative_edge_index():
    edges = EDGES.copy()
    edges[8] = [-1, 3]
    with raises("edges[8] = [-1, 3] is out of range [0, 7)"):
        wheel(edges=edges)


@pytest.mark.parametrize("dtype", [float, np.float32, bool])
def test_non_integer_edges(dtype):
    with raises(f"edges.dtype = {np.dtype(dtype)}; expected an integer type"):
        wheel(edges=EDGES.astype(dtype))


def test_integer_dtypes_and_lists_are_accepted():
    for edges in (EDGES.astype(np.int32), EDGES.astype(np.uint16), EDGES.tolist()):
        net = wheel(edges=edges)
        assert net.edges.dtype == np.int64
        np.testing.assert_array_equal(net.edges, EDGES)


def test_repeated_edge():
    edges = np.vstack([EDGES, EDGES[4]])
    with raises(f"edges[4, 12] repeat the edge {EDGES[4].tolist()} (1 repeated edge(s))"):
        wheel(edges=edges)


def test_repeated_edge_reversed():
    edges = np.vstack([EDGES, EDGES[7][::-1]])
    with raises(f"edges[7, 12] repeat the edge {EDGES[7].tolist()}"):
        wheel(edges=edges)


def test_self_loop():
    edges = np.vstack([EDGES, [3, 3]])
    with raises("edges[12] = [3, 3] is a self-loop"):
        wheel(edges=edges)


# -- boundary and connectivity ----------------------------------------------------------------


def test_boundary_shape_and_dtype():
    with raises("boundary.shape = (6,); expected (7,)"):
        wheel(boundary=BOUNDARY[:6])
    with raises("boundary.dtype = int64; expected bool"):
        wheel(boundary=BOUNDARY.astype(np.int64))


def test_no_boundary_node():
    with raises("boundary has no True entry"):
        wheel(boundary=np.zeros(7, dtype=bool))


def test_isolated_interior_node():
    x = np.vstack([POSITIONS, [0.3, 0.3]])
    with raises("node 7 is interior and has no edge (1 isolated interior node(s))"):
        wheel(positions=x, boundary=np.append(BOUNDARY, False))


def test_isolated_boundary_node_is_allowed():
    x = np.vstack([POSITIONS, [2.0, 2.0]])
    net = wheel(positions=x, boundary=np.append(BOUNDARY, True))
    assert net.degree[7] == 0


def test_piece_touching_no_boundary_node():
    # A triangle of interior nodes 7, 8, 9 away from the wheel.
    x = np.vstack([POSITIONS, [[3.0, 0.0], [4.0, 0.0], [3.5, 0.8]]])
    edges = np.vstack([EDGES, [[7, 8], [8, 9], [7, 9]]])
    with raises("nodes [7, 8, 9] form a piece of 3 node(s) that touches no boundary node"):
        wheel(positions=x, edges=edges, boundary=np.append(BOUNDARY, [False] * 3))


def test_floppy_piece_message_is_truncated_for_large_pieces():
    n = 15
    chain = np.column_stack([np.arange(7, 7 + n - 1), np.arange(8, 7 + n)])
    x = np.vstack([POSITIONS, np.column_stack([np.arange(n) + 3.0, np.zeros(n)])])
    with raises(f"nodes {list(range(7, 17))}... form a piece of {n} node(s)"):
        wheel(
            positions=x,
            edges=np.vstack([EDGES, chain]),
            boundary=np.append(BOUNDARY, [False] * n),
        )


# -- per-edge parameters ----------------------------------------------------------------------


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_bad_k(bad):
    k = np.ones(E)
    k[3] = bad
    # The value itself is printed with repr (np.float64(...) under numpy 2): match around it.
    with raises("k[3] = ") as info:
        wheel(k=k)
    assert str(bad) in str(info.value)
    assert "spring constants must be finite and > 0" in str(info.value)


@pytest.mark.parametrize("bad", [0.0, -2.0, np.nan])
def test_bad_scalar_k(bad):
    with raises("k[0] = "):
        wheel(k=bad)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("k", "k.shape = (11,); expected (12,) (one per edge)"),
        ("l0", "l0.shape = (11,); expected (12,) (one per edge)"),
        ("rest_length", "rest_length.shape = (11,); expected (12,) (one per edge)"),
        ("stiffness_disorder", "stiffness_disorder.shape = (11,); expected (12,) (one per edge)"),
    ],
)
def test_per_edge_shape(name, message):
    with raises(message):
        wheel(**{name: np.ones(E - 1)})


@pytest.mark.parametrize("bad", [-0.5, np.nan, np.inf])
def test_bad_rest_length(bad):
    rest = np.zeros(E)
    rest[2] = bad
    with raises("rest_length[2] = ") as info:
        wheel(rest_length=rest)
    assert str(bad) in str(info.value)
    assert "must be finite and >= 0" in str(info.value)


@pytest.mark.parametrize("bad", [-0.5, np.nan, np.inf])
def test_bad_l0(bad):
    l0 = np.ones(E)
    l0[9] = bad
    with raises("l0[9] = ") as info:
        wheel(l0=l0)
    assert str(bad) in str(info.value)
    assert "initial lengths must be finite and >= 0" in str(info.value)


def test_stiffness_disorder_with_zero_initial_length():
    l0 = np.ones(E)
    l0[2] = 0.0
    sd = np.zeros(E, dtype=bool)
    sd[2] = True
    with raises("l0[2] = ") as info:
        wheel(l0=l0, stiffness_disorder=sd)
    assert "with stiffness_disorder[2] = True" in str(info.value)
    # Zero l0 alone is fine (D = l0 does not divide by it), and so is D = 1 elsewhere.
    assert wheel(l0=l0).l0[2] == 0.0
    assert wheel(l0=l0, stiffness_disorder=~sd).stiffness_disorder.sum() == E - 1


def test_scalar_per_edge_values_broadcast():
    net = wheel(k=2.5, rest_length=0.1, stiffness_disorder=True, l0=1.5)
    for name, value in [("k", 2.5), ("rest_length", 0.1), ("stiffness_disorder", True)]:
        np.testing.assert_array_equal(getattr(net, name), np.full(E, value))
    np.testing.assert_array_equal(net.l0, np.full(E, 1.5))


# -- cell and l_tri ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("cell", "message"),
    [
        ((0.0, 0.0, 1.0), "expected finite (xlo, ylo, xhi, yhi)"),
        ((0.0, 0.0, 1.0, 1.0, 2.0), "expected finite (xlo, ylo, xhi, yhi)"),
        ((0.0, 0.0, np.nan, 1.0), "expected finite (xlo, ylo, xhi, yhi)"),
        ((0.0, -np.inf, 1.0, 1.0), "expected finite (xlo, ylo, xhi, yhi)"),
        ((1.0, 0.0, -1.0, 1.0), "expected every hi > lo (xlo, ylo, xhi, yhi)"),
        ((0.0, 1.0, 1.0, 1.0), "expected every hi > lo (xlo, ylo, xhi, yhi)"),
    ],
)
def test_bad_cell(cell, message):
    with raises("cell = ") as info:
        wheel(cell=cell)
    assert message in str(info.value)


def test_collinear_network_needs_an_explicit_cell():
    # The default cell is the bounding box, which has zero height for a straight chain.
    x = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    edges, boundary = [[0, 1], [1, 2]], np.array([True, False, True])
    with raises("cell = (0.0, 0.0, 2.0, 0.0) (the bounding box of positions: pass cell)"):
        Network(x, edges, boundary)
    assert Network(x, edges, boundary, cell=(0, -1, 2, 1)).area == 4.0


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_bad_l_tri(bad):
    with raises("l_tri = "):
        wheel(l_tri=bad)


# -- immutability and copies ------------------------------------------------------------------

ARRAYS = ("positions", "edges", "boundary", "k", "l0", "rest_length", "stiffness_disorder")


@pytest.mark.parametrize("name", ARRAYS)
def test_arrays_are_read_only(name):
    array = getattr(wheel(), name)
    assert not array.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        array[0] = array[1]


def test_fields_and_params_are_frozen():
    net = wheel(params={"dl": 0.35})
    with pytest.raises(dataclasses.FrozenInstanceError):
        net.positions = POSITIONS
    with pytest.raises(TypeError):
        net.params["dl"] = 0.0
    assert isinstance(net.cell, tuple)


def test_inputs_are_copied():
    fields = {
        "positions": POSITIONS.copy(),
        "edges": EDGES.copy(),
        "boundary": BOUNDARY.copy(),
        "k": np.linspace(1, 2, E),
        "l0": np.linspace(1, 2, E),
        "rest_length": np.linspace(0, 0.5, E),
        "stiffness_disorder": np.arange(E) % 2 == 0,
    }
    params = {"dl": 0.35}
    before = {name: value.copy() for name, value in fields.items()}
    net = Network(**fields, params=params)
    for name, value in fields.items():
        assert not np.shares_memory(getattr(net, name), value), name
        value[...] = value[::-1].copy()  # scramble the caller's arrays
    params["dl"] = 0.0
    for name in fields:
        np.testing.assert_array_equal(getattr(net, name), before[name], err_msg=name)
    assert net.params["dl"] == 0.35


# -- replace and keep_edges -------------------------------------------------------------------


def tagged() -> Network:
    """The wheel with per-edge values that identify each edge."""
    b = np.arange(E)
    return wheel(
        k=1.0 + b,
        rest_length=0.01 * b,
        stiffness_disorder=b % 3 == 0,
        kind="II",
        seed=7,
        params={"p": 0.5},
    )


def test_replace_keeps_other_fields():
    net = tagged()
    new = net.replace(kind="III")
    assert new is not net and new.kind == "III"
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(new, name), getattr(net, name))
    assert (new.seed, dict(new.params), new.cell) == (7, {"p": 0.5}, net.cell)


def test_replace_positions_recomputes_l0():
    net = tagged()
    x = POSITIONS * 2.0
    new = net.replace(positions=x)
    np.testing.assert_allclose(new.l0, np.full(E, 2.0), rtol=1e-15)
    np.testing.assert_allclose(new.l0, new.lengths())
    np.testing.assert_array_equal(new.k, net.k)
    # An explicit l0 wins.
    assert net.replace(positions=x, l0=3.0).l0[0] == 3.0


def test_replace_edges_recomputes_l0():
    # With the same number of edges, the old l0 (lengths of the old edges) still has the right
    # shape: it must not silently survive as the initial lengths of different edges.
    x = POSITIONS.copy()
    x[0] = [0.2, 0.1]  # off centre: the spokes now have different lengths
    net = wheel(positions=x)
    new_edges = np.vstack([EDGES[1:], [1, 4]])  # drop spoke (0, 1), add the chord (1, 4)
    new = net.replace(edges=new_edges)
    np.testing.assert_allclose(new.l0, new.lengths())


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"k": -1.0}, "k[0]"),
        ({"boundary": np.zeros(7, dtype=bool)}, "boundary has no True entry"),
        ({"positions": np.full((7, 2), np.nan)}, "positions[0]"),
        ({"cell": (0, 0, 0, 0)}, "cell = "),
    ],
)
def test_replace_revalidates(changes, match):
    with raises(match):
        tagged().replace(**changes)


def test_keep_edges_mask_keeps_per_edge_arrays_aligned():
    net = tagged()
    keep = np.ones(E, dtype=bool)
    keep[[6, 9]] = False  # two rim edges
    new = net.keep_edges(keep)
    assert new.n_edges == E - 2
    for name in ("edges", "k", "l0", "rest_length", "stiffness_disorder"):
        np.testing.assert_array_equal(getattr(new, name), getattr(net, name)[keep], err_msg=name)
    np.testing.assert_array_equal(new.positions, net.positions)
    assert (new.kind, new.seed) == ("II", 7)


def test_keep_edges_indices_permute_every_per_edge_array():
    net = tagged()
    order = np.random.default_rng(0).permutation(E)
    new = net.keep_edges(order, kind="custom")
    assert new.kind == "custom"
    np.testing.assert_array_equal(new.edges, net.edges[order])
    np.testing.assert_array_equal(new.k, net.k[order])
    np.testing.assert_array_equal(new.rest_length, net.rest_length[order])
    np.testing.assert_array_equal(new.stiffness_disorder, net.stiffness_disorder[order])
    np.testing.assert_allclose(new.l0, new.lengths())


def test_keep_edges_revalidates():
    spokes = np.arange(E) < 6
    with raises("node 0 is interior and has no edge"):
        tagged().keep_edges(~spokes)
    with raises("edges[0, 1] repeat the edge"):
        tagged().keep_edges([0, 0, 1])


def test_keep_edges_with_per_edge_changes():
    # keep_edges(keep, **changes) must let a change override a per-edge field of the kept edges
    # (and revalidate it), not collide with the per-edge arrays it passes on itself.
    spokes = np.arange(E) < 6
    new = tagged().keep_edges(spokes, k=2.0)
    np.testing.assert_array_equal(new.k, np.full(6, 2.0))
    with raises("k[0]"):
        tagged().keep_edges(spokes, k=0.0)


# -- derived quantities -----------------------------------------------------------------------


def test_lengths_bond_vectors_degree_area():
    x = POSITIONS.copy()
    x[0] = [0.5, 0.0]
    net = wheel(positions=x, cell=(-2.0, -1.0, 2.0, 1.5))
    expected_spokes = np.linalg.norm(POSITIONS[1:] - [0.5, 0.0], axis=1)
    np.testing.assert_allclose(net.lengths()[:6], expected_spokes, rtol=1e-15)
    np.testing.assert_allclose(net.lengths()[6:], 1.0, rtol=1e-15)
    np.testing.assert_allclose(net.lengths(), net.l0, rtol=0)
    np.testing.assert_array_equal(net.bond_vectors()[0], POSITIONS[1] - [0.5, 0.0])
    np.testing.assert_allclose(net.lengths(2.0 * x), 2.0 * net.lengths(), rtol=1e-15)
    np.testing.assert_array_equal(net.degree, [6, 3, 3, 3, 3, 3, 3])
    assert net.degree.sum() == 2 * net.n_edges
    assert net.area == pytest.approx(4.0 * 2.5)
    assert wheel().area == pytest.approx(2.0 * np.sqrt(3))


def test_check_positions():
    net = wheel()
    out = net.check_positions(POSITIONS.tolist())
    assert out.dtype == float and out.shape == (7, 2)
    with raises("x.shape = (6, 2); expected (7, 2)"):
        net.check_positions(POSITIONS[:6], name="x")
    bad = POSITIONS.copy()
    bad[4] = np.nan
    with raises("positions[4] = [nan, nan] is not finite"):
        net.check_positions(bad)


# -- export -----------------------------------------------------------------------------------


def test_to_networkx():
    import networkx as nx

    x = np.vstack([POSITIONS, [2.0, 2.0]])  # plus an isolated boundary node
    net = wheel(
        positions=x,
        boundary=np.append(BOUNDARY, True),
        k=1.0 + np.arange(E),
        stiffness_disorder=np.arange(E) == 3,
        rest_length=0.25,
        kind="I",
        seed=3,
    )
    graph = net.to_networkx()
    assert isinstance(graph, nx.Graph)
    assert graph.number_of_nodes() == net.n_nodes == 8
    assert graph.number_of_edges() == net.n_edges == E
    assert graph.graph == {"kind": "I", "seed": 3, "cell": net.cell}
    assert graph.nodes[0] == {"pos": (0.0, 0.0), "boundary": False}
    assert graph.nodes[7] == {"pos": (2.0, 2.0), "boundary": True}
    for b, (i, j) in enumerate(EDGES.tolist()):
        data = graph.edges[j, i]
        assert data == {
            "index": b,
            "k": 1.0 + b,
            "l0": pytest.approx(1.0),
            "rest_length": 0.25,
            "stiffness_disorder": b == 3,
        }
    assert dict(graph.degree) == dict(enumerate(net.degree.tolist()))
    moved = net.to_networkx(positions=2.0 * x)
    assert moved.nodes[1]["pos"] == (2.0, 0.0)
    with raises("positions.shape = (7, 2); expected (8, 2)"):
        net.to_networkx(positions=POSITIONS)


def test_keep_nodes_renumbers_edges_and_angles():
    from lmpnet.bending import Bending
    from lmpnet.generate import make_network

    net = make_network("I", seed=0, nx=6, ny=6).with_bending(0.5)
    keep = np.ones(net.n_nodes, dtype=bool)
    keep[[7, 14]] = False  # two interior nodes
    part = net.keep_nodes(keep)
    old = np.flatnonzero(keep)  # new index -> old index
    assert part.n_nodes == net.n_nodes - 2
    kept_edges = ~np.isin(net.edges, [7, 14]).any(axis=1)
    np.testing.assert_array_equal(old[part.edges], net.edges[kept_edges])
    np.testing.assert_array_equal(part.l0, net.l0[kept_edges])
    kept_angles = ~np.isin(net.angles, [7, 14]).any(axis=1)
    np.testing.assert_array_equal(old[part.angles], net.angles[kept_angles])
    np.testing.assert_array_equal(part.theta0, net.theta0[kept_angles])
    energy = Bending.of(net).angle_energies(net.positions + 0.01)[kept_angles].sum()
    assert Bending.of(part).energy(part.positions + 0.01) == pytest.approx(energy, rel=1e-14)
    fewer = net.keep_nodes(keep, edges=np.arange(net.n_edges) != 0)
    assert fewer.n_edges == part.n_edges - 1
    with pytest.raises(NetworkError, match="bool mask"):
        net.keep_nodes(np.flatnonzero(keep))
