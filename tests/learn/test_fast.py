"""The fast path (optimizers.learn.fast): a stored plan polished, or the full pipeline.

The tasks are validation seeds (400000 on), where the fast path's choices were made; its
reported figures come from another set (benchmarks/fast_path.py)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from helpers import refused

from aubo_env.geometry.primitives import Sphere
from aubo_env.scenario.random_tasks import random_scenario
from optimizers.learn.fast import CELL_LIBRARY, SPHERE_LIBRARY, library_for, plan_fast
from optimizers.planning.planner import PYBULLET_AGREEMENT, plan


def sphere_task(seed: int):
    return random_scenario(np.random.default_rng(seed))


def crowded(task):
    """The task with seven small spheres high above the arm: more than any library holds."""
    far = tuple(Sphere(np.array([0.4 + 0.01 * i, -0.5, 0.9]), 0.02) for i in range(7))
    return dataclasses.replace(task, obstacles=far)


@pytest.fixture(scope="module")
def stored():
    """A task whose nearest stored plans hold: the fast path, and the full pipeline."""
    task = sphere_task(400_000)
    return plan_fast(task, progress=False), plan(task, progress=False)


def test_a_covered_task_is_planned_by_one_polish_at_the_full_pipelines_time(stored):
    fast, full = stored
    assert fast.source == "fast path" and fast.settings["fast_path"]["taken"]
    assert fast.evaluations <= 3 < 100 < full.evaluations
    assert fast.trajectory.duration <= 1.01 * full.trajectory.duration
    margin = fast.settings["clearance_margin"]
    assert fast.exact_clearances[0] >= margin - PYBULLET_AGREEMENT  # PyBullet's own distance, every 1 ms


def test_where_the_stored_plans_do_not_serve_the_full_pipeline_plans():
    """Seed 400002: the best stored plan lies beyond the pipeline's gate, so the runs follow."""
    task = sphere_task(400_002)
    fast = plan_fast(task, progress=False)
    assert fast.source != "fast path" and not fast.settings["fast_path"]["taken"]
    assert "not taken" in fast.settings["fast_path"]["why"]
    assert fast.evaluations > 1_000
    assert fast.trajectory.duration <= 1.01 * plan(task, progress=False).trajectory.duration


def test_the_libraries_cover_what_the_docstring_says():
    task = sphere_task(400_000)
    assert library_for(task)[0] is not None and library_for(task)[1].startswith("the random-task library")
    assert len(library_for(task)[0]) == sum(1 for line in SPHERE_LIBRARY.read_text().splitlines()
                                            if '"obs"' in line) > 1000
    cell = random_scenario(np.random.default_rng(400_000), 6, cell=True)
    assert any(o.kind != "sphere" for o in cell.obstacles)
    assert library_for(cell)[1] == "the random-cell library" and CELL_LIBRARY.is_file()
    library, why = library_for(crowded(task))
    assert library is None and why == "7 obstacles, more than the stored cells' 6"


def test_an_uncovered_task_is_plan_itself_bit_for_bit():
    task = crowded(sphere_task(400_000))
    fast = plan_fast(task, budget=300, progress=False)
    assert fast.settings["fast_path"] == {"library": None, "taken": False,
                                          "why": "not covered: 7 obstacles, more than the stored cells' 6"}
    assert np.array_equal(fast.action, plan(task, budget=300, progress=False).action)


def test_the_fast_path_takes_plans_arguments_only():
    with pytest.raises(ValueError, match="optimizer is plan\\(\\)'s"):
        plan_fast(None, optimizer="bka")
    with pytest.raises(ValueError, match="policy is plan\\(\\)'s"):
        plan_fast(None, policy=object())


def test_the_command_line_fast_path_writes_its_source(tmp_path, capsys):
    from optimizers.app.cli import main

    task = tmp_path / "task.yaml"  # JSON is YAML
    task.write_text(json.dumps(sphere_task(400_000).to_dict()))
    out = tmp_path / "out"
    argv = ["optimize", "--fast", "--scenario", str(task), "--no-plots", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    record = json.loads((out / "result.json").read_text())
    assert record["source"] == "fast path" and record["fast_path"]["taken"]
    assert record["fast_path"]["library"].startswith("the random-task library")
    words = refused(capsys, ["optimize", "--fast", "--optimizer", "bka", "--out", str(tmp_path / "b")])
    assert "--fast plans with the default pipeline and a stored plan: drop --optimizer" in words
    words = refused(capsys, ["optimize", "--fast", "--scenario", "examples/cycle.yaml", "--out",
                             str(tmp_path / "c")])
    assert "--fast plans single motions from stored plans" in words
