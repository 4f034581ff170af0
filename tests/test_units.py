"""Every dataset and measured scalar of a results store states its units (issue 16).

Lengths are in ``l_tri``, stresses and moduli in ``k`` (2D), pore areas in ``A0``, forces in
``k l_tri``, energies in ``k l_tri^2``; each dataset carries ``units`` and ``description``
attributes, and each group describes its scalar attributes in ``units_of`` and
``description_of`` (JSON, ``{name: ...}``). Settings (engine options, generator parameters,
provenance) are documented by the scene and are not described. Read with h5py alone.
"""

from __future__ import annotations

import json

import h5py
import pytest

from lmpnet.run import read_results, run_scene
from lmpnet.scene import load_scene
from lmpnet.store import Store
from lmpnet.units import describe

EVERY = """\
[network]
kind = "III"
nx = 8
ny = 8
realizations = 2
[law]
name = "quartic"
[shear]
gammas = [0.01, 0.02]
[failure]
step = 0.1
max_strain = 0.2
[measure]
quantities = ["lengths", "stretches", "pores", "degrees", "modulus", "stress_strain",
              "statistics", "rigidity", "failure"]
initial = true
"""
SETTINGS = ("options", "params", "provenance")


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("units") / "every.h5"
    run_scene(load_scene(EVERY), path, processes=1, progress=False)
    return path


def _groups(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj))  # None: visititems goes on
    return out


def test_every_dataset_has_units_and_a_description(store):
    with h5py.File(store, "r") as f:
        missing = [name for name, obj in _groups(f).items() if isinstance(obj, h5py.Dataset)
                   and name.startswith(("realizations", "summary"))
                   and not {"units", "description"} <= set(obj.attrs)]  # fmt: skip
        assert missing == []
        g = f["realizations/seed_00000"]
        assert g["relax/positions"].attrs["units"] == "l_tri"
        assert g["generate/k"].attrs["units"] == "k"
        assert g["pores/relaxed"].attrs["units"] == "A0"
        assert g["relax/bond_forces"].attrs["units"] == "k l_tri"
        assert g["stress_strain/shear_stress"].attrs["units"].startswith("k (2D)")
        assert f["summary/pool/lengths/relaxed"].attrs["units"] == "l_tri"


def test_every_measured_scalar_is_described(store):
    with h5py.File(store, "r") as f:
        undescribed = []
        for name, obj in _groups(f).items():
            if not isinstance(obj, h5py.Group) or not name.startswith(("realizations/",
                                                                        "summary")):
                continue
            if any(part in SETTINGS for part in name.split("/")):
                continue
            encoded = set(obj.attrs.get("json_attributes", ()))
            units = json.loads(obj.attrs["units_of"]) if "units_of" in obj.attrs else {}
            text = json.loads(obj.attrs.get("description_of", "{}"))
            for attr in obj.attrs:
                if attr in ("json_attributes", "units_of", "description_of") or attr in encoded:
                    continue
                if attr in ("key", "status", "written_at", "written_by", "lmpnet_version",
                            "lammps_version", "stages_run"):
                    continue  # the store's own bookkeeping
                if attr not in units or attr not in text:
                    undescribed.append(f"{name}@{attr}")
        assert undescribed == []
        sm = f["realizations/seed_00000/shear_modulus"]
        assert json.loads(sm.attrs["units_of"])["mu"] == "k (2D); k / l_tri (3D)"
        assert json.loads(sm.attrs["units_of"])["ratio"] == "1"
        relax = f["realizations/seed_00000/relax"]
        assert json.loads(relax.attrs["units_of"])["error_bound"] == "l_tri"


def test_the_descriptions_are_not_part_of_the_record(store):
    results = read_results(Store(store))
    assert "units_of" not in results[0]["relax"] and "units" not in results[0]


def test_describe_names_settings_none():
    assert describe("relax/options/dmax") is None and describe("generate/params/dl") is None
    assert describe("rank/pores/relaxed/fits/lognormal/params/scale")[0] == "A0"
    assert describe("statistics_table/row/mean_initial_length_std")[0] == "l_tri"
