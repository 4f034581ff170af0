"""The field's networks (diluted lattice, Mikado, Delaunay, Voronoi), each against a known
property derived independently of the generator."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy.spatial import ConvexHull

import lmpnet
from lmpnet import generate_field
from lmpnet.errors import ParameterError
from lmpnet.generate import generators, triangular_lattice
from lmpnet.rigidity import rigidity

SMALL = {
    "diluted": {"nx": 12, "ny": 12, "p": 0.8},
    "mikado": {"n_fibres": 120, "length": 3.0, "side": 10.0},
    "delaunay": {"n_nodes": 150, "side": 12.0},
    "voronoi": {"n_cells": 100, "side": 10.0},
}


def test_registered_beside_the_papers_classes():
    assert set(generators(2)) == {"I", "II", "III", "IV", *SMALL}
    assert "mikado" not in generators(3)
    with pytest.raises(ParameterError, match="unknown parameter\\(s\\) nodes for class mikado"):
        lmpnet.make_network("mikado", seed=0, nodes=3)


@pytest.mark.parametrize("kind", SMALL)
def test_same_seed_same_network(kind):
    a, b = (lmpnet.make_network(kind, seed=4, **SMALL[kind]) for _ in range(2))
    c = lmpnet.make_network(kind, seed=5, **SMALL[kind])
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.edges, b.edges)
    assert a.kind == kind and a.seed == 4 and dict(a.params) == SMALL[kind] | dict(a.params)
    same = a.positions.shape == c.positions.shape and np.array_equal(a.positions, c.positions)
    assert not (same and np.array_equal(a.edges, c.edges))


# -- the bond-diluted lattice --------------------------------------------------------------------


def test_diluted_at_p_one_is_the_lattice():
    net = lmpnet.make_network("diluted", seed=0, nx=9, ny=8, p=1.0)
    positions, edges, held = triangular_lattice(9, 8)
    assert np.array_equal(net.edges, edges) and np.array_equal(net.boundary, held)
    assert np.array_equal(net.positions, positions)


def test_diluted_keeps_a_binomial_fraction():
    """At p = 0.9 nothing is cut off in practice: kept bonds ~ Binomial(E, p), pooled over
    seeds within 4 standard deviations."""
    e = len(triangular_lattice(20, 20)[1])
    kept = sum(lmpnet.make_network("diluted", seed=s, nx=20, ny=20, p=0.9).n_edges
               for s in range(10))  # fmt: skip
    n = 10 * e
    assert abs(kept - 0.9 * n) <= 4 * np.sqrt(n * 0.9 * 0.1)


def test_diluted_rigidity_percolation():
    """Springs at rest, central forces: the triangular lattice's rigidity threshold is
    p_c ~ 0.66 (Jacobs & Thorpe 1995); the pebble game finds a spanning rigid cluster above it
    and none below, on a 20 x 22 lattice."""
    for p, spans in ((0.58, False), (0.75, True)):
        for seed in range(3):
            net = lmpnet.make_network("diluted", seed=seed, nx=20, ny=22, p=p)
            assert rigidity(net.replace(rest_length=net.l0), modulus=False).spans == spans


# -- Mikado --------------------------------------------------------------------------------------


def test_crossings_against_brute_force():
    rng = np.random.default_rng(1)
    lines = generate_field.fibres(rng, 60, 3.0, 8.0)
    pairs, points, t = generate_field.crossings(lines)
    ab = shapely.get_coordinates(lines).reshape(-1, 2, 2)
    found = set()
    for i in range(len(ab)):
        for j in range(i + 1, len(ab)):
            p, r, q, s = ab[i, 0], ab[i, 1] - ab[i, 0], ab[j, 0], ab[j, 1] - ab[j, 0]
            cross = r[0] * s[1] - r[1] * s[0]
            u = ((q - p)[0] * s[1] - (q - p)[1] * s[0]) / cross
            v = ((q - p)[0] * r[1] - (q - p)[1] * r[0]) / cross
            if 0 <= u <= 1 and 0 <= v <= 1:
                found.add((i, j))
                k = [tuple(x) for x in pairs.tolist()].index((i, j))
                assert np.allclose(points[k], p + u * r, atol=1e-12)
                assert t[k, 0] == pytest.approx(u * np.linalg.norm(r), abs=1e-12)
    assert found == {tuple(x) for x in pairs.tolist()}


def test_mikado_crossing_density():
    """Isotropic fibres of length L at n per area cross n^2 L^2 / pi times per area. Counted in
    the square inset by L from the sides, where the walls change nothing (every fibre through
    it has its centre in the box); pooled over seeds, a Poisson count within 4 sigma."""
    n_fibres, length, side = 400, 3.0, 20.0
    count, area = 0, 0.0
    for seed in range(5):
        lines = generate_field.fibres(np.random.default_rng(seed), n_fibres, length, side)
        _, points, _ = generate_field.crossings(lines)
        inside = ((points > length) & (points < side - length)).all(axis=1)
        count += int(inside.sum())
        area += (side - 2 * length) ** 2
    n = n_fibres / side**2
    expected = n**2 * length**2 / np.pi * area
    assert abs(count - expected) <= 4 * np.sqrt(expected)


def test_mikado_nodes_are_crosslinks_and_wall_points():
    kind, params = "mikado", {"n_fibres": 300, "length": 4.0, "side": 15.0}
    net = lmpnet.make_network(kind, seed=2, **params)
    lines = generate_field.fibres(np.random.default_rng(2), 300, 4.0, 15.0)
    _, points, _ = generate_field.crossings(lines)
    degree = net.degree
    inner = net.positions[~net.boundary]
    # Every interior node is a crossing of two fibres: degree 2, 3 or 4, never dangling.
    assert set(np.unique(degree[~net.boundary])) <= {2, 3, 4}
    distance = np.linalg.norm(inner[:, None] - points[None], axis=2).min(axis=1)
    assert distance.max() == 0.0
    # Held nodes are where fibres meet the sides, each the end of one chain.
    x = net.positions[net.boundary]
    assert np.allclose(np.minimum(x, 15.0 - x).min(axis=1), 0.0, atol=1e-12)
    assert set(np.unique(degree[net.boundary])) == {1}
    # Each spring lies on one fibre: its midpoint is on a fibre's line.
    mid = shapely.points(0.5 * (net.positions[net.edges[:, 0]] + net.positions[net.edges[:, 1]]))
    tree = shapely.STRtree(lines)
    assert tree.query_nearest(mid, return_distance=True)[1].max() < 1e-9


# -- Delaunay and Voronoi ------------------------------------------------------------------------


def test_delaunay_is_fully_triangulated():
    """Euler for a triangulation of N points with h on the hull: E = 3N - 3 - h, T = 2N - 2 - h
    (T = E - N + 1 bounded faces)."""
    net = lmpnet.make_network("delaunay", seed=3, n_nodes=500, side=20.0)
    h = len(ConvexHull(net.positions).vertices)
    assert net.n_nodes == 500
    assert net.n_edges == 3 * net.n_nodes - 3 - h
    assert net.n_edges - net.n_nodes + 1 == 2 * net.n_nodes - 2 - h


def test_voronoi_degree_three_and_euler():
    """Inside, three cell walls meet at each Voronoi vertex; walls meeting the square's sides
    are held there. With the sides as edges, Euler gives V - E + n_cells = 1 for the interior
    vertices V and the walls E."""
    n_cells, side = 300, 15.0
    net = lmpnet.make_network("voronoi", seed=1, n_cells=n_cells, side=side)
    degree = net.degree
    assert set(np.unique(degree[~net.boundary])) == {3}
    assert set(np.unique(degree[net.boundary])) == {1}
    x = net.positions[net.boundary]
    assert np.allclose(np.minimum(x, side - x).min(axis=1), 0.0, atol=1e-9)
    assert int((~net.boundary).sum()) - net.n_edges + n_cells == 1


# -- both engines --------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", SMALL)
def test_engines_agree(kind):
    net = lmpnet.make_network(kind, seed=1, **SMALL[kind])
    a = lmpnet.relax(net, "quartic", engine="lammps")
    b = lmpnet.relax(net, "quartic", engine="reference", ftol=1e-11)
    assert a.converged and b.converged
    assert np.linalg.norm(a.positions - b.positions) <= a.error_bound + b.error_bound
