"""Tests of lmpnet.springs: closed forms, finite differences, invariants, LAMMPS conventions."""

import numpy as np
import pytest

import lmpnet
from lmpnet import Network, ParameterError, Springs
from lmpnet.springs import check_law

EPS = np.finfo(float).eps


def c2_c4(law, disorder, k, l0):
    """The D switch written out: D = l0 -> (k, k); D = 1 -> (k / l0, k / l0^3); harmonic c4 = 0."""
    c2 = k / l0 if disorder else k
    c4 = (k / l0**3 if disorder else k) if law == "quartic" else 0.0
    return c2, c4


def two_nodes(l0, k, disorder, lt):
    """Node 0 held, node 1 free, one spring of initial length l0 along (3, 4) / 5.

    (Not along x: the default cell is the bounding box, which must have a non-zero area.)
    """
    return Network(
        [[0.0, 0.0], [0.6 * l0, 0.8 * l0]], [[0, 1]], [True, False],
        k=k, stiffness_disorder=disorder, rest_length=lt,
    )  # fmt: skip


# (law, D = 1?, lt, k, l0, current length L, energy, tension), worked out by hand:
#   c2, c4 from the D switch, r = L - lt, e = c2 r^2 / 2 + c4 r^4 / 4, t = c2 r + c4 r^3.
TWO_NODE_CASES = [
    ("harmonic", False, 0.0, 1.0, 1.0, 1.0, 0.5, 1.0),  # c2 = 1, r = 1
    ("harmonic", False, 0.0, 2.0, 1.0, 1.5, 2.25, 3.0),  # c2 = 2, r = 1.5: 2.25, 3
    ("harmonic", True, 0.0, 2.0, 4.0, 2.0, 1.0, 1.0),  # c2 = 2/4, r = 2: 0.25 * 4, 0.5 * 2
    ("harmonic", False, 0.3, 1.0, 1.0, 1.3, 0.5, 1.0),  # r = 1
    ("harmonic", True, 0.3, 3.0, 2.0, 0.8, 0.1875, 0.75),  # c2 = 1.5, r = 0.5
    ("harmonic", False, 0.3, 1.0, 1.0, 0.1, 0.02, -0.2),  # compressed below lt: r = -0.2
    ("quartic", False, 0.0, 1.0, 1.0, 2.0, 6.0, 10.0),  # c2 = c4 = 1, r = 2: 2 + 4, 2 + 8
    ("quartic", True, 0.0, 8.0, 2.0, 1.0, 2.25, 5.0),  # c2 = 4, c4 = 1, r = 1: 2 + 1/4, 4 + 1
    ("quartic", False, 0.3, 2.0, 1.5, 1.3, 1.5, 4.0),  # c2 = c4 = 2, r = 1: 1 + 1/2, 2 + 2
    ("quartic", True, 0.3, 0.5, 0.5, 0.8, 0.1875, 1.0),  # c2 = 1, c4 = 4, r = 1/2
    ("quartic", True, 0.3, 1.0, 1.0, 0.1, 0.0204, -0.208),  # c2 = c4 = 1, r = -0.2
]


@pytest.mark.parametrize(("law", "disorder", "lt", "k", "l0", "length", "e", "t"), TWO_NODE_CASES)
def test_two_nodes_closed_form(law, disorder, lt, k, l0, length, e, t):
    springs = Springs.of(two_nodes(l0, k, disorder, lt), law)
    c2, c4 = c2_c4(law, disorder, k, l0)
    np.testing.assert_allclose([springs.c2[0], springs.c4[0], springs.lt[0]], [c2, c4, lt])
    r = length - lt
    assert c2 * r**2 / 2 + c4 * r**4 / 4 == pytest.approx(e, rel=1e-12)  # the table itself
    # Deformed along a tilted direction, away from the origin: energy, tension, forces.
    u = np.array([np.cos(0.7), np.sin(0.7)])
    x = np.array([[0.2, -0.1], [0.2, -0.1] + length * u])
    assert springs.energy(x) == pytest.approx(e, rel=1e-12)
    lengths = np.linalg.norm(springs.bond_vectors(x), axis=1)
    np.testing.assert_allclose(springs.bond_energy(lengths), [e], rtol=1e-12)
    np.testing.assert_allclose(springs.bond_tension(lengths), [t], rtol=1e-12)
    # A stretched spring pulls node 0 towards node 1 (f_0 = +t u) and node 1 back.
    np.testing.assert_allclose(springs.forces(x), [t * u, -t * u], rtol=1e-12, atol=1e-15)


def triangle(disorder, lt, k=(1.0, 2.0, 0.5)):
    """A 3-4-5 right triangle: edges (0,1), (0,2), (1,2) of initial lengths 3, 4, 5."""
    return Network(
        [[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]], [[0, 1], [0, 2], [1, 2]], [True, False, False],
        k=np.array(k), stiffness_disorder=disorder, rest_length=lt,
    )  # fmt: skip


DISORDER_MODES = {
    "D=l0": [False, False, False],
    "D=1": [True, True, True],
    "mixed": [False, True, True],
}


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
@pytest.mark.parametrize("mode", DISORDER_MODES)
@pytest.mark.parametrize("lt", [0.0, 0.3])
def test_triangle_closed_form(law, mode, lt):
    disorder = DISORDER_MODES[mode]
    k = (1.0, 2.0, 0.5)
    springs = Springs.of(triangle(disorder, lt, k), law)
    # Stretched uniformly by 1.2 and shifted: lengths 3.6, 4.8, 6.0.
    x = 1.2 * np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]]) + [5.0, -2.0]
    energy, tensions = 0.0, []
    for b, (l0, length) in enumerate([(3.0, 3.6), (4.0, 4.8), (5.0, 6.0)]):
        c2, c4 = c2_c4(law, disorder[b], k[b], l0)
        r = length - lt
        energy += c2 * r**2 / 2 + c4 * r**4 / 4
        tensions.append(c2 * r + c4 * r**3)
    assert springs.energy(x) == pytest.approx(energy, rel=1e-12)
    lengths = np.linalg.norm(springs.bond_vectors(x), axis=1)
    np.testing.assert_allclose(lengths, [3.6, 4.8, 6.0], rtol=1e-14)
    np.testing.assert_allclose(springs.bond_tension(lengths), tensions, rtol=1e-12)


# -- derivatives against finite differences ------------------------------------------------

H = 1e-6
# Central differences: truncation ~ h^2 |E'''| / 6 ~ 1e-12 and round-off ~ eps |E| / h ~ 2e-10
# relative to the O(1) scale of these small networks. 1e-6 leaves a wide margin for both, and is
# still 1e6 below the O(1) error of a wrong factor or sign.
FD_RTOL = 1e-6


def fd_networks():
    rng = np.random.default_rng(7)
    small = lmpnet.make_network("I", seed=3, nx=5, ny=5)
    mixed = rng.random(small.n_edges) < 0.5
    cases = []
    for law in ("harmonic", "quartic"):
        for lt in (0.0, 0.3):
            cases.append((f"triangle-{law}-lt{lt}", triangle([False, True, True], lt), law))
            net = small.replace(stiffness_disorder=mixed, rest_length=lt)
            cases.append((f"lattice-{law}-lt{lt}", net, law))
    return cases


FD_CASES = fd_networks()


def fd_cells_and_3d():
    """Periodic (springs across the cell's sides, tilted cell) and 3D networks, both laws."""
    periodic = lmpnet.make_network("I", seed=3, nx=6, ny=6, periodic=True)
    wrapped = lmpnet.make_network("IV", seed=3, n_nodes=80, side=9.0, periodic=True)
    networks = {
        "periodic-I-tilted": periodic.replace(tilt=1.5),
        "periodic-IV": wrapped,
        "3d-I": lmpnet.make_network("I", seed=3, dim=3, nx=4, ny=4, nz=4),
        "3d-IV": lmpnet.make_network("IV", seed=3, dim=3, n_nodes=80, side=4.0),
    }
    laws = ("harmonic", "quartic")
    return [(f"{name}-{law}", net, law) for name, net in networks.items() for law in laws]


FD_ALL = FD_CASES + fd_cells_and_3d()


def deformed(network, seed):
    """Positions moved randomly by up to 0.3 (some springs end up compressed below lt = 0.3)."""
    rng = np.random.default_rng(seed)
    return network.positions + rng.uniform(-0.3, 0.3, network.positions.shape)


@pytest.mark.parametrize(("name", "network", "law"), FD_ALL, ids=[c[0] for c in FD_ALL])
def test_forces_are_minus_directional_derivative(name, network, law):
    springs = Springs.of(network, law)
    x = deformed(network, 1)
    v = np.random.default_rng(2).normal(size=x.shape)
    v /= np.linalg.norm(v)
    slope = (springs.energy(x + H * v) - springs.energy(x - H * v)) / (2 * H)
    f = springs.forces(x)
    assert -np.sum(f * v) == pytest.approx(slope, rel=FD_RTOL, abs=FD_RTOL * np.abs(f).max())


@pytest.mark.parametrize(("name", "network", "law"), FD_ALL, ids=[c[0] for c in FD_ALL])
def test_hessian_is_minus_force_derivative(name, network, law):
    springs = Springs.of(network, law)
    x = deformed(network, 3)
    hessian = springs.hessian(x)
    assert hessian.shape == (network.dim * network.n_nodes,) * 2
    for seed in range(3):
        v = np.random.default_rng(seed).normal(size=x.shape)
        v /= np.linalg.norm(v)
        fd = -(springs.forces(x + H * v) - springs.forces(x - H * v)).ravel() / (2 * H)
        hv = hessian @ v.ravel()  # dofs x0, y0, (z0,) x1, ... = ravel of (N, d)
        assert np.linalg.norm(hv - fd) <= FD_RTOL * np.linalg.norm(hv)


@pytest.mark.parametrize(("name", "network", "law"), FD_CASES, ids=[c[0] for c in FD_CASES])
def test_hessian_symmetric_and_forces_balanced(name, network, law):
    springs = Springs.of(network, law)
    x = deformed(network, 4)
    hessian = springs.hessian(x)
    scale = np.abs(hessian).max()
    assert np.abs(hessian - hessian.T).max() <= 1e-14 * scale
    # Rigid motions cost nothing: H annihilates a translation.
    shift = np.tile([1.0, -2.0], network.n_nodes)
    assert np.abs(hessian @ shift).max() <= 1e-12 * scale
    # Central pair forces: each bond's two forces cancel, so the total force and torque vanish.
    f = springs.forces(x)
    f_scale = np.abs(f).max() * network.n_edges
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=4 * EPS * f_scale)
    torque = np.sum(x[:, 0] * f[:, 1] - x[:, 1] * f[:, 0])
    assert abs(torque) <= 4 * EPS * f_scale * np.abs(x).max()


@pytest.mark.parametrize(("name", "network", "law"), FD_ALL, ids=[c[0] for c in FD_ALL])
def test_hessian_bound_bounds_the_spectrum(name, network, law):
    springs = Springs.of(network, law)
    x = deformed(network, 5)
    eigenvalues = np.linalg.eigvalsh(springs.hessian(x).toarray())
    bound = springs.hessian_bound(x)
    assert np.abs(eigenvalues).max() <= bound * (1 + 1e-12)


def test_each_bond_force_pair_cancels():
    springs = Springs.of(two_nodes(1.0, 2.0, True, 0.3), "quartic")
    f = springs.forces(np.array([[0.1, 0.4], [1.7, -0.2]]))
    np.testing.assert_array_equal(f[0], -f[1])


# -- LAMMPS conventions ----------------------------------------------------------------------


def test_lammps_coefficients():
    lt = 0.3
    disorder = DISORDER_MODES["mixed"]
    k = (1.0, 2.0, 0.5)
    expected = [c2_c4("quartic", disorder[b], k[b], l0) for b, l0 in enumerate([3.0, 4.0, 5.0])]
    c2, c4 = np.array(expected).T
    harmonic = Springs.of(triangle(disorder, lt, k), "harmonic")
    np.testing.assert_allclose(
        harmonic.lammps_coefficients("harmonic"), np.column_stack([c2 / 2, np.full(3, lt)])
    )
    quartic = Springs.of(triangle(disorder, lt, k), "quartic")
    np.testing.assert_allclose(
        quartic.lammps_coefficients("class2"),
        np.column_stack([np.full(3, lt), c2 / 2, np.zeros(3), c4 / 4]),
    )
    np.testing.assert_allclose(
        harmonic.lammps_coefficients("class2"),
        np.column_stack([np.full(3, lt), c2 / 2, np.zeros(3), np.zeros(3)]),
    )
    with pytest.raises(ParameterError, match="harmonic"):
        quartic.lammps_coefficients("harmonic")
    with pytest.raises(ParameterError, match="style"):
        quartic.lammps_coefficients("morse")


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_tabulate_matches_bond_energy_and_tension(law):
    springs = Springs.of(triangle(DISORDER_MODES["mixed"], 0.3), law)
    r = np.linspace(0.05, 8.0, 41)
    for b in range(3):
        energy, force = Springs.tabulate(r, springs.c2[b], springs.c4[b], springs.lt[b])
        lengths = np.repeat(r[:, None], 3, axis=1)  # (41, 3): each row, all edges at length r
        expected_e = np.array([springs.bond_energy(row)[b] for row in lengths])
        expected_t = np.array([springs.bond_tension(row)[b] for row in lengths])
        np.testing.assert_allclose(energy, expected_e, rtol=1e-14)
        np.testing.assert_allclose(force, -expected_t, rtol=1e-14)


# -- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize("law", ["linear", "Harmonic", "", "fene"])
def test_bad_law_raises(law):
    with pytest.raises(ParameterError, match="law"):
        Springs.of(triangle(False, 0.0), law)
    with pytest.raises(ParameterError, match="harmonic"):  # the message lists the allowed laws
        check_law(law)


def test_convexity_is_the_same_bits_every_call():
    # ARPACK's own random start moved the modulus (and so every error_bound) by a few ULPs
    # from call to call; the seeded start gives one value (issue 16).
    net = lmpnet.make_network("III", seed=0, nx=30, ny=30)
    springs = Springs.of(net, "harmonic")
    values = {springs.convexity(net.interior).hex() for _ in range(6)}
    assert len(values) == 1
    dense = np.linalg.eigvalsh(springs.laplacian()[net.interior][:, net.interior].toarray())
    assert float.fromhex(values.pop()) == pytest.approx(dense.min(), rel=1e-12)


def test_convexity_is_remembered_by_what_it_depends_on():
    """The eigenvalue is kept by content (edges, c2, interior): the same network asks once, and
    a network whose c2 doubles gets twice the value (lambda_min scales with c2), never the
    remembered one; another interior gets its own."""
    net = lmpnet.make_network("III", seed=1, nx=10, ny=12)
    springs = Springs.of(net, "harmonic")
    first = springs.convexity(net.interior)
    assert springs._smallest_interior_eigenvalue(net.interior) == first
    assert Springs.of(net, "quartic").convexity(net.interior) == first  # same c2
    doubled = Springs.of(net.replace(k=2.0 * net.k), "harmonic").convexity(net.interior)
    assert doubled == pytest.approx(2.0 * first, rel=1e-12)
    held = net.boundary.copy()
    held[np.flatnonzero(net.interior)[0]] = True
    assert springs.convexity(~held) > first  # a node more held: a stiffer interior block
