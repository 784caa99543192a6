"""Benchmarks are not tests, but each must run: a smoke run at tiny sizes."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmarks_run_at_tiny_size_and_print_their_tables():
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick"],
                          capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert done.returncode == 0, done.stderr
    assert "batched / PyBullet" in done.stdout
    assert "BKA's pull toward the origin" in done.stdout
    assert "median / bang-bang bound" in done.stdout
