"""How a session's deck expresses a start exactly (lmpnet.engines.lammps.placement)."""

import numpy as np
import pytest

from lmpnet.engines.lammps.placement import same_but_tilt, shear_strain
from lmpnet.generate import make_network
from lmpnet.geometry import centre_y, sheared_positions, stretched_positions


@pytest.fixture(scope="module")
def state():
    net = make_network("II", seed=2, nx=20, ny=20, periodic=True)
    rng = np.random.default_rng(5)  # unwrapped positions beyond the cell, as a relaxed state's
    return net, net.positions + rng.normal(scale=3.0, size=net.positions.shape)


@pytest.mark.parametrize("gamma", [1e-3, -1e-3, 1e-7, 0.37, -2.5, 1 / 3])
def test_the_strain_of_a_shear_is_found_bit_for_bit(state, gamma):
    # x + gamma (y - y_c) rounds: gamma read off one atom is thousands of ulps off (|x| >> the
    # shift); the strain found gives the start exactly, and is the shortest decimal that does.
    net, x = state
    start = sheared_positions(net, x, gamma)
    found = shear_strain(x, start, centre_y(net))
    assert found is not None
    np.testing.assert_array_equal(sheared_positions(net, x, found), start)
    assert len(repr(found)) <= len(repr(gamma))


@pytest.mark.parametrize("gamma", [1e-3, 1e-7])
def test_one_atom_does_not_give_the_strain(state, gamma):
    # Why shear_strain bisects: the quotient of the atom farthest from y_c is ulps off (52 and
    # ~8e5 here) and does not reproduce the start.
    net, x = state
    start, y_c = sheared_positions(net, x, gamma), centre_y(net)
    i = int(np.argmax(np.abs(x[:, 1] - y_c)))
    one_atom = (start[i, 0] - x[i, 0]) / (x[i, 1] - y_c)
    assert not np.array_equal(sheared_positions(net, x, one_atom), start)


def test_a_start_that_is_no_shear_has_no_strain(state):
    net, x = state
    y_c = centre_y(net)
    assert shear_strain(x, stretched_positions(net, x, 0.01), y_c) is None  # y moved too
    moved = sheared_positions(net, x, 1e-3)
    moved[7, 0] = np.nextafter(moved[7, 0], np.inf)  # one atom one ulp off the shear
    assert shear_strain(x, moved, y_c) is None
    np.testing.assert_array_equal(shear_strain(x, x, y_c), 0.0)


def test_networks_that_differ_only_in_tilt_share_a_session():
    net = make_network("II", seed=2, nx=10, ny=10, periodic=True)
    assert same_but_tilt(net, net.replace(tilt=0.3))
    assert not same_but_tilt(net, net.keep_edges(np.arange(net.n_edges) != 0))
    other = make_network("II", seed=3, nx=10, ny=10, periodic=True)  # the same bonds
    assert np.array_equal(other.edges, net.edges) and not same_but_tilt(net, other)
    held = make_network("II", seed=2, nx=10, ny=10)
    assert not same_but_tilt(held, held)  # a held network is one session's by identity only
