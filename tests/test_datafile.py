"""LAMMPS data files and bond types (lmpnet.engines.lammps.datafile).

Every value is written with ``%.17g``, which reads back to the same double, so the round trips
here are bit-exact (``assert_array_equal``), not approximate. MDAnalysis stores coordinates as
float32: its positions are compared within float32 rounding, ``|x32 - x| <= 2**-24 |x|``.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from conftest import CLASSES

import lmpnet
from lmpnet.engines.lammps.datafile import (
    HELD_TYPE,
    INTERIOR_TYPE,
    BondTypes,
    bond_types,
    read_data,
    write_data,
)
from lmpnet.errors import ParameterError
from lmpnet.springs import Springs

# (law, LAMMPS bond style): the exact style of each law, and the table style (no coefficients).
EXACT = [("harmonic", "harmonic"), ("quartic", "class2")]
STYLES = [*EXACT, ("quartic", "table")]


def _awkward_positions(net: lmpnet.Network, seed: int = 0) -> np.ndarray:
    """Positions whose decimal forms need all 17 digits, plus a subnormal and a negative zero."""
    rng = np.random.default_rng(seed)
    x = net.positions + rng.normal(scale=1e-3, size=net.positions.shape) / 3.0
    x[0] = (5e-324, -0.0)
    x[1] = (1.0 / 3.0, -2.0 / 7.0)
    return x


def _roundtrip(tmp_path, net, law, style, positions=None, **binning) -> tuple[BondTypes, dict]:
    springs = Springs.of(net, law)
    types = bond_types(springs, style, **binning)
    x = net.positions if positions is None else positions
    path = write_data(tmp_path / "network.data", net, x, types)
    return types, read_data(path)


@pytest.mark.parametrize("kind", CLASSES)
@pytest.mark.parametrize(("law", "style"), STYLES)
def test_write_read_roundtrip_is_bit_exact(networks, tmp_path, kind, law, style):
    net = networks[kind]
    x = _awkward_positions(net)
    types, back = _roundtrip(tmp_path, net, law, style, positions=x)
    np.testing.assert_array_equal(back["positions"], x)
    np.testing.assert_array_equal(back["boundary"], net.boundary)
    np.testing.assert_array_equal(back["edges"], net.edges)
    np.testing.assert_array_equal(back["bond_type"], types.of_edge)
    if style == "table":
        assert back["bond_coeffs"].size == 0  # table coefficients live in the deck
    else:
        np.testing.assert_array_equal(back["bond_coeffs"], types.coefficients())
        assert back["bond_coeffs"].shape == (types.n_types, 2 if style == "harmonic" else 4)


@pytest.mark.parametrize("kind", CLASSES)
@pytest.mark.parametrize(("law", "style"), EXACT)
def test_types_carry_exact_coefficients(networks, kind, law, style):
    """Without binning every edge keeps its own coefficients, bit for bit."""
    net = networks[kind]
    springs = Springs.of(net, law)
    types = bond_types(springs, style)
    simulated = types.springs(net)
    assert simulated.law == law
    np.testing.assert_array_equal(simulated.edges, net.edges)
    for name in ("c2", "c4", "lt"):
        np.testing.assert_array_equal(getattr(simulated, name), getattr(springs, name))
    np.testing.assert_array_equal(
        types.coefficients()[types.of_edge - 1], springs.lammps_coefficients(style)
    )
    assert types.max_relative_error == 0.0
    # Class II has one stiffness per edge; the others one coefficient row for all edges.
    n_distinct = len(np.unique(springs.lammps_coefficients(style), axis=0))
    assert types.n_types == n_distinct


@pytest.mark.parametrize(("law", "style"), EXACT)
def test_one_type_per_edge_is_edge_order_and_one_repeat_shares(networks, law, style):
    """Every class-II spring its own stiffness: type ``b + 1`` is edge ``b`` with its own bits;
    two edges with the same stiffness share one type (the general grouping)."""
    net = networks["II"]
    springs = Springs.of(net, law)
    assert len(np.unique(springs.c2)) == net.n_edges
    types = bond_types(springs, style)
    np.testing.assert_array_equal(types.of_edge, np.arange(1, net.n_edges + 1))
    for name in ("c2", "c4", "lt"):
        np.testing.assert_array_equal(getattr(types, name), getattr(springs, name))
    c2, c4 = springs.c2.copy(), springs.c4.copy()
    c2[7], c4[7] = c2[3], c4[3]
    shared = bond_types(dataclasses.replace(springs, c2=c2, c4=c4), style)
    assert shared.n_types == net.n_edges - 1 and shared.of_edge[7] == shared.of_edge[3]
    np.testing.assert_array_equal(shared.c2[shared.of_edge - 1], c2)
    np.testing.assert_array_equal(shared.c4[shared.of_edge - 1], c4)


def _mixed_network() -> lmpnet.Network:
    """Class I (small) with three stiffnesses and three rest lengths, in random order."""
    net = lmpnet.make_network("I", seed=5, nx=8, ny=7)
    rng = np.random.default_rng(7)
    return net.replace(
        k=rng.choice([2.0, 1.0, 0.5], size=net.n_edges),
        rest_length=rng.choice([0.25, 0.0, 0.125], size=net.n_edges),
    )


@pytest.mark.parametrize(("law", "style"), EXACT)
def test_types_are_numbered_by_first_use(tmp_path, law, style):
    net = _mixed_network()
    springs = Springs.of(net, law)
    types = bond_types(springs, style)
    assert types.n_types == 9
    rows = np.column_stack([types.c2, types.c4, types.lt])
    # Type t + 1 first appears after type t along the edges; no two types are equal.
    first = [int(np.flatnonzero(types.of_edge == t)[0]) for t in range(1, types.n_types + 1)]
    assert first == sorted(first) and first[0] == 0
    assert len(np.unique(rows, axis=0)) == types.n_types
    simulated = types.springs(net)
    for name in ("c2", "c4", "lt"):
        np.testing.assert_array_equal(getattr(simulated, name), getattr(springs, name))
    back = read_data(write_data(tmp_path / "mixed.data", net, net.positions, types))
    np.testing.assert_array_equal(back["bond_coeffs"], types.coefficients())


@pytest.mark.parametrize(("law", "style"), [*EXACT, ("quartic", "table")])
def test_two_writes_give_identical_files(tmp_path, law, style):
    paths = []
    for i in range(2):
        net = lmpnet.make_network("II", seed=11, nx=12, ny=10)  # built afresh each time
        types = bond_types(Springs.of(net, law), style)
        paths.append(write_data(tmp_path / f"{i}.data", net, net.positions, types))
    assert paths[0].read_bytes() == paths[1].read_bytes()


def _bins(c: np.ndarray, m: int) -> np.ndarray:
    """The bin of each value: ``log c`` cut into ``m`` equal bins over its range (docstring)."""
    logc = np.log(c)
    lo, hi = logc.min(), logc.max()
    width = (hi - lo) / m if hi > lo else 1.0
    return np.minimum(((logc - lo) / width).astype(np.int64), m - 1)


@pytest.mark.parametrize("fraction", [1.0, 0.5])
@pytest.mark.parametrize("m", [1, 2, 7, 64, 1024])
def test_binning_bounds_types_and_error(m, fraction):
    net = lmpnet.make_network("II", seed=3, stiffness_fraction=fraction)
    springs = Springs.of(net, "quartic")
    types = bond_types(springs, "class2", stiffness_bins=m)
    t = types.of_edge - 1
    assert types.of_edge.min() == 1 and types.of_edge.max() == types.n_types
    # Class II has c4 = c2**3 (k = 1), so the bins of c2 and c4 coincide: at most m types, and
    # at most m distinct values of each coefficient.
    assert types.n_types <= m
    assert len(np.unique(types.c2)) <= m and len(np.unique(types.c4)) <= m
    errors = []
    for name in ("c2", "c4"):
        exact, binned = getattr(springs, name), getattr(types, name)
        # A type never mixes edges of two bins of either coefficient.
        bins = _bins(exact, m)
        per_type = np.unique(np.column_stack([t, bins]), axis=0)
        assert len(per_type) == types.n_types
        bound = (exact.max() / exact.min()) ** (1.0 / m) - 1.0
        error = np.abs(binned[t] / exact - 1.0)
        assert error.max() <= bound * (1 + 1e-12), name
        errors.append(error.max())
    bound = max((c.max() / c.min()) ** (1.0 / m) - 1.0 for c in (springs.c2, springs.c4))
    assert types.max_relative_error <= bound
    assert types.max_relative_error == pytest.approx(max(errors), rel=1e-15)
    simulated = types.springs(net)
    np.testing.assert_array_equal(simulated.c2, types.c2[t])
    np.testing.assert_array_equal(simulated.c4, types.c4[t])
    np.testing.assert_array_equal(simulated.lt, types.lt[t])


@pytest.mark.parametrize("m", [1, 3, 100])
def test_binning_harmonic_gives_at_most_m_types(networks, tmp_path, m):
    net = networks["II"]
    springs = Springs.of(net, "harmonic")
    types = bond_types(springs, "harmonic", stiffness_bins=m)
    assert types.n_types <= m
    bound = (springs.c2.max() / springs.c2.min()) ** (1.0 / m) - 1.0
    assert types.max_relative_error <= bound
    np.testing.assert_array_equal(types.c4, 0.0)
    assert types.springs(net).law == "harmonic"
    back = read_data(write_data(tmp_path / "binned.data", net, net.positions, types))
    np.testing.assert_array_equal(back["bond_type"], types.of_edge)
    np.testing.assert_array_equal(back["bond_coeffs"], types.coefficients())


@pytest.mark.parametrize("bins", [0, -1, 2.5, True, "8"])
def test_binning_refuses_bad_bin_counts(networks, bins):
    with pytest.raises(lmpnet.ParameterError, match="stiffness_bins"):
        bond_types(Springs.of(networks["I"], "harmonic"), "harmonic", stiffness_bins=bins)


def test_unknown_style_is_refused(networks):
    with pytest.raises(lmpnet.ParameterError, match="bond_style"):
        bond_types(Springs.of(networks["I"], "harmonic"), "lepton")


@pytest.mark.parametrize("kind", CLASSES)
def test_mdanalysis_reads_the_data_file_with_its_bonds(networks, tmp_path, kind):
    import MDAnalysis as mda

    net = networks[kind]
    x = _awkward_positions(net)
    types = bond_types(Springs.of(net, "harmonic"), "harmonic")
    path = write_data(tmp_path / "network.data", net, x, types)
    # LAMMPS atom_style bond: atom-ID molecule-ID atom-type x y z.
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the file must parse without complaints
        universe = mda.Universe(str(path), atom_style="id resid type x y z")
    assert universe.atoms.n_atoms == net.n_nodes
    np.testing.assert_array_equal(universe.atoms.ids, np.arange(1, net.n_nodes + 1))
    assert len(universe.bonds) == net.n_edges
    # MDAnalysis sorts bonds and their atoms (bond IDs are lost): compare as sets of pairs.
    theirs = {tuple(pair) for pair in np.sort(universe.bonds.indices, axis=1).tolist()}
    ours = {tuple(pair) for pair in np.sort(net.edges, axis=1).tolist()}
    assert theirs == ours
    positions = universe.atoms.positions
    assert positions.dtype == np.float32
    np.testing.assert_array_equal(positions[:, 2], 0.0)
    # Rounding to float32: half an ulp, 2**-24 relative (the subnormal 5e-324 becomes 0).
    tiny = float(np.finfo(np.float32).smallest_subnormal)
    assert np.all(np.abs(positions[:, :2].astype(float) - x) <= 2.0**-24 * np.abs(x) + tiny)
    expected = np.where(net.boundary, str(HELD_TYPE), str(INTERIOR_TYPE))
    np.testing.assert_array_equal(universe.atoms.types, expected)


# -- angles (bending) ----------------------------------------------------------------------------


def test_angles_round_trip_bit_exact_with_types_by_first_use(tmp_path):
    net = lmpnet.make_network("II", seed=3, nx=8, ny=8)
    kb = np.where(np.arange(net.with_bending(1.0).n_angles) % 3 == 0, 0.25, 1.0 / 3.0)
    net = net.with_bending(kb)
    _, back = _roundtrip(tmp_path, net, "quartic", "class2", _awkward_positions(net))
    np.testing.assert_array_equal(back["angles"], net.angles)
    coeffs = back["angle_coeffs"][back["angle_type"] - 1]
    np.testing.assert_array_equal(coeffs[:, 0], 0.5 * net.bending_k)  # K = kb / 2
    np.testing.assert_array_equal(coeffs[:, 1], np.degrees(net.theta0))  # theta0 in degrees
    first = np.unique(back["angle_type"], return_index=True)[1]
    np.testing.assert_array_equal(np.sort(first), first)  # numbered by first use
    data = (tmp_path / "network.data").read_text()
    assert "Atoms # angle" in data and f"{net.n_angles} angles" in data
    assert f"{len(back['angle_coeffs'])} angle types" in data


def test_a_network_without_angles_writes_no_angle_text(networks, tmp_path):
    net = networks["I"]
    _roundtrip(tmp_path, net, "harmonic", "harmonic")
    data = (tmp_path / "network.data").read_text()
    assert "ngle" not in data and "Atoms # bond" in data


def test_tables_past_the_type_limit_are_refused_before_any_file():
    from lmpnet.engines.lammps.tables import MAX_TABLE_TYPES, check_table_types

    network = lmpnet.make_network("I", seed=0, nx=20, ny=20)
    k = 1.0 + np.arange(network.n_edges) / network.n_edges  # every spring its own stiffness
    springs = Springs.of(network.replace(k=k), "quartic")
    with pytest.raises(ParameterError, match=rf"gives {network.n_edges} bond types on seed 0 "
                       rf"\(more than {MAX_TABLE_TYPES}"):  # fmt: skip
        check_table_types(springs, None, " on seed 0")
    check_table_types(springs, MAX_TABLE_TYPES, " on seed 0")  # binned: allowed
