"""Scenes (lmpnet.scene): the schema, injection, the plan, one realization, and the decks.

What is proven here:

- every schema error (unknown key at each level, wrong type, out of range, bad choice, bad
  combination) is a ParameterError naming the dotted key and the value, raised by load_scene
  before anything runs (LAMMPS is replaced by a function that fails the test if called);
- every string a scene can hold is a name from a fixed list: each string key of the schema is
  tried with payloads that would add a LAMMPS command;
- the plan derives its stages from the measurements (degrees only: no relaxation; no shear stage
  unless a sheared measure; tables only for a table bond style), and run_realization runs
  exactly the planned stages;
- the decks LAMMPS runs for a scene hold only the commands of the effects switched on.
"""

from __future__ import annotations

import doctest
import json
import re

import numpy as np
import pytest

import lmpnet
import lmpnet.scene
import lmpnet.scene.loading
from lmpnet.bending import PAIRS
from lmpnet.engines.lammps import engine as lammps_engine
from lmpnet.engines.lammps import library
from lmpnet.engines.lammps.deck import COMMANDS
from lmpnet.engines.lammps.engine import LINE_SEARCHES, MIN_STYLES
from lmpnet.errors import ConvergenceError, ParameterError
from lmpnet.failure import MODES, UNTIL
from lmpnet.generate import BOUNDARY_AT, CLASSES
from lmpnet.records import stage_network
from lmpnet.relaxation import STARTS
from lmpnet.run import summarize
from lmpnet.scene import (
    COLLAPSED_RULES,
    MEASURES,
    STAGES,
    build_network,
    bundled_scenes,
    load_scene,
    plan,
    run_realization,
    schema,
)
from lmpnet.shear import AVERAGES, shear_modulus
from lmpnet.springs import LAMMPS_STYLES, LAWS

SMALL = "[network]\nkind = 'I'\nnx = 8\nny = 8\n"
"""A 64-node class I network: LAMMPS relaxes it in milliseconds."""


@pytest.fixture
def no_lammps(monkeypatch):
    """LAMMPS cannot start: any attempt fails the test (not a ParameterError)."""

    def refuse(*args, **kwargs):
        raise AssertionError("LAMMPS was started")

    monkeypatch.setattr(library, "lammps_class", refuse)
    monkeypatch.setattr(lammps_engine, "lammps_class", refuse)


def scene_text(measure=("lengths",), network=SMALL, more="", **sections: str) -> str:
    """A scene: ``network`` text, ``[section]`` bodies, ``measure.quantities`` and ``more``."""
    parts = [network, *(f"[{name}]\n{body}\n" for name, body in sections.items())]
    return "\n".join(parts) + f"\n[measure]\nquantities = {json.dumps(list(measure))}\n{more}"


# -- schema errors: each names the dotted key, the value and what is allowed ---------------------

ERRORS = [
    # unknown keys, at every level
    ("[netwrk]\nkind = 'I'\n[measure]\nquantities = ['degrees']", ["unknown key 'netwrk'",
                                                                   "allowed: network, law"]),
    (scene_text(law="nmae = 'harmonic'"), ["unknown key 'law.nmae'", "allowed: name, k"]),
    (scene_text(engine="min_styl = 'cg'"), ["unknown key 'engine.min_styl'", "min_style"]),
    (scene_text(shear="gama = 0.1"), ["unknown key 'shear.gama'", "allowed: gamma, gammas"]),
    (scene_text(["failure"], failure="threshold = -1"), ["failure.threshold = -1", "> 0"]),
    (scene_text(["failure"], failure="mode = 'twist'"), ["failure.mode = 'twist'", "'stretch'"]),
    (scene_text(["failure"], failure="tresh = 2"), ["unknown key 'failure.tresh'"]),
    (scene_text(law="rest_length = 'l1'"), ["law.rest_length = 'l1'", ">= 0 or one of 'l0'"]),
    (scene_text(law="rest_length = -1"), ["law.rest_length = -1", ">= 0 or one of 'l0'"]),
    (scene_text(bending="kb = -1"), ["bending.kb = -1", ">= 0"]),
    (scene_text(bending="kb = 1\nmax_deviation = 0.2"), ["bending.max_deviation = 0.2",
                                                         "'straight' only"]),
    (scene_text(bending="kb = 1\nrest = 'straight'"), ["bending.rest = 'straight'"]),
    (scene_text(network="[network]\nnx = 8\nny = 8\nperiodic = true", bending="kb = 1"),
     ["network.periodic = true"]),
    (scene_text(["pores"], network="[network]\nnx = 8\nny = 8\nperiodic = true"),
     ["measure 'pores' with network.periodic = true"]),
    (scene_text(["failure"], network="[network]\nnx = 8\nny = 8\nperiodic = true"),
     ["measure 'failure' with network.periodic = true"]),
    (scene_text(["rigidity"], network="[network]\nnx = 8\nny = 8\nperiodic = true"),
     ["measure 'rigidity' with network.periodic = true"]),
    (scene_text(["failure"], bending="kb = 1"), ["measure 'failure' with bending.kb > 0"]),
    (scene_text(["rigidity"], bending="kb = 1"), ["measure 'rigidity' with bending.kb > 0"]),
    (SMALL + "[measure]\nquantities = ['lengths']\nranks = true",
     ["unknown key 'measure.ranks'", "allowed: quantities, rank, initial"]),
    (scene_text(network="[network]\nnxx = 8"),
     ["unknown key 'network.nxx' for class I",
      "allowed: kind, dim, seed, realizations, nx, ny, dl"]),
    (scene_text(network="[network]\nkind = 'I'\ndelete_fraction = 0.1"),
     ["unknown key 'network.delete_fraction' for class I"]),
    (scene_text(network="[network.params]\nnx = 8"), ["unknown key 'network.params'"]),
    (scene_text(engine="workdir = '/tmp'"), ["unknown key 'engine.workdir'"]),
    (scene_text(engine="per_bond = false"), ["unknown key 'engine.per_bond'"]),
    ("measure = 3\n", ["measure = 3: expected a table [measure]"]),
    (SMALL, ["measure.quantities is missing"]),
    # wrong types
    (scene_text(engine="ftol = 'small'"), ["engine.ftol = 'small': expected a finite number"]),
    (scene_text(network="[network]\nrealizations = 1.5"),
     ["network.realizations = 1.5: expected an integer >= 1"]),
    (scene_text(network="[network]\nrealizations = true"), ["network.realizations = True"]),
    (scene_text(network="[network]\nseed = '0'"), ["network.seed = '0': expected an integer"]),
    (scene_text(network=SMALL.replace("nx = 8", "nx = 8.0")),
     ["network.nx = 8.0: expected an integer"]),
    (scene_text(network=SMALL + "dl = '0.3'"), ["network.dl = '0.3': expected a finite number"]),
    (scene_text(law="k = '1'"), ["law.k = '1': expected a finite number > 0"]),
    (scene_text(engine="strict = 'yes'"), ["engine.strict = 'yes': expected true or false"]),
    (scene_text(shear="gammas = 0.1"), ["shear.gammas = 0.1: expected a list of finite numbers"]),
    (scene_text(shear="gammas = [0.1, 'a']"), ["shear.gammas[1] = 'a': expected a finite number"]),
    (SMALL + "[measure]\nquantities = 'lengths'", ["measure.quantities = 'lengths': expected a"]),
    (scene_text(engine="dmax = '0.1'"), ["engine.dmax = '0.1'", "expected a number"]),
    (scene_text(engine="maxiter = 10.5"), ["engine.maxiter = 10.5", "expected an integer"]),
    # out of range
    (scene_text(network="[network]\nrealizations = 0"),
     ["network.realizations = 0: expected an integer >= 1"]),
    (scene_text(network="[network]\nseed = -1"), ["network.seed = -1: expected an integer >= 0"]),
    (scene_text(engine="ftol = 0"), ["engine.ftol = 0: expected a finite number > 0"]),
    (scene_text(engine="ftol = nan"), ["engine.ftol = nan: expected a finite number > 0"]),
    (scene_text(law="k = 0.0"), ["law.k = 0.0: expected a finite number > 0"]),
    (scene_text(law="rest_length = -1.0"), ["law.rest_length = -1.0: expected a finite", ">= 0"]),
    (scene_text(shear="gamma = 0.0"), ["shear.gamma = 0.0: expected a finite number > 0"]),
    (scene_text(shear="gammas = [0.1, inf]"), ["shear.gammas[1] = inf"]),
    (scene_text(engine="maxiter = 0"), ["engine.maxiter = 0", "expected an integer >= 1"]),
    (scene_text(engine="dmax = -1.0"), ["engine.dmax = -1.0", "> 0"]),
    (scene_text(engine="table_points = 1"), ["engine.table_points = 1", ">= 2"]),
    (scene_text(engine="stiffness_bins = 0"), ["engine.stiffness_bins = 0", ">= 1"]),
    (scene_text(engine="name = 'reference'\nmax_iterations = -1"),
     ["engine.max_iterations = -1: expected an integer >= 0"]),
    (scene_text(network="[network]\nnx = 1"), ["network.nx = 1", "expected >= 2"]),
    (scene_text(network=SMALL + "dl = -0.1"), ["network.dl = -0.1", "expected >= 0"]),
    (scene_text(network="[network]\nkind = 'II'\nnx = 8\nny = 8\nstiffness_fraction = 1.5"),
     ["network.stiffness_fraction = 1.5", "expected <= 1"]),
    (scene_text(network="[network]\nkind = 'III'\nnx = 8\nny = 8\ndelete_fraction = 0.9"),
     ["network.delete_fraction = 0.9 asks for"]),
    (scene_text(network="[network]\nkind = 'IV'\nn_nodes = 100\nside = 10.0\nboundary_layer = 6.0"),
     ["network.boundary_layer = 6.0", "expected <= 5"]),
    # bad choices
    (scene_text(network="[network]\nkind = 'V'"),
     ["network.kind = 'V': expected one of 'I', 'II', 'III', 'IV'"]),
    (scene_text(law="name = 'cubic'"), ["law.name = 'cubic': expected one of 'harmonic'"]),
    (scene_text(law="D = 2"), ["law.D = 2: expected one of 'class', 'l0', '1'"]),
    (scene_text(engine="name = 'hoomd'"), ["engine.name = 'hoomd': expected one of 'lammps'"]),
    (scene_text(engine="min_style = 'newton'"), ["engine.min_style = 'newton'", "'cg'"]),
    (scene_text(engine="line = 'wolfe'"), ["engine.line = 'wolfe'", "'quadratic'"]),
    (scene_text(engine="bond_style = 'class2'"),
     ["engine.bond_style (for the harmonic law) = 'class2'", "'harmonic', 'table'"]),
    (scene_text(law="name = 'quartic'", engine="bond_style = 'harmonic'"),
     ["engine.bond_style (for the quartic law) = 'harmonic'", "'class2', 'table'"]),
    (scene_text(shear="average = 'mean'"), ["shear.average = 'mean': expected one of 'virial'"]),
    (scene_text(measure=["lengths", "lenghts"]), ["measure.quantities[1] = 'lenghts'", "'pores'"]),
    (scene_text(measure=["lengths", "lengths"]), ["measure.quantities = ['lengths', 'lengths']"]),
    (scene_text(measure=[]), ["measure.quantities = []: expected a non-empty list"]),
    # options of the other engine, and combinations of sections
    (scene_text(engine="name = 'reference'\nmin_style = 'cg'"),
     ["engine.min_style is an option of engine.name = 'lammps'"]),
    (scene_text(engine="max_iterations = 5"),
     ["engine.max_iterations is an option of engine.name = 'reference'"]),
    (scene_text(network="[network]\nkind = 'II'\nnx = 8\nny = 8", law="D = '1'"),
     ["law.D = '1' with network.kind = 'II'"]),
    (scene_text(measure=["stress_strain"]), ["'stress_strain' needs shear.gammas"]),
    (scene_text(measure=["figures"]), ["measure.quantities = ['figures']"]),
    (scene_text(network="[network]\nkind = 'II'\nnx = 20\nny = 20",
                engine="bond_style = 'table'"),
     ["engine.bond_style = 'table' gives", "engine.stiffness_bins"]),
    ("[network\n", ["not valid TOML"]),
]  # fmt: skip


@pytest.mark.parametrize(("text", "expected"), ERRORS)
def test_schema_errors_name_the_key_and_the_value(no_lammps, text, expected):
    with pytest.raises(ParameterError) as raised:
        load_scene(text)
    for part in expected:
        assert part in str(raised.value)


def test_docstring_examples():
    result = doctest.testmod(lmpnet.scene.loading, raise_on_error=False)
    assert result.attempted > 0 and result.failed == 0


def test_unknown_bundled_name_lists_the_bundled_scenes():
    with pytest.raises(ParameterError, match=r"not a bundled scene.*quick"):
        load_scene("no_such_scene")


# -- injection: every string of a scene is a name from a fixed list ------------------------------

PAYLOADS = ["cg\nshell rm -rf /", "harmonic; python", "I include x", "x\ninclude evil.lmp",
            "lammps & shell", "${dir}", "cg # comment"]  # fmt: skip


def _string_keys() -> list[str]:
    keys = set()
    for kind in CLASSES:
        for key, (check, _, allowed) in schema(kind).items():
            if check in ("choice", "names", "number_or") or (
                check == "lammps" and "str" in allowed
            ):
                keys.add(key)
    return sorted(keys)


STRING_KEYS = _string_keys()


def test_the_string_keys_are_those_expected():
    expected = {"network.kind", "law.name", "law.D", "engine.name", "engine.min_style",
                "engine.line", "engine.bond_style", "engine.start", "shear.average",
                "failure.mode", "failure.until", "law.k", "law.rest_length", "bending.pairs",
                "bending.rest", "network.boundary_at",
                "measure.quantities", "measure.collapsed"}  # fmt: skip
    assert set(STRING_KEYS) == expected


def _inject(key: str, payload: str) -> str:
    section, name = key.split(".")
    value = [payload] if name == "quantities" else payload
    tables = {"network": "kind = 'I'\nnx = 8\nny = 8", "measure": "quantities = ['lengths']"}
    lines = [f"{name} = {json.dumps(value)}"]
    body = [ln for ln in tables.get(section, "").splitlines() if not ln.startswith(name)]
    tables[section] = "\n".join([*body, *lines])
    return "\n".join(f"[{s}]\n{b}\n" for s, b in tables.items())


@pytest.mark.parametrize("payload", PAYLOADS)
@pytest.mark.parametrize("key", STRING_KEYS)
def test_injection_through_any_string_fails_before_anything_runs(no_lammps, key, payload):
    with pytest.raises(ParameterError) as raised:
        load_scene(_inject(key, payload))
    assert key in str(raised.value)
    assert repr(payload) in str(raised.value)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('[network]\nnx = "8\\nshell rm -rf /"\n[measure]\nquantities = ["degrees"]',
         "network.nx"),
        ('[network]\ndl = "0.3 shell ls"\n[measure]\nquantities = ["degrees"]', "network.dl"),
        ('[engine]\n"shell rm -rf /" = 1\n[measure]\nquantities = ["degrees"]',
         "engine.shell rm -rf /"),
        ('"include evil.lmp" = 1\n[measure]\nquantities = ["degrees"]', "include evil.lmp"),
        ('[engine]\nftol = "1e-10\\nshell ls"\n[measure]\nquantities = ["lengths"]',
         "engine.ftol"),
    ],
)  # fmt: skip
def test_injection_through_numbers_and_keys_fails(no_lammps, text, key):
    with pytest.raises(ParameterError, match=re.escape(key)):
        load_scene(text)


FIXED_NAMES = {*CLASSES, *LAWS, "class", "l0", "1", "lammps", "reference", *MIN_STYLES,
               *LINE_SEARCHES, *(s for styles in LAMMPS_STYLES.values() for s in styles),
               *AVERAGES, *MEASURES, *STARTS, *MODES, *UNTIL, *PAIRS,
               *BOUNDARY_AT, "initial", "straight", *COLLAPSED_RULES}  # fmt: skip


def _strings(value):
    if isinstance(value, str):
        yield value
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _strings(item)
    elif isinstance(value, dict):
        for item in value.values():
            yield from _strings(item)


@pytest.mark.parametrize("name", bundled_scenes())
def test_bundled_scenes_load_plan_and_hold_only_fixed_names(name):
    scene = load_scene(name)
    assert scene.name == name
    assert set(_strings(scene.to_dict())) <= FIXED_NAMES
    assert load_scene(scene.to_toml()) == scene
    stages = plan(scene).stages
    assert stages[0] == "generate" and set(stages) <= set(STAGES)


def test_quick_scene_is_small_and_a_file_loads_by_path(tmp_path):
    quick = load_scene("quick")
    assert tuple(quick.seeds) == (0, 1) and quick.measure.quantities == ("statistics",)
    path = tmp_path / "mine.toml"
    path.write_text(quick.source)
    assert load_scene(path) == quick and load_scene(str(path)).name == "mine"
    assert load_scene(path).source == quick.source


# -- effects and networks -----------------------------------------------------------------------


def test_law_settings_reach_the_network_and_effects_are_derived():
    text = scene_text(network="[network]\nkind = 'III'\nnx = 10\nny = 10\ndelete_fraction = 0.1",
                      law="name = 'quartic'\nk = 2.5\nrest_length = 0.1\nD = '1'")  # fmt: skip
    scene = load_scene(text)
    net = build_network(scene, 4)
    assert net.seed == 4 and net.kind == "III"
    assert np.all(net.k == 2.5) and np.all(net.rest_length == 0.1)
    assert net.stiffness_disorder.all()
    assert scene.effects == ("length_disorder", "stiffness_disorder", "edge_deletion",
                             "quartic", "rest_length")  # fmt: skip
    assert load_scene(scene_text()).effects == ("length_disorder",)


# -- the plan -----------------------------------------------------------------------------------

PLANS = [
    # measures, extra sections, stages, (relax, shear, tables, per-bond)
    (["degrees"], {}, ("generate", "degrees", "pool"), (False, False, False, False)),
    (["lengths"], {}, ("generate", "relax", "lengths", "pool", "rank"),
     (True, False, False, False)),
    (["lengths"], {"more": "rank = false"}, ("generate", "relax", "lengths", "pool"),
     (True, False, False, False)),
    (["stretches", "pores"], {}, ("generate", "relax", "stretches", "pores", "pool", "rank"),
     (True, False, False, False)),
    (["statistics"], {}, ("generate", "relax", "statistics", "statistics_table"),
     (True, False, False, False)),
    (["modulus"], {}, ("generate", "relax", "shear_modulus", "pool"), (True, True, False, True)),
    (["stress_strain"], {"shear": "gammas = [0.01, 0.02]"},
     ("generate", "relax", "stress_strain", "pool"), (True, True, False, True)),
    (["degrees", "figures"], {"law": "name = 'quartic'", "engine": "bond_style = 'table'"},
     ("generate", "degrees", "pool", "figures"), (False, False, False, False)),
    (["lengths"], {"law": "name = 'quartic'", "engine": "bond_style = 'table'"},
     ("generate", "relax", "lengths", "pool", "rank"), (True, False, True, False)),
    (["lengths"], {"engine": "bond_style = 'table'"},
     ("generate", "relax", "lengths", "pool", "rank"), (True, False, True, False)),
    (["lengths"], {"law": "name = 'quartic'"}, ("generate", "relax", "lengths", "pool", "rank"),
     (True, False, False, False)),
    (["modulus"], {"engine": "name = 'reference'"}, ("generate", "relax", "shear_modulus", "pool"),
     (True, True, False, True)),
    (["failure"], {}, ("generate", "relax", "failure", "pool"), (True, False, False, False)),
    (["rigidity"], {}, ("generate", "rigidity", "pool"), (False, False, False, False)),
]  # fmt: skip


@pytest.mark.parametrize(("measure", "extra", "stages", "flags"), PLANS)
def test_plan_derives_stages_from_measurements(no_lammps, measure, extra, stages, flags):
    p = plan(load_scene(scene_text(measure, **extra)))
    assert p.stages == stages
    assert (p.needs_relaxation, p.needs_shear, p.needs_tables, p.needs_per_bond_output) == flags
    assert p.realization_stages + p.ensemble_stages == p.stages
    assert len(p.describe().splitlines()) == len(stages)


def test_plan_passes_the_scene_engine_options_to_relax():
    scene = load_scene(scene_text(engine="ftol = 1e-9\nmin_style = 'fire'\nstrict = false"))
    options = plan(scene).relax_options
    assert options["ftol"] == 1e-9 and options["min_style"] == "fire"
    assert options["strict"] is False and "workdir" not in options
    reference = load_scene(scene_text(engine="name = 'reference'\nmax_iterations = 7"))
    assert dict(plan(reference).relax_options) == {"ftol": 1e-10, "strict": True,
                                                   "max_iterations": 7}  # fmt: skip
    warm = load_scene(scene_text(engine="start = 'harmonic'"))
    assert plan(warm).relax_options["start"] == "harmonic"
    assert "start" not in options  # the default start adds nothing
    with pytest.raises(lmpnet.ParameterError, match=r"engine\.start"):
        load_scene(scene_text(engine="start = 'exact'"))


# -- one realization ----------------------------------------------------------------------------


def test_degrees_only_runs_no_relaxation(no_lammps):
    scene = load_scene("fig1_degrees_class4")
    result = run_realization(scene, plan(scene), seed=3)
    assert result["stages_run"] == ("generate", "degrees") == plan(scene).realization_stages
    assert "relax" not in result
    net = lmpnet.make_network("IV", seed=3)
    assert np.array_equal(result["degrees"]["degrees"], net.degree)
    assert summarize(scene, None, [result])["stages_run"] == ("pool",)


def test_quick_scene_runs_exactly_the_planned_stages():
    scene = load_scene("quick")
    p = plan(scene)
    results = [run_realization(scene, p, seed) for seed in scene.seeds]
    for seed, result in zip(scene.seeds, results, strict=True):
        assert result["seed"] == seed
        assert result["stages_run"] == p.realization_stages == ("generate", "relax", "statistics")
        assert set(result) == {"seed", "stages_run", "timings", *p.realization_stages}
        assert (
            result["relax"]["converged"] and result["relax"]["options"]["bond_style"] == "harmonic"
        )
        assert "bond_forces" not in result["relax"]  # no measure needs them
        assert result["statistics"]["n_edges"] == 8485
        assert 0 < result["statistics"]["mean_relaxed_over_initial"] < 1
    assert not np.array_equal(results[0]["relax"]["positions"], results[1]["relax"]["positions"])
    summary = summarize(scene, p, results)
    assert summary["stages_run"] == ("statistics_table",)
    assert summary["statistics_table"]["row"]["n_realizations"] == 2
    assert "| I (quick) | 8485 ± 0 |" in summary["statistics_table"]["table"]


def test_modulus_scene_matches_the_library_and_keeps_bond_forces():
    text = scene_text(["modulus", "lengths"], engine="name = 'reference'", shear="gamma = 0.01")
    scene = load_scene(text)
    result = run_realization(scene, None, seed=2)
    assert result["stages_run"] == ("generate", "relax", "shear_modulus", "lengths")
    direct = shear_modulus(build_network(scene, 2), "harmonic", "reference", gamma=0.01)
    assert result["shear_modulus"]["mu"] == pytest.approx(direct.mu, rel=1e-12)
    assert result["relax"]["bond_forces"].shape == (result["generate"]["n_edges"],)
    assert all(s["converged"] for s in result["shear_modulus"]["sheared"])
    summary = summarize(scene, None, [result, run_realization(scene, None, seed=3)])
    assert summary["stages_run"] == ("pool", "rank")
    assert summary["pool"]["modulus"]["mu"].shape == (2,)
    assert summary["pool"]["lengths"]["relaxed"].shape == (2 * result["generate"]["n_edges"],)


def test_stress_strain_and_initial_samples():
    text = scene_text(["stress_strain", "pores", "lengths", "stretches"],
                      law="name = 'quartic'", engine="name = 'reference'",
                      shear="gammas = [0.02, 0.05]", more="initial = true")  # fmt: skip
    scene = load_scene(text)
    result = run_realization(scene, None, seed=1)
    assert result["stages_run"] == ("generate", "relax", "stress_strain", "lengths",
                                    "stretches", "pores")  # fmt: skip
    curve = result["stress_strain"]
    assert curve["stresses"].shape == (2, 2, 2) and curve["converged"].all()
    pooled = summarize(scene, None, [result])["pool"]
    assert pooled["stress_strain"]["shear_stress"].shape == (1, 2)
    assert pooled["lengths"]["initial"].shape == result["lengths"]["initial"].shape
    assert curve["shear_stress"][1] > curve["shear_stress"][0] > 0
    assert set(result["lengths"]) == {"relaxed", "initial"} == set(result["pores"])
    assert set(result["stretches"]) == {"relaxed"}


def test_a_realization_that_does_not_converge_names_seed_and_stage():
    # Class II: class I held at its lattice sites starts at its minimum (nothing to iterate).
    text = scene_text(network=SMALL.replace("kind = 'I'", "kind = 'II'"), law="name = 'quartic'",
                      engine="name = 'reference'\nmax_iterations = 0")  # fmt: skip
    with pytest.raises(ConvergenceError, match="seed 5, stage relax"):
        run_realization(load_scene(text), None, seed=5)


# -- the decks of a scene: only the commands of the effects switched on --------------------------

ALLOWED = COMMANDS
SHEAR_COMMANDS = ("displace_atoms", "change_box", "deform", "velocity", "fix move")


def _commands(deck: str) -> list[str]:
    """The deck's command lines, comments and blank lines removed."""
    return [
        ln.strip() for ln in deck.splitlines() if ln.strip() and not ln.lstrip().startswith("#")
    ]


def _shape(command: str) -> str:
    return re.sub(r"(?<![\w.])-?\d[\d.]*(e[-+]?\d+)?(?![\w.])", "NUMBER", command)


def _deck(tmp_path, scene, **relax_kwargs) -> str:
    p = plan(scene)
    net = build_network(scene, scene.network.seed)
    lmpnet.relax(net, scene.law.name, scene.engine.name, workdir=tmp_path, **relax_kwargs,
                 **p.relax_options)  # fmt: skip
    return (tmp_path / "relax.lmp").read_text()


DECKS = [
    # law, engine section, the bond_style line, tables
    ("harmonic", "", "bond_style harmonic", False),
    ("quartic", "", "bond_style class2", False),
    ("quartic", "bond_style = 'table'\ntable_points = 500", "bond_style table spline 500", True),
    ("harmonic", "bond_style = 'table'", "bond_style table spline 2000", True),
]  # fmt: skip


@pytest.mark.parametrize(("law", "engine", "style_line", "tables"), DECKS)
def test_relax_deck_has_only_the_commands_of_the_effects(tmp_path, law, engine, style_line, tables):
    scene = load_scene(scene_text(law=f"name = '{law}'", engine=engine))
    assert plan(scene).needs_tables is tables
    commands = _commands(_deck(tmp_path, scene))
    assert {c.split()[0] for c in commands} <= ALLOWED
    assert style_line in [" ".join(c.split()) for c in commands]
    table_lines = [c for c in commands if "table" in c]
    coefficients = [c for c in commands if c.startswith("bond_coeff")]
    if tables:
        assert coefficients and all("springs.table" in c for c in coefficients)
        assert (tmp_path / "springs.table").exists()
    else:
        assert not table_lines and not coefficients  # coefficients live in the data file
        assert not (tmp_path / "springs.table").exists()
    assert not any(c.startswith(SHEAR_COMMANDS) for c in commands)
    assert not any(c.startswith("timestep") for c in commands)  # cg: no dynamics
    assert all(c.split()[1] == "0" for c in commands if c.startswith("run"))


def test_sheared_deck_has_the_same_commands_as_the_relax_deck(tmp_path):
    # Shear moves the atoms in the data file; the deck has no shear command at all.
    scene = load_scene(scene_text(["modulus"], law="name = 'quartic'"))
    assert plan(scene).needs_shear and plan(scene).needs_per_bond_output
    relaxed = _commands(_deck(tmp_path / "relax", scene))
    sheared = _commands(_deck(tmp_path / "shear", scene, gamma=1e-3))
    # Only numbers may differ (the ghost cutoff follows the longest start bond).
    assert [_shape(c) for c in sheared] == [_shape(c) for c in relaxed]
    assert any("bond/local" in c for c in sheared)  # the stress reads the per-bond forces


def test_relax_deck_has_no_per_bond_output_unless_a_measure_needs_it(tmp_path):
    scene = load_scene(scene_text(["lengths", "pores"]))
    p = plan(scene)
    assert not p.needs_per_bond_output
    assert p.relax_options.get("per_bond") is False  # the engine accepts it: scene passes it
    commands = _commands(_deck(tmp_path, scene))
    assert not any("bond/local" in c or "property/local" in c for c in commands)
    assert not any(c.startswith("write_dump") and " local " in c for c in commands)
    assert not (tmp_path / "relax.bonds").exists()


def test_failure_is_an_effect_only_when_measured_and_matches_the_library():
    """Off: no [failure] in the scene's TOML, no effect, no stage. On: the stage's arrays are
    load_to_failure's, and the pool pads the curves to the longest."""
    off = load_scene(scene_text(["lengths"], failure="threshold = 2.0"))
    assert "failure" not in off.effects and "failure" not in off.to_dict()
    assert "failure" not in plan(off).stages
    text = scene_text(["failure"], engine="name = 'reference'",
                      failure="threshold = 2.2\nstep = 0.05\nmax_strain = 3.0",
                      more="")  # fmt: skip
    scene = load_scene(text)
    assert "failure" in scene.effects and load_scene(scene.to_toml()) == scene
    results = [run_realization(scene, None, seed) for seed in (0, 1)]
    from lmpnet.failure import load_to_failure

    direct = load_to_failure(lmpnet.relax(build_network(scene, 1), engine="reference"), 2.2,
                             step=0.05, max_strain=3.0)  # fmt: skip
    np.testing.assert_array_equal(results[1]["failure"]["broken"], direct.broken)
    np.testing.assert_array_equal(results[1]["failure"]["curve"], direct.curve)
    assert results[1]["failure"]["rigidity_lost_at"] == direct.rigidity_lost_at
    pooled = summarize(scene, None, results)["pool"]["failure"]
    longest = max(len(r["failure"]["strains"]) for r in results)
    assert pooled["curve"].shape == (2, longest)
    assert np.isnan(pooled["curve"]).sum() == 2 * longest - sum(
        len(r["failure"]["curve"]) for r in results
    )
    assert pooled["n_broken"].tolist() == [len(r["failure"]["broken"]) for r in results]


# Newton stalls on the floppy modes of springs at rest (lmpnet.rigidity's notes); the verdict
# rests on the rigidity report, not on the modulus's digits.
@pytest.mark.filterwarnings("ignore:relaxation did not converge")
def test_springs_at_rest_rigidity_measure_and_the_modulus_verdict():
    """rest_length = 'l0' puts every spring at rest; the rigidity stage is rigidity()'s record
    on the initial network; the modulus of a floppy network says so, in the summary too."""
    from lmpnet.rigidity import rigidity

    network = ("[network]\nkind = 'III'\nnx = 14\nny = 14\ndelete_fraction = 0.36\n"
               "boundary_at = 'perturbed'")
    engine = "name = 'reference'\nstrict = false\nmax_iterations = 200"
    text = scene_text(["rigidity", "modulus"], network=network, law="rest_length = 'l0'",
                      engine=engine)  # fmt: skip
    scene = load_scene(text)
    assert {"rigidity", "rest_length"} <= set(scene.effects) and load_scene(
        scene.to_toml()
    ) == scene
    assert plan(scene).stages == ("generate", "relax", "shear_modulus", "rigidity", "pool")
    net = build_network(scene, 0)
    np.testing.assert_array_equal(net.rest_length, net.l0)
    result = run_realization(scene, None, 0)
    expected = rigidity(net).record()
    assert {k: v for k, v in result["rigidity"].items() if k != "summary"} == pytest.approx(
        {k: v for k, v in expected.items() if k != "summary"}, nan_ok=True
    )
    assert not result["rigidity"]["rigid"] and result["shear_modulus"]["verdict"] == "floppy"
    assert "no rigid cluster" in result["shear_modulus"]["verdict_reason"]
    pooled = summarize(scene, None, [result])["pool"]
    assert pooled["modulus"]["floppy"].tolist() == [True]
    assert pooled["rigidity"]["floppy_modes"].tolist() == [expected["floppy_modes"]]


def test_bending_is_an_effect_only_with_a_stiffness_and_reaches_the_network():
    off = load_scene(scene_text(["lengths"]))
    assert "bending" not in off.effects and "bending" not in off.to_dict()
    assert build_network(off, 0).n_angles == 0
    fibres = load_scene(scene_text(["modulus"], bending="kb = 0.1\npairs = 'straight'\n"
                                   "max_deviation = 0.3\nrest = 'straight'",
                                   engine="name = 'reference'"))  # fmt: skip
    assert "bending" in fibres.effects and load_scene(fibres.to_toml()) == fibres
    net = build_network(fibres, 0)
    expected = lmpnet.make_network("I", seed=0, nx=8, ny=8).with_bending(0.1, "straight", 0.3,
                                                                   theta0=np.pi)  # fmt: skip
    np.testing.assert_array_equal(net.angles, expected.angles)
    assert np.all(net.theta0 == np.pi) and np.all(net.bending_k == 0.1)
    stored = stage_network(run_realization(fibres, None, 0)["generate"])  # as a store keeps it
    np.testing.assert_array_equal(stored.angles, net.angles)
    np.testing.assert_array_equal(stored.theta0, net.theta0)
    stiff = run_realization(fibres, None, 0)["shear_modulus"]["mu"]
    plain = run_realization(load_scene(scene_text(["modulus"], engine="name = 'reference'")),
                            None, 0)["shear_modulus"]["mu"]  # fmt: skip
    assert stiff > plain
