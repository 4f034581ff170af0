"""The benchmarks still run: each one's ``--quick`` smoke run, on small networks, to the end.

Benchmarks measure and never assert; these tests only check that a change in lmpnet did not
break a benchmark's script (both of the ones below once stopped with an error that no test
saw: ``rank`` of class I's lengths, all equal after a harmonic relaxation).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _quick(script: str, tmp_path: Path) -> str:
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), "--quick", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_stage_breakdown_runs(tmp_path):
    _quick("stage_breakdown.py", tmp_path)
    text = (tmp_path / "stage_breakdown.md").read_text()
    assert "| minimize |" in text and "| shear |" in text


@pytest.mark.slow
def test_accuracy_vs_time_runs(tmp_path):
    _quick("accuracy_vs_time.py", tmp_path)
    text = (tmp_path / "accuracy_vs_time.md").read_text()
    assert "### harmonic: worst error over classes I-IV" in text and "Pareto" in text
