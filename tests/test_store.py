"""lmpnet.store and the records of lmpnet.records it keeps: round trips, failures, resume,
concurrent writers, SIGKILL, h5py-only reading."""

from __future__ import annotations

import dataclasses
import doctest
import hashlib
import json
import multiprocessing
import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Mapping

import h5py
import numpy as np
import pytest

import lmpnet
import lmpnet.store
import lmpnet.store.store
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed
from lmpnet.shear import shear_modulus, stress
from lmpnet.store import Store, environment, provenance, realization_key
from lmpnet.store.records import (
    mapping_to_record,
    modulus_to_record,
    record_to_arrays,
    record_to_mapping,
    record_to_relaxed,
    relaxed_to_record,
)

SCENE = '[network]\nkind = "I"\nseeds = [0, 1, 2]\n# the text is kept verbatim: é, µ, tabs\t\n\n'


@pytest.fixture(scope="module")
def class_one():
    """The brief's real result: class I, seed 1, relaxed by LAMMPS."""
    return lmpnet.relax(lmpnet.make_network("I", seed=1))


def _same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _same_value(a, b) -> bool:
    """Equal, with arrays compared bit for bit, mappings recursively and tuples as lists."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return _same_bits(a, b)
    if isinstance(a, dict) or isinstance(b, dict):
        return set(a) == set(b) and all(_same_value(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_same_value(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a):
        return np.isnan(b)
    return type(a) is type(b) and a == b


def _plain(value):
    """``value`` with its (nested, read-only) mappings made dicts."""
    if isinstance(value, Mapping):
        return {key: _plain(item) for key, item in value.items()}
    return value


def assert_same_relaxed(got: Relaxed, want: Relaxed) -> None:
    for field in dataclasses.fields(Network):
        a, b = getattr(got.network, field.name), getattr(want.network, field.name)
        a = dict(a) if field.name == "params" else a
        b = dict(b) if field.name == "params" else b
        assert _same_value(a, b), f"network.{field.name}"
    for field in dataclasses.fields(Relaxed):
        if field.name in ("network", "simulated"):
            continue
        a, b = getattr(got, field.name), getattr(want, field.name)
        if field.name in ("timings", "options", "extras"):
            a, b = _plain(a), _plain(b)
        assert _same_value(a, b), field.name
    assert (got.simulated is None) == (want.simulated is None)
    if want.simulated is not None:
        for name in ("law", "c2", "c4", "lt", "n_nodes", "edges"):
            assert _same_value(getattr(got.simulated, name), getattr(want.simulated, name)), name
        assert (got.simulated.bending is None) == (want.simulated.bending is None)
        if want.simulated.bending is not None:  # the simulated springs keep the angles
            for name in ("angles", "kb", "theta0"):
                a, b = (getattr(s.simulated.bending, name) for s in (got, want))
                assert _same_value(a, b), f"simulated.bending.{name}"


# -- round trips ------------------------------------------------------------------------------


CASES = {
    "reference class IV": lambda: lmpnet.relax(
        lmpnet.make_network("IV", seed=4, n_nodes=200, side=14), engine="reference"
    ),
    "binned class II": lambda: lmpnet.relax(
        lmpnet.make_network("II", seed=2, nx=10, ny=10), "quartic", stiffness_bins=8
    ),
    "binned class II with bending": lambda: lmpnet.relax(
        lmpnet.make_network("II", seed=2, nx=10, ny=10).with_bending(0.1),
        "quartic",
        stiffness_bins=8,
    ),
}


@pytest.mark.parametrize("case", ["lammps class I", *CASES])
def test_relaxed_round_trip_is_bit_exact(tmp_path, class_one, case):
    relaxed = class_one if case == "lammps class I" else CASES[case]()
    arrays, attrs = relaxed_to_record(relaxed)
    store = Store.create(tmp_path / "run.h5", SCENE, {"seeds": [1]})
    store.write_realization("seed_00001", arrays, {**attrs, "seed": 1})

    for source in ("part", "consolidated"):
        if source == "consolidated":
            store.consolidate()
            shutil.rmtree(tmp_path / "run.h5.d")  # from run.h5 alone
            store = Store(tmp_path / "run.h5")
        read = store.read_realization("seed_00001")
        assert read.status == "ok" and read.error is None
        assert set(read.arrays) == set(arrays)
        for name, value in arrays.items():
            assert _same_value(
                read.arrays[name], value if isinstance(value, str) else np.asarray(value)
            ), name
        assert set(read.attrs) == {*attrs, "seed"}
        for name, value in attrs.items():
            assert _same_value(read.attrs[name], _plain(value)), name
        assert_same_relaxed(read.relaxed(), relaxed)
        assert_same_relaxed(record_to_relaxed(read.arrays, read.attrs), relaxed)
        assert read.info["lammps_version"] == lmpnet.store.lammps_version()


def test_every_field_has_a_place_in_the_record(class_one):
    fields = record_to_arrays(*relaxed_to_record(class_one))
    assert set(fields) == {f.name for f in dataclasses.fields(Relaxed)}
    assert set(fields["network"]) == {f.name for f in dataclasses.fields(Network)}


def test_stages_of_a_shear_modulus_measurement(tmp_path):
    modulus = shear_modulus(lmpnet.make_network("I", seed=1, nx=10, ny=10), ftol=1e-11)
    store = Store.create(tmp_path / "run.h5", SCENE)
    store.write_realization("seed_00001", *modulus_to_record(modulus))
    read = store.read_realization("seed_00001")
    assert read.groups == ["network", "relaxed", "sheared_minus", "sheared_plus"]
    assert read.attrs["mu"] == modulus.mu and read.attrs["ratio"] == modulus.ratio
    assert not any(path.startswith("relaxed/network/") for path in read.arrays)  # stored once
    plus = read.relaxed("sheared_plus")
    assert_same_relaxed(plus, modulus.sheared[0])
    assert_same_relaxed(read.relaxed("relaxed"), modulus.relaxed)
    assert _same_bits(stress(plus), read.arrays["stress_plus"])  # recomputed from what is stored
    with pytest.raises(KeyError, match="no group 'sheared'"):
        read.group("sheared")


def test_a_nested_result_of_stages_round_trips(tmp_path):
    result = {
        "seed": 3,
        "stages_run": ("relax", "shear_modulus"),
        "timings": {"relax": 0.25, "shear_modulus": 0.5},
        "relax": {"positions": np.random.default_rng(3).random((5, 2)), "converged": True},
        "shear_modulus": {"mu": 1.25, "stress_plus": np.eye(2), "gamma": 1e-3},
        "lengths": {"relaxed": np.arange(4.0), "initial": np.ones(4)},
    }
    store = Store.create(tmp_path / "run.h5", SCENE)
    store.write_realization(realization_key(3), *mapping_to_record(result))
    read = store.read_realization(realization_key(3))
    assert read.groups == ["lengths", "relax", "shear_modulus", "timings"]
    assert _same_value(record_to_mapping(read.arrays, read.attrs), result)
    with h5py.File(tmp_path / "run.h5.d" / "ok" / "seed_00003.h5", "r") as f:
        assert f["realizations/seed_00003/shear_modulus"].attrs["mu"] == 1.25
    with pytest.raises(ValueError, match="mapping key 'a/b'"):
        mapping_to_record({"stage": {"a/b": 1}})


# -- failures, done, bad input ------------------------------------------------------------------


def test_failures_are_recorded_and_do_not_count_as_done(tmp_path):
    store = Store.create(tmp_path / "run.h5", SCENE)
    for seed in (0, 1, 2):
        store.write_realization(realization_key(seed), {"x": np.arange(seed + 1.0)}, {"seed": seed})
    try:
        raise lmpnet.ConvergenceError("relaxation did not converge: seed 3")
    except lmpnet.ConvergenceError as error:
        store.write_failure("seed_00003", error, {"seed": 3}, arrays={"reached": np.ones(2)})
    store.write_failure("seed_00004", "LAMMPS died", {"seed": 4})
    assert store.done() == {"seed_00000", "seed_00001", "seed_00002"}
    assert "seed_00001" in store and "seed_00003" not in store
    assert store.failures() == {
        "seed_00003": "relaxation did not converge: seed 3",
        "seed_00004": "LAMMPS died",
    }
    failed = store.read_realization("seed_00003")
    assert failed.status == "failed" and failed.info["error_type"] == "ConvergenceError"
    assert "raise lmpnet.ConvergenceError" in failed.info["traceback"]
    assert failed.attrs == {"seed": 3} and _same_bits(failed.arrays["reached"], np.ones(2))

    store.write_realization("seed_00004", {"x": np.zeros(1)}, {"seed": 4})  # a retry succeeds
    store.write_failure("seed_00000", "a later re-run failed", {"seed": 0})  # success wins
    assert store.done() == {"seed_00000", "seed_00001", "seed_00002", "seed_00004"}
    assert list(store.failures()) == ["seed_00003"]
    store.consolidate()
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert sorted(f["realizations"]) == store.realizations()
        assert sorted(f["failures"]) == ["seed_00003"]
        assert f.attrs["n_realizations"] == 4 and f.attrs["n_failures"] == 1
        assert f["failures/seed_00003"].attrs["error_type"] == "ConvergenceError"


def test_bad_input_is_refused_and_leaves_nothing(tmp_path):
    path = tmp_path / "run.h5"
    with pytest.raises(FileNotFoundError, match=r"Store\.create"):
        Store(path)
    with pytest.raises(ValueError, match="NUL"):
        Store.create(path, "a\x00b")
    store = Store.create(path, SCENE)
    with pytest.raises(FileExistsError, match="exist_ok"):
        Store.create(path, SCENE)
    assert Store.create(path, SCENE, exist_ok=True).scene_text == SCENE
    with pytest.raises(ValueError, match="another scene"):
        Store.create(path, SCENE + "# changed\n", exist_ok=True)
    for key in ("seed/3", "", "_hidden", "a.b", 3):
        with pytest.raises(ValueError, match="key = "):
            store.write_realization(key, {})
    with pytest.raises(ValueError, match="reserved"):
        store.write_realization("k", {}, {"status": "mine"})
    with pytest.raises(TypeError, match="array 'bad' has dtype object"):
        store.write_realization("k", {"bad": np.array([{}, None])})
    with pytest.raises(TypeError, match=r"attribute 'f' .* cannot be stored"):
        store.write_realization("k", {}, {"f": object()})
    with pytest.raises(ValueError, match="given twice"):
        store.write_realization("k", {"a/x": np.ones(1)}, groups={"a": ({"x": np.ones(1)}, {})})
    with pytest.raises(KeyError, match="'k' is not in the store"):
        store.read_realization("k")
    assert store.done() == set() and not list((tmp_path / "run.h5.d" / "tmp").iterdir())
    with pytest.raises(ValueError, match="seed = -1"):
        realization_key(-1)


def test_attributes_round_trip_their_types(tmp_path):
    attrs = {
        "text": "x",
        "empty": "",
        "nul": "a\x00b",
        "flag": True,
        "n": 7,
        "big": 2**70,
        "x": 0.1,
        "nan": float("nan"),
        "none": None,
        "list": [1, 2.5, "a"],
        "mapping": {"a": {"b": [1, None]}},
        "vector": np.arange(3.0),
        "deep/er/name": 1.5,
        "long": "x" * 100_000,  # beyond HDF5's 64 kB compact attribute storage
    }
    arrays = {
        "log": "line 1\nline 2\n",
        "scalar": np.float64(2.0),
        "labels": np.array(["a", "bc"]),
        "mask": np.array([True, False]),
        "empty": np.zeros((0, 2)),
        "i32": np.arange(3, dtype=np.int32),
    }
    store = Store.create(tmp_path / "run.h5", SCENE)
    store.write_realization("k", arrays, attrs)
    read = store.read_realization("k")
    for name, value in attrs.items():
        assert _same_value(read.attrs[name], value), name
    for name, value in arrays.items():
        assert _same_value(
            read.arrays[name], value if isinstance(value, str) else np.asarray(value)
        ), name


def test_provenance_and_scene_are_kept(tmp_path):
    engine = {"min_style": "cg", "ftol": 1e-10, "workdir": None}
    store = Store.create(tmp_path / "run.h5", SCENE, {"seeds": [0, 1, 2], "engine": engine})
    reopened = Store(tmp_path / "run.h5")
    assert reopened.scene_text == SCENE
    prov = reopened.provenance
    assert prov["seeds"] == [0, 1, 2] and prov["engine"] == engine
    assert set(environment()) <= set(prov)
    assert prov["lammps_version"] == lmpnet.engines.lammps.library.info()["version"]
    assert prov["lmpnet_version"] == lmpnet.__version__ and prov["h5py_version"] == h5py.__version__
    store.consolidate()
    shutil.rmtree(tmp_path / "run.h5.d")
    assert Store(tmp_path / "run.h5").provenance == prov
    assert Store(tmp_path / "run.h5").scene_text == SCENE


def test_docstring_example():
    result = doctest.testmod(lmpnet.store.store, optionflags=doctest.ELLIPSIS, raise_on_error=False)
    assert result.attempted > 0 and result.failed == 0


# -- resume from run.h5 alone, orphaned temporaries --------------------------------------------


def test_a_store_resumes_from_its_run_file_alone(tmp_path):
    store = Store.create(tmp_path / "run.h5", SCENE)
    store.write_realization("a", {"x": np.ones(2)})
    store.write_failure("b", "boom")
    store.consolidate()
    shutil.rmtree(tmp_path / "run.h5.d")
    store = Store(tmp_path / "run.h5")
    assert store.done() == {"a"} and store.failures() == {"b": "boom"}
    store.write_realization("b", {"x": np.zeros(2)})  # the retry of the failure
    store.write_realization("c", {"x": np.full(2, 3.0)})
    assert store.done() == {"a", "b", "c"} and store.failures() == {}
    store.consolidate()
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert sorted(f["realizations"]) == ["a", "b", "c"] and len(f["failures"]) == 0
        assert f["realizations/c/x"][1] == 3.0


def test_orphaned_temporaries_of_dead_writers_are_swept(tmp_path):
    store = Store.create(tmp_path / "run.h5", SCENE)
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    host = provenance.host()
    tmp = tmp_path / "run.h5.d" / "tmp"
    orphan = tmp / f"k~{int(dead.stdout)}~{host}~0000.tmp"
    mine = tmp / f"k~{os.getpid()}~{host}~0000.tmp"
    elsewhere = tmp / f"k~{int(dead.stdout)}~other-host~0000.tmp"
    for file in (orphan, mine, elsewhere):
        file.write_bytes(b"half an HDF5 file")
    store.consolidate()
    assert not orphan.exists() and mine.exists() and elsewhere.exists()
    assert store.done() == set()


# -- concurrency and SIGKILL ----------------------------------------------------------------


def _context():
    """Worker processes forked from a server that has imported lmpnet once (the import takes
    0.3-2 s, a fork 10 ms). The server never starts LAMMPS (MPI), so forking it is safe.

    Python 3.11's forkserver ignores the parent's sys.path when it preloads, so this module
    (in tests/) may not preload: what it imports does, and each worker runs just its body.
    """
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["pytest", "h5py", "lmpnet.store", "lmpnet.shear", __name__])
    return context


def _concurrent_writer(path: str, worker: int, n: int, barrier) -> None:
    store = Store(path)
    barrier.wait()
    for i in range(n):
        data = np.full(50_000, 1000.0 * worker + i)
        store.write_realization(f"w{worker}_{i:02d}", {"data": data}, {"worker": worker, "i": i})
        store.write_realization("shared", {"data": data}, {"worker": worker, "i": i})
        if i % 3 == 2:
            store.consolidate()


def test_concurrent_writers_never_corrupt_the_store(tmp_path):
    path = str(tmp_path / "run.h5")
    Store.create(path, SCENE)
    context = _context()
    barrier = context.Barrier(2)
    workers = [
        context.Process(target=_concurrent_writer, args=(path, w, 10, barrier)) for w in (0, 1)
    ]
    for p in workers:
        p.start()
    for p in workers:
        p.join(60)
    assert [p.exitcode for p in workers] == [0, 0]
    store = Store(path)
    expected = {f"w{w}_{i:02d}" for w in (0, 1) for i in range(10)} | {"shared"}
    assert store.done() == expected
    for key in expected:
        read = store.read_realization(key)
        value = 1000.0 * read.attrs["worker"] + read.attrs["i"]
        assert _same_bits(read.arrays["data"], np.full(50_000, value)), key
    store.consolidate()
    with h5py.File(path, "r") as f:
        assert set(f["realizations"]) == expected and f.attrs["n_realizations"] == 21
    assert not list((tmp_path / "run.h5.d" / "tmp").iterdir())


def _relax_writer(path: str, n: int, events) -> None:
    """A run's driver: relax seeds 0..n-1 (every 10th + 7 fails), skipping what is done."""
    store = Store.create(path, SCENE, {"seeds": list(range(n))}, exist_ok=True)
    done = store.done()
    for seed in range(n):
        key = realization_key(seed)
        if key in done:
            continue
        events.send(("start", key))
        try:
            if seed % 10 == 7:
                raise RuntimeError(f"seed {seed} fails on purpose")
            relaxed = lmpnet.relax(lmpnet.make_network("I", seed=seed, nx=10, ny=10))
        except Exception as error:
            store.write_failure(key, error, {"seed": seed})
        else:
            arrays, attrs = relaxed_to_record(relaxed)
            store.write_realization(key, arrays, {**attrs, "seed": seed})
        time.sleep(0.02)


def _big_writer(path: str, n: int, size: int, mode: str, events) -> None:
    """Write n realizations of one (size,) array each, or consolidate forever."""
    store = Store.create(path, "big = true\n", {"n": n}, exist_ok=True)
    while mode == "consolidate":
        events.send(("consolidate", ""))
        store.consolidate()
    done = store.done()
    for i in range(n):
        key = f"big_{i:02d}"
        if key in done:
            continue
        data = np.arange(size, dtype=float) + i
        events.send(("start", key))
        store.write_realization(key, {"data": data}, {"i": i})


def _run(target, *args, kill_after: str | None = None, nth: int = 1, delay: float = 0.0):
    """Run ``target(*args, events)`` in a worker; SIGKILL it ``delay`` s after its ``nth`` event
    ``kill_after`` (``"launch"``: ``delay`` s after it starts).

    Returns the keys it started, whether it finished, and its pid.
    """
    context = _context()
    receive, events = context.Pipe(duplex=False)
    worker = context.Process(target=target, args=(*args, events))
    worker.start()
    events.close()
    if kill_after == "launch":
        time.sleep(delay)
        os.kill(worker.pid, signal.SIGKILL)
    started, seen = [], 0
    while True:
        try:
            event, key = receive.recv()
        except EOFError:  # the worker finished or was killed
            break
        if event == "start":
            started.append(key)
        if event == kill_after:
            seen += 1
            if seen == nth:
                time.sleep(delay)
                os.kill(worker.pid, signal.SIGKILL)
                break
    worker.join(30)
    receive.close()
    return started, worker.exitcode == 0, worker.pid


def _check_intact(store: Store, expected: dict[str, Relaxed]) -> set[str]:
    done = store.done()
    assert done <= set(expected)
    for key in done:
        read = store.read_realization(key)
        assert _same_bits(read.arrays["positions"], expected[key].positions), key
        assert_same_relaxed(
            read.relaxed(),
            dataclasses.replace(
                expected[key], timings=read.attrs["timings"], log=read.arrays["log"]
            ),
        )
    for key, message in store.failures().items():
        assert message == f"seed {int(key[5:])} fails on purpose"
    return done


def test_sigkill_mid_ensemble_then_resume(tmp_path):
    path, n = tmp_path / "run.h5", 20
    expected = {
        realization_key(s): lmpnet.relax(lmpnet.make_network("I", seed=s, nx=10, ny=10))
        for s in range(n)
        if s % 10 != 7
    }
    rng = random.Random(1)
    for _ in range(3):  # during the relaxation, the write or the pause of the nth seed
        args = {"kill_after": "start", "nth": rng.randint(2, 5), "delay": rng.uniform(0, 0.05)}
        _, finished, _ = _run(_relax_writer, path, n, **args)
        assert not finished
        _check_intact(Store(path), expected)
    before = Store(path).done()
    assert 0 < len(before) < len(expected)  # the kills fell mid-ensemble
    started, finished, pid = _run(_relax_writer, path, n)
    assert finished and set(started) == {realization_key(s) for s in range(n)} - before
    store = Store(path)
    assert _check_intact(store, expected) == set(expected)
    assert set(store.failures()) == {"seed_00007", "seed_00017"}
    resumed = f"{provenance.socket.gethostname()}:{pid}"
    for key in store.done():  # what was committed before was not recomputed
        assert (store.read_realization(key).info["written_by"] == resumed) == (key not in before)


def test_sigkill_while_writing_large_arrays_and_consolidating(tmp_path):
    path, n, size = tmp_path / "run.h5", 6, 50_000_000 // 8  # 50 MB per realization
    tmp = tmp_path / "run.h5.d" / "tmp"

    def temporaries() -> set:
        return set(tmp.iterdir()) if tmp.exists() else set()

    verified = {}  # key: (inode, mtime) of the part whose 50 MB were compared

    def check() -> set[str]:
        if not (path.exists() or (tmp_path / "run.h5.d" / "meta.h5").exists()):
            return set()  # killed before the store was created
        store = Store(path)
        for key in store.done():
            stat = (tmp_path / "run.h5.d" / "ok" / f"{key}.h5").stat()
            if verified.get(key) != (stat.st_ino, stat.st_mtime_ns):  # new since last check
                data = store.read_realization(key).arrays["data"]
                assert _same_bits(data, np.arange(size, dtype=float) + int(key[4:])), key
                verified[key] = (stat.st_ino, stat.st_mtime_ns)
        return store.done()

    rng = random.Random(2)
    mid_write = 0
    for round_ in range(5):
        if round_ == 0:  # at a random moment: start-up, create, or a write
            args = {"kill_after": "launch", "delay": rng.uniform(0.0, 0.3)}
        else:  # within the ~50 ms of writing and fsyncing 50 MB
            args = {"kill_after": "start", "nth": rng.randint(1, 2)}
            args["delay"] = rng.uniform(0.0, 0.03)
        before = temporaries()
        _, finished, _ = _run(_big_writer, path, n, size, "write", **args)
        mid_write += bool(temporaries() - before)
        assert not finished
        check()
    assert mid_write >= 1  # some kill left a half-written temporary behind, never read
    before = check()
    started, finished, _ = _run(_big_writer, path, n, size, "write")
    assert finished and set(started) == {f"big_{i:02d}" for i in range(n)} - before
    assert check() == {f"big_{i:02d}" for i in range(n)}

    Store(path).consolidate()
    mid_consolidate = 0
    for _ in range(2):  # killed while rebuilding run.h5: the previous one stays whole
        before = temporaries()
        _, finished, _ = _run(
            _big_writer,
            path,
            n,
            size,
            "consolidate",
            kill_after="consolidate",
            delay=rng.uniform(0.0, 0.3),
        )
        assert not finished
        mid_consolidate += bool(temporaries() - before)
        with h5py.File(path, "r") as f:
            assert sorted(f["realizations"]) == [f"big_{i:02d}" for i in range(n)]
            for i in range(n):
                data = f[f"realizations/big_{i:02d}/data"][()]
                assert _same_bits(data, np.arange(size, dtype=float) + i), i
    assert mid_consolidate >= 1  # some kill fell while the new run file was being written
    Store(path).consolidate()
    assert not temporaries()  # the kills' leftovers are swept


# -- readable without lmpnet -------------------------------------------------------------------

PLAIN_READER = textwrap.dedent(
    """
    import hashlib, json, sys
    sys.modules["lmpnet"] = None  # any import of lmpnet now fails
    import h5py

    with h5py.File(sys.argv[1], "r") as f:
        g = f["realizations/seed_00001"]
        x = g["positions"][()]
        print(json.dumps({
            "sha256": hashlib.sha256(x.tobytes()).hexdigest(),
            "shape": list(x.shape),
            "dtype": str(x.dtype),
            "edges": list(g["network/edges"].shape),
            "scene": f["scene"].asstr()[()],
            "keys": sorted(f["realizations"]),
            "options": json.loads(g.attrs["options"]),
            "converged": bool(g.attrs["converged"]),
            "lammps_version": int(f["provenance"].attrs["lammps_version"]),
            "lmpnet_imported": any(m.startswith("lmpnet") and sys.modules[m] for m in sys.modules),
        }))
    """
)


def test_run_file_is_readable_with_h5py_alone(tmp_path, class_one):
    store = Store.create(tmp_path / "run.h5", SCENE, {"seeds": [1]})
    store.write_realization("seed_00001", *relaxed_to_record(class_one))
    store.consolidate()
    out = subprocess.run(
        [sys.executable, "-c", PLAIN_READER, str(tmp_path / "run.h5")],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    )
    got = json.loads(out.stdout)
    assert got["sha256"] == hashlib.sha256(class_one.positions.tobytes()).hexdigest()
    assert got["shape"] == [2900, 2] and got["dtype"] == "float64" and got["edges"] == [8485, 2]
    assert got["scene"] == SCENE and got["keys"] == ["seed_00001"] and got["converged"]
    assert got["options"] == dict(class_one.options)
    assert got["lammps_version"] == lmpnet.store.lammps_version()
    assert not got["lmpnet_imported"]
