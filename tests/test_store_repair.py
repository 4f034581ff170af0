"""A store with an unreadable file is repaired, not blocked (issue 16, reliability).

Each case breaks one file of a finished store the way a disk, a copy or a kill can (truncated,
zero-length, random bytes, a part copied over another, a truncated meta or run file, a
truncated summary), then runs the scene again: the bad file is moved aside to
``RESULTS.h5.d/corrupt/`` (named in the report), its realization is computed again, and the
store ends up holding the same bits as an intact run. Nothing good is moved.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from lmpnet.run import read_results, run_scene
from lmpnet.scene import load_scene
from lmpnet.store import Store

# Degrees only: no LAMMPS, a few milliseconds per realization.
SCENE = load_scene("[network]\nkind = 'III'\nnx = 8\nny = 8\nrealizations = 4\n"
                   "[measure]\nquantities = ['degrees']\n")  # fmt: skip


def _run(path):
    return run_scene(SCENE, path, processes=1, progress=False)


@pytest.fixture(scope="module")
def intact(tmp_path_factory):
    folder = tmp_path_factory.mktemp("intact")
    _run(folder / "run.h5")
    return folder


def _bits(store: Store) -> list:
    out = []
    for r in read_results(store):
        out.append((r["seed"], r["degrees"]["degrees"].tobytes(), r["generate"]["edges"].tobytes()))
    return out


def _truncate(file: Path, keep: float = 0.9) -> None:
    size = file.stat().st_size
    with open(file, "r+b") as f:
        f.truncate(int(size * keep))


def _empty(file: Path) -> None:
    file.write_bytes(b"")


def _random(file: Path) -> None:
    file.write_bytes(np.random.default_rng(0).bytes(file.stat().st_size))


BREAK = {
    "truncated part": ("ok/seed_00002.h5", _truncate),
    "zero-length part": ("ok/seed_00002.h5", _empty),
    "random part": ("ok/seed_00002.h5", _random),
    "truncated meta": ("meta.h5", _truncate),
    "truncated summary": ("summary.h5", _truncate),
}


@pytest.fixture
def broken_copy(intact, tmp_path):
    shutil.copytree(intact, tmp_path, dirs_exist_ok=True)
    return tmp_path / "run.h5"


@pytest.mark.parametrize("case", list(BREAK))
def test_a_broken_file_is_moved_aside_and_recomputed(intact, broken_copy, case):
    name, damage = BREAK[case]
    bad = Path(f"{broken_copy}.d") / name
    good = {p.name: p.read_bytes() for p in Path(f"{broken_copy}.d/ok").iterdir() if p != bad}
    damage(bad)
    if name.startswith("ok/"):
        broken_copy.unlink()  # else the run file's copy of the realization is used
    report = _run(broken_copy)
    assert report.ok, report.text()
    assert len(report.repaired) == 1 and str(bad) in report.repaired[0], report.repaired
    assert "moved aside" in report.text() and str(bad) in report.text()
    aside = list(Path(f"{broken_copy}.d/corrupt").iterdir())
    assert len(aside) == 1
    if name.startswith("ok/"):
        assert report.computed == ("seed_00002",)
    else:
        assert report.computed == ()
    store = Store(broken_copy)
    assert _bits(store) == _bits(Store(intact / "run.h5"))
    for part, data in good.items():  # no good part was touched
        assert Path(f"{broken_copy}.d/ok/{part}").read_bytes() == data
    with h5py.File(broken_copy, "r") as f:  # the run file is whole again
        assert sorted(f["realizations"]) == [f"seed_{i:05d}" for i in range(4)]
    assert _run(broken_copy).repaired == ()  # repaired once, for good


def test_a_broken_part_held_by_the_run_file_is_read_from_it(intact, broken_copy):
    _truncate(Path(f"{broken_copy}.d/ok/seed_00001.h5"))
    report = _run(broken_copy)
    assert report.computed == () and "read from the run file" in report.repaired[0]
    assert _bits(Store(broken_copy)) == _bits(Store(intact / "run.h5"))


def test_a_part_copied_over_another_is_moved_aside(intact, broken_copy):
    parts = Path(f"{broken_copy}.d/ok")
    shutil.copyfile(parts / "seed_00003.h5", parts / "seed_00002.h5")  # was a KeyError
    broken_copy.unlink()
    report = _run(broken_copy)
    assert report.computed == ("seed_00002",)
    assert "does not hold 'realizations/seed_00002'" in report.repaired[0]
    assert _bits(Store(broken_copy)) == _bits(Store(intact / "run.h5"))


def test_a_truncated_run_file_is_rebuilt_from_the_parts(intact, broken_copy):
    _truncate(broken_copy, 0.5)
    with pytest.raises(OSError, match=r"run.h5 cannot be read .*Store.repair\(\)"):
        Store(broken_copy).done()
    report = _run(broken_copy)
    assert report.computed == () and "rebuilt from the parts" in report.repaired[0]
    assert _bits(Store(broken_copy)) == _bits(Store(intact / "run.h5"))


def test_meta_and_run_file_both_truncated_are_made_again(intact, broken_copy):
    _truncate(Path(f"{broken_copy}.d/meta.h5"))
    _truncate(broken_copy)
    report = _run(broken_copy)
    assert len(report.repaired) == 2 and report.computed == ()  # the parts were kept
    assert Store(broken_copy).scene_text == SCENE.source
    assert _bits(Store(broken_copy)) == _bits(Store(intact / "run.h5"))


def test_the_cli_names_the_file_and_succeeds(intact, broken_copy, tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.source)
    bad = Path(f"{broken_copy}.d/ok/seed_00001.h5")
    _truncate(bad)
    lmpnet = Path(sys.executable).parent / "lmpnet"
    # The same scene text, so the store is resumed (not refused as another scene's).
    done = subprocess.run([str(lmpnet), "run", str(scene), "--out", str(broken_copy), "-p", "1",
                           "--no-progress"], capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert str(bad) in done.stdout and "moved aside" in done.stdout


def test_a_store_that_cannot_be_rebuilt_is_named(tmp_path):
    path = tmp_path / "alone.h5"
    path.write_bytes(b"\x89HDF\r\n\x1a\n" + os.urandom(100))  # no parts folder to rebuild from
    with pytest.raises(OSError, match=r"alone\.h5"):
        Store(path)
