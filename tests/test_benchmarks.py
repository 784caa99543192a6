"""Benchmarks are not tests, but each must run: a smoke run at tiny sizes, one benchmark a
test (so that a parallel test run spreads them over its workers)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Each benchmark of ``benchmarks/run.py --only`` and what its table must print.
PRINTS = {
    "throughput": ["## Trajectory evaluations per second", "batched / PyBullet"],
    "plans": ["## Plan quality", "### The same tasks with the real arm's envelope"],
    "main": ["## The main job"],
    "cycle": ["## Whole cycles"],
    "cycle-suite": ["## The cycle suite", "| `examples/cycles/pick_place.yaml` |",
                    "Median ratio to the relaxed bound"],
    "gap": ["## The gap to the limit"],
    "league": ["## The optimiser league: CEC-2022"],
    "quality": ["BKA's pull toward the origin", "median / bang-bang bound"],
    "warm": ["## The kept random-task policies"],
    "threshold": ["## The plan selectors' likely form", "| the fastest at least 0.97 likely |"],
    "cap": ["## The polish's cap on a solve's trial points", "| final time moved by the cap"],
    "jerk": ["## Jerk and TCP speed limits", "### Where the stop knots sit", "episodes / CPU s"],
    "many": ["## plan_many", "equal those on 1, bit for bit", "| 2 | 2 |"],
    "recheck": ["## The 1 ms re-check", "| main_job | 702 |"],
    "replan": ["## The committed examples planned again", "| main_job | BLAS Sandybridge |"],
    "envs": ["## The envs' speed", "| AuboTrajectoryRandom-v0 | batched draws |"],
    "anytime": ["## Anytime: the best strict plan within a time limit", "| paper task | 0.1 |"],
    "fast": ["## The fast path: a stored plan polished", "| sphere tasks | 2 | 2 | 2 |", "| cells | 2 |"],
}


@pytest.mark.parametrize("name", sorted(PRINTS))
def test_each_benchmark_runs_at_tiny_size_and_prints_its_table(name):
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick", "--only", name],
                          capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert done.returncode == 0, done.stderr
    for text in PRINTS[name]:
        assert text in done.stdout, f"{name}: {text!r} not printed"


def test_every_mutation_finds_its_text_exactly_once():
    """benchmarks/mutations.py breaks the code at each mutation's exact text: a text the
    code no longer holds (moved, reworded) would silently test nothing."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from mutation_list import MUTATIONS

    lost = [m.name for m in MUTATIONS if (ROOT / m.path).read_text().count(m.old) != 1]
    assert lost == []
