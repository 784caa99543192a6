"""Sweeps: a Dask LocalCluster of 2 workers equals the sequential run, results stream to
the file, an interrupted sweep runs only what is missing, bad grids are named."""

import json

import numpy as np
import pytest

from optimizers.sweep import load_grid, run_sweep

GRID = """
scenarios: [paper, random:1]
optimizers: [bka, cmaes]
seeds: [0, 1]
budget: 240
num_via_points: 1
"""


@pytest.fixture
def grid(tmp_path):
    path = tmp_path / "grid.yaml"
    path.write_text(GRID)
    return load_grid(path)


def test_local_cluster_of_two_equals_sequential_and_resumes(grid, tmp_path):
    sequential = run_sweep(grid, tmp_path / "seq.jsonl", sequential=True, progress=False)
    assert len(sequential) == 8
    # An interrupted sweep: three jobs made it to the file, the last line was cut mid-write.
    lines = (tmp_path / "seq.jsonl").read_text().splitlines()
    partial = tmp_path / "dask.jsonl"
    partial.write_text("\n".join(lines[:3]) + "\n" + lines[3][:40])
    distributed = run_sweep(grid, partial, workers=2, progress=False)
    for a, b in zip(sequential, distributed, strict=True):
        assert (a["scenario"], a["optimizer"], a["seed"]) == (b["scenario"], b["optimizer"], b["seed"])
        assert a["best_cost"] == b["best_cost"]
        np.testing.assert_array_equal(a["action"], b["action"])
    rows = [json.loads(line) for line in partial.read_text().splitlines()[4:]]
    assert len(rows) == 5  # only the five missing jobs ran
    assert run_sweep(grid, partial, workers=2, progress=False) == distributed  # nothing left to do


@pytest.mark.parametrize("text, message", [
    ("scenarios: [paper]\noptimizers: [bka]\nseeds: [0]\nbudget: -5\n", "budget"),
    ("scenarios: [paper]\noptimizers: [newton]\nseeds: [0]\n", "unknown optimizers"),
    ("scenarios: [random:x]\noptimizers: [bka]\nseeds: [0]\n", "random:N"),
    ("scenarios: []\noptimizers: [bka]\nseeds: [0]\n", "scenarios must be a non-empty list"),
    ("scenarios: [paper]\noptimizers: [bka]\nseeds: [0]\nspeed: 3\n", "unknown sweep keys"),
])
def test_bad_grids_are_named(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_grid(path)
