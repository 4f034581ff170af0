"""Figures of what was measured, and only that (issue 16).

``lmpnet plot`` of a modulus-only store drew lengths, stretches, QQ fits and degrees it never
measured; ``[measure] figures`` wrote no PNG although the plan said "drawn and saved by the
runner". Now the scene's measurements decide (``lmpnet.run.FIGURES``), and ``run_scene`` draws
them for a scene that asks for ``figures``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from lmpnet.cli import main
from lmpnet.run import FIGURES, draw_figures, run_scene
from lmpnet.scene import MEASURES, load_scene


def _scene(quantities: str, law: str = "harmonic") -> str:
    return (f"[network]\nkind = 'III'\nnx = 10\nny = 10\nrealizations = 2\n[law]\nname = "
            f"'{law}'\n[shear]\ngammas = [0.01, 0.02]\n[measure]\nquantities = {quantities}\n")


def _png(path: Path) -> bool:
    return path.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


@pytest.mark.parametrize(("quantities", "expected"), [
    ("['modulus']", {"network.png", "modulus.png"}),
    ("['stretches', 'stress_strain']", {"network.png", "stretches.png", "stress_strain.png"}),
    ("['pores', 'lengths']", {"network.png", "pores.png", "qq_pores.png", "lengths.png",
                              "qq_lengths.png"}),
    ("['rigidity']", {"network.png"}),
])  # fmt: skip
def test_plot_draws_only_what_was_measured(tmp_path, capsys, quantities, expected):
    store = tmp_path / "r.h5"
    run_scene(load_scene(_scene(quantities)), store, processes=1, progress=False)
    assert main(["plot", str(store), "-o", str(tmp_path / "png")]) == 0
    written = {Path(line).name for line in capsys.readouterr().out.split()}
    assert written == expected
    assert {p.name for p in (tmp_path / "png").iterdir()} == expected
    assert all(_png(tmp_path / "png" / name) for name in expected)


def test_measure_figures_writes_the_promised_pngs(tmp_path):
    store = tmp_path / "deg.h5"
    report = run_scene(load_scene(_scene("['degrees', 'figures']")), store, processes=1,
                       progress=False)  # fmt: skip
    folder = tmp_path / "deg_figures"
    assert report.ok and {p.name for p in report.figures} == {"network.png", "degrees.png"}
    assert all(p.parent == folder and _png(p) for p in report.figures)
    assert f"figures   2 PNG(s) in {folder}" in report.text()
    elsewhere = tmp_path / "else"
    report = run_scene(load_scene(_scene("['degrees', 'figures']")), store, processes=1,
                       progress=False, figures_folder=elsewhere)  # fmt: skip
    assert {p.parent for p in report.figures} == {elsewhere}
    assert set(draw_figures(store, tmp_path / "again")) == {tmp_path / "again" / p.name
                                                             for p in report.figures}


def test_every_measurement_is_either_drawn_or_said_to_have_no_figure():
    assert set(FIGURES) <= set(MEASURES)
    assert set(MEASURES) - set(FIGURES) == {"rigidity", "figures"}
