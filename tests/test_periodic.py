"""Periodic cells: networks, springs, both engines, shear by tilting, stress, scenes, records."""

import numpy as np
import pytest

from lmpnet import relax
from lmpnet.engines.lammps import evaluate
from lmpnet.engines.lammps.datafile import (
    bond_types,
    check_closest_images,
    periodic_box,
    read_data,
    write_data,
)
from lmpnet.errors import NetworkError, ParameterError
from lmpnet.generate import make_network, periodic_triangular_lattice
from lmpnet.network import Network
from lmpnet.records import network_to_record, record_to_network, stage_network
from lmpnet.scene import load_scene, run_realization
from lmpnet.shear import lammps_stress, shear, shear_modulus, stress
from lmpnet.springs import Springs

SIZES = {"I": {"nx": 12, "ny": 12}, "III": {"nx": 12, "ny": 12, "delete_fraction": 0.2},
         "IV": {"n_nodes": 200, "side": 13.0}}  # fmt: skip


@pytest.fixture(scope="module", params=list(SIZES))
def periodic(request):
    return make_network(request.param, seed=2, periodic=True, **SIZES[request.param])


# -- networks ------------------------------------------------------------------------------------


def test_periodic_lattice_wraps_every_node_to_degree_six():
    x, edges, images = periodic_triangular_lattice(6, 4)
    net = Network(x, edges, np.arange(24) == 0, cell=(0, 0, 6, 4 * np.sqrt(3) / 2), images=images)
    assert net.n_edges == 3 * 24 and np.all(net.degree == 6)
    np.testing.assert_allclose(net.lengths(), 1.0, rtol=1e-14)  # every spring one spacing
    assert set(map(tuple, np.unique(images, axis=0))) <= {(a, b) for a in (-1, 0, 1)
                                                           for b in (0, 1)}  # fmt: skip
    with pytest.raises(ParameterError, match="even ny"):
        periodic_triangular_lattice(6, 5)


def test_periodic_classes_draw_the_same_numbers():
    """Same seed, same draws: the perturbed positions are those of the held network."""
    held = make_network("I", seed=4, nx=10, ny=10)
    wrapped = make_network("I", seed=4, nx=10, ny=10, periodic=True)
    np.testing.assert_array_equal(held.positions, wrapped.positions)
    assert wrapped.boundary.sum() == 1 and wrapped.params["periodic"] is True
    assert "periodic" not in held.params
    four = make_network("IV", seed=4, periodic=True, n_nodes=300, side=15.0)
    assert four.lengths().max() < 15.0 / 4  # neighbours through the sides, not across the cell


def test_network_checks_images_and_tilt():
    x, edges, images = periodic_triangular_lattice(4, 4)
    held = np.arange(16) == 0
    cell = (0, 0, 4, 2 * np.sqrt(3))
    with pytest.raises(NetworkError, match="images"):
        Network(x, edges, held, cell=cell, images=images[:-1])
    with pytest.raises(NetworkError, match="needs its cell"):
        Network(x, edges, held, images=images)
    with pytest.raises(NetworkError, match="tilt"):
        Network(x, edges, held, cell=cell, tilt=0.5)
    net = Network(x, edges, held, cell=cell, images=images, tilt=0.5)
    np.testing.assert_array_equal(net.box, [[4, 0], [0.5, 2 * np.sqrt(3)]])
    kept = net.keep_edges(np.arange(net.n_edges) % 3 != 0)
    np.testing.assert_array_equal(kept.images, images[np.arange(net.n_edges) % 3 != 0])
    arrays, attrs = network_to_record(net)
    back = record_to_network(arrays, attrs)
    np.testing.assert_array_equal(back.images, net.images)
    assert back.tilt == 0.5


# -- the reference (finite differences: tests/test_springs.py) ------------------------------------


def test_shift_load_is_the_c2_gradient_beyond_the_laplacian(periodic):
    springs = Springs.of(periodic, "harmonic")
    x = periodic.positions
    gradient = springs.laplacian() @ x + springs.shift_load()
    np.testing.assert_allclose(gradient, -springs.forces(x), atol=1e-12)


def test_exact_solve_and_newton_agree(periodic):
    exact = relax(periodic, "harmonic", "reference")
    newton = relax(periodic.replace(rest_length=1e-12), "harmonic", "reference")
    assert exact.options["method"] == "exact sparse solve" and newton.options["method"] == "newton"
    assert np.abs(exact.positions - newton.positions).max() < 1e-9


def test_class_i_relaxes_to_the_regular_lattice_and_its_modulus_is_sqrt3_k():
    """Harmonic zero-rest-length springs of equal k on the periodic lattice: every node at the
    mean of its neighbours is the regular lattice (up to the held node's translation), whatever
    dl; the modulus is then sqrt(3) k, the same as the regular held lattice's."""
    net = make_network("I", seed=0, nx=10, ny=10, periodic=True)
    relaxed = relax(net, "harmonic", "reference")
    np.testing.assert_allclose(relaxed.bond_lengths, 1.0, rtol=1e-10)
    m = shear_modulus(relaxed)
    assert abs(m.mu - np.sqrt(3.0)) <= m.error_bound + 1e-12


def test_shear_tilts_the_cell_and_accumulates(periodic):
    relaxed = relax(periodic, "harmonic", "reference")
    once = shear(relaxed, 0.01)
    twice = shear(once, 0.02)
    ly = periodic.box[1, 1]
    assert once.network.tilt == pytest.approx(0.01 * ly) and twice.gamma == pytest.approx(0.03)
    assert twice.network.tilt == pytest.approx(0.03 * ly, rel=1e-12)
    np.testing.assert_array_equal(twice.network.l0, periodic.l0)  # the initial lengths stay


# -- LAMMPS ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_lammps_energy_and_forces_in_a_tilted_cell(periodic, law):
    tilted = periodic.replace(tilt=0.3 * periodic.box[0, 0])  # tilt beyond Lx / 4
    springs = Springs.of(tilted, law)
    x = tilted.positions + 0.05 * np.random.default_rng(1).normal(size=tilted.positions.shape)
    out = evaluate(tilted, springs, x)
    f = springs.forces(x)
    f[tilted.boundary] = 0.0
    scale = np.abs(springs.forces(x)).max()
    assert abs(out["energy"] - springs.energy(x)) <= 1e-12 * springs.energy(x)
    assert np.abs(out["forces"] - f).max() <= 1e-12 * scale
    lengths = np.linalg.norm(springs.bond_vectors(x), axis=1)  # LAMMPS's closest images
    np.testing.assert_allclose(out["lengths"], lengths, rtol=1e-12)
    np.testing.assert_allclose(out["tensions"], springs.bond_tension(lengths), rtol=1e-10,
                               atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_lammps_relaxes_and_shears_as_the_reference(periodic, law):
    lmp, ref = relax(periodic, law, "lammps"), relax(periodic, law, "reference")
    assert np.linalg.norm(lmp.positions - ref.positions) <= lmp.error_bound + ref.error_bound
    m_lmp, m_ref = shear_modulus(lmp), shear_modulus(ref)
    assert abs(m_lmp.mu - m_ref.mu) <= m_lmp.error_bound + m_ref.error_bound
    sheared = m_lmp.sheared[0]
    assert sheared.network.tilt > 0
    s, p = stress(sheared), lammps_stress(sheared)
    assert np.abs(s - p).max() <= 1e-10 * np.abs(s).max()  # LAMMPS's periodic virial


def test_data_file_has_the_reduced_tilt_and_reads_back(tmp_path, periodic):
    tilted = periodic.replace(tilt=1.3 * periodic.box[0, 0])
    box = periodic_box(tilted)
    assert abs(box[1, 0]) <= box[0, 0] / 2
    assert (tilted.box[1, 0] - box[1, 0]) / box[0, 0] == pytest.approx(1.0)  # one whole cell
    springs = Springs.of(tilted, "harmonic")
    path = write_data(
        tmp_path / "p.data", tilted, tilted.positions, bond_types(springs, "harmonic")
    )
    assert f"{box[1, 0]:.17g} 0 0 xy xz yz" in path.read_text()
    back = read_data(path)
    np.testing.assert_array_equal(back["positions"], tilted.positions)
    np.testing.assert_array_equal(back["edges"], tilted.edges)


def test_a_spring_longer_than_half_the_cell_is_refused():
    x, edges, images = periodic_triangular_lattice(3, 4)
    net = Network(x, edges, np.arange(12) == 0, cell=(0, 0, 3, 2 * np.sqrt(3)), images=images)
    check_closest_images(net, net.positions)  # 1 < 3 / 2
    stretched = net.positions.copy()
    stretched[1] += [0.8, 0.0]
    with pytest.raises(NetworkError, match="nearer image"):
        check_closest_images(net, stretched)


# -- scenes, analysis, failure -------------------------------------------------------------------


def test_scene_switch_effect_and_stored_network():
    text = (
        "[network]\nkind = 'III'\nnx = 10\nny = 10\ndelete_fraction = 0.1\nperiodic = true\n"
        "[engine]\nname = 'reference'\n[measure]\nquantities = ['lengths', 'modulus']"
    )
    scene = load_scene(text)
    assert "periodic" in scene.effects and load_scene(scene.to_toml()) == scene
    assert "periodic" not in load_scene(text.replace("periodic = true", "")).effects
    with pytest.raises(ParameterError, match=r"network\.periodic = 1"):
        load_scene(text.replace("periodic = true", "periodic = 1"))
    result = run_realization(scene, None, 0)
    net = stage_network(result["generate"])
    assert net.periodic and np.array_equal(net.images, result["generate"]["images"])
    assert result["shear_modulus"]["mu"] > 0


def test_pores_and_failure_refuse_a_periodic_network(periodic):
    from lmpnet.analysis import pore_areas
    from lmpnet.failure import load_to_failure

    with pytest.raises(ParameterError, match="periodic"):
        pore_areas(periodic)
    with pytest.raises(ParameterError, match="periodic"):
        load_to_failure(relax(periodic, engine="reference"), 2.0)


def test_a_stored_sheared_state_keeps_its_tilt(periodic):
    from lmpnet.records import record_to_relaxed, relaxed_to_record

    sheared = shear(relax(periodic, "harmonic", "reference"), 0.02)
    back = record_to_relaxed(*relaxed_to_record(sheared, network=False), network=periodic)
    assert back.network.tilt == sheared.network.tilt != 0
    np.testing.assert_allclose(back.network.lengths(back.positions), back.bond_lengths,
                               rtol=1e-14)  # fmt: skip
    graph = periodic.to_networkx()
    assert graph.edges[tuple(periodic.edges[0])]["image"] == tuple(periodic.images[0].tolist())


# -- the LAMMPS session (issue 15): a periodic cell in memory, sheared by tilting ----------------

SESSION_STYLES = {
    "harmonic": ("harmonic", {}),
    "quartic-class2": ("quartic", {}),
    # An explicit table end: the tables (and so the session's set-up) are the same for every
    # start; by default each start's own range would write other tables, and open a session each.
    "quartic-table": ("quartic", {"bond_style": "table", "table_max": 6.0}),
}


@pytest.fixture
def opened(monkeypatch) -> list:
    """The sessions opened while the test runs (one entry per ``Session`` built)."""
    from lmpnet.engines.lammps import session

    built = []
    real = session.Session.__init__

    def counting(self, *args, **kwargs):
        built.append(args[0])
        real(self, *args, **kwargs)

    monkeypatch.setattr(session.Session, "__init__", counting)
    return built


def _within_bounds(a, b) -> None:
    """Two relaxed states of one network: positions within the sum of their error bounds."""
    assert a.network.tilt == b.network.tilt
    assert np.linalg.norm(a.positions - b.positions) <= a.error_bound + b.error_bound


@pytest.mark.parametrize("style", SESSION_STYLES)
def test_a_session_shears_a_periodic_cell_as_the_files_path(periodic, style, opened, tmp_path):
    # relax + shear_modulus: the files path (a workdir: a data file, an instance and dumps per
    # minimization) against one session, which tilts the cell in memory for each shear.
    from lmpnet.engines.lammps.session import scope

    law, options = SESSION_STYLES[style]
    try:
        files = shear_modulus(periodic, law, rigidity=False, workdir=tmp_path, **options)
    except NetworkError as error:  # class IV's dangling springs collapse: no tables there
        assert "relax to length 0" in str(error) and "bond_style" in options
        with pytest.raises(NetworkError, match="relax to length 0"), scope():
            shear_modulus(periodic, law, rigidity=False, **options)
        return
    assert not opened
    with scope() as sessions:
        live = shear_modulus(periodic, law, rigidity=False, **options)
        assert len(opened) == 1 and len(sessions[0].states) == 4  # start + 3 minimizations
    assert sessions[0].closed
    # The relaxation starts from the data file in both: the same bits.
    for name in ("positions", "bond_forces", "bond_lengths"):
        np.testing.assert_array_equal(getattr(files.relaxed, name), getattr(live.relaxed, name))
    assert files.relaxed.energy == live.relaxed.energy
    # A shear's start is remapped into the tilted cell once more in memory than by read_data
    # (docs/lammps-notes.md): round-off apart, within the solvers' bounds.
    for a, b in zip(files.sheared, live.sheared, strict=True):
        _within_bounds(a, b)
        # |dt_b| <= max e''(l) |dl_b| and |dl_b| <= |dx_i| + |dx_j| <= 2 |dx|_2
        stiffest = a.springs.bond_curvature(np.maximum(a.bond_lengths, b.bond_lengths)).max()
        gap = np.abs(a.bond_forces - b.bond_forces).max()
        assert gap <= 2 * stiffest * (a.error_bound + b.error_bound)
    assert abs(files.mu - live.mu) <= files.error_bound + live.error_bound
    if "bond_style" not in options:  # exact styles: the reference engine's minimum too
        ref = shear_modulus(periodic, law, "reference", rigidity=False)
        assert abs(live.mu - ref.mu) <= live.error_bound + ref.error_bound
        for a, b in zip(ref.sheared, live.sheared, strict=True):
            _within_bounds(a, b)


def test_a_periodic_stress_strain_curve_runs_in_one_session(periodic, opened):
    from lmpnet.shear import stress_strain

    gammas = [0.01, 0.02, 0.04]
    live = stress_strain(periodic, gammas, "quartic")
    assert len(opened) == 1
    ref = stress_strain(periodic, gammas, "quartic", "reference")
    for a, b in zip(ref.states, live.states, strict=True):
        _within_bounds(a, b)
    assert live.states[-1].network.tilt == pytest.approx(0.04 * periodic.box[1, 1], rel=1e-12)


def test_a_large_tilt_widens_the_ghost_cutoff_in_the_session(tmp_path):
    # Sheared by 1, the springs across the cell grow past the ghost cutoff set from the relaxed
    # lengths: the session widens it (comm_modify cutoff, in the deck too) before minimizing.
    from lmpnet.engines.lammps.session import scope

    net = make_network("II", seed=2, nx=12, ny=12, periodic=True)
    with scope() as sessions:
        relaxed = relax(net, "harmonic")
        cutoff = sessions[0].cutoff
        sheared = shear(relaxed, 1.0)
        assert sessions[0].cutoff > cutoff
        sessions[0].write_deck(tmp_path)
    assert "comm_modify     cutoff" in (tmp_path / "relax.lmp").read_text().split("step1")[-1]
    _within_bounds(sheared, shear(relax(net, "harmonic", "reference"), 1.0))


def test_a_tilt_that_brings_an_image_nearer_is_refused_in_the_session(tmp_path):
    # Sheared by 1, the 3-wide cell's springs reach half its shortest vector: LAMMPS would join
    # the nearer image. The session checks each start in its tilted cell, as the files path.
    from lmpnet.engines.lammps.session import scope

    x, edges, images = periodic_triangular_lattice(3, 4)
    net = Network(x, edges, np.arange(12) == 0, cell=(0, 0, 3, 2 * np.sqrt(3)), images=images)
    with scope(), pytest.raises(NetworkError, match="nearer image"):
        shear(relax(net, "harmonic"), 1.0)
    with pytest.raises(NetworkError, match="nearer image"):
        shear(relax(net, "harmonic", workdir=tmp_path / "relax"), 1.0, workdir=tmp_path / "s")
    shear(relax(net, "harmonic"), 0.5)  # 0.5: every spring shorter than 1.5


def test_a_tilt_past_half_the_cell_flips_by_a_whole_cell_in_the_session(opened):
    # Lx / Ly = 1.15: past gamma = 0.577 the tilt LAMMPS holds jumps by -Lx (reduced as in a
    # data file); the unwrapped starts and their remap keep every state the reference's.
    from lmpnet.shear import stress_strain

    net = make_network("II", seed=2, nx=12, ny=12, periodic=True)
    gammas = [0.5, 0.55, 0.6, 0.65]
    live = stress_strain(net, gammas, "harmonic")
    assert len(opened) == 1
    tilts = [periodic_box(s.network)[1, 0] for s in live.states]
    assert tilts[1] > 0 > tilts[2]  # the flip
    for a, b in zip(live.states, stress_strain(net, gammas, "harmonic", "reference").states,
                    strict=True):  # fmt: skip
        _within_bounds(a, b)
