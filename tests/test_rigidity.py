"""Rigidity diagnostics: Maxwell count, null space, pebble game, rigid clusters, linear modulus.

The strong test: on randomly perturbed (generic) positions the pebble game's floppy modes and
self-stresses equal the numerical null spaces of the rigidity matrix, exactly, across z = 4.
The LAMMPS cross-check: the central-difference modulus of an unstressed network differs from
the linear one by ``K gamma^2`` (the central difference cancels the odd orders) plus the solver
term; ``K`` is measured at ``2 gamma`` on the reference engine, the solver term bounded from the
force residuals and the smallest Hessian eigenvalue.
"""

from __future__ import annotations

import numpy as np
import pytest

import lmpnet
from lmpnet import rigidity as rg
from lmpnet.generate import length_disorder, topological_disorder
from lmpnet.rigidity.pebble import pebble_game
from lmpnet.shear import shear_modulus
from lmpnet.springs import Springs


def unstressed(network: lmpnet.Network) -> lmpnet.Network:
    # At rest where it is: springs at their initial lengths, the boundary held there too.
    return network.replace(rest_length=network.l0, held_positions=None)


def generic(network: lmpnet.Network, seed: int, scale: float = 0.05) -> np.ndarray:
    """The network's positions moved by a random amount: generic positions."""
    rng = np.random.default_rng(seed)
    return network.positions + rng.uniform(-scale, scale, network.positions.shape)


def free_rank_count(network, positions=None) -> int:
    """``2N - rank R`` of the free network, by dense SVD."""
    r = rg.rigidity_matrix(network, positions).toarray()
    return 2 * network.n_nodes - np.linalg.matrix_rank(r)


def framework(points, edges, held=None) -> lmpnet.Network:
    points = np.asarray(points, float)
    boundary = np.zeros(len(points), bool) if held is None else np.asarray(held, bool)
    if held is None:
        boundary[0] = True  # Network needs one held node; held=False games ignore it
    return lmpnet.Network(points, np.asarray(edges), boundary)


# -- the rigidity matrix and Maxwell's count ---------------------------------------------------


def test_rigidity_matrix_is_the_first_order_stretch():
    net = topological_disorder(0, nx=6, ny=6, delete_fraction=0.1)
    r = rg.rigidity_matrix(net)
    assert r.shape == (net.n_edges, 2 * net.n_nodes) and r.nnz == 4 * net.n_edges
    u = np.random.default_rng(1).normal(size=net.positions.shape)
    eps = 1e-7
    plus, minus = net.lengths(net.positions + eps * u), net.lengths(net.positions - eps * u)
    np.testing.assert_allclose(r @ u.ravel(), (plus - minus) / (2 * eps), atol=1e-8)
    # Hessian of unstressed springs at rest = R^T C R.
    net = unstressed(net)
    springs = Springs.of(net, "harmonic")
    h = springs.hessian(net.positions).toarray()
    dense = r.toarray()
    np.testing.assert_allclose(h, dense.T @ (springs.c2[:, None] * dense), atol=1e-12)


def test_rigidity_matrix_refuses_zero_length_edge():
    net = framework([[0, 0], [1, 0], [0, 1]], [[0, 1], [1, 2]])
    x = net.positions.copy()
    x[1] = x[2]
    with pytest.raises(lmpnet.ParameterError, match=r"edge 1 \[1, 2\] has length 0"):
        rg.rigidity_matrix(net, x)


def test_maxwell_count_of_the_held_lattice():
    net = length_disorder(0, nx=10, ny=12)
    m = rg.maxwell_count(net)
    n_free = int(net.interior.sum())
    held_edges = int(net.boundary[net.edges].all(axis=1).sum())
    assert (m.n_free, m.dofs) == (n_free, 2 * n_free)
    assert m.constraints == net.n_edges - held_edges
    assert m.floppy_bound == max(0, m.dofs - m.constraints) == 0
    assert m.self_stress_bound == m.constraints - m.dofs > 0
    assert m.mean_degree == pytest.approx(2 * net.n_edges / net.n_nodes)


# -- hand-made frameworks ----------------------------------------------------------------------


def test_held_chains():
    corners = [[0, 0], [2, 0], [0, 2], [2, 2]]
    held = [True] * 4
    # One interior node on two bars: held in place (no floppy mode, no self-stress)...
    one = framework([*corners, [0.7, 1.2]], [[0, 4], [4, 3]], [*held, False])
    game, null = pebble_game(one), rg.floppy_modes(one)
    assert (game.floppy, game.self_stress) == (null.floppy, null.self_stress) == (0, 0)
    # ... and the ground is one cluster with it.
    assert (game.cluster == game.ground).all()
    # Two interior nodes on three bars: one floppy mode.
    two = framework([*corners, [0.6, 0.9], [1.3, 1.4]], [[0, 4], [4, 5], [5, 3]], [*held, 0, 0])
    game, null = pebble_game(two), rg.floppy_modes(two)
    assert game.floppy == null.floppy == 1 and game.n_clusters == 3
    # A third bar from the interior node to a held one: over-constrained, one self-stress.
    three = framework([*corners, [0.7, 1.2]], [[0, 4], [4, 3], [4, 1]], [*held, False])
    game, null = pebble_game(three), rg.floppy_modes(three)
    assert (game.floppy, game.self_stress) == (null.floppy, null.self_stress) == (0, 1)


# -- the strong test: pebble game == numerical null space at generic positions -----------------


@pytest.mark.parametrize("min_degree", [2, 3])
@pytest.mark.parametrize("fraction", [0.0, 0.2, 0.28, 0.32, 0.36, 0.4])
def test_pebble_game_counts_equal_the_null_space(fraction, min_degree):
    for seed in (0, 1):
        net = topological_disorder(seed, nx=12, ny=14, delete_fraction=fraction,
                                   min_degree=min_degree)  # fmt: skip
        x = generic(net, seed + 10)
        game, null = pebble_game(net), rg.floppy_modes(net, x)
        assert null.gap > 1e6, null  # the rank is decided clearly at generic positions
        assert game.floppy == null.floppy
        assert game.self_stress == null.self_stress
        assert game.floppy >= rg.maxwell_count(net).floppy_bound
        free = pebble_game(net, held=False)
        assert free.free_pebbles == free_rank_count(net, x)


def test_pebble_game_spans_z_4():
    """The counts above run over z = 4 (the test is not all on one side of the threshold)."""
    z = [rg.maxwell_count(topological_disorder(0, nx=14, ny=16, delete_fraction=f,
                                               min_degree=2)).mean_degree
         for f in (0.0, 0.42)]  # fmt: skip
    assert z[0] > 5 and z[1] < 3.5


def test_regular_lattice_has_more_null_space_than_generic():
    """At special positions (collinear rows) the numerical count exceeds the generic one."""
    net = topological_disorder(0, nx=10, ny=10, dl=0.0, delete_fraction=0.3, min_degree=2)
    assert rg.floppy_modes(net).floppy > pebble_game(net).floppy


def test_floppy_modes_refuses_large_dense_problems():
    net = length_disorder(0, nx=10, ny=10)
    with pytest.raises(lmpnet.ParameterError, match=r"128 free dofs > max_dofs = 100"):
        rg.floppy_modes(net, max_dofs=100)


# -- the linear modulus ------------------------------------------------------------------------


def test_regular_lattice_linear_modulus_is_mu0():
    """Affine shear is an equilibrium of the regular lattice at rest: mu = mu_affine = mu0."""
    net = length_disorder(0, nx=12, ny=12, dl=0.0).replace(k=2.0)
    lin = rg.linear_modulus(net)
    assert lin.mu == pytest.approx(np.sqrt(3) / 4 * 2.0, rel=1e-10)
    assert lin.mu_affine == pytest.approx(lin.mu, rel=1e-10) and lin.mu0 == pytest.approx(lin.mu)
    assert not lin.floppy


def test_linear_modulus_equals_the_dense_least_squares():
    net = topological_disorder(1, nx=10, ny=10, delete_fraction=0.2).replace(
        stiffness_disorder=True
    )
    lin = rg.linear_modulus(net)
    springs = Springs.of(net, "harmonic")
    r = rg.rigidity_matrix(net).toarray()
    free = np.repeat(net.interior, 2)
    y_c = 0.5 * (net.cell[1] + net.cell[3])
    u_b = np.zeros((net.n_nodes, 2))
    u_b[:, 0] = net.positions[:, 1] - y_c
    w = np.sqrt(springs.c2)[:, None]
    a, b = w * r[:, free], w[:, 0] * (r[:, ~free] @ u_b.ravel()[~free])
    u, *_ = np.linalg.lstsq(a, -b, rcond=None)
    expected = np.sum((a @ u + b) ** 2) / net.area
    assert lin.mu == pytest.approx(expected, rel=1e-9)
    assert lin.mu <= lin.mu_affine


def test_dangling_chain_transmits_no_shear():
    """A held chain has no floppy mode, yet it is floppy under shear: mu_network = 0."""
    corners = [[0, 0], [2, 0], [0, 2], [2, 2]]
    net = framework([*corners, [0.7, 1.2]], [[0, 4], [4, 3]], [True] * 4 + [False])
    lin = rg.linear_modulus(net)
    assert lin.floppy and lin.mu_network <= lin.resolution and lin.mu_held == 0
    braced = framework([*corners, [0.7, 1.2]], [[0, 4], [4, 3], [4, 1]], [True] * 4 + [False])
    assert not rg.linear_modulus(braced).floppy


# -- verdicts ----------------------------------------------------------------------------------


def test_zero_rest_length_is_always_rigid():
    net = topological_disorder(0, nx=12, ny=14, delete_fraction=0.42, min_degree=2)
    verdict = rg.classify_modulus(net)
    assert verdict.verdict == "rigid" and "tension" in verdict.reason
    assert rg.rigidity(net, modulus=False).tensed


def test_threshold_verdicts():
    above = unstressed(topological_disorder(0, nx=16, ny=18, delete_fraction=0.15))
    below = unstressed(topological_disorder(0, nx=16, ny=18, delete_fraction=0.42, min_degree=2))
    assert rg.classify_modulus(above).verdict == "rigid"
    verdict = rg.classify_modulus(below, 1e-3)
    assert verdict.floppy and "no rigid cluster" in verdict.reason
    assert "measured mu = 0.001" in verdict.reason
    assert verdict.report.floppy_modes > 0 and not verdict.report.spans
    mixed = above.replace(rest_length=above.l0 * np.where(np.arange(above.n_edges) % 2, 2, 0.5))
    assert rg.classify_modulus(mixed).verdict == "undetermined"
    bent = below.with_bending(0.1)  # angles stiffen what the central-force count calls floppy
    verdict = rg.classify_modulus(bent)
    assert verdict.verdict == "undetermined" and "bending" in verdict.reason


# -- engines -----------------------------------------------------------------------------------


def test_lammps_modulus_of_an_unstressed_network_is_the_linear_one():
    net = unstressed(topological_disorder(3, nx=16, ny=18, delete_fraction=0.2))
    lin = rg.linear_modulus(net)
    gamma, ftol = 1e-3, 1e-11
    lammps = shear_modulus(net, "harmonic", "lammps", gamma=gamma, ftol=ftol)
    coarse = shear_modulus(net, "harmonic", "reference", gamma=2 * gamma, ftol=ftol)
    k = (coarse.mu - lin.mu) / (2 * gamma) ** 2  # mu_cd(g) = mu + K g^2 + O(g^4)
    # Solver term: |dx| <= |F| / lambda_min on each sheared state, through d sigma_xy / dx.
    springs = Springs.of(net, "harmonic")
    free = np.repeat(net.interior, 2)
    h = springs.hessian(net.positions)[free][:, free].toarray()
    lam = np.linalg.eigvalsh(h)[0]
    d = net.bond_vectors()
    l = net.lengths()
    grad = rg.rigidity_matrix(net).T @ (springs.c2 * d[:, 0] * d[:, 1] / l)
    sensitivity = np.linalg.norm(grad[free]) / net.area
    solver = sensitivity * sum(s.force_norm for s in lammps.sheared) / lam / (2 * gamma)
    bound = 1.05 * abs(k) * gamma**2 + solver + 1e-12 * lin.mu
    assert abs(lammps.mu - lin.mu) <= bound
    assert abs(lammps.mu - lin.mu) > 0.5 * abs(k) * gamma**2  # the truncation is resolved
    # ... and it is within the linear regime's estimate (gamma / gamma*)^2.
    limit = rg.strain_limit(net, lin)
    assert abs(k) * gamma**2 <= lin.mu * (gamma / limit) ** 2
    assert rg.classify_modulus(lammps.relaxed, lammps.mu).verdict == "rigid"


def test_lammps_modulus_of_a_mechanism_is_tiny_and_called_floppy():
    corners = [[0, 0], [2, 0], [0, 2], [2, 2]]
    net = unstressed(framework([*corners, [0.6, 0.9], [1.3, 1.4]], [[0, 4], [4, 5], [5, 3]],
                               [True] * 4 + [False] * 2))  # fmt: skip
    assert rg.strain_limit(net) == 0.0  # a floppy mode: no linear regime
    lammps = shear_modulus(net, "harmonic", "lammps")
    assert abs(lammps.mu) < 1e-6  # not zero: the solver's residue over 2 gamma
    verdict = rg.classify_modulus(lammps.relaxed, lammps.mu)
    assert verdict.floppy and verdict.report.floppy_modes == 1
    # The reference engine's Newton meets the singular Hessian and shifts it (reported).
    ref = shear_modulus(net, "harmonic", "reference")
    assert abs(ref.mu) < 1e-10
    assert any("shifted Hessian" in s.stop_reason for s in ref.sheared)


@pytest.mark.parametrize(
    ("network", "why"),
    [(lmpnet.make_network("I", seed=0, nx=8, ny=8, periodic=True), "periodic"),
     (lmpnet.make_network("I", seed=0, dim=3, nx=5, ny=5, nz=5), "3D"),
     (lmpnet.make_network("I", seed=0, nx=8, ny=8).with_bending(0.1), "bending")],
)  # fmt: skip
def test_the_count_refuses_what_it_does_not_cover(network, why):
    """Periodic, 3D and bent networks: every count refuses, naming why; a modulus of such a
    network at rest is undetermined (the regular periodic lattice at rest is rigid, and the
    count would have called it floppy)."""
    for name in ("rigidity", "maxwell_count", "rigidity_matrix", "linear_modulus"):
        with pytest.raises(lmpnet.ParameterError, match=f"{name}: .*{why}"):
            getattr(rg, name)(network)
    with pytest.raises(lmpnet.ParameterError, match=why):
        pebble_game(network)
    verdict = rg.classify_modulus(network.replace(rest_length=network.l0))
    assert verdict.verdict == "undetermined" and why in verdict.reason
