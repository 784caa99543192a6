"""The RL baseline and the comparison, on tiny budgets: they run, save, load, evaluate,
write their files, and repeat themselves exactly."""

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # the rl extra; CI installs it

from optimizers import compare, rl  # noqa: E402


def test_hyperparams_files_have_every_algorithm_and_env():
    for algo in rl.ALGORITHMS:
        for env_id in ("AuboTrajectory-v0", "AuboTrajectoryRandom-v0"):
            assert rl.load_hyperparams(algo, env_id)["n_timesteps"] > 0
    with pytest.raises(ValueError, match="algorithm must be one of"):
        rl.load_hyperparams("dqn", "AuboTrajectory-v0")


@pytest.mark.parametrize("algo", ["sac", "ppo", "td3"])
def test_short_training_runs_saves_loads_and_evaluates(algo, tmp_path):
    result = rl.train(algo, "AuboTrajectoryRandom-v0", steps=300, seed=0, out=tmp_path, eval_freq=150,
                      n_eval_episodes=2, progress=False)
    assert result.model_path.exists() and (tmp_path / "progress.csv").exists()
    assert (tmp_path / "evaluations.npz").exists() and (tmp_path / "train.monitor.csv").exists()
    assert len(result.history) == 300
    model = rl.load(result.model_path)
    rows = rl.evaluate_policy(model, [100_000, 100_001])
    assert len(rows) == 2 and all(r["action"].shape == (15,) for r in rows)
    again = rl.evaluate_policy(rl.load(result.model_path), [100_000, 100_001])
    np.testing.assert_array_equal(rows[0]["action"], again[0]["action"])


def test_warm_start_report_runs():
    model = rl.load(rl.train("ppo", "AuboTrajectoryRandom-v0", steps=200, seed=0, out="/tmp/aubo_ppo_test",
                             eval_freq=200, n_eval_episodes=1, progress=False).model_path)
    report = rl.policy_report(model, [100_000], bka_budget=330, progress=False)
    assert report["tasks"] == 1 and 0 <= report["policy_feasible_rate"] <= 1
    assert report["rows"][0]["bka_feasible"] in (True, False)


def strip_wall_time(table: str) -> list[str]:
    return [line.rsplit("|", 2)[0] for line in table.splitlines()]


def test_comparison_runs_end_to_end_and_repeats_exactly(tmp_path):
    kwargs = {"budget": 300, "seeds": 2, "rl_seeds": 1, "rl_tasks": 1, "tasks": 1,
              "methods": ("bka", "cmaes", "random", "sac", "ppo"), "progress": False}
    first = compare.run(tmp_path / "a", **kwargs)
    for name in ("table.md", "compare.json", "convergence.png", "runs.jsonl"):
        assert (tmp_path / "a" / name).stat().st_size > 0
    second = compare.run(tmp_path / "b", **kwargs)
    assert strip_wall_time((tmp_path / "a" / "table.md").read_text()) == strip_wall_time(
        (tmp_path / "b" / "table.md").read_text())
    assert [r["best_s"] for r in first["runs"]] == [r["best_s"] for r in second["runs"]]
    data = json.loads((tmp_path / "a" / "compare.json").read_text())
    methods = {s["method"] for s in data["summary"]}
    assert methods == set(kwargs["methods"])
    # RL ran on the paper task only, with one seed: the table says so.
    rl_rows = [s for s in data["summary"] if s["method"] in ("sac", "ppo")]
    assert all(s["task"] == "paper" and s["runs"] == 1 for s in rl_rows)
    # Resuming a finished comparison runs nothing new.
    lines = (tmp_path / "a" / "runs.jsonl").read_text().count("\n")
    compare.run(tmp_path / "a", **kwargs)
    assert (tmp_path / "a" / "runs.jsonl").read_text().count("\n") == lines
