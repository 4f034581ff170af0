"""The ``lmpnet`` command: in-process through ``lmpnet.cli.main`` and as the installed script.

The script runs with ``LD_LIBRARY_PATH`` removed from its environment: ``import lmpnet``
preloads the wheel's MPI library itself, so users never set it.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from lmpnet.cli import build_parser, main
from lmpnet.engines.lammps.library import info

SCRIPT = Path(sys.executable).parent / "lmpnet"


def _commands() -> list[str]:
    """The subcommands the parser declares."""
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return list(sub.choices)


def _check_info(text: str) -> None:
    version = info()["version"]
    assert re.search(rf"^LAMMPS version\s+{version}$", text, re.M), text
    assert re.search(r"^package MOLECULE\s+yes$", text, re.M), text
    assert re.search(r"^package CLASS2\s+yes$", text, re.M), text
    assert re.search(r"^MPI support\s+yes$", text, re.M), text
    for style in ("harmonic", "class2", "table"):
        assert re.search(rf"^bond_style {style}\s+yes$", text, re.M), text


def _script(*args: str) -> subprocess.CompletedProcess:
    if not SCRIPT.exists():
        pytest.fail(f"the lmpnet script is not installed beside {sys.executable}")
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    return subprocess.run(
        [str(SCRIPT), *args], env=env, capture_output=True, text=True, timeout=120
    )


def test_info_in_process(capsys):
    assert main(["info"]) == 0
    _check_info(capsys.readouterr().out)


def test_info_script():
    done = _script("info")
    assert done.returncode == 0, done.stderr
    _check_info(done.stdout)


def test_help_lists_the_commands(capsys):
    commands = _commands()
    assert "info" in commands
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    for command in commands:
        assert re.search(rf"^\s+{command}\s", out, re.M), (command, out)


def test_help_script():
    done = _script("--help")
    assert done.returncode == 0, done.stderr
    for command in _commands():
        assert re.search(rf"^\s+{command}\s", done.stdout, re.M), (command, done.stdout)


def test_no_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as stop:
        main([])
    assert stop.value.code == 2
    assert "usage: lmpnet" in capsys.readouterr().err


def test_plot_of_no_store_or_of_a_file_that_is_not_one_says_so(tmp_path, capsys):
    """Both are a user's mistake (exit status 2), each told in the command line's words."""
    assert main(["plot", str(tmp_path / "nothere.h5")]) == 2
    assert "no store at" in (err := capsys.readouterr().err) and "`lmpnet run SCENE --out" in err
    script = tmp_path / "not-hdf5.py"
    script.write_text("print('hello')\n")
    assert main(["plot", str(script)]) == 2
    assert "is not an HDF5 file" in capsys.readouterr().err
