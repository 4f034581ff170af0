"""The LAMMPS engine against springs.py and the reference engine: the cross-checks.

Tolerances are derived, not tuned:

- exact bond styles (harmonic, class2) agree with springs.py to round-off: relative 1e-12 on
  energies (8485 terms of O(1) summed in a different order) and 1e-12 of the largest force;
- tables agree within the spline bound 5/384 dr^4 6 c4 per bond (computed by the engine from
  the table spacing, :func:`lmpnet.engines.lammps.tables.energy_error_bound`); their forces are
  cubic in r, which a clamped cubic spline reproduces but for round-off;
- relaxed positions: both energies are strongly convex with modulus mu (Springs.convexity), so
  each result lies within force_norm / mu of the exact minimum (Relaxed.error_bound), and two
  results within the sum of their bounds.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import CLASSES, LAWS

import lmpnet
from lmpnet.engines.lammps import evaluate, run_deck
from lmpnet.springs import Springs

STYLES = [
    ("harmonic", "harmonic"),
    ("harmonic", "table"),
    ("quartic", "class2"),
    ("quartic", "table"),
]


@pytest.mark.parametrize("kind", CLASSES)
@pytest.mark.parametrize(("law", "style"), STYLES)
def test_initial_energy_and_forces_match_springs(networks, kind, law, style):
    net = networks[kind]
    springs = Springs.of(net, law)
    # Class II has one stiffness per bond: tables need binning, and are then compared with the
    # binned springs LAMMPS simulates.
    bins = 64 if (style == "table" and kind == "II") else None
    out = evaluate(net, springs, net.positions, bond_style=style, stiffness_bins=bins)
    springs = out["options"]["types"].springs(net)
    energy = springs.energy(net.positions)
    forces = springs.forces(net.positions)
    scale = np.abs(forces).max()
    if style == "table":
        bound = out["options"]["table_error"]  # per bond
        assert abs(out["energy"] - energy) <= bound.sum() + 1e-12 * abs(energy)
        assert np.all(np.abs(out["energies"] - springs.bond_energy(net.lengths())) <= bound + 1e-12)
    else:
        assert out["energy"] == pytest.approx(energy, rel=1e-12)
        np.testing.assert_allclose(
            out["energies"], springs.bond_energy(net.lengths()), rtol=1e-12, atol=1e-14
        )
    interior = net.interior
    np.testing.assert_allclose(
        out["forces"][interior], forces[interior], rtol=0, atol=1e-12 * scale
    )
    np.testing.assert_array_equal(out["forces"][net.boundary], 0.0)  # fix setforce holds them
    np.testing.assert_allclose(
        out["tensions"], springs.bond_tension(net.lengths()), rtol=0, atol=1e-12 * scale
    )
    np.testing.assert_allclose(out["vectors"], net.bond_vectors(), rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", CLASSES)
@pytest.mark.parametrize("law", LAWS)
def test_relaxed_positions_match_reference(networks, reference, kind, law):
    result = lmpnet.relax(networks[kind], law, engine="lammps", ftol=1e-10)
    ref = reference[kind, law]
    assert result.converged and ref.converged
    assert result.force_norm <= 1e-10
    bound = result.error_bound + ref.error_bound
    assert np.isfinite(bound)
    error = np.linalg.norm(result.positions - ref.positions)
    assert error <= bound, f"{error:.3g} > bound {bound:.3g}"
    held = networks[kind].boundary
    np.testing.assert_array_equal(result.positions[held], networks[kind].start_positions[held])
    # Energy: E(x) - E(x*) <= |F|^2 / (2 mu) for a strongly convex energy.
    mu = result.springs.convexity(networks[kind].interior)
    assert result.energy - ref.energy <= (
        result.force_norm**2 + ref.force_norm**2
    ) / mu + 1e-12 * abs(ref.energy)
    # The per-bond tensions LAMMPS reports are springs.py's at LAMMPS's positions.
    np.testing.assert_allclose(
        result.bond_forces,
        result.springs.bond_tension(result.bond_lengths),
        rtol=0,
        atol=1e-12 * np.abs(result.bond_forces).max(),
    )


@pytest.mark.parametrize("dl", [0.0, 0.35, 0.5])
def test_quartic_table_relaxes_like_class2(dl):
    net = lmpnet.make_network("I", seed=3, dl=dl)
    exact = lmpnet.relax(net, "quartic", bond_style="class2")
    table = lmpnet.relax(net, "quartic", bond_style="table", table_points=4000)
    assert table.options["bond_style"] == "table"
    # The table law differs from the exact one by at most its spline error; its minimum moves by
    # that much at most (the force spline is exact), so the two agree within their bounds.
    assert (
        np.linalg.norm(exact.positions - table.positions) <= exact.error_bound + table.error_bound
    )
    assert abs(exact.energy - table.energy) <= table.options["table_energy_error_bound"] + 1e-9


def test_table_refuses_bonds_that_collapse_to_zero_length(networks):
    # Class IV has "twin" nodes that zero-rest-length springs pull onto one point: r = 0 gives
    # NaN in LAMMPS tables (and a minimize that never returns), so lmpnet refuses up front.
    with pytest.raises(lmpnet.NetworkError, match=r"relax to length 0.*class2"):
        lmpnet.relax(networks["IV"], "quartic", bond_style="table")
    exact = lmpnet.relax(networks["IV"], "quartic")  # class2 handles r = 0 exactly
    assert exact.converged and (exact.bond_lengths < 1e-9).sum() > 100


def test_harmonic_shape_does_not_depend_on_k(networks):
    net = networks["I"]
    base = lmpnet.relax(net, "harmonic")
    stiff = lmpnet.relax(net.replace(k=7.3), "harmonic")
    assert np.linalg.norm(base.positions - stiff.positions) <= base.error_bound + stiff.error_bound
    # ...whereas stiffness disorder changes it (so the comparison above can fail).
    disordered = lmpnet.relax(networks["II"], "harmonic")
    assert np.linalg.norm(base.positions - disordered.positions) > 1e3 * base.error_bound


def test_stiffness_binning_error_is_bounded(networks):
    from lmpnet.engines.lammps.datafile import bond_types

    net = networks["II"]
    springs = Springs.of(net, "harmonic")
    exact = lmpnet.relax(net, "harmonic", engine="reference")
    bins = 64
    types = bond_types(springs, "harmonic", bins)
    binned = lmpnet.relax(net, "harmonic", stiffness_bins=bins)
    assert binned.options["n_bond_types"] == types.n_types <= bins
    # The binned law's exact minimum x~ satisfies |x~ - x*| <= |F~(x*)| / mu~, where F~ is the
    # binned law's force at the exact minimum x* of the true law (strong convexity).
    binned_springs = types.springs(net)
    f = binned_springs.forces(exact.positions)[net.interior]
    bound = np.linalg.norm(f) / binned_springs.convexity(net.interior) + binned.error_bound
    error = np.linalg.norm(binned.positions - exact.positions)
    assert 0 < error <= bound
    ratio = springs.c2.max() / springs.c2.min()
    assert types.max_relative_error <= ratio ** (1 / bins) - 1


def test_not_converged_is_reported_never_hidden(networks):
    net = networks["I"]
    with pytest.raises(lmpnet.ConvergenceError) as caught:
        lmpnet.relax(net, "harmonic", maxiter=3)
    result = caught.value.result
    assert not result.converged and result.force_norm > result.ftol
    assert result.iterations == 3
    with pytest.warns(RuntimeWarning, match="did not converge"):
        result = lmpnet.relax(net, "harmonic", maxiter=3, strict=False)
    assert not result.converged
    assert "max iterations" in result.stop_reason


def test_lammps_error_becomes_exception_with_message(tmp_path):
    deck = tmp_path / "bad.lmp"
    deck.write_text("units lj\nbond_style no_such_style\n")
    with pytest.raises(lmpnet.LammpsError, match="no_such_style") as caught:
        run_deck(tmp_path, deck)
    assert caught.value.log is not None
    with open(caught.value.log) as log:
        assert "no_such_style" in log.read()


def test_options_are_validated(networks):
    net = networks["I"]
    with pytest.raises(lmpnet.ParameterError, match=r"unknown LAMMPS engine option.*min_styl"):
        lmpnet.relax(net, min_styl="cg")
    with pytest.raises(lmpnet.ParameterError, match="min_style = 'newton'"):
        lmpnet.relax(net, min_style="newton")
    with pytest.raises(lmpnet.ParameterError, match=r"bond_style .*harmonic law.*'class2'"):
        lmpnet.relax(net, "harmonic", bond_style="class2")
    with pytest.raises(lmpnet.ParameterError, match="maxiter = 0"):
        lmpnet.relax(net, maxiter=0)
    with pytest.raises(lmpnet.ParameterError, match=r"table_max = .* below the longest"):
        lmpnet.relax(net, "quartic", bond_style="table", table_max=1.0)
    with pytest.raises(lmpnet.ParameterError, match=r"distinct bond types.*stiffness_bins"):
        lmpnet.relax(networks["II"], "quartic", bond_style="table")


@pytest.mark.parametrize("min_style", ["cg", "hftn", "sd", "fire"])
def test_min_styles_reach_the_reference(networks, reference, min_style):
    net = networks["III"]
    options = {"timestep": 0.1} if min_style == "fire" else {}
    result = lmpnet.relax(net, "harmonic", min_style=min_style, ftol=1e-8, **options)
    ref = reference["III", "harmonic"]
    assert np.linalg.norm(result.positions - ref.positions) <= result.error_bound + ref.error_bound


def test_workdir_keeps_files_and_log(networks, tmp_path):
    result = lmpnet.relax(networks["I"], "quartic", workdir=tmp_path)
    for name in ("network.data", "relax.lmp", "log.lammps", "relax.atoms", "relax.bonds"):
        assert (tmp_path / name).exists(), name
    assert "Minimization stats" in result.log
    assert result.options["workdir"] == str(tmp_path)


def test_per_bond_output_only_when_asked(networks, tmp_path):
    net = networks["III"]
    lean = lmpnet.relax(net, "quartic", per_bond=False, workdir=tmp_path / "lean")
    full = lmpnet.relax(net, "quartic", workdir=tmp_path / "full")
    deck = (tmp_path / "lean" / "relax.lmp").read_text()
    assert "bond/local" not in deck and "property/local" not in deck and "local ${dir}" not in deck
    assert not (tmp_path / "lean" / "relax.bonds").exists()
    assert "bond/local" in (tmp_path / "full" / "relax.lmp").read_text()
    assert "force_vectors" not in lean.extras and "force_vectors" in full.extras
    # Same minimization; tensions from springs.py equal LAMMPS's own to round-off.
    np.testing.assert_array_equal(lean.positions, full.positions)
    np.testing.assert_allclose(
        lean.bond_forces, full.bond_forces, rtol=0, atol=1e-12 * np.abs(full.bond_forces).max()
    )


# -- bending (angle_style harmonic) --------------------------------------------------------------
# Round-off tolerances: the energy is a sum of positive terms, so both sums err by at most
# 64 eps |E| (the reference engine's ROUNDOFF); the force vectors by the round-off floor that
# lmpnet.relaxation.force_floor estimates (springs and angles: stiffness times coordinate
# magnitude times eps). Relaxed positions: near the minimum x* (positive definite interior
# Hessian, smallest eigenvalue lambda_min, from eigsh at Newton's minimum) the linearization
# gives |x - x*| <= |F(x)| / lambda_min; the two results lie within the sum for both, each
# force norm padded by its round-off floor.

BENDING_EPS = 64 * np.finfo(float).eps


def _bent(kind="II", pairs="consecutive", n=12, kb=0.37, **kw):
    return lmpnet.make_network(kind, seed=2, nx=n, ny=n).with_bending(kb, pairs, **kw)


@pytest.mark.parametrize("pairs", ["consecutive", "straight"])
@pytest.mark.parametrize("law", LAWS)
def test_bending_energy_and_forces_match_reference(pairs, law):
    from lmpnet.relaxation import force_floor

    net = _bent(pairs=pairs)
    rng = np.random.default_rng(3)
    x = net.positions + 0.02 * rng.standard_normal(net.positions.shape)
    x[net.boundary] = net.positions[net.boundary]
    springs = Springs.of(net, law)
    # Precondition: no angle in LAMMPS's clamp zone (tested on its own below). Seeds 0, 1, 2
    # and 5 put 1-2 of the 305 straight pairs there: fibres come near straight easily.
    assert not springs.bending.lammps_clamped(x).any()
    out = evaluate(net, springs, x)
    energy = springs.energy(x)
    assert abs(out["energy"] - energy) <= BENDING_EPS * energy
    forces = springs.forces(x)
    forces[net.boundary] = 0.0
    # LAMMPS's own round-off grows near straight: it takes sin(theta) = sqrt(1 - c^2) from the
    # cosine c (absolute error ~eps), a relative error ~eps / sin^2(theta) on 1/sin(theta) and so
    # on the angle's forces (bending.py's atan2 has none of it). Measured on the straight pairs
    # here (sin(theta) >= 2.6e-3): 1e-12, 10x springs.py's floor.
    f_i, f_j = springs.bending.arm_forces(x)
    size = np.linalg.norm(f_i, axis=1) + np.linalg.norm(f_j, axis=1)
    amplified = 4 * np.finfo(float).eps * size / np.sin(springs.bending.theta(x)) ** 2
    bound = force_floor(springs, net, x) + np.sqrt(3 * np.sum(amplified**2))
    assert np.linalg.norm(out["forces"] - forces) <= bound
    assert np.abs(forces).max() > 0.1  # the forces compared are not all negligible


@pytest.mark.parametrize("delta", [1e-4, 5e-4, 9e-4, 2e-3, 1e-1])
def test_lammps_angle_forces_are_clamped_near_straight(delta):
    """Measured LAMMPS behaviour (LAMMPS-NOTES-bending.md): angle_style harmonic divides by
    max(sin(theta), 0.001), so within 1e-3 rad of straight its forces are too small by
    sin(theta) / 0.001. If this test fails, LAMMPS changed: revisit the notes and the clamp
    diagnosis in lmpnet.relaxation."""
    pos = np.array([[0.0, 0.0], [-1.0, 0.0], [np.cos(delta), np.sin(delta)]])
    for theta0 in (np.pi, np.pi - 0.2):
        net = lmpnet.Network(
            pos, np.array([[0, 1], [0, 2]]), np.array([False, True, True]),
            k=1e-30, angles=[[1, 0, 2]], bending_k=1.0, theta0=[theta0],
        )  # fmt: skip
        springs = Springs.of(net, "harmonic")
        exact = springs.bending.forces(pos)[0]
        got = evaluate(net, springs, pos)["forces"][0]
        factor = min(1.0, np.sin(delta) / 1e-3)
        # acos(c) near pi loses digits: theta carries ~eps / delta absolute error.
        tol = 1e-6 if delta < 1e-3 else 1e-9
        np.testing.assert_allclose(got, factor * exact, rtol=tol, atol=0)
        assert springs.bending.lammps_clamped(pos)[0] == (factor < 1)


@pytest.mark.parametrize("law", LAWS)
def test_bending_relaxation_matches_newton_within_the_linearized_bound(law):
    from scipy.sparse.linalg import eigsh

    net = _bent(n=20, kb=0.1)
    ref = lmpnet.relax(net, law, engine="reference", ftol=1e-11)
    result = lmpnet.relax(net, law, engine="lammps", ftol=1e-10)
    assert ref.options["method"] == "newton" and result.converged
    assert np.isnan(result.error_bound)  # no strong convexity with bending: honestly unknown
    springs = Springs.of(net, law)
    dof = np.flatnonzero(np.repeat(net.interior, 2))
    hessian = springs.hessian(ref.positions)[dof][:, dof].tocsc()
    lam = eigsh(hessian, k=1, sigma=0.0, which="LM", return_eigenvectors=False)[0]
    assert lam > 0
    bound = (result.force_norm + result.force_floor + ref.force_norm + ref.force_floor) / lam
    error = np.linalg.norm(result.positions - ref.positions)
    assert error <= bound, f"{error:.3g} > bound {bound:.3g}"
    # E(x) - E(x*) <= |F|^2 / (2 lambda) near the minimum, plus the energies' round-off.
    assert result.energy - ref.energy <= (
        result.force_norm**2 / (2 * lam) + BENDING_EPS * ref.energy
    )


def test_straight_fibres_at_rest_report_the_clamp():
    # theta0 = pi: the relaxed fibres come within 1e-3 rad of straight, where LAMMPS's forces are
    # too small; springs.py's residual stays above ftol and the reason is given.
    net = _bent("I", "straight", n=20, kb=0.1, theta0=np.pi)
    with pytest.warns(RuntimeWarning, match="within 1e-3 rad of straight"):
        result = lmpnet.relax(net, "harmonic", engine="lammps", ftol=1e-10, strict=False)
    assert not result.converged


# -- the session (issue 15): the bits of the files path, one instance per network ----------------

SESSION_CASES = {
    "2D harmonic": (lambda: lmpnet.make_network("II", seed=4, nx=12, ny=12), "harmonic"),
    "2D quartic": (lambda: lmpnet.make_network("II", seed=4, nx=12, ny=12), "quartic"),
    "3D quartic": (lambda: lmpnet.make_network("I", seed=4, dim=3, nx=4, ny=4, nz=4), "quartic"),
    "bending": (lambda: lmpnet.make_network("II", seed=3, nx=10, ny=10).with_bending(0.1),
                "quartic"),
}  # fmt: skip


def _same_bits(a, b) -> None:
    for name in ("positions", "bond_forces", "bond_lengths"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.extras["force_vectors"], b.extras["force_vectors"])
    assert a.energy == b.energy and a.iterations == b.iterations


@pytest.mark.parametrize("case", SESSION_CASES, ids=list(SESSION_CASES))
def test_a_session_gives_the_bits_of_a_data_file_per_relaxation(case, tmp_path):
    # The files path (a workdir: data file, fresh instance and dumps per relaxation) against
    # one session for the relaxation and both shears of the modulus.
    from lmpnet.engines.lammps.session import scope
    from lmpnet.shear import shear_modulus

    make, law = SESSION_CASES[case]
    net = make()
    files = shear_modulus(net, law, rigidity=False, workdir=tmp_path)
    with scope() as sessions:
        live = shear_modulus(net, law, rigidity=False)
        assert len(sessions) == 1 and len(sessions[0].states) == 4  # start + 3 minimizations
    assert sessions[0].closed
    for a, b in zip((files.relaxed, *files.sheared), (live.relaxed, *live.sheared), strict=True):
        _same_bits(a, b)
    assert files.mu == live.mu


def test_a_session_is_closed_when_a_relaxation_fails():
    # A table too short for the sheared start: the session refuses it and is closed at the end
    # of the block; the next block opens a new one.
    from lmpnet.engines.lammps.session import scope

    net = lmpnet.make_network("II", seed=4, nx=10, ny=10)
    with pytest.raises(lmpnet.ParameterError), scope() as sessions:
        relaxed = lmpnet.relax(net, "quartic")
        lmpnet.relax(net, "quartic", gamma=1.0, positions=relaxed.positions, bond_style="table",
                     table_max=float(net.lengths(relaxed.positions).max()) * 1.01)  # fmt: skip
    assert all(s.closed for s in sessions)


def test_a_kept_instance_gives_the_bits_of_a_new_one():
    # A session's instance, cleared at its end, serves the next session (one rank); the same
    # bits as a new instance's. Its per-bond rows, aligned by LAMMPS's stored order, equal the
    # same rows matched by atom ID.
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

    from lmpnet.engines.lammps import instances, session
    from lmpnet.engines.lammps.deck import Deck
    from lmpnet.engines.lammps.options import LammpsOptions
    from lmpnet.engines.lammps.output import align_bonds
    from lmpnet.engines.lammps.relax_deck import axes

    instances.close_idle()
    net, law = SESSION_CASES["2D quartic"][0](), "quartic"
    fresh = lmpnet.relax(net, law)
    assert len(instances.IDLE) == 1
    kept = instances.IDLE[0][1]
    again = lmpnet.relax(net, law)
    assert len(instances.IDLE) == 1 and instances.IDLE[0][1] is kept
    _same_bits(fresh, again)
    opts = LammpsOptions.from_kwargs({})
    with session.Session(net, Springs.of(net, law), again.positions, opts) as live:
        assert live.lmp is kept
        rows = live.bonds()
        live.lmp.commands_string(Deck().add("bond_computes", label="t", vectors=axes("d", 2),
                                            forces=axes("f", 2)).text)  # fmt: skip
        table = np.column_stack([  # copied before the session ends
            np.array(live.lmp.numpy.extract_compute(f"{c}_t", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY),
                     dtype=float) for c in ("pair", "bond")])  # fmt: skip
    by_id = align_bonds(table, net.edges, 2)
    for name in rows:
        np.testing.assert_array_equal(rows[name], by_id[name], err_msg=name)
