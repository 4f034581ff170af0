"""Shared fixtures: one network of each class (seed 3), built once per session."""

from __future__ import annotations

import pytest

import lmpnet

CLASSES = ("I", "II", "III", "IV")
LAWS = ("harmonic", "quartic")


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
