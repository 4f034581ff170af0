"""A LAMMPS session continues with a part of its network: broken springs turned off in memory.

A loading to failure breaks springs after every increment; each break leaves a part of the
network (``Network.keep_nodes``). The session of the whole turns the lost springs off
(``delete_bonds``) instead of reading a new data file: the same bits as a new session per part
(the bond lists keep their order, so every force sums in the same order), one instance for the
whole loading, and a deck that ``lmp -in`` replays bit for bit.
"""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

import lmpnet
from lmpnet.engines.lammps import library
from lmpnet.engines.lammps.output import align_bonds, read_atoms
from lmpnet.engines.lammps.parts import batches
from lmpnet.engines.lammps.session import Session, scope
from lmpnet.failure import load_to_failure
from lmpnet.network import derivation
from lmpnet.network_checks import has_edges

FAILURE_FIELDS = ("strains", "stresses", "peak_stresses", "energies", "n_springs", "broken",
                  "broken_round", "broken_stretch", "detached", "detached_nodes")  # fmt: skip


@pytest.fixture
def count_sessions(monkeypatch):
    """A list that grows by one for every new :class:`Session`."""
    opened: list[Session] = []
    original = Session.__init__

    def counting(self, *args, **kwargs):
        opened.append(self)
        original(self, *args, **kwargs)

    monkeypatch.setattr(Session, "__init__", counting)
    return opened


def test_a_loading_to_failure_runs_in_one_session_with_the_bits_of_one_per_part(
    count_sessions, monkeypatch
):
    network = lmpnet.make_network("I", seed=3, nx=14, ny=14)
    relaxed = lmpnet.relax(network, "harmonic")
    count_sessions.clear()
    narrowed = load_to_failure(relaxed, 2.2, step=0.05, max_strain=3.0)
    assert len(count_sessions) == 1
    assert narrowed.relaxations > 20 and len(narrowed.broken) > 20

    monkeypatch.setattr(Session, "part", lambda self, *args: None)  # a new session per part
    count_sessions.clear()
    fresh = load_to_failure(relaxed, 2.2, step=0.05, max_strain=3.0)
    assert len(count_sessions) > 10
    for name in FAILURE_FIELDS:
        np.testing.assert_array_equal(getattr(narrowed, name), getattr(fresh, name), name)
    for name in ("positions", "bond_forces", "bond_lengths"):
        np.testing.assert_array_equal(getattr(narrowed.final, name), getattr(fresh.final, name))


def _part(network: lmpnet.Network, seed: int, fraction: float) -> lmpnet.Network:
    """``network`` less a random ``fraction`` of its springs and the pieces that touch no held
    node (as a loading to failure leaves it)."""
    from lmpnet.failure import _held_part

    keep = np.random.default_rng(seed).random(network.n_edges) > fraction
    return _held_part(network, keep)[0]


def test_a_part_of_a_part_continues_the_same_session():
    network = lmpnet.make_network("II", seed=2, nx=14, ny=14)
    with scope() as sessions:
        whole = lmpnet.relax(network, "harmonic")
        first = _part(network, 1, 0.1)
        second = _part(first, 2, 0.1)
        nodes = derivation(first)[1][derivation(second)[1]]
        state = lmpnet.relax(second, "harmonic", positions=whole.positions[nodes])
        assert len(sessions) == 1 and sessions[0].network is second
    alone = lmpnet.relax(second, "harmonic", positions=whole.positions[nodes])
    for name in ("positions", "bond_forces", "bond_lengths"):
        np.testing.assert_array_equal(getattr(state, name), getattr(alone, name))
    np.testing.assert_array_equal(state.extras["force_vectors"], alone.extras["force_vectors"])


@pytest.mark.parametrize("case", ["tables", "another law"])
def test_a_part_the_session_cannot_continue_gets_its_own(case):
    network = lmpnet.make_network("I", seed=2, nx=10, ny=10)  # one stiffness: one table
    options = {"bond_style": "table"} if case == "tables" else {}
    with scope() as sessions:
        whole = lmpnet.relax(network, "quartic", **options)
        part = _part(network, 1, 0.1)
        law = "quartic" if case == "tables" else "harmonic"
        lmpnet.relax(part, law, positions=whole.positions[derivation(part)[1]], **options)
        assert len(sessions) == 1 and sessions[0].network is part  # the whole's was closed
        assert not sessions[0].cut.size


def test_batches_turn_off_exactly_the_lost_springs():
    # delete_bonds GROUP multi turns off every bond with both atoms in the group.
    network = lmpnet.make_network("III", seed=1, nx=12, ny=12)
    edges = network.edges
    for seed, fraction in ((0, 0.02), (1, 0.3), (2, 0.9), (3, 1.0)):
        lost = np.random.default_rng(seed).random(len(edges)) < fraction
        groups = batches(edges[lost], edges[~lost], network.n_nodes)
        off = np.zeros(len(edges), dtype=bool)
        for atoms in groups:
            inside = np.zeros(network.n_nodes, dtype=bool)
            inside[atoms] = True
            off |= inside[edges[:, 0]] & inside[edges[:, 1]]
        np.testing.assert_array_equal(off, lost)
        assert len(groups) <= max(1, int(lost.sum()))


def test_lmp_replays_a_narrowed_session_bit_for_bit(tmp_path):
    network = lmpnet.make_network("I", seed=3, nx=14, ny=14)
    part = _part(network, 4, 0.5)
    nodes = derivation(part)[1]
    assert part.n_nodes < network.n_nodes  # pieces came off
    with scope() as sessions:
        whole = lmpnet.relax(network, "harmonic")
        start = lmpnet.geometry.sheared_positions(part, whole.positions[nodes], 0.05)
        state = lmpnet.relax(part, "harmonic", positions=start)
        assert len(sessions) == 1
        live = sessions[0]
        cut = live.cut
        live.write_deck(tmp_path)
    deck = (tmp_path / "relax.lmp").read_text()
    assert deck.count("delete_bonds    cut multi") >= 1
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    done = subprocess.run([*library.lmp_command(), "-in", "relax.lmp"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:]
    atoms = read_atoms(tmp_path / "step1.atoms", network.n_nodes)["positions"]
    np.testing.assert_array_equal(atoms, whole.positions)
    atoms = read_atoms(tmp_path / "step2.atoms", network.n_nodes)["positions"]
    np.testing.assert_array_equal(atoms[nodes], state.positions)
    table = _dump_rows(tmp_path / "step2.bonds")
    table = table[~has_edges(cut, table[:, :2].astype(np.int64) - 1, network.n_nodes)]
    bonds = align_bonds(table, nodes[part.edges])
    np.testing.assert_array_equal(bonds["tensions"], state.bond_forces)
    np.testing.assert_array_equal(bonds["lengths"], state.bond_lengths)


def _dump_rows(path) -> np.ndarray:
    """The rows of a one-frame ``dump local`` (after its ``ITEM: ENTRIES`` line)."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ENTRIES")) + 1
    return np.array([[float(v) for v in line.split()] for line in lines[start:] if line])


def test_a_session_counts_its_set_up_in_the_first_relaxation_timings():
    # The data file and read_data happen once per session, before its first minimization: that
    # relaxation's timings carry them (a later one, in the same session, does not).
    import re

    network = lmpnet.make_network("II", seed=2, nx=30, ny=30)
    with scope():
        first = lmpnet.relax(network, "harmonic", start="harmonic")
        again = lmpnet.relax(network, "harmonic", positions=first.positions)
    read_data = float(re.search(r"read_data CPU = ([0-9.eE+-]+)", first.log).group(1))
    assert first.timings["lammps"] >= read_data > 0
    assert "read_data" not in again.log and again.timings["write"] < first.timings["write"]
    for state in (first, again):
        parts = state.timings["write"] + state.timings["lammps"] + state.timings["parse"]
        assert parts <= state.timings["total"]
