"""The ``lmpnet`` commands of a scene: scenes, run, deck (run with lmp and mpiexec), plot, --help.

What is proven here:

- ``lmpnet scenes`` lists every bundled scene with its description, and prints one that loads
  back as the same scene;
- ``lmpnet run quick`` fills a store and reports what it computed; a bad scene is a usage
  error (exit 2) that names what is allowed;
- ``lmpnet deck quick`` writes decks that the standalone ``lmp -in relax.lmp`` runs in their
  folder, writing dumps that :func:`lmpnet.analysis.read_lammps` reads: on one rank the very
  positions of the store, bit for bit; under ``mpiexec -n 2`` a converged state within the
  solvers' error bounds of them;
- ``lmpnet plot`` draws PNG files from the store;
- every subcommand's ``--help`` exits 0 and mentions each of its options.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess

import numpy as np
import pytest

from lmpnet.analysis import read_lammps
from lmpnet.cli import build_parser, main
from lmpnet.engines.lammps import library
from lmpnet.records import stage_network
from lmpnet.run import read_results
from lmpnet.scene import bundled_scenes, describe_bundled, load_scene
from lmpnet.springs import Springs
from lmpnet.store import Store


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def _lmp(command: list[str], cwd) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{command}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """``lmpnet run quick --out quick.h5 --processes 1``: ``(store path, stdout)``."""
    out = tmp_path_factory.mktemp("cli") / "quick.h5"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        status = main(["run", "quick", "--out", str(out), "--processes", "1", "--no-progress"])
    assert status == 0, stdout.getvalue()
    return out, stdout.getvalue()


@pytest.fixture(scope="module")
def decks(tmp_path_factory):
    folder = tmp_path_factory.mktemp("decks")
    assert main(["deck", "quick", "-o", str(folder)]) == 0
    return folder


def test_scenes_lists_every_bundled_scene(capsys):
    assert main(["scenes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(bundled_scenes())
    for line, name in zip(lines, bundled_scenes(), strict=True):
        assert line.endswith(describe_bundled(name)) and describe_bundled(name)
    assert any(line.startswith("quick ") and "Quick start" in line for line in lines)


def test_scenes_prints_a_scene_that_loads_back(capsys):
    assert main(["scenes", "quick"]) == 0
    text = capsys.readouterr().out
    assert load_scene(text) == load_scene("quick")
    assert "1. generate (realization)" in text and "statistics_table (ensemble)" in text


def test_run_fills_the_store_and_reports(quick):
    path, out = quick
    store = Store(path)
    assert store.done() == {"seed_00000", "seed_00001"} and path.exists()
    assert "computed  2: seed_00000 seed_00001" in out
    assert "| I (quick) | 8485 ± 0 |" in out and f"lmpnet plot {path}" in out


def test_run_again_computes_nothing(quick, capsys):
    path, _ = quick
    assert main(["run", "quick", "--out", str(path), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "computed  0: -" in out and "skipped   2 (already in the store)" in out


def test_a_bad_scene_is_a_usage_error(tmp_path, capsys):
    assert main(["run", "no_such_scene", "--out", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err
    assert "lmpnet run: error: scene 'no_such_scene' is not a bundled scene" in err
    assert "quick" in err
    bad = tmp_path / "bad.toml"
    bad.write_text("[network]\nkind = 'V'\n[measure]\nquantities = ['lengths']\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "x.h5")]) == 2
    assert "network.kind = 'V'" in capsys.readouterr().err
    assert not (tmp_path / "x.h5.d").exists()  # nothing ran, no store


def test_deck_writes_one_folder_per_seed(decks, tmp_path, capsys):
    assert sorted(p.name for p in decks.iterdir()) == ["PROTOCOL.txt", "scene.toml", "seed_00000",
                                                       "seed_00001"]
    for name in ("seed_00000", "seed_00001"):
        assert {p.name for p in (decks / name).iterdir()} == {"network.data", "relax.lmp"}
    assert load_scene(decks / "scene.toml") == load_scene("quick")
    assert main(["deck", "quick", "-o", str(tmp_path), "--seed", "1"]) == 0
    out = capsys.readouterr().out
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["PROTOCOL.txt", "scene.toml", "seed_00001"]
    assert "lmp -in relax.lmp" in out and "mpiexec -n 2 lmp -in relax.lmp" in out


def test_a_deck_runs_with_lmp_and_gives_the_stored_bits(quick, decks):
    folder = decks / "seed_00000"
    _lmp([*library.lmp_command(), "-in", "relax.lmp"], cwd=folder)
    network, x = read_lammps(folder / "network.data", folder / "relax.atoms")
    (result, _) = read_results(Store(quick[0]))
    stored = stage_network(result["generate"])
    np.testing.assert_array_equal(network.edges, stored.edges)
    np.testing.assert_array_equal(network.boundary, stored.boundary)
    assert x.tobytes() == result["relax"]["positions"].tobytes()  # lmp reproduces the run
    assert (folder / "relax.bonds").exists() and (folder / "log.lammps").exists()


@pytest.mark.mpi
def test_a_deck_runs_under_mpiexec(quick, decks):
    folder = decks / "seed_00001"
    command = [*library.mpiexec_command(2), *library.lmp_command(), "-in", "relax.lmp"]
    _lmp(command, cwd=folder)
    assert "2 by 1 by 1 MPI processor grid" in (folder / "log.lammps").read_text()
    _, x = read_lammps(folder / "network.data", folder / "relax.atoms")
    result = read_results(Store(quick[0]))[1]
    network = stage_network(result["generate"])
    springs = Springs.of(network, "harmonic")
    force_norm = float(np.linalg.norm(springs.forces(x)[network.interior]))
    assert force_norm <= load_scene("quick").engine.ftol  # converged under MPI too
    bound = result["relax"]["error_bound"] + force_norm / springs.convexity(network.interior)
    assert np.linalg.norm(x - result["relax"]["positions"]) <= bound


def test_plot_draws_the_figures_of_the_store(quick, tmp_path, capsys):
    path, _ = quick
    assert main(["plot", str(path), "-o", str(tmp_path / "figures")]) == 0
    printed = capsys.readouterr().out.split()
    # quick measures statistics only: its mean length and degree as distributions (issue 16:
    # nothing the scene did not measure, so no stretches.png and no qq_lengths.png).
    names = {"network.png", "lengths.png", "degrees.png"}
    assert {os.path.basename(p) for p in printed} == names
    for name in names:
        data = (tmp_path / "figures" / name).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000, name


def test_plot_of_a_missing_store_is_an_error(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "none.h5")]) == 2
    assert "no store at" in capsys.readouterr().err


@pytest.mark.parametrize("command", sorted(_subparsers()))
def test_help_of_every_command_mentions_its_options(command, capsys):
    with pytest.raises(SystemExit) as stop:
        main([command, "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    sub = _subparsers()[command]
    for action in sub._actions:
        for option in action.option_strings:
            assert option in out, (command, option)
        if not action.option_strings:
            assert action.metavar in out, (command, action.metavar)
    assert out.startswith(f"usage: lmpnet {command}")
    if command != "info":
        assert "examples:" in out
