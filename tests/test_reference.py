"""Tests of lmpnet.engines.reference, through lmpnet.relax(..., engine="reference")."""

import numpy as np
import pytest
import scipy.sparse as sp

import lmpnet
from lmpnet import ConvergenceError, ParameterError, Springs

EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def class_i():
    return lmpnet.make_network("I", seed=1)


@pytest.fixture(scope="module")
def harmonic_i(class_i):
    return lmpnet.relax(class_i, "harmonic", engine="reference")


def test_harmonic_exact_solve(class_i, harmonic_i):
    net, result = class_i, harmonic_i
    assert result.converged
    assert result.stop_reason == "exact sparse solve"
    assert result.options["method"] == "exact sparse solve"
    assert result.iterations == 1
    x = result.positions
    np.testing.assert_array_equal(x[net.boundary], net.start_positions[net.boundary])
    # The force on node i sums c2 (x_j - x_i): terms of size ~ c2 |x| that cancel. Round-off in
    # the solve and in that sum is a few eps per term, so the 2-norm over the 2M interior dofs
    # is ~ eps sqrt(2M) times the sum of |terms| at a node; allow 10 times that (6e-11 here).
    springs = Springs.of(net, "harmonic")
    c2 = springs.c2
    i, j = net.edges.T
    terms = np.bincount(i, c2, net.n_nodes) + np.bincount(j, c2, net.n_nodes)
    scale = float((terms * np.abs(x).max()).max())
    bound = 10 * EPS * np.sqrt(2 * net.interior.sum()) * scale
    assert result.force_norm <= bound
    assert result.force_norm <= 1e-10
    # Each interior node at the c2-weighted mean of its neighbours.
    w = sp.coo_matrix((np.r_[c2, c2], (np.r_[i, j], np.r_[j, i])), shape=(net.n_nodes,) * 2)
    w = w.tocsr()
    mean = (w @ x) / np.asarray(w.sum(axis=1))
    interior = net.interior
    np.testing.assert_allclose(x[interior], mean[interior], rtol=0, atol=1e-12 * np.abs(x).max())
    # ...and that is a real statement: the initial positions are far from it.
    assert np.abs(net.positions[interior] - mean[interior]).max() > 0.05
    assert result.energy == pytest.approx(springs.energy(x), rel=1e-14)
    assert result.energy < springs.energy(net.positions)


@pytest.mark.parametrize(
    ("kind", "params"),
    [("I", {}), ("II", {"stiffness_fraction": 1.0}), ("III", {}), ("IV", {})],
)
def test_quartic_newton_converges(kind, params):
    net = lmpnet.make_network(kind, seed=1, **params)
    result = lmpnet.relax(net, "quartic", engine="reference", ftol=1e-10)
    assert result.converged
    assert result.force_norm <= 1e-10
    assert result.options["method"] == "newton"
    assert result.options["start"] == "harmonic solution"
    np.testing.assert_array_equal(result.positions[net.boundary], net.start_positions[net.boundary])
    harmonic = lmpnet.relax(net, "harmonic", engine="reference")
    quartic = Springs.of(net, "quartic")
    assert result.energy == pytest.approx(quartic.energy(result.positions), rel=1e-14)
    if kind == "I":
        # Held at its lattice sites, class I relaxes to the regular lattice under any law of
        # equal springs: the harmonic start is the quartic minimum, and Newton has nothing to do.
        assert result.iterations == 0
        np.testing.assert_allclose(result.bond_lengths, 1.0, rtol=0, atol=1e-11)
    else:
        assert 1 <= result.iterations <= 30
        assert result.energy < quartic.energy(harmonic.positions)


def test_harmonic_shape_does_not_depend_on_k(class_i, harmonic_i):
    scaled = lmpnet.relax(class_i.replace(k=7.3 * class_i.k), "harmonic", engine="reference")
    np.testing.assert_allclose(scaled.positions, harmonic_i.positions, rtol=0, atol=1e-10)
    assert scaled.energy == pytest.approx(7.3 * harmonic_i.energy, rel=1e-12)


def test_stiffness_disorder_changes_the_shape(class_i, harmonic_i):
    # Same seed: class II is class I's very network with c2 = k / l0 on every edge.
    net = lmpnet.make_network("II", seed=1, stiffness_fraction=1.0)
    np.testing.assert_array_equal(net.positions, class_i.positions)
    result = lmpnet.relax(net, "harmonic", engine="reference")
    assert result.converged
    assert np.abs(result.positions - harmonic_i.positions).max() > 1e-2


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_nonzero_rest_length_uses_newton(class_i, law):
    net = class_i.replace(rest_length=0.5)
    result = lmpnet.relax(net, law, engine="reference")
    assert result.converged
    assert result.options["method"] == "newton"
    assert result.options["start"] == "given positions"
    assert result.iterations <= 30
    np.testing.assert_array_equal(result.positions[net.boundary], net.start_positions[net.boundary])
    assert result.energy < Springs.of(net, law).energy(net.positions)


def test_max_iterations_not_converged():
    class_ii = lmpnet.make_network("II", seed=1)  # class I's harmonic start is its minimum
    with pytest.warns(RuntimeWarning, match="did not converge"):
        result = lmpnet.relax(
            class_ii, "quartic", engine="reference", max_iterations=1, strict=False
        )
    assert not result.converged
    assert result.iterations == 1
    assert "max_iterations" in result.stop_reason
    with pytest.raises(ConvergenceError) as info:
        lmpnet.relax(class_ii, "quartic", engine="reference", max_iterations=1, strict=True)
    assert info.value.result is not None and not info.value.result.converged


def test_small_network_exact_and_newton_agree():
    # Harmonic lt = 0 through Newton (lt = 1e-300 forces the Newton path) equals the exact solve.
    net = lmpnet.make_network("I", seed=2, nx=6, ny=6)
    exact = lmpnet.relax(net, "harmonic", engine="reference")
    newton = lmpnet.relax(net.replace(rest_length=1e-300), "harmonic", engine="reference")
    assert newton.options["method"] == "newton"
    np.testing.assert_allclose(newton.positions, exact.positions, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"maxiter": 5}, "maxiter.*allowed: ftol, max_iterations"),
        ({"max_iterations": -1}, "max_iterations"),
        ({"max_iterations": 2.5}, "max_iterations"),
    ],
)
def test_bad_options(class_i, options, match):
    with pytest.raises(ParameterError, match=match):
        lmpnet.relax(class_i, "harmonic", engine="reference", **options)


def test_newton_energy_never_rises(class_i):
    net = class_i.replace(rest_length=0.5)
    springs = Springs.of(net, "harmonic")
    energies = [springs.energy(net.positions)]
    for n in range(1, 5):
        with pytest.warns(RuntimeWarning):
            result = lmpnet.relax(
                net, "harmonic", engine="reference", max_iterations=n, strict=False
            )
        assert result.iterations == n
        energies.append(result.energy)
    assert np.all(np.diff(energies) < 0)


def test_indefinite_hessian_is_shifted():
    # Stiffness disorder and lt = 0.5 leave short springs compressed: the Hessian at the start
    # is indefinite and the first steps need H + tau I.
    net = lmpnet.make_network("II", seed=1).replace(rest_length=0.5)
    result = lmpnet.relax(net, "harmonic", engine="reference")
    assert result.converged
    assert "shifted Hessian" in result.stop_reason
    assert "steepest" not in result.stop_reason
    assert result.iterations <= 30


def test_unreachable_ftol_stops_at_round_off_floor(class_i):
    # ~2e-12 is the round-off floor of the force sum on this network: 1e-16 cannot be reached,
    # and Newton must say so and stop instead of iterating to max_iterations.
    with pytest.warns(RuntimeWarning):
        result = lmpnet.relax(class_i, "quartic", engine="reference", ftol=1e-16, strict=False)
    assert not result.converged
    assert "round-off floor" in result.stop_reason
    assert result.iterations < 30
    assert result.force_norm < 1e-10
