"""The main job end to end on a tiny budget: files, a controller-ready CSV that PyBullet
finds collision-free and within the limits, and clean failures."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from aubo_env.scenario import paper_scenario
from aubo_env.sim import BulletScene

ROOT = Path(__file__).resolve().parents[1]


def run(*args):
    return subprocess.run([sys.executable, str(ROOT / "examples" / "bka_optimize.py"), *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    done = run("--budget", "3030", "--seed", "1", "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    return out, done.stdout


def test_writes_every_file(outputs):
    out, stdout = outputs
    for name in ("result.json", "trajectory.csv", "path3d.png", "joints.png", "convergence.png"):
        assert (out / name).stat().st_size > 0, name
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    result = json.loads((out / "result.json").read_text())
    for key in ("optimizer", "seed", "budget", "evaluations", "duration_s", "feasible", "min_clearance_m",
                "via_points_rad", "segment_durations_s", "history"):
        assert key in result, key
    assert result["feasible"] and result["optimizer"] == "bka" and result["evaluations"] <= 3030
    assert result["duration_s"] >= result["bang_bang_bound_s"]
    assert "collision-free" in stdout and "lower bound" in stdout and "collides" in stdout


def test_csv_is_a_feasible_trajectory_from_start_to_goal(outputs):
    check_csv(outputs[0])


def test_toppra_retiming_is_faster_on_the_same_path_and_still_feasible(tmp_path):
    done = run("--budget", "3030", "--seed", "1", "--out", str(tmp_path), "--quiet", "--retime", "toppra",
               "--no-plots")
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["cubic"] is False and result["retimed"] == "toppra"
    assert result["bang_bang_bound_s"] <= result["duration_s"] < result["cubic_duration_s"]
    assert "no longer cubic" in done.stdout
    check_csv(tmp_path)


def check_csv(out):
    with open(out / "trajectory.csv") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = np.array([[float(v) for v in row] for row in reader])
    assert header == ["t"] + [f"{k}{j}" for k in ("q", "qd", "qdd") for j in range(1, 7)]
    sc = paper_scenario()
    t, q, qd, qdd = rows[:, 0], rows[:, 1:7], rows[:, 7:13], rows[:, 13:19]
    np.testing.assert_allclose(np.diff(t)[:-1], 1 / 250, atol=1e-9)
    assert t[0] == 0.0
    np.testing.assert_allclose(q[0], sc.start, atol=1e-8)
    np.testing.assert_allclose(q[-1], sc.goal, atol=1e-8)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-8)
    assert np.all(np.abs(qd) <= sc.limits.velocity * (1 + 1e-7))
    assert np.all(np.abs(qdd) <= sc.limits.acceleration * (1 + 1e-7))
    assert np.all(np.abs(q) <= sc.limits.position)
    # Velocity integrates to position: the file is self-consistent for a controller.
    trapezoid = 0.5 * (qd[1:] + qd[:-1]) * (1 / 250)
    np.testing.assert_allclose(np.diff(q, axis=0)[:-1], trapezoid[:-1], atol=2e-5)
    scene = BulletScene(sc.link_radius)
    scene.set_obstacles(sc.obstacles)
    for pose in q:
        scene.set_joint_angles(pose)
        assert scene.clearances().min() >= 0
    scene.close()


def test_unplannable_scenario_fails_cleanly(tmp_path):
    # With no via point the only trajectory is the direct cubic, which hits the obstacle.
    done = run("--budget", "60", "--via-points", "0", "--out", str(tmp_path / "x"), "--quiet")
    assert done.returncode == 2
    assert "no feasible trajectory" in done.stderr
    assert not (tmp_path / "x" / "result.json").exists() and not (tmp_path / "x" / "trajectory.csv").exists()


def test_invalid_scenario_file_fails_cleanly(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"start": [0] * 6, "goal": [0, 0, 0, 0, 0, 9], "obstacles": []}))
    done = run("--scenario", str(bad), "--budget", "60", "--out", str(tmp_path / "y"), "--quiet")
    assert done.returncode == 2
    assert "goal[5] = 9.0000 rad is outside the joint limit" in done.stderr


def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    args = ["--budget", "9030", "--seed", "4", "--quiet", "--no-plots"]
    whole = run(*args, "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    out = tmp_path / "killed"
    command = [sys.executable, str(ROOT / "examples" / "bka_optimize.py"), *args, "--out", str(out)]
    child = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not (out / "checkpoint.pkl").exists() and time.time() < deadline:
        time.sleep(0.02)
    time.sleep(0.3)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert not (out / "result.json").exists(), "the run finished before it could be killed"
    resumed = run(*args, "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    a = json.loads((tmp_path / "whole" / "result.json").read_text())
    b = json.loads((out / "result.json").read_text())
    assert a["history"] == b["history"] and a["action"] == b["action"] and a["duration_s"] == b["duration_s"]
    assert (tmp_path / "whole" / "trajectory.csv").read_text() == (out / "trajectory.csv").read_text()


def test_resume_refuses_a_checkpoint_of_another_run(tmp_path):
    assert run("--budget", "630", "--quiet", "--no-plots", "--out", str(tmp_path)).returncode == 0
    done = run("--budget", "930", "--quiet", "--no-plots", "--out", str(tmp_path), "--resume")
    assert done.returncode == 2 and "belongs to another run" in done.stderr
