"""Reading LAMMPS's dumps (lmpnet.engines.lammps.output): rows in any order.

On one rank LAMMPS writes the per-bond rows in bond (edge) order and the atoms in ID order, so a
reader that ignored the atom IDs would pass every serial test; under MPI the rows come rank by
rank. Here the dumps of a real run are rewritten with their rows shuffled, reversed, and with
bonds listed from their other end (``batom1``/``batom2`` swapped, which flips LAMMPS's ``dx dy``
and ``fx fy``), and must read back to the same arrays. The expected values are independent of
the readers: bond vectors and lengths from the dumped positions, tensions from the spring law
written out (quartic, D = l0, k = 1: ``t = l + l^3``).
"""

from __future__ import annotations

import numpy as np
import pytest

import lmpnet
from lmpnet.engines.lammps.output import read_atoms, read_bonds
from lmpnet.errors import LammpsError

HEADER = 9  # ITEM lines and box bounds before the rows of a dump


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dumps")
    net = lmpnet.make_network("I", seed=4, nx=8, ny=8)
    relaxed = lmpnet.relax(net, "quartic", workdir=folder)
    return net, relaxed, folder


def _rewrite(source, target, rows):
    """``source``'s dump with its rows replaced by ``rows`` (text lines), header kept."""
    lines = source.read_text().splitlines()
    target.write_text("\n".join(lines[:HEADER] + rows) + "\n")
    return target


def _rows(path):
    return path.read_text().splitlines()[HEADER:]


def _swap_ends(row: str) -> str:
    """The same bond listed from its other end: atoms swapped, dx dy and fx fy negated."""
    a, b, dist, dx, dy, force, fx, fy, energy = row.split()
    neg = [v[1:] if v.startswith("-") else "-" + v for v in (dx, dy, fx, fy)]
    return " ".join([b, a, dist, neg[0], neg[1], force, neg[2], neg[3], energy])


def _expected(net, x):
    """Bond vectors x_j - x_i, lengths and tensions t = l + l^3 at the positions x."""
    vectors = x[net.edges[:, 1]] - x[net.edges[:, 0]]
    lengths = np.linalg.norm(vectors, axis=1)
    return vectors, lengths, lengths + lengths**3


def test_serial_rows_come_in_edge_order(run):
    """What makes the permutation invisible on one rank (and the tests below necessary)."""
    net, _, folder = run
    ids = np.array([row.split()[:2] for row in _rows(folder / "relax.bonds")], dtype=int)
    np.testing.assert_array_equal(ids - 1, net.edges)


@pytest.mark.parametrize("order", ["shuffled", "reversed", "ends swapped", "shuffled and swapped"])
def test_bond_rows_in_any_order_read_back_aligned_with_the_edges(run, tmp_path, order):
    net, relaxed, folder = run
    rows = _rows(folder / "relax.bonds")
    rng = np.random.default_rng(0)
    if "shuffled" in order:
        rows = [rows[i] for i in rng.permutation(len(rows))]
    if order == "reversed":
        rows = rows[::-1]
    if "swapped" in order:
        rows = [_swap_ends(r) if rng.random() < 0.5 else r for r in rows]
    bonds = read_bonds(_rewrite(folder / "relax.bonds", tmp_path / "bonds", rows), net.edges)
    vectors, lengths, tensions = _expected(net, relaxed.positions)
    # dist, dx, dy are LAMMPS's own arithmetic on the same doubles: round-off of |x| ~ 8.
    np.testing.assert_allclose(bonds["vectors"], vectors, rtol=0, atol=1e-14)
    np.testing.assert_allclose(bonds["lengths"], lengths, rtol=0, atol=1e-14)
    np.testing.assert_allclose(bonds["tensions"], tensions, rtol=1e-13)
    # LAMMPS's force of spring (i, j) on node i: t (x_j - x_i) / l, pulling i towards j.
    f_on_i = (tensions / lengths)[:, None] * vectors
    np.testing.assert_allclose(bonds["force_vectors"], f_on_i, rtol=0, atol=1e-13)
    # The spring energy written out: l^2 / 2 + l^4 / 4.
    np.testing.assert_allclose(bonds["energies"], lengths**2 / 2 + lengths**4 / 4, rtol=1e-13)
    np.testing.assert_array_equal(bonds["tensions"], relaxed.bond_forces)  # as the engine read


def test_atom_rows_in_any_order_read_back_by_id(run, tmp_path):
    net, relaxed, folder = run
    rows = _rows(folder / "relax.atoms")
    shuffled = [rows[i] for i in np.random.default_rng(1).permutation(len(rows))]
    for order in (shuffled, rows[::-1]):
        atoms = read_atoms(_rewrite(folder / "relax.atoms", tmp_path / "atoms", order), net.n_nodes)
        np.testing.assert_array_equal(atoms["positions"], relaxed.positions)


def test_a_lost_or_repeated_bond_row_is_an_error(run, tmp_path):
    net, _, folder = run
    rows = _rows(folder / "relax.bonds")
    repeated = rows[:-1] + rows[:1]  # as many rows as edges, one edge twice, one missing
    with pytest.raises(LammpsError, match="lost or duplicated"):
        read_bonds(_rewrite(folder / "relax.bonds", tmp_path / "bonds", repeated), net.edges)
