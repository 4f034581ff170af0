"""Configurations read back from plain LAMMPS files (lmpnet.analysis.lammps_io).

``read_lammps`` reads positions as float64 text (not MDAnalysis's float32 coordinates), so a
configuration read from lmpnet's files, or from LAMMPS's own ``write_data`` and full-precision
dumps, is bit-identical to the :class:`~lmpnet.relaxation.Relaxed` and every measure agrees
exactly (``assert_array_equal``). The last test records why MDAnalysis's coordinates are not
used: float32 (``2**-24`` relative) and, for dumps, shifted to the box origin.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import lmpnet
from lmpnet.analysis import bond_lengths, degrees, pore_areas, read_lammps, stretches
from lmpnet.engines.lammps.library import lammps_class


@pytest.fixture(scope="module")
def relaxed_runs(networks, tmp_path_factory):
    """``(kind, law) -> (Relaxed, folder)`` with lmpnet's files kept in ``folder``."""
    runs = {}
    for kind, law in [("I", "harmonic"), ("I", "quartic"), ("III", "harmonic"), ("IV", "harmonic")]:
        folder = tmp_path_factory.mktemp(f"run-{kind}-{law}")
        runs[kind, law] = lmpnet.relax(networks[kind], law, workdir=folder), folder
    return runs


def _edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    e = np.sort(edges, axis=1)
    return e[:, 0] * n + e[:, 1]


@pytest.mark.parametrize(
    ("kind", "law"), [("I", "harmonic"), ("I", "quartic"), ("III", "harmonic"), ("IV", "harmonic")]
)
def test_lmpnet_files_give_the_relaxed_configuration_exactly(relaxed_runs, kind, law):
    relaxed, folder = relaxed_runs[kind, law]
    net = relaxed.network
    network, x = read_lammps(folder / "network.data", folder / "relax.atoms")
    # The data file holds the start: held nodes at their held positions (lattice sites).
    np.testing.assert_array_equal(network.positions, net.start_positions)
    np.testing.assert_array_equal(network.edges, net.edges)  # bond-ID order, same orientation
    np.testing.assert_array_equal(network.boundary, net.boundary)
    np.testing.assert_array_equal(network.l0, net.lengths(net.start_positions))
    np.testing.assert_array_equal(x, relaxed.positions)
    np.testing.assert_array_equal(bond_lengths(network, x), bond_lengths(relaxed))
    # l0 is the initial network's, which a data file of the start cannot carry: pass it.
    np.testing.assert_array_equal(stretches(network.replace(l0=net.l0), x), stretches(relaxed))
    np.testing.assert_array_equal(degrees(network, x), degrees(relaxed))
    np.testing.assert_array_equal(pore_areas(network, x), pore_areas(relaxed))


def test_without_a_dump_the_positions_are_the_data_files(relaxed_runs):
    relaxed, folder = relaxed_runs["I", "harmonic"]
    network, x = read_lammps(folder / "network.data")
    start = relaxed.network.start_positions
    np.testing.assert_array_equal(x, start)
    np.testing.assert_array_equal(pore_areas(network, x), pore_areas(relaxed.network, start))


def _lammps(folder, *commands):
    """Run lmpnet's deck in ``folder`` through the Python module, then ``commands``."""
    lmp = lammps_class()(
        cmdargs=["-screen", "none", "-log", "none", "-nocite", "-var", "dir", str(folder)]
    )
    try:
        lmp.file(str(folder / "relax.lmp"))
        for command in commands:
            lmp.command(command)
    finally:
        lmp.close()


def _dump_frame(step: int, positions: np.ndarray, order: np.ndarray) -> str:
    """One frame of a 3D LAMMPS dump (``id type x y z``), rows in ``order``."""
    (xlo, ylo), (xhi, yhi) = positions.min(axis=0).tolist(), positions.max(axis=0).tolist()
    x = positions.tolist()
    rows = "".join(f"{i + 1} 1 {x[i][0]!r} {x[i][1]!r} 0\n" for i in order)
    return (
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(positions)}\n"
        f"ITEM: BOX BOUNDS ss ss pp\n{xlo!r} {xhi!r}\n{ylo!r} {yhi!r}\n-0.5 0.5\n"
        f"ITEM: ATOMS id type x y z\n{rows}"
    )


def test_a_3d_dump_is_read_through_mdanalysis_last_frame_exact(relaxed_runs, tmp_path):
    relaxed, folder = relaxed_runs["I", "quartic"]
    net = relaxed.network
    _lammps(folder, "write_dump all custom ${dir}/lmp3d.dump id type x y z "
                    "modify format float %.17g")  # fmt: skip
    # A two-frame trajectory: the start (rows shuffled), then LAMMPS's relaxed frame.
    order = np.random.default_rng(1).permutation(net.n_nodes)
    trajectory = tmp_path / "trajectory.dump"
    trajectory.write_text(
        _dump_frame(0, net.positions, order) + (folder / "lmp3d.dump").read_text()
    )
    network, x = read_lammps(folder / "network.data", trajectory)
    np.testing.assert_array_equal(x, relaxed.positions)
    np.testing.assert_array_equal(bond_lengths(network, x), bond_lengths(relaxed))
    # One frame only, rows shuffled: still in atom-ID order.
    single = tmp_path / "start.dump"
    single.write_text(_dump_frame(0, relaxed.positions, order))
    np.testing.assert_array_equal(read_lammps(folder / "network.data", single)[1], x)


def test_a_data_file_written_by_lammps_is_read(relaxed_runs):
    relaxed, folder = relaxed_runs["I", "harmonic"]
    net = relaxed.network
    _lammps(folder, "write_data ${dir}/lmp_written.data")
    network, x = read_lammps(folder / "lmp_written.data")
    np.testing.assert_array_equal(x, relaxed.positions)  # LAMMPS writes round-trip digits
    np.testing.assert_array_equal(network.boundary, net.boundary)
    # LAMMPS renumbers bonds as it writes them: compare edge by edge through the node pair.
    ours, theirs = _edge_keys(net.edges, net.n_nodes), _edge_keys(network.edges, net.n_nodes)
    assert np.array_equal(np.sort(ours), np.sort(theirs))
    match = np.argsort(theirs)[np.searchsorted(np.sort(theirs), ours)]
    np.testing.assert_array_equal(bond_lengths(network, x)[match], bond_lengths(relaxed))
    np.testing.assert_allclose(np.sort(pore_areas(network, x)), np.sort(pore_areas(relaxed)))


def test_boundary_type_must_exist(relaxed_runs):
    relaxed, folder = relaxed_runs["I", "harmonic"]
    with pytest.raises(lmpnet.ParameterError, match=r"boundary_type = 3.*types present: 1, 2"):
        read_lammps(folder / "network.data", boundary_type=3)
    # Type 1 held instead: a valid network with the other nodes free.
    network, _ = read_lammps(folder / "network.data", boundary_type=1)
    np.testing.assert_array_equal(network.boundary, relaxed.network.interior)


def _without_z(text: str) -> str:
    """A dump of lmpnet before issue 16: ``id type x y fx fy`` (no z column)."""
    lines = text.splitlines()
    assert lines[8] == "ITEM: ATOMS id type x y z fx fy"
    body = [" ".join(w[:4] + w[5:]) for w in (line.split() for line in lines[9:])]
    return "\n".join([*lines[:8], "ITEM: ATOMS id type x y fx fy", *body]) + "\n"


def test_unreadable_dumps_are_refused_with_the_reason(relaxed_runs, tmp_path):
    _, folder = relaxed_runs["I", "harmonic"]
    text = _without_z((folder / "relax.atoms").read_text())  # dumps without z
    other_2d = tmp_path / "other.dump"
    other_2d.write_text(
        text.replace("ITEM: ATOMS id type x y fx fy", "ITEM: ATOMS id type x y vx vy")
    )
    with pytest.raises(lmpnet.ParameterError, match="needs x y z"):
        read_lammps(folder / "network.data", other_2d)
    two_frames = tmp_path / "two.dump"
    two_frames.write_text(text + text)
    with pytest.raises(lmpnet.ParameterError, match="2 frames"):
        read_lammps(folder / "network.data", two_frames)
    scaled = tmp_path / "scaled.dump"
    scaled.write_text(
        text.replace("ITEM: ATOMS id type x y fx fy", "ITEM: ATOMS id type xs ys fx fy")
    )
    with pytest.raises(lmpnet.ParameterError, match="unscaled x and y"):
        read_lammps(folder / "network.data", scaled)
    with pytest.raises(lmpnet.ParameterError, match="no 'ITEM: ATOMS'"):
        read_lammps(folder / "network.data", folder / "relax.lmp")


def test_why_mdanalysis_coordinates_are_not_used(relaxed_runs):
    """MDAnalysis 2.x: float32 coordinates, and dump coordinates moved to the box origin."""
    import MDAnalysis

    relaxed, folder = relaxed_runs["I", "quartic"]
    _lammps(folder, "write_dump all custom ${dir}/lmp3d.dump id type x y z "
                    "modify format float %.17g")  # fmt: skip
    data = MDAnalysis.Universe(str(folder / "network.data"), atom_style="id resid type x y z")
    x0 = relaxed.network.start_positions  # what the data file holds
    assert data.atoms.positions.dtype == np.float32
    assert np.all(np.abs(data.atoms.positions[:, :2] - x0) <= 2.0**-24 * np.abs(x0))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Reader has no dt information")
        dump = MDAnalysis.Universe(
            str(folder / "network.data"), str(folder / "lmp3d.dump"), format="LAMMPSDUMP",
            atom_style="id resid type x y z",
        )  # fmt: skip
        shifted = dump.trajectory[-1].positions[:, :2].astype(float)
    header = (folder / "lmp3d.dump").read_text().splitlines()
    lower = [float(header[5].split()[0]), float(header[6].split()[0])]  # xlo, ylo of the box
    np.testing.assert_allclose(shifted, relaxed.positions - lower, rtol=0, atol=1e-5)
    assert np.abs(lower).min() > 100 * 1e-5  # the shift is far above the tolerance above
