"""The repository's own files: no merge left half done.

A merge whose conflicts were committed unresolved leaves ``<<<<<<<`` / ``>>>>>>>`` lines in a
file (it happened once, in the README and the CHANGELOG): every tracked text file is scanned.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tracked() -> list[Path]:
    try:
        done = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                              check=True, timeout=60)  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout (an installed copy): nothing to scan")
    return [ROOT / name for name in done.stdout.decode().split("\0") if name]


def test_no_conflict_markers_in_tracked_files():
    found = []
    for path in _tracked():
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except (UnicodeDecodeError, FileNotFoundError, IsADirectoryError):
            continue  # binary (figures, stores) or removed in the work tree
        for n, line in enumerate(lines, 1):
            if line.startswith(("<<<<<<< ", ">>>>>>> ")):
                found.append(f"{path.relative_to(ROOT)}:{n}: {line}")
    assert not found, "unresolved merge conflicts:\n" + "\n".join(found)
