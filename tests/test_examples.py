"""The figure scripts of examples/: each runs in --quick mode and writes what it promises."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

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
    table = text[text.index("| seed |"):].split("\n\n")[0].splitlines()[2:]
    rows = [line.split(" | ") for line in table]
    assert [row[0] for row in rows] == ["| 0", "| 1"]
    for row in rows:
        atoms, bonds = map(int, row[1].split(" / "))
        nodes, edges = map(int, row[2].split(" / "))
        dropped = int(row[4].split()[0])
        assert atoms == 405 and nodes + dropped == atoms and 0 < edges <= bonds
