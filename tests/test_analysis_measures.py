"""Measures (lmpnet.analysis.measures): normalizations, degrees, pooling over an ensemble."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

import lmpnet
import lmpnet.analysis.measures
from lmpnet import Network, Relaxed
from lmpnet.analysis.measures import (
    MEASURES,
    bond_lengths,
    configuration,
    degree_histogram,
    degrees,
    lattice_cell_area,
    pooled,
    pore_areas,
    stretches,
)
from lmpnet.errors import NetworkError, ParameterError
from lmpnet.generate import triangular_lattice


def by_hand(network: Network, positions: np.ndarray) -> Relaxed:
    """A Relaxed at ``positions``, built without an engine."""
    d = network.bond_vectors(positions)
    zeros = np.zeros(network.n_edges)
    return Relaxed(
        network=network, law="harmonic", engine="reference", positions=positions, energy=0.0,
        bond_vectors=d, bond_lengths=np.linalg.norm(d, axis=1), bond_forces=zeros,
        converged=True, residual=0.0, force_norm=0.0, ftol=1e-10, iterations=0,
        evaluations=0, stop_reason="built by hand",
    )  # fmt: skip


@pytest.fixture(scope="module")
def lattice() -> Network:
    return lmpnet.make_network("I", seed=0, dl=0.0)


def test_cell_area():
    assert lattice_cell_area() == pytest.approx(np.sqrt(3) / 4)
    assert lattice_cell_area(2.0) == pytest.approx(np.sqrt(3))


def test_regular_lattice_is_all_ones(lattice):
    np.testing.assert_allclose(bond_lengths(lattice), 1.0, rtol=1e-12)
    np.testing.assert_allclose(stretches(lattice), 1.0, rtol=1e-12)
    areas = pore_areas(lattice)
    assert areas.shape == (2 * 49 * 57,)
    np.testing.assert_allclose(areas, 1.0, rtol=1e-8)  # snap-rounding grid 1e-9
    np.testing.assert_allclose(pore_areas(lattice, grid_size=None), 1.0, rtol=1e-12)


def test_relaxed_regular_lattice_stays_regular(lattice):
    # Every interior node of the regular lattice already sits at the mean of its neighbours.
    relaxed = lmpnet.relax(lattice, engine="reference")
    np.testing.assert_allclose(bond_lengths(relaxed), 1.0, rtol=1e-10)
    np.testing.assert_allclose(stretches(relaxed), 1.0, rtol=1e-10)
    np.testing.assert_allclose(pore_areas(relaxed), 1.0, rtol=1e-8)


def test_normalizations_follow_l_tri_and_l0():
    x, edges, boundary = triangular_lattice(6, 5)
    net = Network(2.0 * x, edges, boundary, l_tri=2.0)  # spacing 2 in these units
    np.testing.assert_allclose(bond_lengths(net), 1.0, rtol=1e-12)
    np.testing.assert_allclose(pore_areas(net), 1.0, rtol=1e-8)
    # Stretched by 10 % about the origin: l1 = 1.1 l0.
    state = by_hand(net, 1.1 * net.positions)
    np.testing.assert_allclose(stretches(state), 1.1, rtol=1e-12)
    np.testing.assert_allclose(bond_lengths(state), 1.1, rtol=1e-12)
    np.testing.assert_allclose(pore_areas(state), 1.21, rtol=1e-8)


def test_measures_of_a_relaxed_use_its_positions():
    net = lmpnet.make_network("I", seed=3, nx=8, ny=7)
    moved = net.positions + np.where(net.boundary[:, None], 0.0, 0.05)
    state = by_hand(net, moved)
    np.testing.assert_allclose(bond_lengths(state), net.lengths(moved))
    np.testing.assert_allclose(stretches(state), state.stretches)
    np.testing.assert_allclose(bond_lengths(net), net.lengths())  # a Network: initial positions
    np.testing.assert_allclose(bond_lengths(net, moved), bond_lengths(state))  # or given ones
    np.testing.assert_allclose(pore_areas(net, moved), pore_areas(state))


def test_degrees_histogram_of_the_lattice(lattice):
    d = degrees(lattice)
    assert d.shape == (2900,)
    # Interior nodes: 6. Bottom row: 2, 4 x 48, 3; top row: 3, 4 x 48, 2; the side nodes of
    # the 56 middle rows alternate 3 and 5 (offset rows).
    assert degree_histogram(d).tolist() == [0, 0, 2, 58, 96, 56, 2688]
    assert d.mean() == pytest.approx(5.85, abs=0.005)
    assert degree_histogram(degrees(lattice, interior_only=True)).tolist() == [0] * 6 + [2688]
    net = lmpnet.make_network("III", seed=0)
    # Deletion keeps every degree >= 3 (the lattice's two degree-2 corners stay as they are).
    assert (degrees(net) >= np.minimum(3, degrees(lattice))).all()
    assert degrees(net).mean() == pytest.approx(4.39, abs=0.005)
    assert degrees(by_hand(net, net.positions)).tolist() == degrees(net).tolist()


def test_degree_histogram_rejects_non_integers():
    with pytest.raises(ParameterError, match="non-negative integers"):
        degree_histogram(np.array([1.5, 2.0]))


def test_pooled_concatenates_realizations():
    nets = [lmpnet.make_network("I", seed=s, nx=6, ny=5) for s in range(3)]
    states = [by_hand(n, n.positions * 1.01) for n in nets]
    for name, measure in MEASURES.items():
        expected = np.concatenate([measure(s) for s in states])
        np.testing.assert_array_equal(pooled(name, states), expected)
        np.testing.assert_array_equal(pooled(measure, states), expected)
    # (network, positions) pairs, and keyword arguments passed on.
    pairs = [(n, n.positions * 1.01) for n in nets]
    np.testing.assert_array_equal(pooled("stretches", pairs), pooled("stretches", states))
    interior = pooled("degrees", nets, interior_only=True)
    assert interior.shape == (3 * 4 * 3,) and (interior == 6).all()
    assert pooled("bond_lengths", nets).shape == (3 * nets[0].n_edges,)


def test_pooled_errors():
    net = lmpnet.make_network("I", seed=0, nx=4, ny=3)
    with pytest.raises(ParameterError, match="measure = 'areas'; expected one of"):
        pooled("areas", [net])
    with pytest.raises(ParameterError, match="no items"):
        pooled("bond_lengths", [])


def test_stretch_of_a_zero_length_edge_is_an_error():
    x, edges, boundary = triangular_lattice(4, 3)
    l0 = np.ones(len(edges))
    l0[5] = 0.0
    net = Network(x, edges, boundary, l0=l0)
    with pytest.raises(ParameterError, match=r"l0\[5\] = 0"):
        stretches(net)


def test_configuration_checks_its_input(lattice):
    with pytest.raises(ParameterError, match="expected a Relaxed or a Network"):
        configuration(np.zeros((3, 2)))
    with pytest.raises(NetworkError, match=r"positions.shape = \(3, 2\)"):
        bond_lengths(lattice, np.zeros((3, 2)))


def test_docstring_examples():
    result = doctest.testmod(lmpnet.analysis.measures, raise_on_error=False)
    assert result.attempted > 0 and result.failed == 0
