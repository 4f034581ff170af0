"""The command line as users expect it (issue 16): ``--version``, ``python -m lmpnet``, logging
of the engine's recovery attempts (off by default, ``-v``), named errors for a bad ``--out``."""

from __future__ import annotations

import logging
import os
import subprocess
import sys

import numpy as np
import pytest

import lmpnet
from lmpnet.cli import main


def _python(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    return subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True,
                          timeout=300)  # fmt: skip


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"lmpnet {lmpnet.__version__}"


def test_python_m_lmpnet():
    done = _python("-m", "lmpnet", "--version")
    assert done.returncode == 0 and done.stdout.strip() == f"lmpnet {lmpnet.__version__}"
    done = _python("-m", "lmpnet", "scenes")
    assert done.returncode == 0 and "quick" in done.stdout


def _contrast() -> lmpnet.Network:
    net = lmpnet.make_network("I", seed=3, nx=20, ny=20)
    rng = np.random.default_rng(0)
    return net.replace(k=np.where(rng.random(net.n_edges) < 0.5, 1e6, 1.0))


def test_recovery_attempts_are_logged_as_they_happen(caplog):
    with caplog.at_level(logging.INFO, logger="lmpnet"):
        result = lmpnet.relax(_contrast(), "harmonic", ftol=1e-5)
    attempts = result.options["attempts"]
    assert len(attempts) >= 3
    logged = [r for r in caplog.records if r.name == "lmpnet.engines.lammps.engine"]
    messages = [r.getMessage() for r in logged]
    assert len(messages) == len(attempts) - 1, messages  # one line per recovery attempt
    for n, (message, attempt) in enumerate(zip(messages, attempts[1:], strict=True), 2):
        assert message.startswith(f"LAMMPS recovery attempt {n} (400 nodes): "
                                  f"{attempt['min_style']}, line {attempt['line']}")


def test_logging_is_off_by_default_and_v_turns_it_on():
    code = ("import numpy as np, lmpnet\n"
            "net = lmpnet.make_network('I', seed=3, nx=20, ny=20)\n"
            "k = np.where(np.random.default_rng(0).random(net.n_edges) < 0.5, 1e6, 1.0)\n"
            "lmpnet.relax(net.replace(k=k), 'harmonic', ftol=1e-5)\n")  # fmt: skip
    quiet = _python("-c", code)
    assert quiet.returncode == 0 and "recovery" not in quiet.stderr, quiet.stderr
    loud = _python("-c", "import logging; logging.basicConfig(level=logging.INFO)\n" + code)
    assert "LAMMPS recovery attempt 2" in loud.stderr


def test_cli_v_sets_up_the_handler(tmp_path, capsys):
    assert main(["-v", "scenes"]) == 0
    handlers = [h for h in logging.getLogger("lmpnet").handlers if getattr(h, "_lmpnet_cli", 0)]
    assert len(handlers) == 1 and logging.getLogger("lmpnet").level == logging.INFO
    assert main(["-vv", "scenes"]) == 0  # no second handler
    assert len([h for h in logging.getLogger("lmpnet").handlers
                if getattr(h, "_lmpnet_cli", 0)]) == 1  # fmt: skip
    logging.getLogger("lmpnet").removeHandler(handlers[0])
    logging.getLogger("lmpnet").setLevel(logging.NOTSET)


def test_out_of_a_directory_is_a_named_usage_error(tmp_path, capsys):
    assert main(["run", "quick", "--out", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"--out '{tmp_path}' is a directory; expected the store's run file" in err
    assert list(tmp_path.iterdir()) == []
    from lmpnet.run import run_scene
    from lmpnet.scene import load_scene

    with pytest.raises(lmpnet.ParameterError, match=r"store_path = .* is a directory"):
        run_scene(load_scene("quick"), tmp_path, progress=False)
