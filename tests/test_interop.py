"""lmpnet's files in the tools users already have: MDAnalysis reads every dump (issue 16).

``mda.Universe("network.data", "relax.atoms", format="LAMMPSDUMP")`` loads the topology (atoms,
bonds) from the data file and the trajectory from the dump: the dump has a ``z`` column also in
2D (MDAnalysis's reader refused it before: "No coordinate information detected"). MDAnalysis
keeps float32 positions shifted by the dump's box origin (``xlo ylo zlo``); with the origin
added back they equal lmpnet's within float32. lmpnet's own readers read the same dumps
exactly, and dumps of earlier versions (no ``z``) still.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import lmpnet
from lmpnet.analysis import read_lammps
from lmpnet.engines.lammps.output import read_atoms

mda = pytest.importorskip("MDAnalysis")

CASES = {
    "2D": ("III", {"nx": 12, "ny": 12}),
    "2D periodic": ("I", {"nx": 8, "ny": 8, "periodic": True}),
    "3D": ("I", {"dim": 3, "nx": 5, "ny": 5, "nz": 5}),
}


def _origin(dump) -> np.ndarray:
    lines = dump.read_text().splitlines()
    start = lines.index(next(line for line in lines if line.startswith("ITEM: BOX BOUNDS")))
    return np.array([float(lines[start + 1 + i].split()[0]) for i in range(3)])


@pytest.mark.parametrize("case", list(CASES))
def test_mdanalysis_loads_topology_and_trajectory(case, tmp_path):
    kind, params = CASES[case]
    net = lmpnet.make_network(kind, seed=1, **params)
    relaxed = lmpnet.relax(net, "quartic", workdir=tmp_path)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Reader has no dt information")
        u = mda.Universe(str(tmp_path / "network.data"), str(tmp_path / "relax.atoms"),
                         format="LAMMPSDUMP")  # fmt: skip
        assert (len(u.atoms), len(u.bonds), u.trajectory.n_frames) == (
            net.n_nodes, net.n_edges, 1)
        x = u.atoms.positions.astype(float)
    assert x.shape == (net.n_nodes, 3)
    origin = _origin(tmp_path / "relax.atoms")
    if net.periodic:  # MDAnalysis wraps nothing: the unwrapped xu yu zu, shifted
        assert u.dimensions[:2] == pytest.approx(net.box.diagonal(), rel=1e-6)
    shifted = x[:, : net.dim] + origin[: net.dim]
    scale = np.abs(relaxed.positions).max() + np.abs(origin).max()
    np.testing.assert_allclose(shifted, relaxed.positions, rtol=0, atol=4 * 2**-24 * scale)
    if net.dim == 2:
        np.testing.assert_array_equal(x[:, 2] + origin[2], 0.0)
    exact = read_atoms(tmp_path / "relax.atoms", net.n_nodes, net.dim)["positions"]
    np.testing.assert_array_equal(exact, relaxed.positions)  # lmpnet's reader: exact


def test_read_lammps_reads_the_new_dumps_exactly(tmp_path):
    net = lmpnet.make_network("IV", seed=2, n_nodes=200, side=12.0)
    relaxed = lmpnet.relax(net, "harmonic", workdir=tmp_path)
    network, x = read_lammps(tmp_path / "network.data", tmp_path / "relax.atoms")
    np.testing.assert_array_equal(x, relaxed.positions)
    np.testing.assert_array_equal(network.edges, net.edges)


def test_an_old_dump_without_z_still_reads(tmp_path):
    net = lmpnet.make_network("I", seed=0, nx=6, ny=6)
    relaxed = lmpnet.relax(net, "harmonic", workdir=tmp_path)
    lines = (tmp_path / "relax.atoms").read_text().splitlines()
    head, body = lines[:9], lines[9:]
    assert head[8] == "ITEM: ATOMS id type x y z fx fy"
    head[8] = "ITEM: ATOMS id type x y fx fy"
    old = ["{} {} {} {} {} {}".format(*(w[:4] + w[5:])) for w in (line.split() for line in body)]
    (tmp_path / "old.atoms").write_text("\n".join(head + old) + "\n")
    np.testing.assert_array_equal(read_atoms(tmp_path / "old.atoms", net.n_nodes)["positions"],
                                  relaxed.positions)  # fmt: skip
    _, x = read_lammps(tmp_path / "network.data", tmp_path / "old.atoms")
    np.testing.assert_array_equal(x, relaxed.positions)
