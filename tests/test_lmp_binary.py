"""The files lmpnet writes run unchanged with the wheel's standalone ``lmp`` (and under MPI).

Measured facts these tests pin down:

- ``lmp -in relax.lmp`` in a copy of the work folder reproduces the Python driver **bit for
  bit** (identical dump files, so identical positions and bond tensions): the ``lmp``
  executable links the same ``liblammps.so.0`` as the Python module (``ldd``), reads the same
  deck and data file and, on one rank, does the same floating-point operations in the same
  order.
- No ``LD_LIBRARY_PATH`` is needed, neither for ``lmp`` (the wheel's entry point is a Python
  wrapper that puts mpich's ``lib/`` on the loader path of its child) nor for ``mpiexec`` (the
  hydra launcher does not link ``libmpi``; each rank is again the ``lmp`` wrapper). The
  environment of these runs is ``os.environ`` with ``LD_LIBRARY_PATH`` removed.
- ``mpiexec -n 2 lmp`` is not bitwise equal to one rank (forces are summed in another order;
  2-norm difference ~5e-13 on class I) but it stops at the same iteration. Both results are
  within ``force_norm / mu`` of the exact minimum (``Relaxed.error_bound``, the energy is
  mu-strongly convex), so they are within the sum of the two bounds (~1.5e-8) of each other.
"""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest

import lmpnet
from lmpnet.engines.lammps import library
from lmpnet.engines.lammps.output import read_atoms, read_bonds, read_minimize_stats
from lmpnet.springs import Springs

CASES = [
    ("harmonic", {}),
    ("quartic", {}),  # class2
    ("quartic", {"bond_style": "table"}),
]
IDS = ["harmonic", "quartic-class2", "quartic-table"]
INPUTS = ("network.data", "relax.lmp", "springs.table")
OUTPUTS = ("relax.atoms", "relax.bonds")


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    return env


def _run(command: list[str], cwd) -> subprocess.CompletedProcess:
    done = subprocess.run(
        command, cwd=cwd, env=_environment(), capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, f"{command} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def network() -> lmpnet.Network:
    return lmpnet.make_network("I", seed=3)


@pytest.fixture(scope="module", params=CASES, ids=IDS)
def driven(request, network, tmp_path_factory):
    """``(law, Relaxed, folder)``: a relaxation by the Python driver, its files kept."""
    law, options = request.param
    folder = tmp_path_factory.mktemp("driver")
    return law, lmpnet.relax(network, law, workdir=folder, **options), folder


def _copy_inputs(folder, target):
    """The work folder copied, without the driver's outputs (so ``lmp`` must write them)."""
    shutil.copytree(folder, target)
    for name in (*OUTPUTS, "log.lammps"):
        (target / name).unlink(missing_ok=True)
    return target


def test_lmp_reproduces_the_driver_bit_for_bit(network, driven, tmp_path):
    _, relaxed, folder = driven
    copy = _copy_inputs(folder, tmp_path / "copy")
    _run([*library.lmp_command(), "-in", "relax.lmp"], cwd=copy)
    for name in OUTPUTS:
        assert (copy / name).read_bytes() == (folder / name).read_bytes(), name
    atoms = read_atoms(copy / "relax.atoms", network.n_nodes)
    bonds = read_bonds(copy / "relax.bonds", network.edges)
    np.testing.assert_array_equal(atoms["positions"], relaxed.positions)
    np.testing.assert_array_equal(bonds["tensions"], relaxed.bond_forces)
    stats = read_minimize_stats((copy / "log.lammps").read_text())
    assert stats[-1].iterations == relaxed.iterations
    assert stats[-1].evaluations == relaxed.evaluations


def test_lmp_runs_the_deck_from_another_folder(network, driven, tmp_path):
    _, relaxed, folder = driven
    copy = _copy_inputs(folder, tmp_path / "copy")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    _run([*library.lmp_command(), "-var", "dir", str(copy), "-in", str(copy / "relax.lmp")],
         cwd=elsewhere)  # fmt: skip
    for name in OUTPUTS:
        assert (copy / name).read_bytes() == (folder / name).read_bytes(), name
        assert not (elsewhere / name).exists()
    np.testing.assert_array_equal(
        read_atoms(copy / "relax.atoms", network.n_nodes)["positions"], relaxed.positions
    )


@pytest.mark.mpi
def test_mpiexec_two_ranks_agree_within_the_error_bounds(network, driven, tmp_path):
    law, relaxed, folder = driven
    copy = _copy_inputs(folder, tmp_path / "copy")
    command = [*library.mpiexec_command(2), *library.lmp_command(), "-in", "relax.lmp"]
    _run(command, cwd=copy)
    log = (copy / "log.lammps").read_text()
    assert "2 by 1 by 1 MPI processor grid" in log  # two ranks really ran
    x = read_atoms(copy / "relax.atoms", network.n_nodes)["positions"]
    bonds = read_bonds(copy / "relax.bonds", network.edges)  # raises unless all E bonds once
    assert len(bonds["tensions"]) == network.n_edges
    np.testing.assert_array_equal(x[network.boundary], network.start_positions[network.boundary])

    springs = Springs.of(network, law)
    force_norm = float(np.linalg.norm(springs.forces(x)[network.interior]))
    mu = springs.convexity(network.interior)
    bound = relaxed.error_bound + force_norm / mu
    assert force_norm <= relaxed.ftol
    assert np.linalg.norm(x - relaxed.positions) <= bound
    # The tensions LAMMPS reports under MPI are springs.py's at the MPI positions.
    expected = springs.bond_tension(network.lengths(x))
    scale = np.abs(expected).max()
    np.testing.assert_allclose(bonds["tensions"], expected, rtol=0, atol=1e-12 * scale)


# -- bending: atom_style angle, angle_style harmonic ---------------------------------------------


@pytest.fixture(scope="module")
def bent(tmp_path_factory):
    """``(network, Relaxed, folder)`` of a class II network with bending, its files kept."""
    net = lmpnet.make_network("II", seed=3, nx=20, ny=20).with_bending(0.1)
    folder = tmp_path_factory.mktemp("bent")
    return net, lmpnet.relax(net, "quartic", workdir=folder), folder


def test_lmp_reproduces_a_bending_run_bit_for_bit(bent, tmp_path):
    net, relaxed, folder = bent
    assert "angle_style" in (folder / "relax.lmp").read_text()
    copy = _copy_inputs(folder, tmp_path / "copy")
    _run([*library.lmp_command(), "-in", "relax.lmp"], cwd=copy)
    for name in OUTPUTS:
        assert (copy / name).read_bytes() == (folder / name).read_bytes(), name
    np.testing.assert_array_equal(
        read_atoms(copy / "relax.atoms", net.n_nodes)["positions"], relaxed.positions
    )


@pytest.mark.mpi
def test_mpiexec_two_ranks_keep_every_angle(bent, tmp_path):
    """The ghost cutoff is set from the longest bond; an angle lives with its centre atom and
    both its end atoms are one bond away, so the same cutoff covers it (LAMMPS would stop with
    "Angle atoms missing" otherwise). Two ranks reach the same minimum within the linearized
    bound (|F| / lambda_min for each, lambda_min of the interior Hessian there)."""
    from scipy.sparse.linalg import eigsh

    net, relaxed, folder = bent
    copy = _copy_inputs(folder, tmp_path / "copy")
    command = [*library.mpiexec_command(2), *library.lmp_command(), "-in", "relax.lmp"]
    _run(command, cwd=copy)
    log = (copy / "log.lammps").read_text()
    assert "2 by 1 by 1 MPI processor grid" in log
    assert f"{net.n_angles} angles" in log  # every angle read, none lost
    x = read_atoms(copy / "relax.atoms", net.n_nodes)["positions"]
    springs = Springs.of(net, "quartic")
    force_norm = float(np.linalg.norm(springs.forces(x)[net.interior]))
    assert force_norm <= relaxed.ftol
    dof = np.flatnonzero(np.repeat(net.interior, 2))
    h = springs.hessian(relaxed.positions)[dof][:, dof].tocsc()
    lam = eigsh(h, k=1, sigma=0.0, which="LM", return_eigenvectors=False)[0]
    bound = (force_norm + relaxed.force_norm + 2 * relaxed.force_floor) / lam
    assert np.linalg.norm(x - relaxed.positions) <= bound


# -- a session's deck: the whole sequence it ran, replayed --------------------------------------


def _session_sequence(law: str, network: lmpnet.Network, folder, more: float = 0.01):
    """Relax, shear modulus (two shears from the relaxed state), two continued strains (0.01,
    then ``more``), all in one LAMMPS session; its deck written to ``folder``. Returns the
    states in step order."""
    from lmpnet.engines.lammps.session import scope
    from lmpnet.shear import shear, shear_modulus

    with scope() as sessions:
        modulus = shear_modulus(network, law, rigidity=False)
        first = shear(modulus.relaxed, 0.01)
        second = shear(first, more)
        assert len(sessions) == 1  # one instance for the five minimizations
        sessions[0].write_deck(folder)
    return [modulus.relaxed, *modulus.sheared, first, second]


def _replayed_bit_for_bit(folder, network, states) -> None:
    """``lmp -in relax.lmp`` in ``folder`` dumps every state's positions and per-bond rows."""
    _run([*library.lmp_command(), "-in", "relax.lmp"], cwd=folder)
    for n, state in enumerate(states, 1):
        atoms = read_atoms(folder / f"step{n}.atoms", network.n_nodes)
        bonds = read_bonds(folder / f"step{n}.bonds", network.edges)
        np.testing.assert_array_equal(atoms["positions"], state.positions)
        np.testing.assert_array_equal(bonds["tensions"], state.bond_forces)
        np.testing.assert_array_equal(bonds["force_vectors"], state.extras["force_vectors"])


REPLAYED = {
    "held": lambda: lmpnet.make_network("II", seed=2, nx=14, ny=14),
    # Periodic: each shear tilts the cell (change_box) and sets the unwrapped positions; class
    # IV's atoms cross the cell's sides (image flags other than 0).
    "periodic II": lambda: lmpnet.make_network("II", seed=2, nx=14, ny=14, periodic=True),
    "periodic IV": lambda: lmpnet.make_network("IV", seed=2, n_nodes=200, side=13.0,
                                               periodic=True),
}  # fmt: skip


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
@pytest.mark.parametrize("case", REPLAYED)
def test_lmp_replays_a_session_bit_for_bit(case, law, tmp_path):
    # The session moved the atoms in memory; its deck says how (set from fix store/state, the
    # shear formula, a periodic cell's tilt and remap): lmp -in of it reaches the same bits at
    # every step.
    network = REPLAYED[case]()
    states = _session_sequence(law, network, tmp_path)
    deck = (tmp_path / "relax.lmp").read_text()
    assert "fix             step1 all store/state" in deck and deck.count("set             ") >= 3
    if network.periodic:
        assert deck.count("change_box      all xy final") == 4  # +g, -g, +0.01, +0.01 more
        assert states[-1].network.tilt == pytest.approx(0.02 * network.box[1, 1], rel=1e-12)
    _replayed_bit_for_bit(tmp_path, network, states)


@pytest.mark.mpi
@pytest.mark.parametrize(("case", "more"), [("held", 0.01), ("periodic II", 0.01),
                                            ("periodic II", 1.0)],
                         ids=["held", "periodic", "periodic sheared by 1"])  # fmt: skip
def test_mpiexec_replays_a_session_within_the_error_bounds(case, more, tmp_path):
    # Sheared by 1 more, the springs outgrow the ghost cutoff of the relaxed cell: the deck
    # widens it (comm_modify cutoff), and on two ranks every bond's atoms are still found.
    network = REPLAYED[case]()
    states = _session_sequence("harmonic", network, tmp_path, more)
    if more > 0.5:
        assert "comm_modify     cutoff" in (tmp_path / "relax.lmp").read_text().split("step4")[-1]
    command = [*library.mpiexec_command(2), *library.lmp_command(), "-in", "relax.lmp"]
    _run(command, cwd=tmp_path)
    for n, state in enumerate(states, 1):
        x = read_atoms(tmp_path / f"step{n}.atoms", network.n_nodes)["positions"]
        # Both are within their error bound of the same minimum (the two-rank run stops at
        # ftol too; its residual is below ftol, so its bound is at most the one-rank bound
        # with ftol in place of the force norm).
        bound = state.error_bound + (state.ftol + state.force_floor) / (
            state.springs.convexity(network.interior)
        )
        assert np.linalg.norm(x - state.positions) <= bound


@pytest.mark.parametrize("periodic", [False, True], ids=["held", "periodic"])
def test_lmp_replays_starts_no_formula_expresses_bit_for_bit(periodic, tmp_path):
    # A stretched start (read_dump of the exact start) and a return to an earlier state (set
    # from its fix store/state): the loading to failure and the recovery attempts do both. A
    # periodic cell's are unwrapped (xu yu), remapped once into the cell as the session does.
    from lmpnet.engines.lammps.session import scope
    from lmpnet.geometry import stretched_positions

    network = lmpnet.make_network("II", seed=2, nx=12, ny=12, periodic=periodic)
    with scope() as sessions:
        first = lmpnet.relax(network, "quartic")
        stretched = lmpnet.relax(
            network, "quartic", positions=stretched_positions(network, first.positions, 0.02)
        )
        back = lmpnet.relax(network, "quartic", positions=first.positions)
        assert len(sessions) == 1
        sessions[0].write_deck(tmp_path)
    deck = (tmp_path / "relax.lmp").read_text()
    assert "read_dump" in deck and "fix             step1 all store/state" in deck
    assert ("displace_atoms" in deck) == periodic
    _replayed_bit_for_bit(tmp_path, network, (first, stretched, back))


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_a_periodic_scenes_deck_shears_as_the_session_bit_for_bit(law, tmp_path):
    # write_relax_deck's shears (a scene's deck) of a periodic cell: the tilt of each sheared
    # state, the shear formula from the kept unwrapped state, the remap: lmp -in of it reaches
    # the session's bits for the modulus's shears and a continued stress-strain curve.
    from lmpnet.engines.lammps.options import LammpsOptions
    from lmpnet.engines.lammps.relax_deck import write_relax_deck
    from lmpnet.shear import shear_modulus, stress_strain

    network = REPLAYED["periodic IV"]()
    g = 1e-3
    shears = (("shear_plus", g, True), ("shear_minus", -g, True), ("strain_001", 0.01, True),
              ("strain_002", 0.01, False))  # fmt: skip
    with lmpnet.relaxation.sessions():
        modulus = shear_modulus(network, law, gamma=g, rigidity=False)
        curve = stress_strain(modulus.relaxed, [0.01, 0.02])
    write_relax_deck(tmp_path, network, Springs.of(network, law), network.start_positions,
                     1e-10, LammpsOptions.from_kwargs({}), shears=shears)  # fmt: skip
    _run([*library.lmp_command(), "-in", "relax.lmp"], cwd=tmp_path)
    states = [modulus.relaxed, *modulus.sheared, *curve.states]
    for label, state in zip(["relax", *(s[0] for s in shears)], states, strict=True):
        atoms = read_atoms(tmp_path / f"{label}.atoms", network.n_nodes)
        bonds = read_bonds(tmp_path / f"{label}.bonds", network.edges)
        np.testing.assert_array_equal(atoms["positions"], state.positions, err_msg=label)
        np.testing.assert_array_equal(bonds["tensions"], state.bond_forces, err_msg=label)
