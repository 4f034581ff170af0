"""The 2D pebble game: hand-made frameworks, the held ground, rigid clusters, the paper's size.

The counts are checked against ``2N - rank R`` (dense SVD of the rigidity matrix) on
frameworks at generic positions; tests/test_rigidity.py runs the strong cross-check on whole
networks across z = 4.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import lmpnet
from lmpnet import rigidity as rg
from lmpnet.generate import length_disorder, topological_disorder
from lmpnet.rigidity.pebble import pebble_game


def framework(points, edges, held=None) -> lmpnet.Network:
    points = np.asarray(points, float)
    boundary = np.zeros(len(points), bool) if held is None else np.asarray(held, bool)
    if held is None:
        boundary[0] = True  # Network needs one held node; held=False games ignore it
    return lmpnet.Network(points, np.asarray(edges), boundary)


def free_rank_count(network, positions=None) -> int:
    """``2N - rank R`` of the free network, by dense SVD."""
    r = rg.rigidity_matrix(network, positions).toarray()
    return 2 * network.n_nodes - np.linalg.matrix_rank(r)


def generic(network: lmpnet.Network, seed: int, scale: float = 0.05) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return network.positions + rng.uniform(-scale, scale, network.positions.shape)


TRIANGLE = ([[0, 0], [1, 0], [0.4, 0.9]], [[0, 1], [1, 2], [0, 2]])
SQUARE = ([[0, 0], [1, 0], [1.05, 1], [0.02, 0.97]], [[0, 1], [1, 2], [2, 3], [0, 3]])
BRACED = (SQUARE[0], [*SQUARE[1], [0, 2]])
DOUBLY_BRACED = (SQUARE[0], [*SQUARE[1], [0, 2], [1, 3]])


@pytest.mark.parametrize(
    ("shape", "floppy", "redundant", "clusters"),
    [(TRIANGLE, 0, 0, 1), (SQUARE, 1, 0, 4), (BRACED, 0, 0, 1), (DOUBLY_BRACED, 0, 1, 1)],
    ids=["triangle", "square", "square+diagonal", "square+2 diagonals"],
)
def test_free_frameworks(shape, floppy, redundant, clusters):
    net = framework(*shape)
    game = pebble_game(net, held=False)
    assert game.trivial == 3
    assert (game.floppy, game.redundant, game.n_clusters) == (floppy, redundant, clusters)
    assert game.free_pebbles == free_rank_count(net)


def test_bowtie_is_two_clusters_and_a_bar_makes_it_one():
    points = [[0, 0], [1, 0.1], [0.5, 0.9], [1.6, 1.0], [2.1, 0.2]]
    bowtie = [[0, 1], [1, 2], [0, 2], [2, 3], [3, 4], [2, 4]]
    game = pebble_game(framework(points, bowtie), held=False)
    assert game.floppy == 1 and game.n_clusters == 2
    np.testing.assert_array_equal(game.cluster, [0, 0, 0, 1, 1, 1])
    braced = pebble_game(framework(points, [*bowtie, [1, 4]]), held=False)
    assert braced.floppy == 0 and braced.n_clusters == 1 and braced.redundant == 0


def test_a_single_held_node_leaves_the_rotation():
    net = framework(*TRIANGLE, held=[True, False, False])
    game = pebble_game(net)
    assert game.trivial == 2 and game.floppy == 1 == rg.floppy_modes(net).floppy


def test_held_held_edges_are_redundant_and_in_the_ground():
    net = length_disorder(0, nx=8, ny=8)
    game = pebble_game(net)
    held_edges = net.boundary[net.edges].all(axis=1)
    assert game.n_held_edges == held_edges.sum() > 0
    assert not game.independent[held_edges].any()
    assert (game.cluster == game.ground).all()  # the intact lattice is rigid with the ground
    assert game.floppy == 0


# -- the paper's size --------------------------------------------------------------------------


@pytest.mark.slow
def test_pebble_game_at_the_papers_size():
    """A few seconds at 2900 nodes (the dense SVD takes minutes there: once, by hand, at
    f = 0.32, min_degree = 2, it gave the game's 44 floppy modes and 272 self-stresses)."""
    for fraction in (0.0, 0.25, 0.32, 0.4):
        net = topological_disorder(0, delete_fraction=fraction, min_degree=2)
        t0 = time.perf_counter()
        held, free = pebble_game(net), pebble_game(net, held=False)
        assert net.n_nodes == 2900 and time.perf_counter() - t0 < 10
        assert held.floppy >= rg.maxwell_count(net).floppy_bound
        if fraction == 0.0:
            assert held.floppy == 0 and free.largest_cluster_fraction() == 1.0
        if fraction == 0.4:
            assert held.floppy > 400 and free.largest_cluster_fraction() < 0.05
