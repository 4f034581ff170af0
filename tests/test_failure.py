"""Loading to failure: the protocol, its bookkeeping, and LAMMPS against the reference."""

import numpy as np
import pytest

from lmpnet import relax
from lmpnet.errors import ParameterError
from lmpnet.failure import affine_positions, load_to_failure, spans
from lmpnet.generate import make_network
from lmpnet.network import Network
from lmpnet.shear import shear, stress, stress_error


@pytest.fixture(scope="module")
def lattice():
    return make_network("I", seed=3, nx=14, ny=14)


@pytest.fixture(scope="module")
def reference_run(lattice):
    relaxed = relax(lattice, "harmonic", "reference")
    return load_to_failure(relaxed, 2.2, step=0.05, max_strain=3.0)


def test_lammps_breaks_the_same_springs_as_the_reference(lattice, reference_run):
    """The cross-check: the same springs in the same order at the same strains and rounds, and
    stresses within the two solvers' error bounds; both runs certified (every decision farther
    from the threshold than the positions' error bound)."""
    ref = reference_run
    lmp = load_to_failure(relax(lattice, "harmonic", "lammps"), 2.2, step=0.05, max_strain=3.0)
    assert ref.certified and lmp.certified
    assert len(ref.broken) > 20 and ref.rigidity_lost_at is not None
    for name in ("broken", "broken_round", "broken_strain", "strains", "n_springs", "spanning"):
        np.testing.assert_array_equal(getattr(lmp, name), getattr(ref, name), err_msg=name)
    assert lmp.rigidity_lost_at == ref.rigidity_lost_at
    bound = lmp.stress_error + ref.stress_error
    assert np.all(np.abs(lmp.curve - ref.curve) <= bound)


def test_deterministic(lattice, reference_run):
    again = load_to_failure(relax(lattice, "harmonic", "reference"), 2.2, step=0.05, max_strain=3.0)
    for name in ("broken", "broken_stretch", "stresses", "peak_stresses", "energies"):
        np.testing.assert_array_equal(getattr(again, name), getattr(reference_run, name))


def test_bookkeeping(lattice, reference_run):
    run = reference_run
    # Broken in order of strain, then round; within a round by stretch, largest first.
    key = np.lexsort((-run.broken_stretch, run.broken_round, run.broken_strain))
    np.testing.assert_array_equal(key, np.arange(len(run.broken)))
    assert np.all(run.broken_stretch > run.threshold)
    assert len(set(run.broken.tolist())) == len(run.broken)
    removed = len(run.broken) + len(run.detached)
    assert run.n_springs[-1] == lattice.n_edges - removed == run.final.network.n_edges
    assert np.all(run.final.stretches <= run.threshold)  # nothing left over the threshold
    assert run.spanning[:-1].all() and not run.spanning[-1]
    assert run.rigidity_lost_at == run.strains[-1]
    assert np.all(np.diff(run.n_springs) <= 0)


def test_first_increment_is_lmpnets_simple_shear(lattice):
    """Before anything breaks, a loaded state is lmpnet.shear's sheared state."""
    relaxed = relax(lattice, "harmonic", "reference")
    run = load_to_failure(relaxed, 10.0, step=0.02, max_strain=0.04, until="max_strain")
    assert len(run.broken) == 0 and len(run.strains) == 3
    sheared = shear(shear(relaxed, 0.02, ftol=1e-10), 0.02)
    bound = run.stress_error[-1] + stress_error(sheared)
    assert abs(run.curve[-1] - stress(sheared)[0, 1]) <= bound
    assert run.curve[0] == stress(relaxed)[0, 1]


def test_stretch_is_cauchy_stress_of_the_stretched_cell(lattice):
    relaxed = relax(lattice, "harmonic", "reference")
    run = load_to_failure(relaxed, 10.0, step=0.05, max_strain=0.05, mode="stretch")
    # The stretch written from the geometry: about the middle of the 14 rows, y_c = 6.5 sqrt(3)/2.
    y_c = 6.5 * np.sqrt(3.0) / 2.0
    x = relaxed.positions.copy()
    x[:, 1] = y_c + 1.05 * (x[:, 1] - y_c)
    direct = relax(lattice, "harmonic", "reference", positions=x)
    assert run.component == (1, 1)
    bound = run.stress_error[-1] + stress_error(direct, (1, 1)) / 1.05
    assert abs(run.curve[-1] - stress(direct)[1, 1] / 1.05) <= bound
    assert run.curve[-1] > run.curve[0] > 0  # stretching along y pulls harder along y


def _frame_with_pendant():
    """A held square frame, a free node a tied to two opposite corners by springs of short l0
    (stretch 2 when relaxed), and a free node b hanging from a only."""
    x = [[0, 0], [4, 0], [4, 4], [0, 4], [2, 2], [2.5, 2]]
    edges = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 4], [2, 4], [4, 5]]
    half_diagonal = np.sqrt(8.0)
    l0 = [4, 4, 4, 4, half_diagonal / 2, half_diagonal / 1.9, 0.5]
    boundary = np.array([True] * 4 + [False] * 2)
    return Network(x, edges, boundary, l0=l0)


def test_pieces_cut_off_from_the_boundary_are_detached():
    net = _frame_with_pendant()
    run = load_to_failure(relax(net, "harmonic", "reference"), 1.5, step=0.1, max_strain=0.2,
                          until="max_strain")  # fmt: skip
    # Edge 4 (stretch 2.0) before edge 5 (1.9): one round, largest first.
    np.testing.assert_array_equal(run.broken, [4, 5])
    np.testing.assert_allclose(run.broken_stretch, [2.0, 1.9], rtol=1e-12)
    np.testing.assert_array_equal(run.broken_round, [1, 1])
    np.testing.assert_array_equal(run.detached, [6])
    np.testing.assert_array_equal(run.detached_nodes, [4, 5])
    assert run.final.network.n_nodes == 4 and run.final.network.n_edges == 4
    assert run.strains.tolist() == [0.0, 0.1, 0.2]  # the frame is loaded on


def test_spans():
    x = [[0, 0], [2, 0], [1, 1], [1, 2], [0, 3], [2, 3]]
    boundary = np.array([True, True, False, False, True, True])
    chain = Network(x, [[0, 2], [1, 2], [2, 3], [3, 4], [3, 5]], boundary)
    bottom, top = chain.held_faces()
    np.testing.assert_array_equal(np.flatnonzero(bottom), [0, 1])
    np.testing.assert_array_equal(np.flatnonzero(top), [4, 5])
    assert spans(chain)
    cut = Network(x, [[0, 2], [1, 2], [3, 4], [3, 5], [0, 1], [4, 5]], boundary)
    assert not spans(cut)  # the held frame's own springs do not count


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"threshold": 0.0}, "threshold"), ({"threshold": np.nan}, "threshold"),
     ({"step": -0.1}, "step"), ({"max_strain": 0.001}, "max_strain"),
     ({"mode": "twist"}, "mode"), ({"until": "never"}, "until")],
)  # fmt: skip
def test_bad_arguments_are_named(lattice, kwargs, name):
    relaxed = relax(lattice, "harmonic", "reference")
    args = {"threshold": 2.0, **kwargs}
    with pytest.raises(ParameterError, match=name):
        load_to_failure(relaxed, **args)


def test_refuses_a_sheared_state(lattice):
    sheared = relax(lattice, "harmonic", "reference", gamma=0.1)
    with pytest.raises(ParameterError, match="gamma"):
        load_to_failure(sheared, 2.0)


def test_an_unknown_error_bound_certifies_nothing(lattice):
    """Non-zero rest lengths: no rigorous bound, so no decision is certified (margin NaN)."""
    relaxed = relax(lattice.replace(rest_length=0.3), "harmonic", "reference")
    run = load_to_failure(relaxed, 2.0, step=0.1, max_strain=0.3, until="max_strain")
    assert np.isnan(run.margin) and not run.certified and np.isnan(run.stress_error).all()


def test_every_spring_breaking_ends_the_loading_consistently(lattice):
    run = load_to_failure(relax(lattice, "harmonic", "reference"), 0.5)  # all stretched past
    assert len(run.broken) == lattice.n_edges and run.n_springs.tolist() == [0]
    assert run.stresses.shape == run.peak_stresses.shape == (1, 2, 2)
    assert np.all(run.stresses == 0) and np.any(run.peak_stresses != 0)
    assert run.rigidity_lost_at == 0.0 and "rigidity lost at 0" in repr(run)


def test_a_bent_network_is_refused(lattice):
    with pytest.raises(ParameterError, match="bent network"):
        load_to_failure(relax(lattice.with_bending(0.1), "harmonic", "reference"), 2.0)


def test_margin_is_reached_on_a_stopped_tripod_whose_decision_is_wrong():
    """The certification margin, valid and tight, on a case with a known answer.

    A tripod (tests/test_shear.py: one free node at the centre of three held nodes at distance
    l = 0.5, at 90, 210 and 330 degrees, quartic, k = 1) sheared by g = 2e-3. Newton stopped at
    its start (max_iterations = 0, the harmonic solution) is off the minimum by e along x, with
    |e| = error_bound / (1 + 2 l^2) (the isotropic Hessian, derived in test_shear.py). Spring 2
    (at 330 degrees, direction (sqrt(3)/2, -1/2)) is then too short by (sqrt(3)/2) |e|. With D =
    l0 the springs do not depend on l0, so l0 can put the threshold (2) halfway between its
    stopped and its exact length: the stopped state keeps it, the exact minimum breaks it. The
    margin must say the decision is not certified, and it is the gap (sqrt(3)/4) |e| over
    2 error_bound: sqrt(3) / (8 (1 + 2 l^2)) = 0.144, up to the O(g) anisotropy (1 %)."""
    l, gamma, threshold = 0.5, 2e-3, 2.0
    angles = np.radians([90.0, 210.0, 330.0])
    x = np.vstack([[0.0, 0.0], l * np.column_stack([np.cos(angles), np.sin(angles)])])
    x[:, 0] += gamma * x[:, 1]
    held = np.array([False, True, True, True])
    tripod = Network(x, [[0, 1], [0, 2], [0, 3]], held)
    with pytest.warns(RuntimeWarning, match="did not converge"):
        stopped = relax(tripod, "quartic", "reference", max_iterations=0, strict=False)
    exact = relax(tripod, "quartic", "reference", ftol=1e-14)
    short, long_ = stopped.bond_lengths[2], exact.bond_lengths[2]
    assert long_ - short == pytest.approx(np.sqrt(3) / 2 * np.linalg.norm(
        stopped.positions[0] - exact.positions[0]), rel=1e-2)  # fmt: skip
    l0 = stopped.bond_lengths.copy()  # springs 0 and 1 at stretch 1, far from the threshold
    l0[2] = 0.5 * (short + long_) / threshold
    net = tripod.replace(l0=l0)
    with pytest.warns(RuntimeWarning, match="did not converge"):
        stopped = relax(net, "quartic", "reference", max_iterations=0, strict=False)
    run = load_to_failure(stopped, threshold, step=0.01, max_strain=0.01, until="max_strain")
    truth = load_to_failure(relax(net, "quartic", "reference", ftol=1e-14), threshold, step=0.01,
                            max_strain=0.01, until="max_strain")  # fmt: skip
    assert truth.certified and truth.broken.tolist() == [2] and truth.broken_strain[0] == 0.0
    assert 0.0 not in run.broken_strain  # the stopped state decided wrongly at strain 0...
    assert not run.certified  # ...and the margin says so
    expected = np.sqrt(3.0) / (8.0 * (1.0 + 2.0 * l**2))
    assert run.margin == pytest.approx(expected, rel=1e-2)


def test_affine_maps_are_about_the_cells_centre():
    """Written from the geometry: a 3 x 2 rectangle from (10, 20) to (13, 22), centre row
    y_c = 21. Shear by 0.1 moves x by 0.1 (y - 21); stretch by 0.5 moves y to 21 + 1.5 (y - 21)."""
    x = np.array([[10.0, 20.0], [13.0, 20.0], [13.0, 22.0], [10.0, 22.0], [11.0, 21.5]])
    net = Network(x, [[0, 4], [1, 4], [2, 4], [3, 4]], np.array([True] * 4 + [False]))
    sheared = affine_positions(net, x, "shear", 0.1)
    np.testing.assert_allclose(sheared, [[9.9, 20], [12.9, 20], [13.1, 22], [10.1, 22],
                                         [11.05, 21.5]], rtol=0, atol=1e-14)  # fmt: skip
    stretched = affine_positions(net, x, "stretch", 0.5)
    np.testing.assert_allclose(stretched, [[10, 19.5], [13, 19.5], [13, 22.5], [10, 22.5],
                                           [11, 21.75]], rtol=0, atol=1e-14)  # fmt: skip
