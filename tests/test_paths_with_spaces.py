"""Folders whose names have spaces, on every path LAMMPS is given (issue 16, reliability).

LAMMPS splits a command into words after it substitutes ``${dir}``: unquoted, a data file in
``wd with space/`` was read as ``read_data wd`` with keywords ``with`` ... ("Unknown read_data
keyword"). Every path in the templates is quoted (``"${dir}/network.data"``: LAMMPS still
substitutes inside double quotes), and the ``lmp -var dir DIR`` line ``lmpnet deck`` prints is
shell-quoted. Tested with real runs: the Python module (a ``workdir``, a ``TMPDIR``), and the
wheel's ``lmp`` binary on the printed line.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import lmpnet
from lmpnet.cli import main
from lmpnet.engines.lammps.output import read_atoms


@pytest.fixture(scope="module")
def small():
    return lmpnet.make_network("III", seed=2, nx=10, ny=10)


@pytest.mark.parametrize(("law", "options"), [("harmonic", {}), ("quartic", {}),
                                              ("quartic", {"bond_style": "table"})])  # fmt: skip
def test_a_workdir_with_spaces(small, tmp_path, law, options):
    folder = tmp_path / "wd with space" / "and more"
    result = lmpnet.relax(small, law, workdir=folder, **options)
    assert result.converged
    for name in ("network.data", "relax.lmp", "relax.atoms", "relax.bonds", "log.lammps"):
        assert (folder / name).is_file(), name
    plain = lmpnet.relax(small, law, **options)
    np.testing.assert_array_equal(result.positions, plain.positions)  # same run, same bits


def test_a_tmpdir_with_spaces(small, tmp_path, monkeypatch):
    spaced = tmp_path / "t mp"
    spaced.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(spaced))  # what TMPDIR="$PWD/t mp" sets
    result = lmpnet.relax(small, "quartic")
    assert result.converged
    assert list(spaced.iterdir()) == []  # the temporary folder was used and removed


def test_the_printed_lmp_line_runs_for_a_folder_with_spaces(small, tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text("[network]\nkind = 'III'\nnx = 10\nny = 10\nseed = 2\n"
                     "[law]\nname = 'quartic'\n[measure]\nquantities = ['lengths']\n")  # fmt: skip
    out = tmp_path / "my decks"
    assert main(["deck", str(scene), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    (line,) = [s for s in printed.splitlines() if s.startswith("or from anywhere: ")]
    command = line.removeprefix("or from anywhere: ")
    assert re.fullmatch(r"lmp -var dir '.*my decks/seed_00002' -in '.*relax.lmp'", command)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    env.pop("LD_LIBRARY_PATH", None)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    done = subprocess.run(["bash", "-c", command + " -log none -screen none"], cwd=elsewhere,
                          env=env, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    x = read_atoms(out / "seed_00002" / "relax.atoms", small.n_nodes)["positions"]
    reference = lmpnet.relax(small, "quartic", "reference")
    assert np.abs(x - reference.positions).max() < 1e-8


def test_a_folder_with_a_double_quote_is_refused(small, tmp_path):
    with pytest.raises(lmpnet.ParameterError, match="double quote"):
        lmpnet.relax(small, workdir=tmp_path / 'say "cheese"')


def test_lmpnet_run_with_a_tmpdir_with_spaces(tmp_path):
    # The case: TMPDIR="$PWD/t mp" lmpnet run ... failed every realization.
    spaced = tmp_path / "t mp"
    spaced.mkdir()
    scene = tmp_path / "s.toml"
    scene.write_text("[network]\nkind = 'III'\nnx = 10\nny = 10\nrealizations = 2\n"
                     "[measure]\nquantities = ['lengths']\n")  # fmt: skip
    env = dict(os.environ, TMPDIR=str(spaced))
    env.pop("LD_LIBRARY_PATH", None)
    done = subprocess.run([str(Path(sys.executable).parent / "lmpnet"), "run", str(scene),
                           "--out", str(tmp_path / "r.h5"), "-p", "1", "--no-progress"],
                          env=env, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "failed    0" in done.stdout
    assert list(spaced.iterdir()) == []
