"""One record layout per object (lmpnet.store.records): a realization's record and a scene's
stages write the same names, and stores written in the layouts before it still read.

The old layouts are built here as the code before the one layout wrote them (the scene's
``generate`` and ``relax`` stage dicts, verbatim from that code), stored with the store's own
writer, and read back with today's readers; the other way round, today's layout is read with the
old ``generate`` reader (verbatim), as an older lmpnet would read a new store.
"""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest

import lmpnet
import lmpnet.run
import lmpnet.scene
from lmpnet.network import Network
from lmpnet.store import Store
from lmpnet.store.records import (
    PER_BOND,
    mapping_to_record,
    network_from_mapping,
    network_to_mapping,
    network_to_record,
    record_to_mapping,
    record_to_network,
    relaxed_from_mapping,
    relaxed_to_mapping,
    relaxed_to_record,
    stage_network,
)

scene_plan = importlib.import_module("lmpnet.scene.plan")  # the module, not the function plan
SCENE = '[network]\nkind = "I"\n'
SCENE_8 = '[network]\nkind = "I"\nnx = 8\nny = 8\n[measure]\nquantities = ["lengths"]\n'
_NAMES = ("positions", "edges", "boundary", "k", "l0", "rest_length", "stiffness_disorder")


def _old_generate_stage(net: Network) -> dict:
    """The scene's generate stage before the one layout (lmpnet.scene._generate, verbatim)."""
    optional = {"images": net.images, "tilt": net.tilt} if net.periodic else {}
    if net.n_angles:  # bent: the angles are part of the network
        optional.update(angles=net.angles, bending_k=net.bending_k, theta0=net.theta0)
    if net.held_positions is not None:  # held elsewhere than at positions
        optional["held_positions"] = net.held_positions
    return {"kind": net.kind, "params": dict(net.params), "n_nodes": net.n_nodes,
            "n_edges": net.n_edges, "cell": net.cell, "area": net.area, "seed": net.seed,
            "l_tri": net.l_tri, **optional,
            **{name: getattr(net, name) for name in _NAMES}}  # fmt: skip


def _old_relax_stage(r, per_bond: bool) -> dict:
    """The scene's relax stage before the one layout (lmpnet.scene._relax, verbatim)."""
    out = {"converged": r.converged, "force_norm": r.force_norm, "residual": r.residual,
           "error_bound": r.error_bound, "energy": r.energy, "iterations": r.iterations,
           "positions": r.positions, "evaluations": r.evaluations,
           "stop_reason": r.stop_reason, "timings": dict(r.timings), "options": dict(r.options),
           "log": r.log, "law": r.law, "engine": r.engine, "ftol": r.ftol}  # fmt: skip
    if per_bond:
        out["bond_forces"] = r.bond_forces
    return out


def _old_stage_network(stage) -> Network:
    """The generate stage's reader before the one layout (records.stage_network, verbatim)."""
    fields = {name: stage[name] for name in (*_NAMES, "kind", "params")}
    cell = stage.get("cell")
    optional = {name: stage[name] for name in ("angles", "bending_k", "theta0") if name in stage}
    if "images" in stage:
        optional.update(images=stage["images"], tilt=float(stage["tilt"]))
    if "held_positions" in stage:
        optional["held_positions"] = stage["held_positions"]
    return Network(**fields, cell=None if cell is None else tuple(float(c) for c in cell),
                   seed=stage.get("seed"), l_tri=float(stage.get("l_tri", 1.0)),
                   **optional)  # fmt: skip


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.asarray(a).shape == np.asarray(b).shape and np.array_equal(a, b)
    return a == b


def assert_same_network(got: Network, want: Network) -> None:
    for field in dataclasses.fields(Network):
        a, b = getattr(got, field.name), getattr(want, field.name)
        if field.name == "params":
            a, b = dict(a), dict(b)
        assert _same(a, b), field.name


NETWORKS = {
    "plain": lambda: lmpnet.make_network("I", seed=3, nx=8, ny=8),
    "bent": lambda: lmpnet.make_network("I", seed=1, nx=6, ny=6, dl=0.0).with_bending(
        1.0, "straight"
    ),
    "periodic": lambda: lmpnet.make_network("I", seed=2, nx=8, ny=8, periodic=True),
}


@pytest.fixture(params=sorted(NETWORKS))
def network(request):
    return NETWORKS[request.param]()


def _stored(tmp_path, mapping) -> dict:
    """``mapping`` written as a realization of a store and read back as a nested mapping."""
    store = Store.create(tmp_path / "run.h5", SCENE)
    store.write_realization("seed_00000", *mapping_to_record(mapping))
    return store.read_realization("seed_00000").mapping()


def test_a_network_has_one_layout(network):
    # the record's arrays and attributes are the layout's entries, nothing more, nothing less
    arrays, attrs = network_to_record(network)
    assert {**arrays, **attrs}.keys() == network_to_mapping(network).keys()
    assert_same_network(record_to_network(arrays, attrs), network)
    assert_same_network(network_from_mapping(network_to_mapping(network)), network)


def test_the_generate_stage_is_the_networks_layout():
    scene = lmpnet.scene.load_scene(SCENE_8)
    state: dict = {}
    out = scene_plan._generate(scene, lmpnet.scene.plan(scene), 0, state)  # as run_realization
    want = network_to_mapping(state["network"])
    assert set(out) - set(want) == {"n_nodes", "n_edges", "area"}  # derived, for readers
    assert set(want) <= set(out)
    assert all(_same(out[name], want[name]) for name in want)


def test_old_generate_stages_read_back(tmp_path, network):
    stored = _stored(tmp_path, {"generate": _old_generate_stage(network)})["generate"]
    assert "cell" not in stored or not isinstance(stored["cell"], np.ndarray)  # a JSON list
    assert_same_network(stage_network(stored), network)
    assert_same_network(network_from_mapping(stored), network)


def test_an_older_lmpnet_reads_the_new_generate_stage(tmp_path, network):
    stored = _stored(tmp_path, {"generate": network_to_mapping(network)})["generate"]
    assert isinstance(stored["cell"], np.ndarray) and stored["angles"].shape[1] == 3
    assert_same_network(_old_stage_network(stored), network)


@pytest.mark.parametrize("per_bond", [False, True])
def test_old_and_new_relax_stages_read_back_alike(tmp_path, network, per_bond):
    relaxed = lmpnet.relax(network, "harmonic", "reference", ftol=1e-10)
    new = relaxed_to_mapping(
        relaxed, network=False, per_bond=("bond_forces",) if per_bond else (), extras=False
    )
    for relax in (_old_relax_stage(relaxed, per_bond), new):
        stages = _stored(tmp_path / str(id(relax)), {"generate": _old_generate_stage(network),
                                                      "relax": relax})  # fmt: skip
        got = relaxed_from_mapping(stages["relax"], stage_network(stages["generate"]))
        assert np.array_equal(got.positions, relaxed.positions)
        assert (got.law, got.engine, got.ftol) == (relaxed.law, relaxed.engine, relaxed.ftol)
        assert got.energy == relaxed.energy and got.iterations == relaxed.iterations
        # the per-bond arrays left out are recomputed at the positions, as the engine does
        scale = np.abs(relaxed.bond_lengths).max()
        assert np.allclose(got.bond_lengths, relaxed.bond_lengths, rtol=0, atol=1e-12 * scale)
        assert np.allclose(got.bond_vectors, relaxed.bond_vectors, rtol=0, atol=1e-12 * scale)
        if per_bond:
            assert np.array_equal(got.bond_forces, relaxed.bond_forces)


def test_a_relaxed_record_is_the_relaxed_layout(network):
    relaxed = lmpnet.relax(network, "harmonic", "reference", ftol=1e-10)
    arrays, attrs = relaxed_to_record(relaxed)
    layout = relaxed_to_mapping(relaxed)
    assert record_to_mapping(arrays, attrs).keys() == layout.keys()
    assert set(PER_BOND) <= set(arrays) and "network/positions" in arrays
    assert isinstance(attrs["timings"], dict)  # a setting is one JSON attribute in a record


def test_a_relax_stage_without_its_law_takes_the_stores_scene(tmp_path):
    # relax stages written before they recorded law, engine and ftol: the store's scene says them
    text = SCENE_8 + '[law]\nname = "quartic"\n[engine]\nname = "reference"\nftol = 1e-9\n'
    network = lmpnet.make_network("I", seed=0, nx=8, ny=8)
    relaxed = lmpnet.relax(network, "quartic", "reference", ftol=1e-9)
    relax = _old_relax_stage(relaxed, per_bond=False)
    for name in ("law", "engine", "ftol"):
        del relax[name]
    store = Store.create(tmp_path / "run.h5", text)
    stages = {"generate": _old_generate_stage(network), "relax": relax}
    store.write_realization("seed_00000", *mapping_to_record(stages))
    with pytest.raises(KeyError, match=r"read it with lmpnet\.run\.read_realization"):
        store.read_realization("seed_00000").relaxed()  # the store does not read its scene
    got = lmpnet.run.read_realization(store, "seed_00000").relaxed()
    assert (got.law, got.engine, got.ftol) == ("quartic", "reference", 1e-9)
    assert np.array_equal(got.positions, relaxed.positions)
    scale = np.abs(relaxed.bond_forces).max()  # recomputed at the positions: round-off apart
    assert np.allclose(got.bond_forces, relaxed.bond_forces, rtol=0, atol=1e-12 * scale)
