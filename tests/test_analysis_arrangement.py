"""The arrangement path of the pores (lmpnet.analysis.arrangement): shapely's faces, in numpy."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from test_analysis_pores import NOT_PLANE, SQUARE_EDGES, UNIT_SQUARE

import lmpnet
from lmpnet.analysis import arrangement
from lmpnet.analysis.pores import GRID, NODING_BELOW, arrangement_faces, faces

# Snap rounding moves every vertex and crossing by <= GRID / 2 (module docstring of pores):
# a face's area by <= its perimeter times GRID; the faces here have perimeters below ~20.
ATOL = 20 * GRID


def assert_same_faces(positions, edges, *, counts=True):
    """The arrangement path finds the faces (and areas, to the grid) shapely's noding finds."""
    positions, edges = np.asarray(positions, dtype=float), np.asarray(edges)
    fast = faces(positions, edges, method="arrangement")
    slow = faces(positions, edges, method="noding")
    assert fast.method == "arrangement" and slow.method == "noding"
    assert fast.n_faces == slow.n_faces
    np.testing.assert_allclose(np.sort(fast.areas), np.sort(slow.areas), rtol=0, atol=ATOL)
    if counts:
        assert (fast.n_dangles, fast.n_cut_edges) == (slow.n_dangles, slow.n_cut_edges)
    polygons = fast.polygons
    assert np.all(shapely.is_valid(polygons))
    np.testing.assert_allclose(shapely.area(polygons), fast.areas, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(shapely.union_all(polygons).area, fast.total_area, rtol=1e-9)
    return fast, slow


@pytest.mark.parametrize(
    ("name", "positions", "edges"),
    [
        *NOT_PLANE,
        ("a loose square inside a square", np.vstack([UNIT_SQUARE * 3, UNIT_SQUARE + 1]),
         [*SQUARE_EDGES, *(np.array(SQUARE_EDGES) + 4).tolist()]),
        ("nested three deep", np.vstack([UNIT_SQUARE * 9, UNIT_SQUARE * 5 + 2, UNIT_SQUARE + 4]),
         [*SQUARE_EDGES, *(np.array(SQUARE_EDGES) + 4).tolist(),
          *(np.array(SQUARE_EDGES) + 8).tolist()]),
        ("a T-junction", np.array([[0, 0], [2, 0], [1, 1], [1, 0.0]]),
         [[0, 1], [1, 2], [2, 0], [2, 3]]),
        ("a node on an edge", np.array([[0, 0], [2, 0], [1, 1], [1, 0.0], [1, -1.0]]),
         [[0, 1], [1, 2], [2, 0], [0, 4], [4, 1], [2, 3], [3, 4]]),
        ("three edges through one point", np.array([[0, 0], [2, 2], [2, 0], [0, 2], [1, 0],
                                                     [1, 2.0]]),
         [[0, 1], [2, 3], [4, 5], [0, 2], [2, 1], [1, 3], [3, 0]]),
        ("a sliver thinner than the grid", np.array([[0, 0], [1, 0], [0.5, 1e-10], [0.5, 1.0]]),
         [[0, 1], [1, 2], [2, 0], [0, 3], [3, 1]]),
    ],
)  # fmt: skip
def test_known_drawings(name, positions, edges):
    assert_same_faces(positions, edges)


def test_nested_pieces_are_holes_of_the_innermost_face():
    x = np.vstack([UNIT_SQUARE * 9, UNIT_SQUARE * 5 + 2, UNIT_SQUARE + 4])
    edges = [*SQUARE_EDGES, *(np.array(SQUARE_EDGES) + 4).tolist(),
             *(np.array(SQUARE_EDGES) + 8).tolist()]  # fmt: skip
    fast = faces(x, edges, method="arrangement")
    np.testing.assert_allclose(np.sort(fast.areas), [1.0, 25.0 - 1.0, 81.0 - 25.0])
    assert sorted(fast.n_holes.tolist()) == [0, 1, 1]


@pytest.mark.parametrize("kind", ["I", "II", "III", "IV"])
@pytest.mark.parametrize("relaxed", [False, True], ids=["initial", "relaxed"])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_paper_classes(kind, relaxed, seed):
    net = lmpnet.make_network(kind, seed=seed)
    x = lmpnet.relax(net, "harmonic", "reference", strict=False).positions if relaxed else None
    fast, slow = assert_same_faces(net.positions if x is None else x, net.edges)
    if kind == "IV":
        assert slow.n_crossings > 0 and fast.n_crossings > 0


def test_collapsed_pieces_and_dangling_ends():
    # Zero-rest-length springs (the default relaxation of class IV) collapse pieces onto points
    # and lines; class III at min_degree 1 has dangling ends and chains.
    net = lmpnet.make_network("IV", seed=3)
    collapsed = lmpnet.relax(net, engine="reference").positions
    assert_same_faces(collapsed, net.edges)
    loose = lmpnet.make_network("III", seed=1, delete_fraction=0.4, min_degree=1)
    assert (loose.degree == 1).any()
    relaxed = lmpnet.relax(loose, "harmonic", "reference", strict=False)
    for x in (loose.positions, relaxed.positions):
        assert_same_faces(x, loose.edges)


def test_a_periodic_network_drawn_flat():
    # The wrapping edges cross the whole drawing: long segments, many crossings.
    net = lmpnet.make_network("II", seed=1, nx=12, ny=10, periodic=True)
    _, slow = assert_same_faces(net.positions, net.edges)
    assert slow.n_crossings > 0


def test_auto_takes_the_arrangement_path_for_large_drawings():
    net = lmpnet.make_network("IV", seed=1, n_nodes=5000)
    assert net.n_edges >= NODING_BELOW
    auto = faces(net.positions, net.edges)
    assert auto.method == "arrangement"
    small = lmpnet.make_network("IV", seed=1)
    assert small.n_edges < NODING_BELOW and faces(small.positions, small.edges).method == "noding"
    # Floating-point noding (no grid) has no arrangement path.
    assert faces(small.positions, small.edges, grid_size=None, method="arrangement").method == (
        "noding"
    )
    assert arrangement_faces(np.zeros((2, 2)), np.zeros((0, 2), dtype=int)) is None


def test_snap_rounds_as_geos_does():
    x = np.random.default_rng(0).uniform(-700.0, 700.0, (20_000, 2))
    geos = shapely.get_coordinates(shapely.set_precision(shapely.multipoints(x), GRID))
    ours = arrangement.snap(x, GRID)
    assert np.array_equal(np.unique(ours.view(np.complex128)), np.unique(geos.view(np.complex128)))


def test_candidate_pairs_are_every_overlapping_pair_once():
    rng = np.random.default_rng(1)
    a = rng.uniform(0, 10, (400, 2))
    b = a + rng.normal(0, 0.8, a.shape) * rng.choice([0.2, 1, 5], (400, 1))
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    found = np.concatenate([np.sort(np.column_stack(p), axis=1) for p in
                            arrangement.candidate_pairs(lo, hi)])  # fmt: skip
    overlap = np.all(lo[:, None] <= hi[None], axis=2) & np.all(lo[None] <= hi[:, None], axis=2)
    want = np.column_stack(np.nonzero(np.triu(overlap, 1)))
    assert found.shape == want.shape
    assert np.array_equal(np.unique(found, axis=0), want)


def test_more_pieces_than_the_nesting_test_takes_go_to_noding():
    count = arrangement.MAX_PIECES + 1
    x = np.vstack([UNIT_SQUARE + np.array([2.0 * k, 0.0]) for k in range(count)])
    edges = np.vstack([np.array(SQUARE_EDGES) + 4 * k for k in range(count)])
    assert arrangement.arrangement(x, edges, GRID) is None
    f = faces(x, edges, method="arrangement")
    assert f.method == "noding" and f.n_faces == count
    few = faces(x[:40], edges[:40], method="arrangement")
    assert few.method == "arrangement" and few.n_faces == 10
