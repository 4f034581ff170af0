"""Pores (lmpnet.analysis.pores): bounded faces of drawn networks, crossings split."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
import scipy.sparse as sp
import shapely

import lmpnet
import lmpnet.analysis.pores
from lmpnet.analysis.pores import GRID, _revisits, count_crossings, faces, plane_faces
from lmpnet.errors import NetworkError
from lmpnet.generate import triangular_lattice

A0 = np.sqrt(3.0) / 4.0
UNIT_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
SQUARE_EDGES = [[0, 1], [1, 2], [2, 3], [3, 0]]


def n_triangles(n_nodes: int, edges: np.ndarray) -> int:
    """Triangles of the graph, counted independently of any geometry: trace(A^3) / 6."""
    a = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n_nodes,) * 2)
    a = (a + a.T).tocsr()
    return round(float((a @ a).multiply(a).sum()) / 6)


def assert_union(f):
    """No face double counted: the areas add up to the area of the faces' union."""
    union = shapely.union_all(f.polygons).area
    np.testing.assert_allclose(f.areas.sum(), union, rtol=1e-10)


@pytest.mark.parametrize(("nx", "ny"), [(2, 2), (3, 2), (5, 4), (8, 7)])
def test_regular_lattice_pores_are_its_triangles(nx, ny):
    x, edges, _ = triangular_lattice(nx, ny)
    count = n_triangles(len(x), edges)
    assert count == 2 * (nx - 1) * (ny - 1)
    exact = faces(x, edges, grid_size=None)
    assert exact.n_faces == count
    np.testing.assert_allclose(exact.areas, A0, rtol=1e-12)
    snapped = faces(x, edges)  # the default: snap rounding on a 1e-9 grid
    assert snapped.n_faces == count
    np.testing.assert_allclose(snapped.areas, A0, rtol=1e-8)
    assert (exact.n_crossings, exact.n_dangles, exact.n_cut_edges) == (0, 0, 0)


def test_class_I_at_dl_0_is_the_regular_lattice():
    net = lmpnet.make_network("I", seed=0, dl=0.0)
    f = faces(net.positions, net.edges, grid_size=None)
    assert f.n_faces == n_triangles(net.n_nodes, net.edges) == 2 * 49 * 57
    np.testing.assert_allclose(f.areas, A0, rtol=1e-12)
    np.testing.assert_allclose(faces(net.positions, net.edges).areas, A0, rtol=1e-8)


def test_square_alone_and_with_one_diagonal():
    square = faces(UNIT_SQUARE, SQUARE_EDGES)
    np.testing.assert_allclose(square.areas, [1.0])
    f = faces(3.0 * UNIT_SQUARE, [*SQUARE_EDGES, [0, 2]])
    assert f.n_faces == 2 and f.n_crossings == 0
    np.testing.assert_allclose(f.areas, [4.5, 4.5])


def test_two_crossing_edges_are_split():
    x_alone = faces(UNIT_SQUARE, [[0, 2], [1, 3]])
    assert x_alone.n_faces == 0  # an X bounds nothing
    assert x_alone.n_crossings == 1 and x_alone.n_segments == 4
    f = faces(UNIT_SQUARE, [*SQUARE_EDGES, [0, 2], [1, 3]])
    assert f.n_crossings == 1 and f.n_segments == 8
    np.testing.assert_allclose(np.sort(f.areas), [0.25] * 4)
    # Off-centre crossing: the split point is where the segments meet, not a node.
    # Quadrilateral (0,0) (2,0) (1,1) (0,1): its diagonals meet at (2/3, 2/3).
    x = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    f = faces(x, [*SQUARE_EDGES, [0, 2], [1, 3]])
    np.testing.assert_allclose(np.sort(f.areas), [1 / 6, 1 / 3, 1 / 3, 2 / 3], rtol=1e-8)


def test_deleting_an_edge_between_two_triangles_merges_them():
    x, edges, _ = triangular_lattice(5, 4)
    # An interior edge: both its nodes have degree 6, so it has a triangle on each side.
    degree = np.bincount(edges.ravel())
    b = int(np.flatnonzero((degree[edges] == 6).all(axis=1))[0])
    before = faces(x, edges)
    after = faces(x, np.delete(edges, b, axis=0))
    assert after.n_faces == before.n_faces - 1
    areas = np.sort(after.areas) / A0
    np.testing.assert_allclose(areas[-1], 2.0, rtol=1e-8)
    np.testing.assert_allclose(areas[:-1], 1.0, rtol=1e-8)


def test_deleting_an_edge_from_a_network():
    net = lmpnet.make_network("I", seed=0, dl=0.0, nx=6, ny=5)
    b = int(np.flatnonzero((net.degree[net.edges] == 6).all(axis=1))[0])
    merged = net.keep_edges(np.arange(net.n_edges) != b)
    areas = np.sort(faces(merged.positions, merged.edges).areas) / A0
    assert len(areas) == 2 * 5 * 4 - 1
    np.testing.assert_allclose(areas, [1.0] * (len(areas) - 1) + [2.0], rtol=1e-8)


@pytest.mark.parametrize("bridge", [False, True], ids=["loose", "bridged"])
def test_nested_face_is_a_hole_not_counted_twice(bridge):
    # A triangle inside the unit square, free or joined to a corner by one edge (a cut edge).
    x = np.vstack([UNIT_SQUARE, [[0.4, 0.4], [0.6, 0.4], [0.5, 0.6]]])
    edges = [*SQUARE_EDGES, [4, 5], [5, 6], [6, 4]] + ([[0, 4]] if bridge else [])
    f = faces(x, edges)
    inner = 0.5 * 0.2 * 0.2
    order = np.argsort(f.areas)
    np.testing.assert_allclose(f.areas[order], [inner, 1.0 - inner])
    assert f.n_holes[order].tolist() == [0, 1]
    assert f.n_cut_edges == int(bridge)
    np.testing.assert_allclose(f.total_area, 1.0)
    assert_union(f)


def test_square_in_a_square_joined_at_the_corners():
    inner = 0.25 + 0.5 * UNIT_SQUARE
    x = np.vstack([UNIT_SQUARE, inner])
    edges = [*SQUARE_EDGES, *(np.array(SQUARE_EDGES) + 4).tolist(), [0, 4], [1, 5], [2, 6], [3, 7]]
    f = faces(x, edges)
    assert f.n_faces == 5 and f.n_holes.sum() == 0
    np.testing.assert_allclose(np.sort(f.areas), [0.1875] * 4 + [0.25])
    assert_union(f)


def test_a_dangling_edge_changes_no_area():
    x = np.vstack([UNIT_SQUARE, [[0.5, 0.5]]])
    f = faces(x, [*SQUARE_EDGES, [0, 4]])
    np.testing.assert_allclose(f.areas, [1.0])
    assert f.n_dangles == 1


def test_class_IV_crossings_are_split():
    net = lmpnet.make_network("IV", seed=1)
    f = faces(net.positions, net.edges)
    assert f.n_crossings > 0
    assert f.n_crossings == count_crossings(net.positions, net.edges)
    # Every crossing splits each of its two edges once.
    assert f.n_segments == net.n_edges + 2 * f.n_crossings
    assert (f.areas > 0).all()
    assert shapely.is_valid(f.polygons).all()
    assert_union(f)


def test_relaxed_class_IV_with_collapsed_pieces():
    # Zero-rest-length springs collapse some pieces onto points and lines: the degenerate
    # drawing that floating-point noding fails on; snap rounding must handle it.
    net = lmpnet.make_network("IV", seed=1)
    relaxed = lmpnet.relax(net, engine="reference")
    f = faces(relaxed.positions, net.edges)
    assert f.n_faces > 0 and (f.areas > 0).all()
    assert shapely.is_valid(f.polygons).all()
    assert_union(f)


def test_pores_do_not_depend_on_where_the_network_is():
    x, edges, _ = triangular_lattice(6, 5)
    x = x + np.random.default_rng(0).uniform(-0.3, 0.3, x.shape)
    a = np.sort(faces(x, edges).areas)
    b = np.sort(faces(x + np.array([123.0, -45.0]), edges).areas)
    np.testing.assert_allclose(a, b, rtol=1e-7)


def test_bad_input_is_named():
    with pytest.raises(NetworkError, match=r"positions.shape"):
        faces(np.zeros((3, 3)), [[0, 1]])
    with pytest.raises(NetworkError, match=r"edges\[1\] = \[1, 7\] is out of range"):
        faces(UNIT_SQUARE, [[0, 1], [1, 7]])
    with pytest.raises(NetworkError, match="not finite"):
        faces(np.array([[0.0, 0.0], [np.nan, 1.0]]), [[0, 1]])
    with pytest.raises(NetworkError, match="grid_size"):
        faces(UNIT_SQUARE, SQUARE_EDGES, grid_size=0.0)


def test_default_grid():
    assert faces(UNIT_SQUARE, SQUARE_EDGES, method="noding").grid_size == GRID
    assert faces(UNIT_SQUARE, SQUARE_EDGES, method="noding", grid_size=None).grid_size is None
    with pytest.raises(NetworkError, match="method = 'fast'"):
        faces(UNIT_SQUARE, SQUARE_EDGES, method="fast")


@pytest.mark.parametrize("kind", ["I", "II", "III", "IV"])
@pytest.mark.parametrize("relaxed", [False, True], ids=["initial", "relaxed"])
def test_the_fast_path_finds_the_faces_noding_finds(kind, relaxed):
    net = lmpnet.make_network(kind, seed=2)
    x = lmpnet.relax(net, "harmonic", "reference").positions if relaxed else net.positions
    fast, slow = faces(x, net.edges), faces(x, net.edges, method="noding")
    if kind == "IV":  # crossing edges (and pieces collapsed onto lines): the fast path declines
        assert fast.method == "noding" and plane_faces(x, net.edges) is None
        return
    # Relaxed III has twin nodes collapsed onto a point: contracted, as snap rounding does.
    assert fast.method == "plane" and slow.method == "noding"
    assert fast.n_faces == slow.n_faces and slow.n_crossings == 0
    # Snap rounding moves vertices by <= GRID / 2: areas agree to ~GRID l_tri^2.
    np.testing.assert_allclose(np.sort(fast.areas), np.sort(slow.areas), rtol=0, atol=10 * GRID)
    assert np.all(shapely.is_valid(fast.polygons))
    np.testing.assert_allclose(shapely.area(fast.polygons), fast.areas, rtol=1e-12)
    assert_union(fast)


# Drawings that are not plane embeddings (name, positions, edges); also the arrangement path's
# known cases (test_analysis_arrangement.py).
NOT_PLANE = [
    ("crossing diagonals", UNIT_SQUARE, [*SQUARE_EDGES, [0, 2], [1, 3]]),
    ("dangling edge", np.vstack([UNIT_SQUARE, [[2.0, 2.0]]]), [*SQUARE_EDGES, [2, 4]]),
    ("bridge to a triangle", np.vstack([UNIT_SQUARE, [[3, 0], [4, 0], [3, 1.0]]]),
     [*SQUARE_EDGES, [1, 4], [4, 5], [5, 6], [6, 4]]),
    ("two triangles at one node", np.array([[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1.0]]),
     [[0, 1], [1, 2], [2, 0], [0, 3], [3, 4], [4, 0]]),
    ("overlapping edges", np.array([[0, 0], [1, 0], [2, 0], [1, 1.0]]),
     [[0, 1], [0, 2], [1, 3], [2, 3], [0, 3]]),
    ("two pieces", np.vstack([UNIT_SQUARE, UNIT_SQUARE + 3]),
     [*SQUARE_EDGES, *(np.array(SQUARE_EDGES) + 4).tolist()]),
    ("a square inside a square", np.vstack([UNIT_SQUARE * 3, UNIT_SQUARE + 1]),
     [*SQUARE_EDGES, *(np.array(SQUARE_EDGES) + 4).tolist(), [0, 4]]),
]  # fmt: skip


@pytest.mark.parametrize(("name", "positions", "edges"), NOT_PLANE)
def test_the_fast_path_declines_what_it_cannot_prove(name, positions, edges):
    assert plane_faces(np.asarray(positions, dtype=float), np.asarray(edges)) is None, name
    f = faces(positions, edges)
    assert f.method == "noding"
    assert_union(f)


def test_docstring_examples():
    result = doctest.testmod(lmpnet.analysis.pores, raise_on_error=False)
    assert result.attempted > 0 and result.failed == 0


def test_a_collapsed_edge_is_contracted_as_snap_rounding_does():
    # Node 4 sits on node 2 (a twin pulled onto it), joined to 2 and to 2's neighbours 1 and 3.
    x = np.vstack([UNIT_SQUARE, UNIT_SQUARE[2] + [4e-10, 0.0]])
    edges = [*SQUARE_EDGES, [2, 4], [4, 1], [4, 3]]
    fast = faces(x, edges)
    assert fast.method == "plane" and fast.n_edges == 7 and fast.n_segments == 4
    slow = faces(x, edges, method="noding")
    assert fast.n_faces == slow.n_faces == 1
    np.testing.assert_allclose(fast.areas, slow.areas, atol=10 * GRID)


def test_the_visit_check_does_not_wrap_around_in_int32():
    # scipy labels faces in int32; 4295 * 10**6 wraps to 32704 in 32 bits, so face 4295 leaving
    # node 0 and face 0 leaving node 32704 would look like one face visiting a node twice.
    face = np.array([0, 4295], dtype=np.int32)
    assert not _revisits(face, np.array([32704, 0]), 10**6)
    assert _revisits(np.array([7, 7], dtype=np.int32), np.array([3, 3]), 10**6)
