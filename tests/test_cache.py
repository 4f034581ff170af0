"""The opt-in relaxation cache (lmpnet.cache): its key, and a hit is the first run's bits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import lmpnet.cache
from lmpnet import make_network, relax
from lmpnet.cache import ENVIRONMENT, key, relaxed
from lmpnet.engines.lammps import LammpsOptions

SMALL = {"nx": 8, "ny": 8}


@pytest.fixture
def net():
    return make_network("III", seed=3, delete_fraction=0.2, **SMALL)


@pytest.fixture
def on(tmp_path, monkeypatch):
    monkeypatch.setenv(ENVIRONMENT, str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_an_option_left_out_and_given_at_its_default_are_one_key(net):
    defaults = {f.name: getattr(LammpsOptions(), f.name) for f in dataclasses.fields(LammpsOptions)}
    assert key(net, "harmonic", "lammps") == key(net, "harmonic", "lammps", **defaults)
    assert key(net, "harmonic", "lammps") == key(net, "harmonic", "lammps", ftol=1e-10)


def test_every_input_of_a_relaxation_is_in_the_key(net):
    base = key(net, "harmonic", "lammps")
    moved = net.positions.copy()
    moved[5, 0] = np.nextafter(moved[5, 0], np.inf)  # one ulp of one coordinate
    nudged = dataclasses.replace(net, positions=moved)
    other = {
        "one ulp of a position": key(nudged, "harmonic", "lammps"),
        "the seed": key(dataclasses.replace(net, seed=4), "harmonic", "lammps"),
        "the law": key(net, "quartic", "lammps"),
        "the engine": key(net, "harmonic", "reference"),
        "ftol": key(net, "harmonic", "lammps", ftol=1e-9),
        "an engine option": key(net, "harmonic", "lammps", min_style="fire"),
        "per-bond output": key(net, "harmonic", "lammps", per_bond=False),
        "the start": key(net, "harmonic", "lammps", start="harmonic"),
    }
    assert all(k != base for k in other.values()), [n for n, k in other.items() if k == base]
    assert len(set(other.values())) == len(other)


def test_the_key_tells_types_and_nesting_apart():
    import hashlib

    def digest(value):
        d = hashlib.sha256()
        lmpnet.cache._feed(d, value)
        return d.hexdigest()

    values = [1, 1.0, True, "1", (1,), [1], {"a": 1}, {"a": (1,)}, np.array([1]),
              np.array([1.0]), np.array([[1]]), None]  # fmt: skip
    assert len({digest(v) for v in values}) == len(values)
    assert digest({"a": 1, "b": 2}) == digest({"b": 2, "a": 1})


def test_the_code_version_changes_with_a_source_file(tmp_path, monkeypatch):
    package = tmp_path / "lmpnet"
    package.mkdir()
    (package / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(lmpnet.cache, "_PACKAGE", package)
    lmpnet.cache.code_version.cache_clear()
    try:
        first = lmpnet.cache.code_version()
        (package / "a.py").write_text("x = 2\n")
        lmpnet.cache.code_version.cache_clear()
        assert lmpnet.cache.code_version() != first
    finally:
        lmpnet.cache.code_version.cache_clear()


def test_off_it_is_relax_itself_and_writes_nothing(net, tmp_path, monkeypatch):
    monkeypatch.delenv(ENVIRONMENT, raising=False)
    assert lmpnet.cache.folder() is None
    r = relaxed(net, "harmonic", "lammps")
    np.testing.assert_array_equal(r.positions, relax(net).positions)


def test_a_hit_returns_the_first_runs_bits_without_relaxing(net, on, monkeypatch):
    first = relaxed(net, "harmonic", "lammps", per_bond=True)
    assert len(list(on.glob("*.pickle"))) == 1 and not list(on.glob("*.part"))

    def no_relax(*args, **kwargs):
        raise AssertionError("relaxed again")

    monkeypatch.setattr(lmpnet.cache, "relax", no_relax)
    again = relaxed(net, "harmonic", "lammps", per_bond=True)
    for name in ("positions", "bond_forces", "bond_lengths"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name))
    assert (again.energy, again.force_norm, again.iterations) == (
        first.energy, first.force_norm, first.iterations)  # fmt: skip
    fresh = relax(net, "harmonic", "lammps", per_bond=True)
    np.testing.assert_array_equal(fresh.positions, again.positions)


def test_a_non_converged_relaxation_is_not_kept(net, on):
    with pytest.warns(RuntimeWarning):
        r = relaxed(net, "harmonic", "lammps", ftol=1e-14, maxiter=3, strict=False, recover=False)
    assert not r.converged and not list(on.glob("*.pickle"))


def test_an_unreadable_entry_is_computed_again(net, on):
    first = relaxed(net, "harmonic", "lammps")
    (path,) = on.glob("*.pickle")
    path.write_bytes(b"not a pickle")
    again = relaxed(net, "harmonic", "lammps")
    np.testing.assert_array_equal(again.positions, first.positions)
    assert path.read_bytes() != b"not a pickle"
