"""lmpnet.relax: the one entry point, its arguments and its result type."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

import lmpnet
from lmpnet.generate import triangular_lattice
from lmpnet.network import Network


@pytest.fixture(scope="module")
def net():
    return lmpnet.make_network("III", seed=5)


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_start_positions_set_where_the_boundary_is_held(net, engine):
    start = net.start_positions + np.array([0.3, -0.2])  # a rigid translation of everything
    moved = lmpnet.relax(net, "harmonic", engine, positions=start)
    plain = lmpnet.relax(net, "harmonic", engine)
    np.testing.assert_array_equal(moved.positions[net.boundary], start[net.boundary])
    # Zero-rest harmonic springs: translating the boundary translates the minimum.
    shift = moved.positions - plain.positions - np.array([0.3, -0.2])
    assert np.linalg.norm(shift) <= moved.error_bound + plain.error_bound + 1e-12


def _lattice(n, shift=(0.0, 0.0), dl=0.0, seed=1):
    """An ``n`` x ``n`` triangular lattice built here (not by a class generator), moved by
    ``shift`` and perturbed by ``dl``: its rows are at ``shift[1] + r sqrt(3)/2``."""
    x, edges, boundary = triangular_lattice(n, n)
    x = x + np.asarray(shift) + np.random.default_rng(seed).uniform(-dl, dl, x.shape)
    return Network(x, edges, boundary)


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_gamma_shears_an_off_centre_lattice_about_its_centre(engine):
    """The regular lattice, 40 l_tri above the origin: the shear is x += gamma (y - y_c) about
    the middle row, y_c = 40 + 3.5 sqrt(3)/2 (written from the geometry, not with
    sheared_positions). Zero-rest harmonic springs keep the regular lattice in equilibrium and an
    affinely sheared equilibrium is again one, so every node, interior included, ends at its
    affine place within the relaxation's own bound."""
    net = _lattice(8, shift=(3.0, 40.0))
    gamma = 0.1
    y_c = 40.0 + 3.5 * np.sqrt(3.0) / 2.0
    affine = net.positions.copy()
    affine[:, 0] += gamma * (affine[:, 1] - y_c)
    result = lmpnet.relax(net, "harmonic", engine, gamma=gamma)
    assert result.gamma == gamma
    # Held nodes: placed by the map itself, so to round-off of |x| ~ 50.
    np.testing.assert_allclose(result.positions[net.boundary], affine[net.boundary], atol=1e-13)
    assert np.linalg.norm(result.positions - affine) <= result.error_bound


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
@pytest.mark.parametrize("gamma", [0.0, 0.05])
def test_a_harmonic_start_reaches_the_same_minimum(net, law, gamma):
    exact = lmpnet.relax(net, law, "reference", gamma=gamma, ftol=1e-11)
    plain = lmpnet.relax(net, law, gamma=gamma)
    warm = lmpnet.relax(net, law, gamma=gamma, start="harmonic")
    assert (
        warm.converged and warm.options["relax_start"] == "harmonic" and warm.timings["start"] > 0
    )
    assert plain.options["relax_start"] == "positions" and "start" not in plain.timings
    assert np.linalg.norm(warm.positions - exact.positions) <= warm.error_bound + exact.error_bound
    np.testing.assert_array_equal(warm.positions[net.boundary], plain.positions[net.boundary])
    if law == "harmonic":  # the start is the minimum: LAMMPS only confirms it
        assert warm.iterations <= 1 < plain.iterations
    else:
        assert warm.iterations < plain.iterations


def test_bad_arguments_are_named(net):
    with pytest.raises(lmpnet.ParameterError, match="law = 'linear'"):
        lmpnet.relax(net, "linear")
    with pytest.raises(lmpnet.ParameterError, match="engine = 'petsc'"):
        lmpnet.relax(net, engine="petsc")
    with pytest.raises(lmpnet.ParameterError, match="ftol = -1"):
        lmpnet.relax(net, ftol=-1.0)
    with pytest.raises(lmpnet.ParameterError, match="gamma = nan"):
        lmpnet.relax(net, gamma=float("nan"))
    with pytest.raises(lmpnet.ParameterError, match="start = 'exact'; expected one of"):
        lmpnet.relax(net, start="exact")
    bad = net.positions.copy()
    bad[17] = [np.inf, 0.0]
    with pytest.raises(lmpnet.NetworkError, match=r"positions\[17\]"):
        lmpnet.relax(net, positions=bad)
    with pytest.raises(lmpnet.NetworkError, match=r"positions\.shape"):
        lmpnet.relax(net, positions=net.positions[:-1])


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        (("str",), {}, r"network = 'str': expected a lmpnet.Network"),
        ((None,), {}, r"network = None: expected a lmpnet.Network .* not a NoneType"),
        ((), {"ftol": "1e-10"}, r"ftol = '1e-10'; expected a finite tolerance > 0"),
        ((), {"ftol": True}, r"ftol = True; expected a finite tolerance"),
        ((), {"gamma": "0.1"}, r"gamma = '0.1'; expected a finite strain"),
        ((), {"strict": "no"}, r"strict = 'no'; expected True or False"),
        ((), {"strict": 0}, r"strict = 0; expected True or False"),
        ((), {"engine": ["lammps"]}, r"engine = \['lammps'\]; expected one of"),
    ],
)
def test_wrong_types_are_named_errors(net, args, kwargs, message):
    # Were a numpy TypeError (ftol = "1e-10"), an AttributeError (relax("str")), or taken as
    # true (strict = "no") before issue 16.
    with pytest.raises(lmpnet.ParameterError, match=message):
        lmpnet.relax(*(args or (net,)), **kwargs)


def test_result_is_read_only_and_pickles(net):
    result = lmpnet.relax(net, "quartic")
    with pytest.raises(ValueError, match="read-only"):
        result.positions[0, 0] = 1.0
    with pytest.raises(TypeError):
        result.options["min_style"] = "sd"
    again = pickle.loads(pickle.dumps(result))
    np.testing.assert_array_equal(again.positions, result.positions)
    assert again.network.params == dict(net.params)
    assert again.summary() == result.summary()
    assert again.extras["lammps"]["box"] == result.extras["lammps"]["box"]


def test_summary_and_derived_quantities(net):
    result = lmpnet.relax(net, "harmonic", engine="reference")
    assert "converged" in result.summary() and "exact sparse solve" in result.summary()
    np.testing.assert_allclose(result.stretches, result.bond_lengths / net.l0)
    np.testing.assert_allclose(result.displacements, result.positions - net.positions)
    assert result.error_bound < 1e-8
    assert np.isnan(lmpnet.relax(net.replace(rest_length=0.2), engine="reference").error_bound)


# -- error_bound: valid, and tight -----------------------------------------------------------------
#
# For zero-rest harmonic springs the energy is quadratic with Hessian L_II (x) I_2 (L_II the
# interior block of the c2 Laplacian), so the interior force at x is F = -H (x - x*) and
#     |F| / lambda_max <= |x - x*| <= |F| / lambda_min = error_bound (less its round-off floor).
# The bound is reached when the residual lies in the softest mode, and no relaxation can be
# looser than lambda_min / lambda_max. The Laplacian is built here from the edges (k = 1, D = l0:
# c2 = 1), its spectrum by numpy's dense eigh.


def _interior_laplacian(net):
    n = net.n_nodes
    lap = np.zeros((n, n))
    i, j = net.edges.T
    np.add.at(lap, (i, j), -1.0)
    np.add.at(lap, (j, i), -1.0)
    lap[np.arange(n), np.arange(n)] = -lap.sum(axis=1)
    return lap[net.interior][:, net.interior]


def test_error_bound_is_reached_when_the_residual_is_the_softest_mode():
    """Start at the exact minimum plus eps v (v the softest eigenvector of L_II, along x) and
    stop LAMMPS's fire after one step: its step moves x along F = -lambda_min eps v, so the error
    stays eps' v and error = |F| / lambda_min exactly; error / bound = |F| / (|F| + floor) with
    floor ~ 1e-15 and |F| ~ 2e-3 here: at least 1 - 1e-6 (1e-6 leaves room for the round-off of
    the eigenvector and of the %.17g positions, ~1e-15 relative)."""
    net = _lattice(5, dl=0.3)
    lam, vec = np.linalg.eigh(_interior_laplacian(net))
    exact = lmpnet.relax(net, "harmonic", "reference")
    start = exact.positions.copy()
    start[net.interior, 0] += 1e-3 * vec[:, 0]
    with pytest.warns(RuntimeWarning, match="did not converge"):
        stopped = lmpnet.relax(net, "harmonic", positions=start, min_style="fire", maxiter=1,
                               recover=False, strict=False)  # fmt: skip
    error = np.linalg.norm(stopped.positions - exact.positions)
    assert stopped.force_norm == pytest.approx(lam[0] * error, rel=1e-6)  # it is the soft mode
    assert error <= stopped.error_bound + exact.error_bound  # the exact solve's own round-off
    assert error / stopped.error_bound >= 1 - 1e-6


@pytest.mark.parametrize("maxiter", [1, 2, 3, 5])
def test_error_bound_of_a_relaxation_stopped_early_is_valid_and_tight(maxiter):
    """cg stopped after a few iterations, against the exact sparse solve: the error is at most
    the bound and at least lambda_min / lambda_max of it (0.26 for this 5 x 5 lattice; the
    measured ratios are 0.42-0.73)."""
    net = _lattice(5, dl=0.3)
    lam = np.linalg.eigvalsh(_interior_laplacian(net))
    floor = lam[0] / lam[-1]
    assert floor > 0.25  # a small lattice: a floor that a 30x looser bound would fall through
    exact = lmpnet.relax(net, "harmonic", "reference")
    with pytest.warns(RuntimeWarning, match="did not converge"):
        stopped = lmpnet.relax(net, "harmonic", maxiter=maxiter, recover=False, strict=False)
    error = np.linalg.norm(stopped.positions - exact.positions)
    assert error <= stopped.error_bound + exact.error_bound
    soft = floor * stopped.force_norm / (stopped.force_norm + stopped.force_floor)
    assert error / stopped.error_bound >= soft


def test_error_bound_of_a_stopped_newton_is_valid():
    """The quartic law: the bound uses lambda_min of the c2 Laplacian, a lower bound on the
    quartic Hessian's (the c4 terms are positive semi-definite), so it holds; Newton stopped at
    its start (max_iterations = 0: the harmonic solution) and after one step."""
    net = _lattice(6, dl=0.3)
    exact = lmpnet.relax(net, "quartic", "reference", ftol=1e-13)
    for steps in (0, 1):
        with pytest.warns(RuntimeWarning, match="did not converge"):
            stopped = lmpnet.relax(net, "quartic", "reference", max_iterations=steps,
                                   strict=False)  # fmt: skip
        error = np.linalg.norm(stopped.positions - exact.positions)
        assert error <= stopped.error_bound + exact.error_bound
        assert exact.error_bound < 1e-6 * error  # the comparison is with the minimum itself


# -- the convergence rule ------------------------------------------------------------------------


def test_convergence_is_decided_on_the_2_norm_of_the_interior_forces():
    """Four free nodes, each on its own spring of length 1 and rest length 0.5 (k = 1): each
    carries a force of exactly 0.5, so the largest force is 0.5 and the 2-norm sqrt(4) 0.5 = 1.
    The reference engine with max_iterations = 0 (Newton, rest lengths != 0) returns the start
    unchanged. ftol = 0.75 passes the max-norm but not the 2-norm: not converged."""
    x = [[s, 3.0 * r] for r in range(4) for s in (0.0, 1.0)]
    boundary = np.array([True, False] * 4)
    net = Network(x, [[2 * r, 2 * r + 1] for r in range(4)], boundary, rest_length=0.5)
    with pytest.warns(RuntimeWarning, match="did not converge"):
        loose = lmpnet.relax(net, "harmonic", "reference", max_iterations=0, ftol=0.75,
                             strict=False)  # fmt: skip
    np.testing.assert_array_equal(loose.positions, x)
    assert loose.residual == 0.5 and loose.force_norm == 1.0
    assert not loose.converged
    with pytest.raises(lmpnet.ConvergenceError):
        lmpnet.relax(net, "harmonic", "reference", max_iterations=0, ftol=0.75)
    assert lmpnet.relax(net, "harmonic", "reference", max_iterations=0, ftol=1.0).converged


# -- the tolerance decided before the run (issue 15) -------------------------------------------


def test_an_ftol_just_below_the_floor_is_raised_to_it_before_the_run():
    # The harmonic start is the exact minimum, at the round-off floor of its forces: an ftol
    # of half that floor is raised to it, with a warning, and the start is the answer (no
    # budget spent on round-off: a LAMMPS iteration or two, not maxiter).
    from lmpnet.engines.reference import harmonic_solution
    from lmpnet.springs import Springs, force_floor

    net = lmpnet.make_network("II", seed=5, nx=16, ny=16)
    springs = Springs.of(net, "harmonic")
    floor = force_floor(springs, net, harmonic_solution(springs, net.interior, net.start_positions))
    with pytest.warns(RuntimeWarning, match="raised to it"):
        result = lmpnet.relax(net, "harmonic", start="harmonic", ftol=0.5 * floor)
    assert result.converged and result.ftol == floor
    assert result.options["ftol_requested"] == 0.5 * floor
    assert "raised to the round-off floor" in result.stop_reason
    assert result.force_norm <= floor and result.iterations <= 3


def test_an_ftol_at_or_above_the_floor_is_kept_without_a_warning():
    from lmpnet.springs import Springs, force_floor

    net = lmpnet.make_network("II", seed=5, nx=16, ny=16)
    floor = force_floor(Springs.of(net, "harmonic"), net, net.start_positions)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        result = lmpnet.relax(net, "harmonic", ftol=2 * floor)
    assert result.ftol == 2 * floor and "ftol_requested" not in result.options
