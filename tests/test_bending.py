"""bending.py: the angle energy, its forces and Hessian, and the angles a Network carries.

Tolerances are derived:

- central differences of step ``h`` err by ``h^2/6 |f'''|`` (truncation) plus
  ``eps |E| / h`` (round-off of the energies); with ``h = 1e-6`` and O(1) energies and
  derivatives both are ~1e-10, so 1e-7 relative leaves a factor 1000 while a wrong sign, a
  missing term or a factor 2 is O(1);
- invariances (rotation, translation) hold to round-off of O(1) terms: 1e-12.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import lmpnet
from lmpnet.bending import Bending, angles_at, choose_angles
from lmpnet.errors import NetworkError, ParameterError
from lmpnet.relaxation import force_floor
from lmpnet.springs import Springs

H = 1e-6
REL = 1e-7


def _triplet(theta: float, theta0: float, arm_a: float = 1.0, arm_b: float = 0.7, tilt=0.3):
    """A 3-node network: centre 0, arms to 1 and 2 at angle ``theta``; 1 and 2 held."""
    centre = np.array([0.1, -0.2])
    pos = np.array([
        centre,
        centre + arm_a * np.array([np.cos(tilt), np.sin(tilt)]),
        centre + arm_b * np.array([np.cos(tilt + theta), np.sin(tilt + theta)]),
    ])  # fmt: skip
    return lmpnet.Network(
        pos, np.array([[0, 1], [0, 2]]), np.array([False, True, True]),
        angles=[[1, 0, 2]], bending_k=1.3, theta0=[theta0],
    )  # fmt: skip


TRIPLETS = {
    "acute": (0.5, 0.8),
    "obtuse": (2.0, 1.7),
    "right-at-rest-60": (np.pi / 2, np.pi / 3),
    "nearly-straight-fibre": (np.pi - 1e-3, np.pi),
    "very-nearly-straight-fibre": (np.pi - 1e-5, np.pi),
    "bent-past-rest": (np.pi - 0.05, np.pi - 0.3),
    "very-acute": (0.05, 0.2),
}


def _networks():
    base = lmpnet.make_network("II", seed=4, nx=7, ny=7)
    return {
        "consecutive": base.with_bending(0.4),
        "straight": base.with_bending(0.4, "straight"),
        "straight-theta0-pi": base.with_bending(0.4, "straight", theta0=np.pi),
    }


NETWORKS = _networks()


def _perturbed(net, scale=0.05, seed=0):
    rng = np.random.default_rng(seed)
    return net.positions + scale * rng.standard_normal(net.positions.shape)


def _cases():
    for name, (theta, theta0) in TRIPLETS.items():
        yield pytest.param(_triplet(theta, theta0), None, id=f"triplet-{name}")
    for name, net in NETWORKS.items():
        yield pytest.param(net, _perturbed(net), id=f"network-{name}")


@pytest.mark.parametrize(("net", "x"), list(_cases()))
@pytest.mark.parametrize("seed", [0, 1])
def test_forces_are_minus_the_energy_gradient(net, x, seed):
    bending = Bending.of(net)
    x = net.positions if x is None else x
    rng = np.random.default_rng(seed)
    d = rng.standard_normal(x.shape)
    d /= np.linalg.norm(d)
    fd = -(bending.energy(x + H * d) - bending.energy(x - H * d)) / (2 * H)
    analytic = float((bending.forces(x) * d).sum())
    scale = np.linalg.norm(bending.forces(x)) + 1e-3  # fibres at rest have tiny forces
    assert abs(fd - analytic) <= REL * scale


@pytest.mark.parametrize(("net", "x"), list(_cases()))
@pytest.mark.parametrize("seed", [0, 1])
def test_hessian_is_minus_the_force_jacobian(net, x, seed):
    bending = Bending.of(net)
    x = net.positions if x is None else x
    rng = np.random.default_rng(seed)
    d = rng.standard_normal(x.shape)
    d /= np.linalg.norm(d)
    fd = -(bending.forces(x + H * d) - bending.forces(x - H * d)).ravel() / (2 * H)
    hessian = bending.hessian(x)
    analytic = hessian @ d.ravel()
    scale = abs(hessian).max()
    np.testing.assert_allclose(fd, analytic, rtol=0, atol=REL * scale)
    np.testing.assert_allclose(hessian.toarray(), hessian.toarray().T, rtol=0, atol=1e-14 * scale)


def test_one_angle_by_hand():
    net = _triplet(np.pi / 2, np.pi / 3)
    bending = Bending.of(net)
    assert bending.energy(net.positions) == pytest.approx(0.5 * 1.3 * (np.pi / 6) ** 2, rel=1e-14)
    f_i, f_j = (f[0] for f in bending.arm_forces(net.positions))
    # |f_i| = kb |dtheta| / |a|, perpendicular to the arm, closing the angle.
    assert np.linalg.norm(f_i) == pytest.approx(1.3 * np.pi / 6 / 1.0, rel=1e-14)
    assert np.linalg.norm(f_j) == pytest.approx(1.3 * np.pi / 6 / 0.7, rel=1e-14)
    a = net.positions[1] - net.positions[0]
    assert abs(f_i @ a) <= 1e-15
    closed = net.positions.copy()
    closed[1] += 1e-3 * f_i
    assert bending.theta(closed)[0] < np.pi / 2


@pytest.mark.parametrize("name", list(NETWORKS))
def test_rigid_motions_leave_energy_and_forces_balance(name):
    net = NETWORKS[name]
    bending = Bending.of(net)
    x = _perturbed(net)
    e = bending.energy(x)
    phi = 0.7
    rot = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    moved = x @ rot.T + [3.0, -2.0]
    assert bending.energy(moved) == pytest.approx(e, rel=1e-12)
    f = bending.forces(x)
    np.testing.assert_allclose(bending.forces(moved), f @ rot.T, rtol=0, atol=1e-12)
    # Per angle the three forces sum to zero and exert no torque; so does the total.
    f_i, f_j = bending.arm_forces(x)
    a, b = (x[net.angles[:, k]] - x[net.angles[:, 1]] for k in (0, 2))
    torque = a[:, 0] * f_i[:, 1] - a[:, 1] * f_i[:, 0] + b[:, 0] * f_j[:, 1] - b[:, 1] * f_j[:, 0]
    assert np.abs(torque).max() <= 1e-13
    assert np.abs(f.sum(axis=0)).max() <= 1e-13
    virial = bending.virial(x)
    assert abs(virial[0, 1] - virial[1, 0]) <= 1e-13


def test_consecutive_pairs_count_and_angles_sum_to_a_turn():
    net = lmpnet.make_network("I", seed=2, nx=8, ny=8)
    angles = choose_angles(net.positions, net.edges, "consecutive")
    degree = net.degree
    expected = np.where(degree >= 3, degree, np.where(degree == 2, 1, 0))
    np.testing.assert_array_equal(np.bincount(angles[:, 1], minlength=net.n_nodes), expected)
    # The consecutive angles around a node of degree >= 3 whose arms span more than a half
    # turn each way are its sectors: they add up to 2 pi.
    theta = angles_at(net.positions, angles)
    total = np.bincount(angles[:, 1], weights=theta, minlength=net.n_nodes)
    interior = net.interior & (degree >= 3)
    np.testing.assert_allclose(total[interior], 2 * np.pi, rtol=1e-13)


def test_straight_pairs_of_a_regular_lattice_are_its_fibres():
    net = lmpnet.make_network("I", seed=1, nx=6, ny=6, dl=0.0).with_bending(1.0, "straight")
    counts = np.bincount(net.angles[:, 1], minlength=net.n_nodes)
    np.testing.assert_array_equal(counts[net.degree == 6], 3)  # three lines cross at each node
    np.testing.assert_allclose(net.theta0, np.pi, rtol=0, atol=1e-12)
    none = lmpnet.make_network("I", seed=1, nx=6, ny=6, dl=0.0).with_bending(
        1.0, "straight", max_deviation=0.0
    )
    assert none.n_angles <= net.n_angles  # exactly straight pairs only (round-off decides)


def test_choose_angles_refuses_bad_arguments():
    net = NETWORKS["consecutive"]
    with pytest.raises(ParameterError, match="pairs = 'all'"):
        choose_angles(net.positions, net.edges, "all")
    with pytest.raises(ParameterError, match="max_deviation = 4"):
        choose_angles(net.positions, net.edges, "straight", 4)
    with pytest.raises(NetworkError, match="for pairs = 'straight' only"):
        net.with_bending(1.0, "consecutive", max_deviation=0.1)


# -- the angles a Network carries ----------------------------------------------------------------


def _square():
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    return pos, edges, np.array([True, False, False, True])


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"angles": [[0, 1, 2], [0, 1, 7]]}, r"angles\[1\] = \[0, 1, 7\] is out of range"),
        ({"angles": [[0, 1, 0]]}, r"angles\[0\] = \[0, 1, 0\] has the same arm twice"),
        ({"angles": [[0, 1, 2], [1, 0, 2]]}, r"angles\[1\] = \[1, 0, 2\]: its arm \(c, j\)"),
        ({"angles": [[2, 0, 1]]}, r"angles\[0\] = \[2, 0, 1\]: its arm \(i, c\) = \[2, 0\]"),
        ({"angles": [[0, 1, 2], [2, 1, 0]]}, r"angles\[0, 1\] repeat the angle \[0, 1, 2\]"),
        ({"angles": [[0, 1, 2]], "bending_k": -1.0}, r"bending_k\[0\] = -1.0; must be finite"),
        ({"angles": [[0, 1, 2]], "bending_k": [1.0, 2.0]}, r"bending_k.shape = \(2,\)"),
        ({"angles": [[0, 1, 2]], "theta0": [4.0]}, r"theta0\[0\] = 4.0; expected radians"),
        ({"angles": [[0, 1, 2]], "theta0": [np.nan]}, r"theta0\[0\] = nan"),
        ({"angles": [[0.0, 1.0, 2.0]]}, "angles.dtype = float64"),
        ({"angles": [0, 1, 2]}, r"angles.shape = \(3,\); expected \(A, 3\)"),
    ],
)
def test_network_refuses_bad_angles_naming_field_index_value(changes, message):
    pos, edges, boundary = _square()
    with pytest.raises(NetworkError, match=message):
        lmpnet.Network(pos, edges, boundary, **changes)


def test_network_angles_defaults_and_copies():
    pos, edges, boundary = _square()
    net = lmpnet.Network(pos, edges, boundary, angles=[[0, 1, 2], [1, 2, 3]])
    np.testing.assert_allclose(net.theta0, np.pi / 2, rtol=1e-15)
    np.testing.assert_array_equal(net.bending_k, 1.0)
    assert not net.angles.flags.writeable and not net.theta0.flags.writeable
    plain = lmpnet.Network(pos, edges, boundary)
    assert plain.angles.shape == (0, 3) and plain.n_angles == 0
    assert Springs.of(plain, "harmonic").bending is None  # nothing to pay without angles
    moved = net.replace(positions=pos * [2.0, 1.0])
    np.testing.assert_allclose(moved.theta0, angles_at(moved.positions, moved.angles))
    back = pickle.loads(pickle.dumps(net))
    np.testing.assert_array_equal(back.angles, net.angles)
    np.testing.assert_array_equal(back.theta0, net.theta0)


def test_keep_edges_drops_every_angle_that_loses_an_arm():
    net = NETWORKS["consecutive"]
    rng = np.random.default_rng(5)
    keep = np.ones(net.n_edges, dtype=bool)
    # Delete edges whose nodes keep degree >= 2 (the network stays held).
    degree = net.degree.copy()
    for b in rng.permutation(net.n_edges)[:20]:
        i, j = net.edges[b]
        if degree[i] > 3 and degree[j] > 3:
            keep[b] = False
            degree[[i, j]] -= 1
    kept = net.keep_edges(keep)
    gone = {tuple(sorted(e)) for e in net.edges[~keep].tolist()}
    arms = [(tuple(sorted((i, c))), tuple(sorted((c, j)))) for i, c, j in net.angles.tolist()]
    whole = np.array([a not in gone and b not in gone for a, b in arms])
    assert (~whole).sum() > 0
    np.testing.assert_array_equal(kept.angles, net.angles[whole])
    np.testing.assert_array_equal(kept.theta0, net.theta0[whole])
    np.testing.assert_array_equal(kept.bending_k, net.bending_k[whole])


def test_with_bending_zero_is_the_network_without_bending():
    base = lmpnet.make_network("I", seed=2, nx=8, ny=8)
    zero = base.with_bending(0.0)
    assert zero.n_angles == 0
    x = _perturbed(base)
    a, b = Springs.of(base, "quartic"), Springs.of(zero, "quartic")
    assert a.energy(x) == b.energy(x)
    np.testing.assert_array_equal(a.forces(x), b.forces(x))
    kb = np.where(np.arange(base.with_bending(1.0).n_angles) % 2 == 0, 0.5, 0.0)
    half = base.with_bending(kb)
    assert half.n_angles == int((kb > 0).sum())
    np.testing.assert_array_equal(half.bending_k, 0.5)


# -- Springs with bending ------------------------------------------------------------------------


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_springs_add_bending_to_energy_forces_hessian(law):
    net = NETWORKS["consecutive"]
    x = _perturbed(net)
    with_b, bending = Springs.of(net, law), Bending.of(net)
    without = Springs.of(net.replace(angles=None), law)
    assert with_b.energy(x) == pytest.approx(without.energy(x) + bending.energy(x), rel=1e-14)
    np.testing.assert_allclose(
        with_b.forces(x), without.forces(x) + bending.forces(x), rtol=0, atol=1e-14
    )
    h = with_b.hessian(x)
    np.testing.assert_allclose(
        h.toarray(), (without.hessian(x) + bending.hessian(x)).toarray(), rtol=0, atol=1e-14
    )
    largest = np.abs(np.linalg.eigvalsh(h.toarray())).max()
    assert largest <= with_b.hessian_bound(x)
    assert np.isnan(with_b.convexity(net.interior))
    assert force_floor(with_b, net, x) > force_floor(without, net, x)


def test_lammps_coefficients_are_half_kb_and_degrees():
    net = NETWORKS["consecutive"]
    coeffs = Bending.of(net).lammps_coefficients()
    np.testing.assert_array_equal(coeffs[:, 0], 0.5 * net.bending_k)
    np.testing.assert_allclose(coeffs[:, 1], net.theta0 * 180 / np.pi, rtol=1e-15)


# -- the reference engine with bending -----------------------------------------------------------


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_reference_uses_newton_and_reaches_a_minimum(law):
    net = NETWORKS["consecutive"]
    relaxed = lmpnet.relax(net, law, "reference", ftol=1e-11)
    assert relaxed.options["method"] == "newton"
    assert relaxed.options["start"] == "given positions"
    assert np.isnan(relaxed.error_bound)
    springs = Springs.of(net, law)
    dof = np.flatnonzero(np.repeat(net.interior, 2))
    h = springs.hessian(relaxed.positions)[dof][:, dof].toarray()
    assert np.linalg.eigvalsh(h).min() > 0  # a minimum, not a saddle
    assert relaxed.energy < springs.energy(net.positions)
