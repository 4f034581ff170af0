"""Simple shear, stresses and the shear modulus, on both engines.

Tolerances: moduli from the two engines differ by at most the sum of their solver bounds
(ShearModulus.error_bound, from each state's force residual) plus the round-off of summing
~8500 stress terms of O(1) in two orders (1e-12 relative).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import CLASSES, LAWS

import lmpnet
from lmpnet.shear import lammps_stress, shear, shear_modulus, stress, stress_strain
from lmpnet.springs import Springs

ROUNDOFF = 1e-12


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_regular_lattice_of_zero_rest_springs_has_mu_sqrt3_k(engine):
    net = lmpnet.make_network("I", seed=0, dl=0.0).replace(k=2.5)
    modulus = shear_modulus(net, "harmonic", engine)
    assert modulus.mu == pytest.approx(np.sqrt(3) * 2.5, rel=ROUNDOFF)
    assert modulus.ratio == pytest.approx(4.0, rel=ROUNDOFF)  # prestress: four times mu0


@pytest.mark.parametrize("kind", CLASSES)
@pytest.mark.parametrize("law", LAWS)
def test_lammps_and_reference_moduli_agree(networks, kind, law):
    a = shear_modulus(networks[kind], law, "lammps")
    b = shear_modulus(networks[kind], law, "reference")
    assert np.isfinite(a.error_bound) and np.isfinite(b.error_bound)
    assert abs(a.mu - b.mu) <= a.error_bound + b.error_bound + ROUNDOFF * abs(b.mu)
    if law == "harmonic":
        # Affine shear keeps a zero-rest harmonic equilibrium: mu = (1/A) sum c2 r_y^2.
        r = a.relaxed
        closed = (r.springs.c2 * r.bond_vectors[:, 1] ** 2).sum() / networks[kind].area
        assert a.mu == pytest.approx(closed, rel=ROUNDOFF)
    else:
        assert a.mu > shear_modulus(a.relaxed.network, "harmonic").mu  # stiffening


@pytest.mark.parametrize("law", LAWS)
def test_sheared_equilibrium_balances_per_bond_forces(networks, law):
    net = networks["II"]
    relaxed = lmpnet.relax(net, law)
    sheared = shear(relaxed, 0.05)
    assert sheared.gamma == 0.05 and sheared.converged
    # Boundary held at its sheared place: about the middle of the 58 rows (geometry, not the cell).
    y_c = 28.5 * np.sqrt(3.0) / 2.0
    expected = relaxed.positions[net.boundary].copy()
    expected[:, 0] += 0.05 * (expected[:, 1] - y_c)
    np.testing.assert_allclose(sheared.positions[net.boundary], expected, rtol=0, atol=1e-12)
    # Node forces summed from LAMMPS's own per-bond force vectors balance on interior nodes.
    f_on_i = sheared.extras["force_vectors"]
    nodes = np.zeros((net.n_nodes, 2))
    np.add.at(nodes, net.edges[:, 0], f_on_i)
    np.add.at(nodes, net.edges[:, 1], -f_on_i)
    balance = np.linalg.norm(nodes[net.interior])
    assert balance <= sheared.ftol + 1e-12 * np.abs(f_on_i).max() * np.sqrt(net.n_edges)
    # ...and they are springs.py's forces at LAMMPS's positions.
    springs = sheared.springs
    t = springs.bond_tension(sheared.bond_lengths)
    expected_f = (t / sheared.bond_lengths)[:, None] * sheared.bond_vectors
    np.testing.assert_allclose(f_on_i, expected_f, rtol=0, atol=1e-12 * np.abs(t).max())
    np.testing.assert_allclose(sheared.bond_forces, t, rtol=0, atol=1e-12 * np.abs(t).max())


def test_stress_is_symmetric_and_matches_lammps_pressure(networks):
    sheared = shear(lmpnet.relax(networks["III"], "quartic"), 0.02)
    sigma = stress(sheared)
    # Non-symmetrized virial from LAMMPS's force vectors: sum f_b (x) r_b / A, with f_b the
    # force on node i and r_b = x_j - x_i (both point from i to j in tension).
    f = sheared.extras["force_vectors"]
    asym = np.einsum("bi,bj->ij", f, sheared.bond_vectors) / networks["III"].area
    scale = np.abs(sigma).max()
    assert abs(asym[0, 1] - asym[1, 0]) <= ROUNDOFF * scale
    np.testing.assert_allclose(asym, sigma, rtol=0, atol=ROUNDOFF * scale)
    np.testing.assert_allclose(lammps_stress(sheared), sigma, rtol=0, atol=1e-10 * scale)


def test_length_weighted_stress_relation(networks):
    relaxed = lmpnet.relax(networks["I"], "harmonic")
    total = relaxed.bond_lengths.sum()
    np.testing.assert_allclose(
        stress(relaxed, "length_weighted"), stress(relaxed) * networks["I"].area / total, rtol=1e-14
    )
    m_v = shear_modulus(relaxed)
    m_lw = shear_modulus(relaxed, average="length_weighted")
    assert m_lw.mu == pytest.approx(m_v.mu * networks["I"].area / total, rel=1e-6)
    with pytest.raises(lmpnet.ParameterError, match="average = 'mean'"):
        stress(relaxed, "mean")


def test_large_shear_keeps_every_atom_and_follows_with_tables(networks):
    net = lmpnet.make_network("I", seed=3)
    relaxed = lmpnet.relax(net, "quartic", bond_style="table")
    big = shear(relaxed, 1.0, bond_style="table")  # table range follows the sheared lengths
    exact = shear(lmpnet.relax(net, "quartic"), 1.0)
    assert big.converged and exact.converged
    assert np.linalg.norm(big.positions - exact.positions) <= big.error_bound + exact.error_bound
    assert big.options["table_max"] > big.bond_lengths.max()


def test_stress_strain_curve_quartic_stiffens(networks):
    curve = stress_strain(networks["I"], [0.0, 0.05, 0.1, 0.2], "quartic")
    assert curve.gammas.tolist() == [0.0, 0.05, 0.1, 0.2]
    assert [s.gamma for s in curve.states] == pytest.approx([0.0, 0.05, 0.1, 0.2])
    slopes = np.diff(curve.shear_stress) / np.diff(curve.gammas)
    assert np.all(np.diff(slopes) > 0)  # strain stiffening of zero-rest quartic springs
    assert np.all(np.diff(curve.energies) > 0)


def test_shear_errors(networks):
    with pytest.raises(lmpnet.ParameterError, match="gamma = 0"):
        shear_modulus(networks["I"], gamma=0.0)
    with pytest.raises(lmpnet.ParameterError, match="expected a Network or a Relaxed"):
        shear_modulus("I")
    relaxed = lmpnet.relax(networks["I"], engine="reference")
    with pytest.raises(lmpnet.ParameterError, match="needs a LAMMPS result"):
        lammps_stress(relaxed)


# -- bending -------------------------------------------------------------------------------------


def _bent(kb, n=16, kind="II"):
    return lmpnet.make_network(kind, seed=3, nx=n, ny=n).with_bending(kb)


def test_bending_stress_includes_the_angle_virial_as_lammps_does():
    net = _bent(0.5)
    sheared = shear(lmpnet.relax(net, "quartic"), 0.02)
    sigma = stress(sheared)
    scale = np.abs(sigma).max()
    np.testing.assert_allclose(lammps_stress(sheared), sigma, rtol=0, atol=ROUNDOFF * scale)
    assert abs(sigma[0, 1] - sigma[1, 0]) <= ROUNDOFF * scale
    # Without the angles' virial the stress would not match: the test can tell.
    from lmpnet.bending import Bending

    angle_part = -Bending.of(net).virial(sheared.positions) / net.area
    assert np.abs(angle_part).max() > 1e3 * ROUNDOFF * scale


@pytest.mark.parametrize("law", LAWS)
def test_bending_moduli_agree_within_the_linearized_bound(law):
    """Each sheared state: |x_lammps - x_ref| <= delta = (|F_l| + |F_r| + floors) / lambda_min
    (to first order near the minimum). The stress is the virial -(1/A) sum_n (x_n - x_c) f_n:
    to first order it moves by (1/A) (|F_int| delta + |X - x_c|_2 |H|_2 delta), |H|_2 bounded
    by Springs.hessian_bound; the moduli differ by the two states' sum over 2 gamma, plus the
    round-off of the stress sums."""
    from scipy.sparse.linalg import eigsh

    from lmpnet.springs import Springs

    net = _bent(0.1)
    m_l = shear_modulus(net, law, "lammps", ftol=1e-10)
    m_r = shear_modulus(net, law, "reference", ftol=1e-11)
    assert np.isnan(m_l.error_bound) and np.isnan(m_r.error_bound)
    springs = Springs.of(net, law)
    dof = np.flatnonzero(np.repeat(net.interior, 2))
    bound = 0.0
    for s_l, s_r in zip(m_l.sheared, m_r.sheared, strict=True):
        h = springs.hessian(s_r.positions)[dof][:, dof].tocsc()
        lam = eigsh(h, k=1, sigma=0.0, which="LM", return_eigenvectors=False)[0]
        delta = (s_l.force_norm + s_l.force_floor + s_r.force_norm + s_r.force_floor) / lam
        centred = s_r.positions - s_r.positions.mean(axis=0)
        reach = np.linalg.norm(centred)
        bound += (s_l.force_norm + reach * springs.hessian_bound(s_r.positions)) * delta
        bound += ROUNDOFF * np.abs(stress(s_r)).max() * net.area
    bound /= net.area * 2 * m_l.gamma
    assert abs(m_l.mu - m_r.mu) <= bound, f"{abs(m_l.mu - m_r.mu):.3g} > {bound:.3g}"


def test_modulus_grows_with_bending_stiffness_and_kb_zero_is_the_plain_path():
    base = lmpnet.make_network("I", seed=3, nx=12, ny=12)
    plain = shear_modulus(base, "harmonic", "reference")
    zero = shear_modulus(base.with_bending(0.0), "harmonic", "reference")
    assert zero.mu == plain.mu and zero.error_bound == plain.error_bound  # the same code path
    assert zero.relaxed.options["method"] == "exact sparse solve"
    moduli = [shear_modulus(base.with_bending(kb), "harmonic", "reference").mu
              for kb in (1e-3, 1e-2, 1e-1, 1.0)]  # fmt: skip
    assert plain.mu < moduli[0] < moduli[1] < moduli[2] < moduli[3]


# -- the bounds on a stress and on a modulus: valid, and tight -----------------------------------
#
# A tripod: one free node at the centre of three held nodes at distance l, at 90, 210 and 330
# degrees (k = 1, D = l0: c2 = c4 = 1). By symmetry the centre is the equilibrium of both laws,
# and there the quartic Hessian is isotropic: each spring adds (c2 + c4 l^2) I + 2 c4 r r^T and
# sum r r^T = (3 l^2 / 2) I, so H = 3 (c2 + 2 c4 l^2) I, while error_bound divides by the c2
# Laplacian's 3 c2. An error e therefore has |e| = |F| / (3 (c2 + 2 c4 l^2)) and the bound
# |F| / (3 c2) is reached up to the factor c2 / (c2 + 2 c4 l^2) = 1 / (1 + 2 l^2).
# Sheared by +-g, the harmonic solution (Newton's start: max_iterations = 0 stops there) is the
# affine image of the centre, and the quartic minimum lies a distance O(g l^3) from it along x (a
# mirror x -> -x maps the +g tripod onto the -g one: the x error is odd in g, the y error even
# and O(g^2)). d sigma_xy / dx_free is along x too (sum_b r_x r_y r_b = (-3/4) l^3 e_x), so the
# first-order stress error |grad sigma| |e| reaches stress_error's first-order term
# |grad sigma| error_bound up to the same 1 / (1 + 2 l^2), and the +g and -g errors have opposite
# signs: the modulus's bound (their sum over 2g) is reached by the same factor. Everything else
# (second order, anisotropy once sheared) is O(g) relative: 1e-3 measured at g = 1e-3; 1 % is
# allowed.

TRIPOD_L = 0.5
TRIPOD_RATIO = 1.0 / (1.0 + 2.0 * TRIPOD_L**2)  # 2/3


def _tripod(l=TRIPOD_L):
    angles = np.radians([90.0, 210.0, 330.0])
    x = np.vstack([[0.0, 0.0], l * np.column_stack([np.cos(angles), np.sin(angles)])])
    return lmpnet.Network(x, [[0, 1], [0, 2], [0, 3]], np.array([False, True, True, True]))


def _sigma_xy(net, x):
    """The quartic virial stress written out: (1/A) sum_b (c2 + c4 l^2) r_x r_y, c2 = c4 = 1,
    A the bounding box of the held nodes (sqrt(3) l by 3 l / 2)."""
    r = x[net.edges[:, 1]] - x[net.edges[:, 0]]
    area = np.sqrt(3.0) * TRIPOD_L * 1.5 * TRIPOD_L
    return float(np.sum((1.0 + (r**2).sum(axis=1)) * r[:, 0] * r[:, 1]) / area)


def _stopped_and_exact_moduli(gamma):
    net = _tripod()
    with pytest.warns(RuntimeWarning, match="did not converge"):
        stopped = shear_modulus(net, "quartic", "reference", gamma=gamma, max_iterations=0,
                                strict=False, rigidity=False)  # fmt: skip
    exact = shear_modulus(net, "quartic", "reference", gamma=gamma, ftol=1e-14, rigidity=False)
    return net, stopped, exact


def test_stress_error_is_reached_on_the_tripod_and_valid():
    from lmpnet.shear import stress_error

    net, stopped, exact = _stopped_and_exact_moduli(1e-3)
    assert net.area == pytest.approx(np.sqrt(3.0) * TRIPOD_L * 1.5 * TRIPOD_L, rel=1e-15)
    for state, truth in zip(stopped.sheared, exact.sheared, strict=True):
        assert truth.error_bound < 1e-9 * state.error_bound  # Newton to ftol 1e-14: the minimum
        error = abs(_sigma_xy(net, state.positions) - _sigma_xy(net, truth.positions))
        bound = stress_error(state)
        assert error <= bound
        assert error / bound >= 0.99 * TRIPOD_RATIO
        # The positions' bound is reached by the same factor.
        distance = np.linalg.norm(state.positions - truth.positions)
        assert distance / state.error_bound >= 0.99 * TRIPOD_RATIO


def test_modulus_error_bound_is_reached_on_the_tripod_and_valid():
    _, stopped, exact = _stopped_and_exact_moduli(1e-3)
    error = abs(stopped.mu - exact.mu)
    assert exact.error_bound < 1e-9 * stopped.error_bound
    assert error <= stopped.error_bound
    assert error / stopped.error_bound >= 0.99 * TRIPOD_RATIO


# -- the start of a shear -------------------------------------------------------------------------


def test_a_shear_starts_from_the_affine_image_of_the_whole_state():
    """Zero-rest harmonic springs: the affine image of an equilibrium is an equilibrium (each
    interior force becomes F_x + g F_y, F_y, since the Laplacian's rows sum to zero), so a shear
    of a state relaxed to 1e-11 starts with |F| <= (1 + g) 1e-11, below ftol = 1e-10, and one
    LAMMPS iteration is enough, however large g. A start that sheared only the held boundary
    would leave the interior O(g) out of balance."""
    relaxed = lmpnet.relax(lmpnet.make_network("I", seed=2, nx=20, ny=20), "harmonic", ftol=1e-11)
    for gamma in (0.05, -0.5):
        sheared = shear(relaxed, gamma, ftol=1e-10, maxiter=1, recover=False)
        assert sheared.converged and sheared.iterations <= 1


# -- the readings of the modulus (affine, tension alone, the other average) ---------------------


def _virial_xy(network, law, x):
    """sigma_xy = (1/A) sum_b t_b r_x r_y / l_b, written out (not lmpnet.shear.stress)."""
    springs = Springs.of(network, law)
    r = network.bond_vectors(x)
    l = np.linalg.norm(r, axis=1)
    return float(np.sum(springs.bond_tension(l) * r[:, 0] * r[:, 1] / l) / network.area)


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
@pytest.mark.parametrize("rest", [0.0, 0.3])
def test_affine_modulus_is_the_derivative_of_the_affinely_sheared_stress(law, rest):
    """Every node moved by x += h y and nothing relaxed: the central difference of sigma_xy
    (truncation O(h^2) ~ 1e-10 relative at h = 1e-5) is affine_modulus."""
    from lmpnet.shear import affine_modulus

    net = lmpnet.make_network("III", seed=2, nx=10, ny=12).replace(rest_length=rest)
    h, x = 1e-5, net.positions
    plus, minus = x.copy(), x.copy()
    plus[:, 0] += h * x[:, 1]
    minus[:, 0] -= h * x[:, 1]
    fd = (_virial_xy(net, law, plus) - _virial_xy(net, law, minus)) / (2 * h)
    assert affine_modulus(net, law) == pytest.approx(fd, rel=1e-7)


@pytest.mark.parametrize(
    ("law", "total", "tension"), [("harmonic", 4.0, 1.0), ("quartic", 10.0, 4.0)]
)
def test_the_regular_lattice_splits_into_tension_and_prestress(law, total, tension):
    """A periodic regular lattice of zero-rest-length springs (every l = 1, per node 3 springs
    over sqrt(3)/2 of area): mu = (1/A) sum [t/l r_y^2 + (e'' - t/l) (r_x r_y / l)^2], the
    tension part (1/A) sum e'' (r_x r_y / l)^2, both in mu0 = sqrt(3) k / 4 units: harmonic
    (t/l = e'' = k) 4 and 1, quartic (t/l = 2k, e'' = 4k) 10 and 4. The central difference
    errs by O(gamma^2) = 1e-6."""
    from lmpnet.shear import tension_modulus

    net = lmpnet.make_network("I", seed=0, nx=8, ny=8, dl=0.0, periodic=True)
    m = shear_modulus(net, law, "reference", rigidity=False)
    assert m.ratio == pytest.approx(total, rel=1e-5)
    assert tension_modulus(m) / m.mu0 == pytest.approx(tension, rel=1e-5)
    assert m.difference("virial") == m.mu
    lengths = m.relaxed.bond_lengths.sum()
    assert m.difference("length_weighted") == pytest.approx(m.mu * net.area / lengths, rel=1e-5)


def test_the_error_bound_eigenvalue_is_computed_once_per_modulus(monkeypatch):
    # relax + shear_modulus (in one LAMMPS session) asks for Springs.convexity four times
    # (relaxed, both sheared states, error bounds); the sparse eigenvalue is computed once.
    calls = []
    original = Springs._smallest_interior_eigenvalue

    def counted(self, interior):
        calls.append(1)
        return original(self, interior)

    monkeypatch.setattr(Springs, "_smallest_interior_eigenvalue", counted)
    net = lmpnet.make_network("II", seed=11, nx=13, ny=13)  # a network no other test caches
    modulus = shear_modulus(net, "harmonic", rigidity=False)
    assert np.isfinite(modulus.error_bound) and len(calls) == 1
