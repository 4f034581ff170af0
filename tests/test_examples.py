"""The figure scripts of examples/: each runs in --quick mode and writes what it promises."""

from __future__ import annotations

import importlib.resources
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# script -> the suffixes of the files it writes (name = script name)
SCRIPTS = {
    "fig1_initial_networks": (".png",),
    "fig2_relaxed_networks": (".png",),
    "fig3_length_histograms": (".png",),
    "fig4_qq_lengths": (".png", ".md", ".json"),
    "fig5_laws_per_class": (".png", ".md", ".json"),
    "fig6_shear_modulus": (".png", ".md"),
    "failure_shear": (".png", ".md"),
    "periodic_vs_fixed": (".png", ".md"),
    "fig7_pore_sizes": (".png",),
    "fig8_pore_qq": (".png", ".md", ".json"),
    "appendix_stretch_qq": (".png", ".md", ".json"),
    "appendix_degrees": (".png", ".md", ".json"),
    "appendix_linear_vs_nonlinear": (".png", ".md", ".json"),
    "appendix_class4_laws": (".png", ".md", ".json"),
    "appendix_table": (".md",),
    "rigidity_threshold": (".png", ".md"),
    "bending_stiffness": (".png", ".md"),
    "three_d_classes": (".png", ".md"),
    "own_network_lammps": (".png", ".md", ".json"),
    "own_network_networkx": (".png", ".md", ".json"),
    "reproduction": (),
}
FILES = {"reproduction": ("REPRODUCTION.md", "reproduction.json")}
"""Scripts whose files are not named after them."""


def load(name: str, monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))  # the scripts import _common from their folder
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_script_is_tested():
    found = {p.stem for p in EXAMPLES.glob("*.py") if not p.stem.startswith("_")}
    assert found == set(SCRIPTS)


@pytest.mark.parametrize("name", SCRIPTS)
def test_quick_run_writes_its_files(name, tmp_path, monkeypatch, capsys):
    load(name, monkeypatch).main(["--quick", "--out", str(tmp_path), "--processes", "1"])
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == sorted(FILES.get(name, [name + suffix for suffix in SCRIPTS[name]]))
    if ".png" in SCRIPTS[name]:
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = capsys.readouterr().out
    assert "run time" in out and "2 realizations, quick mode" in out
    if ".json" in SCRIPTS[name]:
        record = json.loads((tmp_path / f"{name}.json").read_text())
        assert record["quick"] and record["realizations"] == 2 and record["engine"] == "lammps"
        for ranking in record["rankings"].values():
            if "unranked" in ranking:  # a constant sample (class I's lengths: the lattice)
                assert "is constant" in ranking["unranked"]
                continue
            fits = ranking["fits"]
            assert ranking["best"] == fits[0]["law"]
            assert {"qq_r", "ks_D", "ad_A2", "ad_critical_5pct"} <= set(fits[0])
        text = (tmp_path / f"{name}.md").read_text()
        assert "| rank | law |" in text and "2 realization(s)" in text


def test_table_has_a_row_per_class_and_law(tmp_path, monkeypatch, capsys):
    load("appendix_table", monkeypatch).main(
        ["--quick", "--out", str(tmp_path), "--processes", "1"]
    )
    text = (tmp_path / "appendix_table.md").read_text()
    assert text.count("| I |") == 2 and text.count("| IV |") == 2
    assert "| II (100 %) |" in text and "| III (25 %) |" in text
    assert "## linear springs (harmonic)" in text and "## nonlinear springs (quartic)" in text
    assert "relaxed / initial mean length" in capsys.readouterr().out


def test_a_script_runs_as_a_program(tmp_path):
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "fig1_initial_networks.py"), "--quick", "--out",
         str(tmp_path), "--realizations", "1"],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "fig1_initial_networks.png").exists()
    assert "run time" in done.stdout


def test_bad_realizations_is_refused(tmp_path, monkeypatch):
    with pytest.raises(SystemExit, match="expected >= 1"):
        load("fig3_length_histograms", monkeypatch).main(["--realizations", "0", "--out",
                                                          str(tmp_path)])  # fmt: skip


@pytest.mark.slow
def test_quick_run_in_worker_processes(tmp_path):
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "fig5_laws_per_class.py"), "--quick", "--out",
         str(tmp_path), "--processes", "2"],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    record = json.loads((tmp_path / "fig5_laws_per_class.json").read_text())
    assert set(record["rankings"]) >= {"I", "II (100 %)", "III (25 %)", "IV"}


def test_own_network_lammps_reads_every_bond_lammps_made(tmp_path, monkeypatch):
    """Each row: the atoms and bonds LAMMPS reports, then what lmpnet kept of them (every atom
    and bond joined to a held atom), the engines within their bounds (the script asserts it)."""
    module = load("own_network_lammps", monkeypatch)
    module.main(["--quick", "--out", str(tmp_path), "--processes", "1"])
    text = (tmp_path / "own_network_lammps.md").read_text()
    table = text[text.index("| seed |") :].split("\n\n")[0].splitlines()[2:]
    rows = [line.split(" | ") for line in table]
    assert [row[0] for row in rows] == ["| 0", "| 1"]
    for row in rows:
        atoms, bonds = map(int, row[1].split(" / "))
        nodes, edges = map(int, row[2].split(" / "))
        dropped = int(row[4].split()[0])
        assert atoms == 405 and nodes + dropped == atoms and 0 < edges <= bonds


# -- every paper figure is defined once: by its bundled scene, which the script runs -------------

FIGURE_SCENES = {
    "fig1_initial_networks": ("fig1_degrees_class4",),
    "fig2_relaxed_networks": ("fig2_stretches_class4",),
    "fig3_length_histograms": ("fig3_lengths",),
    "fig4_qq_lengths": ("fig4a_qq_lengths_class2", "fig4b_qq_lengths_class3"),
    "fig5_laws_per_class": ("fig5_laws_class3",),
    "fig6_shear_modulus": ("fig6_modulus_class2", "fig6b_modulus_class3"),
    "fig7_pore_sizes": ("fig7_pores_class3",),
    "fig8_pore_qq": ("fig8_pore_qq_class4",),
    "appendix_table": ("table_statistics",),
}
"""Each paper figure script -> the bundled scene(s) that define its study."""

OWN_STUDY = {
    *("relax_ensemble", "modulus_sweep", "make_network", "relax", "shear_modulus", "stress_strain"),
    *("_common.ensemble", "_common.network", "_common.params"),
}
"""What a figure script would import or call to build its study itself: lmpnet's functions, or
the helpers of _common for the scripts without a bundled scene."""


def _names(path: Path) -> set[str]:
    """The names a script imports and the ``_common.<name>`` it uses."""
    import ast

    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.alias):
            names.add(node.name.rpartition(".")[2])
        elif isinstance(node, ast.Attribute) and getattr(node.value, "id", None) == "_common":
            names.add(f"_common.{node.attr}")
    return names


def _constants(path: Path) -> tuple[str, ...]:
    """The scene names a script declares in its ``SCENE`` or ``SCENES`` constant."""
    import ast

    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Assign) and node.targets[0].id in ("SCENE", "SCENES"):
            value = ast.literal_eval(node.value)
            return (value,) if isinstance(value, str) else tuple(value)
    return ()


@pytest.mark.parametrize("name", FIGURE_SCENES)
def test_a_figure_script_runs_its_bundled_scene_and_builds_no_study_of_its_own(name):
    from lmpnet.scene import bundled_scenes

    path = EXAMPLES / f"{name}.py"
    assert _constants(path) == FIGURE_SCENES[name]
    assert set(FIGURE_SCENES[name]) <= set(bundled_scenes())
    used = _names(path)
    assert "_common.study" in used
    assert not used & OWN_STUDY, f"{name} builds its study itself: {sorted(used & OWN_STUDY)}"


def test_every_bundled_figure_scene_is_drawn_by_its_script():
    from lmpnet.scene import bundled_scenes, describe_bundled

    drawn = {scene for scenes in FIGURE_SCENES.values() for scene in scenes}
    paper = {n for n in bundled_scenes() if n.startswith("fig") or n == "table_statistics"}
    assert paper == drawn
    for script, scenes in FIGURE_SCENES.items():  # the header says which script draws it
        for scene in scenes:
            text = importlib.resources.files("lmpnet.scenes").joinpath(f"{scene}.toml")
            assert f"examples/{script}.py" in text.read_text(), scene
            assert describe_bundled(scene)


def test_a_scripts_numbers_are_the_scenes_realization(tmp_path, monkeypatch):
    """fig5 at one seed: its pooled lengths and their ranking are those of run_realization of
    the bundled scene's class-III point, at the quick size, for that seed; and the relaxed state
    a script draws is the network of ``generate`` at the positions of ``relax``."""
    import tomllib

    from lmpnet.analysis import bond_lengths, rank
    from lmpnet.scene import Scene, build_network, load_scene, run_realization

    module = load("fig5_laws_per_class", monkeypatch)
    options = ["--quick", "--realizations", "1", "--seed", "3", "--processes", "1"]
    module.main([*options, "--out", str(tmp_path)])
    record = json.loads((tmp_path / "fig5_laws_per_class.json").read_text())
    (point,) = [p for p in load_scene("fig5_laws_class3").points if p.scene.network.kind == "III"]
    data = tomllib.loads(point.scene.to_toml())
    data["network"].update(nx=20, ny=22, seed=3, realizations=1)
    scene = Scene.from_dict(data)
    result = run_realization(scene, None, 3)
    sample = result["lengths"]["relaxed"]
    expected = rank(sample)
    got = record["rankings"]["III (25 %)"]
    assert record["seeds"] == [3] and got["n"] == sample.size == expected.n
    assert [f["law"] for f in got["fits"]] == list(expected.laws)
    assert [f["params"] for f in got["fits"]] == [dict(f.params) for f in expected.fits]
    assert [f["ad_A2"] for f in got["fits"]] == [f.ad_statistic for f in expected.fits]

    common = sys.modules["_common"]
    relaxed = common.relaxed_state(result)
    network = build_network(scene, 3)
    assert np.array_equal(relaxed.network.edges, network.edges)
    assert np.array_equal(relaxed.positions, result["relax"]["positions"])
    # lengths recomputed from the positions: round-off of a norm of O(1) vectors
    assert np.allclose(bond_lengths(relaxed), sample, rtol=0, atol=1e-12)
