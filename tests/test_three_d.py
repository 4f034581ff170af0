"""Three dimensions: the fcc classes, springs, both engines, stress, data files and scenes."""

import numpy as np
import pytest

from lmpnet import relax
from lmpnet.engines.lammps import evaluate
from lmpnet.engines.lammps.datafile import bond_types, read_data, write_data
from lmpnet.errors import NetworkError, ParameterError
from lmpnet.failure import load_to_failure
from lmpnet.generate import make_network, reference_modulus
from lmpnet.generate.space import SPACING, fcc_lattice
from lmpnet.network import Network
from lmpnet.scene import load_scene, run_realization
from lmpnet.shear import lammps_stress, shear_modulus, stress
from lmpnet.springs import Springs

SMALL = {"I": {"nx": 7, "ny": 7, "nz": 7}, "III": {"nx": 7, "ny": 7, "nz": 7},
         "IV": {"n_nodes": 250, "side": 5.6}}  # fmt: skip


@pytest.fixture(scope="module", params=list(SMALL))
def net3(request):
    return make_network(request.param, seed=5, dim=3, **SMALL[request.param])


# -- networks ------------------------------------------------------------------------------------


def test_fcc_lattice_has_twelve_unit_neighbours_inside():
    x, edges, held = fcc_lattice(6, 6, 6)
    net = Network(x, edges, held)
    assert net.dim == 3 and net.n_nodes == 6**3 // 2
    np.testing.assert_allclose(net.lengths(), 1.0, rtol=1e-14)
    assert np.all(net.degree[net.interior] == 12)
    grid = np.rint(x / SPACING).astype(int)
    on_face = np.any((grid == 0) | (grid == 5), axis=1)
    np.testing.assert_array_equal(held, on_face)
    assert net.area == pytest.approx((5 * SPACING) ** 3)  # the cell's volume


def test_classes_in_3d_share_their_draws_and_keep_their_degrees():
    one = make_network("I", seed=2, dim=3, nx=8, ny=8, nz=8)
    two = make_network("II", seed=2, dim=3, nx=8, ny=8, nz=8, stiffness_fraction=0.5)
    three = make_network("III", seed=2, dim=3, nx=8, ny=8, nz=8)
    np.testing.assert_array_equal(one.positions, two.positions)
    np.testing.assert_array_equal(one.positions, three.positions)
    assert two.stiffness_disorder.sum() == round(0.5 * one.n_edges)
    assert three.n_edges == one.n_edges - round(0.25 * one.n_edges)
    started_above = one.degree >= 4
    assert np.all(three.degree[started_above] >= 4)  # the 3D default min_degree
    assert "min_degree" not in three.params and three.params["dim"] == 3
    again = make_network("IV", seed=2, dim=3)
    assert again.dim == 3 and np.array_equal(again.edges, make_network("IV", seed=2, dim=3).edges)
    with pytest.raises(ParameterError, match="in 3D"):
        make_network("I", seed=0, dim=3, periodic=True)
    with pytest.raises(ParameterError, match="dim = 4"):
        make_network("I", seed=0, dim=4)


def test_a_3d_network_checks_its_cell_and_refuses_angles():
    x, edges, held = fcc_lattice(4, 4, 4)
    with pytest.raises(NetworkError, match="zhi"):
        Network(x, edges, held, cell=(0, 0, 1, 1))
    net = Network(x, edges, held)
    with pytest.raises(NetworkError, match="3D"):
        net.with_bending(1.0)


# -- the reference (finite differences: tests/test_springs.py) ------------------------------------


def test_exact_solve_and_newton_agree_in_3d(net3):
    exact = relax(net3, "harmonic", "reference")
    newton = relax(net3.replace(rest_length=1e-12), "harmonic", "reference")
    assert newton.options["method"] == "newton"
    assert np.abs(exact.positions - newton.positions).max() < 1e-9


def test_regular_fcc_modulus_is_the_affine_one():
    """Zero-rest-length harmonic springs on the regular lattice: the affine shear is an
    equilibrium, so mu = (1/V) sum_b c2 r_y^2 exactly (4 mu0 n / (n - 1) on an n^3 grid)."""
    net = make_network("I", seed=0, dl=0.0, dim=3, nx=6, ny=6, nz=6)
    m = shear_modulus(relax(net, "harmonic", "reference"))
    affine = np.sum(net.bond_vectors()[:, 1] ** 2) / net.area
    assert abs(m.mu - affine) <= m.error_bound + 1e-12
    assert m.mu0 == reference_modulus(net) == pytest.approx(1 / np.sqrt(2))
    assert m.ratio == pytest.approx(4 * 6 / 5, rel=1e-12)


# -- LAMMPS ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_lammps_energy_forces_and_bonds_in_3d(net3, law):
    springs = Springs.of(net3, law)
    x = net3.positions + 0.05 * np.random.default_rng(4).normal(size=net3.positions.shape)
    out = evaluate(net3, springs, x)
    f = springs.forces(x)
    f[net3.boundary] = 0.0
    assert abs(out["energy"] - springs.energy(x)) <= 1e-12 * springs.energy(x)
    assert np.abs(out["forces"] - f).max() <= 1e-12 * np.abs(springs.forces(x)).max()
    np.testing.assert_allclose(out["vectors"], springs.bond_vectors(x), rtol=0, atol=1e-13)
    lengths = np.linalg.norm(springs.bond_vectors(x), axis=1)
    np.testing.assert_allclose(out["tensions"], springs.bond_tension(lengths), rtol=1e-10,
                               atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_lammps_relaxes_and_shears_as_the_reference_in_3d(net3, law):
    lmp, ref = relax(net3, law, "lammps"), relax(net3, law, "reference")
    assert np.linalg.norm(lmp.positions - ref.positions) <= lmp.error_bound + ref.error_bound
    m_lmp, m_ref = shear_modulus(lmp), shear_modulus(ref)
    assert abs(m_lmp.mu - m_ref.mu) <= m_lmp.error_bound + m_ref.error_bound
    sheared = m_lmp.sheared[0]
    s, p = stress(sheared), lammps_stress(sheared)
    assert s.shape == (3, 3) and np.abs(s - p).max() <= 1e-10 * np.abs(s).max()


def test_data_file_in_3d_reads_back(tmp_path, net3):
    springs = Springs.of(net3, "harmonic")
    path = write_data(tmp_path / "n.data", net3, net3.positions, bond_types(springs, "harmonic"))
    back = read_data(path)
    np.testing.assert_array_equal(back["positions"], net3.positions)
    np.testing.assert_array_equal(back["edges"], net3.edges)
    assert "-0.5 0.5 zlo zhi" not in path.read_text()


# -- failure and scenes ----------------------------------------------------------------------------


def test_failure_in_3d_breaks_the_same_springs_on_both_engines():
    net = make_network("I", seed=1, dim=3, nx=6, ny=6, nz=6)
    runs = [load_to_failure(relax(net, "harmonic", e), 2.0, step=0.05, max_strain=3.0)
            for e in ("reference", "lammps")]  # fmt: skip
    assert all(r.certified for r in runs) and len(runs[0].broken) > 5
    np.testing.assert_array_equal(runs[0].broken, runs[1].broken)
    assert runs[0].rigidity_lost_at == runs[1].rigidity_lost_at is not None


def test_scene_in_3d():
    text = ("[network]\nkind = 'III'\ndim = 3\nnx = 6\nny = 6\nnz = 6\n[engine]\n"
            "name = 'reference'\n[measure]\nquantities = ['lengths', 'modulus']")  # fmt: skip
    scene = load_scene(text)
    assert "three_dimensions" in scene.effects and load_scene(scene.to_toml()) == scene
    flat = text.replace("dim = 3\n", "").replace("nz = 6\n", "")
    assert "three_dimensions" not in load_scene(flat).effects
    result = run_realization(scene, None, 0)
    assert result["generate"]["positions"].shape[1] == 3 and result["shear_modulus"]["mu"] > 0
    for bad, match in (("pores", "2D only"), ("rigidity", "2D only")):
        with pytest.raises(ParameterError, match=match):
            load_scene(text.replace("'lengths', 'modulus'", f"'{bad}'"))
    with pytest.raises(ParameterError, match=r"'network\.periodic' for class III in 3D"):
        load_scene(text.replace("nz = 6", "nz = 6\nperiodic = true"))
    with pytest.raises(ParameterError, match="bending is 2D only"):
        load_scene(text + "\n[bending]\nkb = 1.0")
