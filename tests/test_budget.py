"""lmpnet.budget: a scene cannot exhaust memory or disk (issue 16, reliability).

Before issue 16, ``realizations = 1000000000`` built a tuple of a billion seeds
(``MemoryError``), ``nx = ny = 10000000`` an uncaught ``MemoryError`` while the first network
was built, and ``table_points`` had no cap (1e7 took more than 60 s). Each is now refused
before anything is built, by a ParameterError naming the setting and the machine's figure.
"""

from __future__ import annotations

import time

import pytest

import lmpnet
from lmpnet import budget
from lmpnet.cli import main
from lmpnet.engines.lammps import LammpsOptions
from lmpnet.run import run_scene
from lmpnet.scene import load_scene


def _scene(network="", engine="", quantities="['lengths']"):
    return (f"[network]\nkind = 'I'\nnx = 6\nny = 6\n{network}\n[engine]\n{engine}\n"
            f"[measure]\nquantities = {quantities}\n")  # fmt: skip


def test_a_billion_realizations_build_no_tuple_and_are_refused_for_disk(tmp_path):
    t = time.perf_counter()
    scene = load_scene(_scene("realizations = 1000000000"))
    assert isinstance(scene.seeds, range) and len(scene.seeds) == 10**9
    with pytest.raises(lmpnet.ParameterError,
                       match=r"network.realizations = 1000000000: .* of disk .* free there"):
        run_scene(scene, tmp_path / "huge.h5", processes=1, progress=False)
    assert time.perf_counter() - t < 5
    assert list(tmp_path.iterdir()) == []  # nothing was written


def test_a_network_past_the_machines_memory_is_refused_before_it_is_built():
    t = time.perf_counter()
    with pytest.raises(lmpnet.ParameterError,
                       match=r"network.nx = 10000000, network.ny = 10000000: one realization "
                       r"of 100000000000000 nodes .* of memory .* more than this machine's"):
        load_scene(_scene().replace("nx = 6\nny = 6", "nx = 10000000\nny = 10000000"))
    with pytest.raises(lmpnet.ParameterError, match=r"network.n_nodes = 10000000000"):
        load_scene("[network]\nkind = 'IV'\nn_nodes = 10000000000\n"
                   "[measure]\nquantities = ['degrees']\n")  # fmt: skip
    assert time.perf_counter() - t < 5


def test_table_points_are_capped_with_a_reason():
    with pytest.raises(lmpnet.ParameterError, match=r"engine.table_points = 10000000; expected "
                       r"<= 100000 \(the spline error"):
        load_scene(_scene(engine="bond_style = 'table'\ntable_points = 10000000"))
    with pytest.raises(lmpnet.ParameterError, match="table_points = 1000000; expected <= 100000"):
        LammpsOptions(table_points=10**6)
    assert LammpsOptions(table_points=budget.MAX_TABLE_POINTS).table_points == 100_000


def test_the_estimate_counts_processes_and_tables():
    nodes, edges = budget.network_size("I", 2, {"nx": 50, "ny": 58})
    assert (nodes, edges) == (2900, 8700)  # an upper bound: the lattice has 8485 edges
    one = budget.check_memory("x", nodes, edges, memory=10**9)
    assert one == 1024 * (2900 + 8700)
    with pytest.raises(lmpnet.ParameterError, match=r"x 2 processes .* \(fewer --processes"):
        budget.check_memory("x", nodes, edges, processes=2, memory=int(1.5 * one))
    with pytest.raises(lmpnet.ParameterError, match="with 256 tables of 100000 points"):
        budget.check_memory("x", nodes, edges, 100_000, 256, memory=10**9)
    assert budget.network_size("IV", 2, {"n_nodes": 100, "neighbors": 4}) == (100, 400)
    assert budget.network_size("I", 3, {"nx": 4, "ny": 4, "nz": 4}) == (32, 192)
    assert budget.machine_memory() > 0 and budget.free_disk(".") > 0


def test_the_paper_scenes_pass(tmp_path):
    for name in ("quick", "fig6_modulus_class2", "table_statistics"):
        scene = load_scene(name)
        nodes, edges = scene.size()
        assert budget.check_memory(name, nodes, edges, processes=2) < 100e6


def test_the_cli_refuses_with_usage_status(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(_scene("realizations = 1000000000"))
    assert main(["run", str(path), "--out", str(tmp_path / "r.h5"), "--no-progress"]) == 2
    assert "network.realizations = 1000000000" in capsys.readouterr().err
