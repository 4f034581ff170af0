"""Ensembles (lmpnet.ensemble): seed order, same results in one process or two, errors."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

import lmpnet.ensemble
import lmpnet.scheduler
from lmpnet import ConvergenceError, ParameterError, Relaxed, make_network, relax
from lmpnet.ensemble import map_tasks, relax_ensemble

SMALL = {"nx": 8, "ny": 8}
SEEDS = [5, 2, 7]  # not sorted: results must follow this order, not the seeds' own


@pytest.fixture(scope="module")
def serial():
    return relax_ensemble("III", SEEDS, processes=1, progress=False, delete_fraction=0.2, **SMALL)


def test_results_follow_the_order_of_the_seeds(serial):
    assert [r.network.seed for r in serial] == SEEDS
    assert all(isinstance(r, Relaxed) and r.converged for r in serial)
    assert all(r.network.kind == "III" and r.engine == "lammps" for r in serial)


def test_a_realization_is_the_network_of_its_seed_relaxed(serial):
    alone = relax(make_network("III", seed=SEEDS[1], delete_fraction=0.2, **SMALL))
    np.testing.assert_array_equal(serial[1].positions, alone.positions)
    np.testing.assert_array_equal(serial[1].network.edges, alone.network.edges)


def test_two_processes_give_the_same_results_as_one(serial):
    parallel = relax_ensemble(
        "III", SEEDS, processes=2, progress=False, delete_fraction=0.2, **SMALL
    )
    assert [r.network.seed for r in parallel] == SEEDS
    for a, b in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.bond_forces, b.bond_forces)
        np.testing.assert_array_equal(a.network.positions, b.network.positions)
        np.testing.assert_array_equal(a.network.edges, b.network.edges)
        assert a.energy == b.energy and a.iterations == b.iterations
        assert dict(a.network.params) == dict(b.network.params)


def test_the_worker_pool_is_kept_for_the_next_ensemble(serial):
    relax_ensemble("I", [0, 1], processes=2, progress=False, **SMALL)
    pool = lmpnet.scheduler._POOLS[2]
    again = relax_ensemble("I", [1, 0], processes=2, progress=False, **SMALL)
    assert lmpnet.scheduler._POOLS[2] is pool
    assert [r.network.seed for r in again] == [1, 0]


def test_law_engine_and_relax_options_are_passed_on():
    (run,) = relax_ensemble(
        "II", [1], law="quartic", engine="reference", processes=1, progress=False,
        relax_options={"ftol": 1e-9}, nx=6, ny=6, stiffness_fraction=0.5,
    )  # fmt: skip
    assert (run.law, run.engine, run.ftol) == ("quartic", "reference", 1e-9)
    assert run.network.stiffness_disorder.sum() == round(0.5 * run.network.n_edges)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"seeds": []}, "seeds is empty"),
        ({"seeds": [1, 1]}, "repeat a seed"),
        ({"seeds": [1], "processes": 0}, "processes = 0"),
        ({"seeds": [1], "spacing": 2.0}, "unknown parameter"),
        ({"seeds": [-1]}, "seed = -1"),
    ],
)
def test_bad_input_fails_before_any_relaxation(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        relax_ensemble("I", progress=False, **kwargs)


@pytest.mark.parametrize("processes", [1, 2])
def test_a_realization_that_does_not_converge_names_its_seed(processes):
    options = {"maxiter": 2, "ftol": 1e-12}
    with pytest.raises(ConvergenceError, match=r"^seed (3|4): ") as caught:
        relax_ensemble("I", [3, 4], processes=processes, progress=False, relax_options=options,
                       **SMALL)  # fmt: skip
    seed = int(str(caught.value).split(":")[0].split()[1])
    assert isinstance(caught.value.result, Relaxed)
    assert caught.value.result.network.seed == seed and not caught.value.result.converged


@pytest.mark.parametrize("processes", [1, 2])
def test_map_tasks_keeps_the_order_of_the_tasks(processes):
    tasks = [(2, 10), (3, 2), (5, 1), (7, 0)]
    assert map_tasks(pow, tasks, processes=processes, progress=False) == [1024, 9, 5, 1]
    assert map_tasks(pow, [], processes=processes, progress=False) == []


@pytest.mark.parametrize("processes", [1, 2])
def test_map_tasks_raises_what_a_task_raised(processes):
    with pytest.raises(ValueError, match="math domain error"):
        map_tasks(math.sqrt, [(4.0,), (-1.0,)], processes=processes, progress=False)


@pytest.mark.parametrize("processes", [0, -1, 1.5, True])
def test_map_tasks_refuses_a_bad_process_count(processes):
    with pytest.raises(ParameterError, match="processes"):
        map_tasks(pow, [(1, 1)], processes=processes, progress=False)


def test_docstring_example():
    result = doctest.testmod(lmpnet.ensemble, raise_on_error=False)
    assert result.attempted > 0 and result.failed == 0


def _worker_state(_):
    import os
    import signal
    import sys

    return {
        "blocked": signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set()),
        "main_file": getattr(sys.modules["__main__"], "__file__", None),
        "preloaded": all(m in sys.modules for m in lmpnet.scheduler.PRELOAD),
        "parent": os.getppid(),
    }


@pytest.mark.skipif(not lmpnet.scheduler.FORKSERVER, reason="no fork server on this platform")
def test_workers_come_from_the_fork_server_preloaded_with_ctrl_c_blocked():
    import os

    states = map_tasks(_worker_state, [(i,) for i in range(2)], processes=2, progress=False)
    for state in states:
        assert state["blocked"] and state["main_file"] is None and state["preloaded"]
        assert state["parent"] != os.getpid()  # forked by the server, not by this process


def test_the_workers_cpu_time_counts_in_the_parents_children_at_exit(tmp_path):
    """A benchmark times a script's workers by RUSAGE_CHILDREN: the fork server, which waits
    for its workers, is waited for at exit."""
    import resource
    import subprocess
    import sys

    script = tmp_path / "busy.py"
    script.write_text(
        "import time\n"
        "from lmpnet.ensemble import map_tasks\n"
        "def busy(seconds):\n"
        "    t = time.process_time()\n"
        "    while time.process_time() - t < seconds:\n"
        "        pass\n"
        "    return time.process_time() - t\n"
        "if __name__ == '__main__':\n"
        "    import busy as module\n"
        "    print(sum(map_tasks(module.busy, [(0.5,), (0.5,)], 2, progress=False)))\n"
    )
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, check=True)  # fmt: skip
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert cpu >= float(done.stdout.split()[-1]) >= 1.0
