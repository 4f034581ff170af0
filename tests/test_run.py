"""lmpnet.run: a scene's ensemble into a store, resumed, with failures, on any scheduler.

What is proven here:

- every realization of the ``quick`` scene is in the store, read back bit for bit as
  run_realization computes it, with the scene text, the versions and the ensemble summary;
- resuming computes nothing (the committed parts are not even rewritten), ``resume=False``
  computes everything again, to the same bits;
- a realization that fails is recorded with its error and traceback, the others complete and
  are summarized, and a resumed run tries the failure again;
- the same seeds give the same bits in this process, in a pool of 2 processes and on a Dask
  LocalCluster of 2 worker processes;
- ``lmpnet run`` killed with SIGKILL mid-ensemble leaves a readable store whose realizations
  are intact, and the same command then computes exactly the missing seeds, ending with the
  bits of a clean run.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import lmpnet
import lmpnet.run
import lmpnet.scheduler
from lmpnet.records import record_to_mapping
from lmpnet.run import read_results, run_scene, summarize
from lmpnet.scene import load_scene, run_realization
from lmpnet.store import Store, lammps_version, realization_key

SCRIPT = Path(sys.executable).parent / "lmpnet"
QUICK = load_scene("quick")
KEYS = ("seed_00000", "seed_00001")

FAILING = """\
# Class III with 40 % deleted: seeds 1 and 2 reach it, seeds 3 and 4 cannot.
[network]
kind = "III"
seed = 1
realizations = 4
nx = 8
ny = 8
delete_fraction = 0.4

[measure]
quantities = ["lengths", "degrees"]
"""


def _arrays(store: Store, key: str) -> dict[str, np.ndarray]:
    """The numeric datasets of a realization (the LAMMPS log, with its timings, left out)."""
    read = store.read_realization(key)
    return {path: a for path, a in read.arrays.items() if isinstance(a, np.ndarray)}


def assert_same_bits(store: Store, other: Store, keys=KEYS) -> None:
    assert store.done() == other.done() == set(keys)
    for key in keys:
        a, b = _arrays(store, key), _arrays(other, key)
        assert set(a) == set(b) and "relax/positions" in a, key
        for path in a:
            assert a[path].dtype == b[path].dtype and a[path].tobytes() == b[path].tobytes(), path


def _part(path: Path, key: str) -> Path:
    return Path(f"{path}.d") / "ok" / f"{key}.h5"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The quick scene run in this process: ``(path, report)``."""
    path = tmp_path_factory.mktemp("quick") / "quick.h5"
    return path, run_scene(QUICK, path, processes=1, progress=False)


def test_every_realization_is_stored_with_the_scene_and_the_versions(quick):
    path, report = quick
    assert report.ok and report.computed == KEYS and not report.skipped and not report.failed
    assert set(report.timings) == set(KEYS) and report.runner == "this process"
    store = Store(path)
    assert store.scene_text == QUICK.source  # verbatim, comments included
    provenance = store.provenance
    assert provenance["lmpnet_version"] == lmpnet.__version__
    assert provenance["lammps_version"] == lammps_version()
    assert provenance["numpy_version"] == np.__version__
    for name in ("python_version", "scipy_version", "h5py_version", "hdf5_version", "host"):
        assert provenance[name], name
    assert provenance["seeds"] == [0, 1] and provenance["scene_name"] == "quick"
    assert provenance["stages"] == ["generate", "relax", "statistics", "statistics_table"]
    results = read_results(store)
    assert [r["seed"] for r in results] == [0, 1]
    for result in results:
        assert result["stages_run"] == ["generate", "relax", "statistics"]
        assert result["relax"]["converged"] and result["statistics"]["n_edges"] == 8485
        assert store.read_realization(realization_key(result["seed"])).info["written_at"]
    direct = run_realization(QUICK, None, 1)  # what a realization computes, read back bit for bit
    assert direct["relax"]["positions"].tobytes() == results[1]["relax"]["positions"].tobytes()
    assert direct["generate"]["edges"].tobytes() == results[1]["generate"]["edges"].tobytes()


def test_the_summary_is_in_the_store_and_in_the_run_file(quick):
    path, report = quick
    table = summarize(QUICK, None, read_results(Store(path)))["statistics_table"]["table"]
    assert report.summary["statistics_table"]["table"] == table
    assert "| I (quick) | 8485 ± 0 |" in table and table in report.text()
    summary = Store(path).read_summary()
    assert summary.attrs["realizations"] == list(KEYS)
    stored = record_to_mapping(summary.arrays, summary.attrs)
    assert stored["statistics_table"]["table"] == table
    assert stored["statistics_table"]["row"]["n_realizations"] == 2
    assert stored["stages_run"] == ["statistics_table"]
    with h5py.File(path, "r") as f:  # one self-contained file, readable with h5py alone
        assert set(f) == {"scene", "provenance", "realizations", "failures", "summary"}
        assert set(f["realizations"]) == set(KEYS) and f.attrs["n_failures"] == 0
        assert f["summary/statistics_table"].attrs["table"] == table


def test_resume_computes_nothing_and_no_resume_recomputes_the_same_bits(quick, tmp_path):
    path, _ = quick
    parts = {key: _part(path, key).stat().st_ino for key in KEYS}
    again = run_scene(QUICK, path, processes=1, progress=False)
    assert again.computed == () and again.skipped == KEYS and again.ok
    assert {key: _part(path, key).stat().st_ino for key in KEYS} == parts  # not rewritten
    assert again.summary["statistics_table"]["table"] in again.text()

    copy = tmp_path / "copy.h5"
    run_scene(QUICK, copy, processes=1, progress=False)
    redone = run_scene(QUICK, copy, processes=1, progress=False, resume=False)
    assert redone.computed == KEYS and redone.skipped == ()
    assert_same_bits(Store(copy), Store(path))


def test_a_store_of_another_scene_is_refused(quick):
    path, _ = quick
    other = load_scene(QUICK.source.replace("realizations = 2", "realizations = 3"))
    with pytest.raises(ValueError, match="holds another scene"):
        run_scene(other, path, processes=1, progress=False)


def test_a_failed_realization_is_recorded_and_the_others_complete(tmp_path):
    scene = load_scene(FAILING)
    report = run_scene(scene, tmp_path / "run.h5", processes=1, progress=False)
    assert report.computed == ("seed_00001", "seed_00002")
    assert list(report.failed) == ["seed_00003", "seed_00004"] and not report.ok
    store = Store(tmp_path / "run.h5")
    assert store.done() == {"seed_00001", "seed_00002"}
    assert store.failures() == dict(report.failed)
    for key in report.failed:
        failure = store.read_realization(key)
        assert failure.status == "failed" and failure.attrs["seed"] == int(key[5:])
        assert failure.info["error_type"] == "ParameterError"
        assert re.match(
            r"network\.delete_fraction = 0\.4 asks for \d+ deleted edges", failure.error
        )
        assert "build_network" in failure.info["traceback"]  # the worker's own traceback
        assert f"{key}: network.delete_fraction" in report.text()
    summary = store.read_summary()  # the ensemble of the two that completed
    assert summary.attrs["realizations"] == ["seed_00001", "seed_00002"]
    lengths = np.concatenate([r["lengths"]["relaxed"] for r in read_results(store)])
    assert summary.arrays["pool/lengths/relaxed"].tobytes() == lengths.tobytes()
    assert summary.attrs["rank/lengths/relaxed/best"] in lmpnet.analysis.LAWS
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert set(f["failures"]) == set(report.failed) and f.attrs["n_realizations"] == 2

    again = run_scene(scene, tmp_path / "run.h5", processes=1, progress=False)
    assert again.skipped == ("seed_00001", "seed_00002") and again.computed == ()
    assert list(again.failed) == ["seed_00003", "seed_00004"]  # failures are tried again


def test_failures_in_a_pool_of_processes(tmp_path):
    report = run_scene(load_scene(FAILING), tmp_path / "run.h5", processes=2, progress=False)
    assert report.runner == "2 processes"
    assert report.computed == ("seed_00001", "seed_00002")
    assert list(report.failed) == ["seed_00003", "seed_00004"]
    failure = Store(tmp_path / "run.h5").read_realization("seed_00003")
    assert (
        failure.info["error_type"] == "ParameterError"
        and "build_network" in failure.info["traceback"]
    )


def test_two_processes_give_the_same_bits(quick, tmp_path):
    report = run_scene(QUICK, tmp_path / "pool.h5", processes=2, progress=False)
    assert report.runner == "2 processes" and report.computed == KEYS
    assert_same_bits(Store(tmp_path / "pool.h5"), Store(quick[0]))


def test_a_dask_cluster_gives_the_same_bits(quick, tmp_path):
    import distributed  # in the test extra: a missing Dask fails, never skips

    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        report = run_scene(QUICK, tmp_path / "dask.h5", scheduler=cluster.scheduler_address,
                           progress=False)  # fmt: skip
        with distributed.Client(cluster) as client:  # a Client works too
            failing = run_scene(load_scene(FAILING), tmp_path / "fail.h5", scheduler=client,
                                progress=False)  # fmt: skip
    assert report.runner == f"dask {cluster.scheduler_address}" and report.computed == KEYS
    assert_same_bits(Store(tmp_path / "dask.h5"), Store(quick[0]))
    assert failing.computed == ("seed_00001", "seed_00002")
    assert list(failing.failed) == ["seed_00003", "seed_00004"]


def test_processes_must_be_a_positive_integer(tmp_path):
    for bad in (0, -1, 1.5, True):
        with pytest.raises(lmpnet.ParameterError, match="processes"):
            run_scene(QUICK, tmp_path / "x.h5", processes=bad, progress=False)


# -- SIGKILL mid-ensemble, then resume --------------------------------------------------------

KILLED = """\
# Eight class I realizations of the paper's size, about 0.3 s each: long enough to be killed.
[network]
kind = "I"
realizations = 8

[measure]
quantities = ["lengths"]
rank = false
"""


def _lmpnet(*args: str, **kwargs) -> subprocess.Popen:
    if not SCRIPT.exists():
        pytest.fail(f"the lmpnet script is not installed beside {sys.executable}")
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    return subprocess.Popen([str(SCRIPT), *args], env=env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, **kwargs)  # fmt: skip


def test_sigkill_mid_ensemble_then_resume(tmp_path):
    scene_file = tmp_path / "killed.toml"
    scene_file.write_text(KILLED)
    path = tmp_path / "killed.h5"
    keys = {realization_key(s) for s in range(8)}
    args = ("run", str(scene_file), "--out", str(path), "--processes", "1", "--no-progress")

    killed = _lmpnet(*args)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and killed.poll() is None:
        if Path(f"{path}.d/meta.h5").exists() and Store(path).done():
            break  # the first realization has landed
        time.sleep(0.01)
    killed.send_signal(signal.SIGKILL)
    killed.communicate()
    assert killed.returncode == -signal.SIGKILL

    store = Store(path)  # readable, from its parts (no run file was consolidated)
    before = store.done()
    assert 0 < len(before) < len(keys), before
    assert not path.exists()
    for key in before:
        read = store.read_realization(key)
        assert read.attrs["seed"] == int(key[5:]) and read.attrs["relax/converged"]
        assert read.info["written_by"].endswith(f":{killed.pid}")

    resumed = _lmpnet(*args)
    out, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    missing = sorted(keys - before)
    assert re.search(rf"^computed  {len(missing)}: {' '.join(missing)}$", out, re.M), out
    assert re.search(rf"^skipped   {len(before)} ", out, re.M), out
    store = Store(path)
    assert store.done() == keys and not store.failures()
    for key in keys:  # each realization was written once, by the run that computed it
        pid = killed.pid if key in before else resumed.pid
        assert store.read_realization(key).info["written_by"].endswith(f":{pid}"), key
    assert not list(Path(f"{path}.d/tmp").glob("*"))  # a killed writer's temporaries swept

    clean = tmp_path / "clean.h5"
    run_scene(load_scene(KILLED), clean, processes=1, progress=False)
    assert_same_bits(store, Store(clean), keys=sorted(keys))
    with h5py.File(path, "r") as f:
        assert set(f["realizations"]) == keys
        summary = record_to_mapping(*Store(path).read_summary().group("pool"))
    assert summary["lengths"]["relaxed"].size == 8 * 8485


def _dies_on_seed_1(text: str, seed: int):
    """A realization task whose worker process dies on seed 1 (as a crash in LAMMPS would)."""
    if seed == 1:
        os._exit(3)
    time.sleep(0.2)  # the others are still in the pool when it dies
    return "ok", {"seed": seed}, 0.0


def test_a_worker_that_dies_fails_only_its_own_realization():
    outcomes = dict(lmpnet.scheduler.outcomes(_dies_on_seed_1, [(s, "", s) for s in range(5)], 2))
    assert sorted(outcomes) == [0, 1, 2, 3, 4]
    status, info, _ = outcomes[1]
    assert status == "failed" and info["error_type"] == "BrokenProcessPool"
    assert "died running this realization alone" in info["error"]
    for seed in (0, 2, 3, 4):
        assert outcomes[seed] == ("ok", {"seed": seed}, 0.0), seed
