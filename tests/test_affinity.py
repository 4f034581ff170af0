"""The non-affinity of the shear response (lmpnet.analysis.affinity, the scene's "nonaffinity").

- a hand-built displacement gives the Gamma computed by hand;
- the regular lattice (class I relaxes to it) responds affinely: Gamma is zero to round-off,
  below the bound the two states' error bounds give;
- LAMMPS and the reference engine agree within the sum of their bounds on a disordered class;
- class III (quartic springs) is non-affine: Gamma well above its bound;
- in a scene: the stage, the store's scalar, the summary line and the figure, for every class
  and both laws.
"""

from __future__ import annotations

import numpy as np
import pytest

import lmpnet
from lmpnet.analysis.affinity import nonaffinity, nonaffinity_bound, nonaffinity_of
from lmpnet.errors import ParameterError
from lmpnet.relaxation import sheared_positions
from lmpnet.run import read_results, run_scene
from lmpnet.run.summary import summary_lines
from lmpnet.scene import load_scene, plan, run_realization
from lmpnet.shear import shear_modulus
from lmpnet.store import Store

GAMMA = 1e-3


def test_a_hand_built_displacement_gives_the_hand_computed_gamma():
    net = lmpnet.make_network("I", seed=0, nx=5, ny=5)
    x0 = net.positions
    gamma = 0.01
    sheared = sheared_positions(net, x0, gamma)
    node = int(np.flatnonzero(net.interior)[2])
    sheared[node] += (3e-4, 4e-4)  # |u - u_affine| = 5e-4 at one interior node, 0 elsewhere
    n = int(net.interior.sum())
    assert nonaffinity_of(net, x0, sheared, gamma) == pytest.approx(25e-8 / (n * 1e-4), rel=1e-12)
    # u - u_affine is what counts: an affine image of any start has Gamma = 0.
    start = x0 + 0.01 * np.sin(np.arange(x0.size)).reshape(x0.shape)
    assert nonaffinity_of(net, start, sheared_positions(net, start, gamma), gamma) < 1e-28
    # A held node's displacement is not counted (the mean is over interior nodes).
    held = int(np.flatnonzero(net.boundary)[0])
    moved = sheared_positions(net, x0, gamma)
    moved[held] += 1.0
    assert nonaffinity_of(net, x0, moved, gamma) == 0.0


def test_bad_input_is_refused():
    net = lmpnet.make_network("I", seed=0, nx=5, ny=5)
    with pytest.raises(ParameterError, match="gamma = 0"):
        nonaffinity_of(net, net.positions, net.positions, 0)
    with pytest.raises(ParameterError, match=r"sheared.shape = \(3, 2\)"):
        nonaffinity_of(net, net.positions, net.positions[:3], 0.1)


@pytest.mark.parametrize("engine", ["reference", "lammps"])
@pytest.mark.parametrize("law", ["harmonic", "quartic"])
def test_the_regular_lattice_is_affine(law, engine):
    net = lmpnet.make_network("I", seed=0, nx=10, ny=10)
    m = shear_modulus(net, law, engine, gamma=GAMMA)
    value, bound = nonaffinity(m.relaxed, m.sheared[0]), nonaffinity_bound(m.relaxed, m.sheared[0])
    assert 0 <= value <= bound and bound < 1e-6


@pytest.mark.parametrize("engine", ["reference", "lammps"])
def test_a_periodic_cell_sheared_by_its_tilt_is_measured_alike(engine):
    """A periodic cell is sheared by tilting it: positions are not wrapped, Gamma is the same
    measure (zero for the lattice, within its bound)."""
    net = lmpnet.make_network("I", seed=0, nx=10, ny=10, periodic=True)
    m = shear_modulus(net, "quartic", engine, gamma=GAMMA)
    assert nonaffinity(m.relaxed, m.sheared[0]) <= nonaffinity_bound(m.relaxed, m.sheared[0])


@pytest.mark.parametrize(("kind", "params"), [("II", {"dl": 0.2}),
                                              ("III", {"delete_fraction": 0.2})])  # fmt: skip
def test_lammps_and_the_reference_engine_agree_within_their_bounds(kind, params):
    net = lmpnet.make_network(kind, seed=0, nx=10, ny=10, **params)
    values, bounds = [], []
    for engine in ("reference", "lammps"):
        m = shear_modulus(net, "quartic", engine, gamma=GAMMA)
        values.append(nonaffinity(m.relaxed, m.sheared[0]))
        bounds.append(nonaffinity_bound(m.relaxed, m.sheared[0]))
    assert abs(values[0] - values[1]) <= sum(bounds)
    assert values[0] > 10 * sum(bounds)  # a disordered network's quartic response is non-affine


def test_class_iii_is_non_affine():
    net = lmpnet.make_network("III", seed=1, nx=10, ny=10, delete_fraction=0.25)
    m = shear_modulus(net, "quartic", "reference", gamma=GAMMA)
    assert nonaffinity(m.relaxed, m.sheared[0]) > 100 * nonaffinity_bound(m.relaxed, m.sheared[0])


NETWORKS = {
    "I": "nx = 8\nny = 8",
    "II": "nx = 8\nny = 8\ndl = 0.2",
    "III": "nx = 8\nny = 8\ndelete_fraction = 0.2",
    "IV": "n_nodes = 120\nside = 10.0",
}


def _scene(kind: str, law: str, quantities=("nonaffinity",), realizations: int = 2) -> str:
    return (f"[network]\nkind = '{kind}'\nrealizations = {realizations}\n{NETWORKS[kind]}\n"
            f"[law]\nname = '{law}'\n[engine]\nname = 'reference'\n"
            f"[measure]\nquantities = {list(quantities)!r}\n")  # fmt: skip


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
@pytest.mark.parametrize("kind", list(NETWORKS))
def test_every_class_and_law_measures_it_in_a_scene(kind, law):
    scene = load_scene(_scene(kind, law, realizations=1))
    assert plan(scene).stages == ("generate", "relax", "nonaffinity", "pool")
    assert "shear" in scene.effects
    out = run_realization(scene, None, 0)["nonaffinity"]
    relaxed = lmpnet.relax(lmpnet.make_network(kind, seed=0, **scene.network.params), law,
                           "reference")  # fmt: skip
    sheared = lmpnet.shear.shear(relaxed, GAMMA)
    assert out["gamma"] == GAMMA
    assert abs(out["value"] - nonaffinity(relaxed, sheared)) <= 2 * out["error_bound"]


def test_with_the_modulus_it_reuses_the_modulus_sheared_state():
    scene = load_scene(_scene("III", "quartic", ("modulus", "nonaffinity"), realizations=1))
    assert plan(scene).stages == ("generate", "relax", "shear_modulus", "nonaffinity", "pool")
    result = run_realization(scene, None, 0)
    net = lmpnet.make_network("III", seed=0, **scene.network.params)
    m = shear_modulus(net, "quartic", "reference", gamma=GAMMA)
    assert result["nonaffinity"]["value"] == nonaffinity(m.relaxed, m.sheared[0])


def test_the_store_the_summary_and_the_figure(tmp_path):
    scene = load_scene(_scene("III", "quartic", ("nonaffinity", "figures")))
    report = run_scene(scene, tmp_path / "g.h5", processes=1, progress=False)
    assert report.ok
    values = [r["nonaffinity"]["value"] for r in read_results(Store(report.path))]
    pool = report.summary["pool"]["nonaffinity"]
    np.testing.assert_array_equal(pool["value"], values)
    assert pool["mean"] == pytest.approx(np.mean(values), rel=1e-15)
    assert pool["std"] == pytest.approx(np.std(values, ddof=1), rel=1e-12)
    (line,) = [s for s in summary_lines(report.summary) if "non-affinity" in s]
    assert f"{pool['mean']:.6g} +- {pool['std']:.3g}" in line and "over 2 seeds" in line
    assert "non-affinity Gamma" in report.text()
    assert {p.name for p in report.figures} == {"network.png", "nonaffinity.png"}


def test_a_sweep_draws_it_per_point(tmp_path):
    text = _scene("III", "quartic", ("nonaffinity", "figures")).replace(
        "delete_fraction = 0.2\n", "") + '[sweep]\n"network.delete_fraction" = [0.1, 0.2]\n'
    report = run_scene(load_scene(text), tmp_path / "s.h5", processes=1, progress=False)
    assert report.ok and {p.name for p in report.figures} == {"sweep_nonaffinity.png"}
    assert "Gamma = " in report.text()
