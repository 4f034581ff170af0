"""A sequence of relaxations keeps every step's files (issue 16, interop).

``stress_strain(r, [0.01, 0.02, 0.03], workdir=...)`` wrote every strain into the same folder,
so only the last strain's files were left; the same held for the two shears of a modulus and
for the increments of a loading to failure. Each relaxation of a sequence now has its own
numbered subfolder, which runs unchanged with ``lmp -in relax.lmp``.
"""

from __future__ import annotations

import numpy as np
import pytest

import lmpnet
from lmpnet.engines.lammps.output import read_atoms
from lmpnet.failure import load_to_failure
from lmpnet.shear import shear_modulus, stress_strain


@pytest.fixture(scope="module")
def net():
    return lmpnet.make_network("III", seed=4, nx=10, ny=10)


def test_stress_strain_keeps_every_strain(net, tmp_path):
    curve = stress_strain(net, [0.01, 0.02, 0.03], "quartic", workdir=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "relax", "strain-001", "strain-002", "strain-003"]
    for n, state in enumerate(curve.states, 1):
        folder = tmp_path / f"strain-{n:03d}"
        assert state.options["workdir"] == str(folder)
        x = read_atoms(folder / "relax.atoms", net.n_nodes)["positions"]
        np.testing.assert_array_equal(x, state.positions)  # each folder holds its own strain
    first = read_atoms(tmp_path / "strain-001" / "relax.atoms", net.n_nodes)["positions"]
    last = read_atoms(tmp_path / "strain-003" / "relax.atoms", net.n_nodes)["positions"]
    assert np.abs(first - last).max() > 1e-3


def test_a_relaxed_state_starts_the_numbering_with_no_relax_folder(net, tmp_path):
    relaxed = lmpnet.relax(net, "harmonic")
    stress_strain(relaxed, [0.02, 0.04], workdir=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["strain-001", "strain-002"]


def test_the_modulus_keeps_both_shears(net, tmp_path):
    m = shear_modulus(net, "quartic", workdir=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["relax", "shear-minus", "shear-plus"]
    plus = read_atoms(tmp_path / "shear-plus" / "relax.atoms", net.n_nodes)["positions"]
    np.testing.assert_array_equal(plus, m.sheared[0].positions)


def test_failure_keeps_every_increment_and_round(net, tmp_path):
    relaxed = lmpnet.relax(net, "harmonic")
    run = load_to_failure(relaxed, threshold=2.2, step=0.1, max_strain=0.5, workdir=tmp_path)
    assert len(run.strains) == 6 and len(set(run.broken_strain)) >= 3  # breaks along the way
    names = sorted(p.name for p in tmp_path.iterdir())
    increments = [n for n in names if "round" not in n]
    assert increments == [f"increment-{n:04d}" for n in range(1, 6)]
    assert len(names) == run.relaxations  # one folder per relaxation, none overwritten
    assert "increment-0003-round-1" in names and "increment-0000-round-1" in names
    final = read_atoms(tmp_path / names[-1] / "relax.atoms", run.final.network.n_nodes)
    np.testing.assert_array_equal(final["positions"], run.final.positions)
