"""Shared fixtures: one network of each class (seed 3), built once per session."""

from __future__ import annotations

import os
import tempfile

import pytest

import lmpnet

CLASSES = ("I", "II", "III", "IV")
LAWS = ("harmonic", "quartic")


@pytest.fixture(scope="session", autouse=True)
def _temporary_folders_under_pytest(tmp_path_factory):
    """lmpnet's temporary working folders go under pytest's own (which pytest prunes): a failed
    LAMMPS run keeps its folder on purpose, and the tests make many of them."""
    folder = str(tmp_path_factory.mktemp("lmpnet-tmp"))
    saved = tempfile.tempdir, os.environ.get("TMPDIR")
    tempfile.tempdir = os.environ["TMPDIR"] = folder  # this process, and the ones it starts
    yield
    tempfile.tempdir = saved[0]
    if saved[1] is None:
        os.environ.pop("TMPDIR", None)
    else:
        os.environ["TMPDIR"] = saved[1]


@pytest.fixture(scope="session")
def networks() -> dict[str, lmpnet.Network]:
    return {kind: lmpnet.make_network(kind, seed=3) for kind in CLASSES}


@pytest.fixture(scope="session")
def reference(networks):
    """The reference relaxation of every class and law, at a tolerance far below LAMMPS's."""
    return {
        (kind, law): lmpnet.relax(networks[kind], law, engine="reference", ftol=1e-11)
        for kind in CLASSES
        for law in LAWS
    }
