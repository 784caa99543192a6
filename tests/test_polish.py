"""The gradient polish (optimizers/polish.py) and the pipeline's polish stage.

Facts are independent of the code under test: the spline's own samples
(CubicTrajectory), PyBullet's distances every millisecond, and a search given four times
the episodes without the polish.
"""

from __future__ import annotations

import numpy as np
import pytest

from aubo_env.scenario import Scenario, as_scenario
from aubo_env.trajectory import CubicTrajectory
from optimizers.driver import minimize
from optimizers.objective import EpisodeObjective
from optimizers.pipeline import make_pipeline, pipeline_env_kwargs
from optimizers.polish import PolishStats, SplineRows


def test_the_spline_rows_are_the_splines_own_samples():
    rng = np.random.default_rng(0)
    k = 5
    knots = rng.uniform(-1, 1, (k + 2, 6))
    total = 1.7  # s
    traj = CubicTrajectory(knots, np.full(k + 1, total / (k + 1)))
    u = rng.uniform(0, 1, 40)
    q, qd, _ = traj.sample(u * total)
    rows_q, rows_qd = SplineRows(k).position_velocity(u)
    np.testing.assert_allclose(rows_q @ knots, q, atol=1e-12)
    np.testing.assert_allclose(rows_qd @ knots / total, qd, atol=1e-12)  # d/dt = d/du / T
    ends = SplineRows(k).acceleration_ends() @ knots / total**2
    t_ends = np.concatenate([[i * total / (k + 1), (i + 1) * total / (k + 1) - 1e-12] for i in range(k + 1)])
    np.testing.assert_allclose(ends, traj.sample(t_ends)[2], atol=1e-6)


def _search(scenario, budget: int, polish: bool, seed: int = 0):
    objective = EpisodeObjective("AuboTrajectory-v0", scenario, **pipeline_env_kwargs())
    opt = make_pipeline(scenario)
    if not polish:
        opt.polish = None
    return minimize(objective, objective.bounds, opt, budget, seed, progress=False), objective


def test_the_polish_beats_a_search_given_four_times_the_episodes():
    short, objective = _search(None, 1_530, polish=True)
    long, _ = _search(None, 6_030, polish=False)
    assert short.f < 0.99 * long.f  # the polish does in one stage what the crawl does not in 4x
    assert short.evaluations <= 1_530
    assert objective.episode.evaluate(np.asarray(short.x, np.float32)[None])["feasible"][0]


def _pybullet_strict(scenario, env_kwargs, action) -> tuple[np.ndarray, bool]:
    import gymnasium as gym

    env = gym.make("AuboTrajectory-v0", scenario=scenario, **env_kwargs).unwrapped
    try:
        _, _, _, _, info = env.step(np.asarray(action, np.float32))
        traj = info["trajectory"]
        exact = env.exact_clearances(traj, dt=0.001)
    finally:
        env.close()
    t = np.append(np.arange(0.0, traj.duration, 0.001), traj.duration)
    q, qd, qdd = traj.sample(t)
    lim = scenario.limits
    within = bool(np.all(np.abs(q) <= lim.position) and np.all(np.abs(qd) <= lim.velocity * (1 + 1e-9))
                  and np.all(np.abs(qdd) <= lim.acceleration * (1 + 1e-9)))
    return exact, within and info["feasible"]


@pytest.mark.parametrize("obstacle", [
    {"type": "box", "center": [0.30, 0.70, 0.20], "size": [0.16, 0.16, 0.16]},
    {"type": "cylinder", "center": [0.30, 0.70, 0.20], "radius": 0.08, "length": 0.3},
])
def test_a_polished_plan_keeps_the_margin_from_boxes_and_cylinders_by_pybullet(obstacle):
    paper = as_scenario(None)
    scenario = Scenario(paper.start, paper.goal, [obstacle], link_radius=0.05)
    result, objective = _search(scenario, 1_530, polish=True)
    exact, strict = _pybullet_strict(scenario, pipeline_env_kwargs(), result.x)
    assert strict
    assert exact[0] >= 0.001 - 2e-4 and exact[1] >= 0.001 - 2e-4 and exact[2] >= 0.0


def test_a_candidate_the_certified_check_refuses_leaves_the_search_best(monkeypatch):
    """A polish whose candidates all collide (the straight line through the sphere): the
    pipeline keeps what the search found, after its three tries."""
    from optimizers import pipeline

    def colliding(self, offsets, delta):
        return np.zeros_like(offsets), PolishStats()

    unpolished, _ = _search(None, 1_527, polish=False)
    monkeypatch.setattr(pipeline.Polisher, "candidate", colliding)
    keep = []
    objective = EpisodeObjective("AuboTrajectory-v0", None, **pipeline_env_kwargs())
    result = minimize(objective, objective.bounds, make_pipeline(), 1_530, 0, progress=False,
                      callback=lambda o: keep[:1] or keep.append(o))
    assert result.f == unpolished.f  # the search's best stands
    tries = keep[0].polish_record
    assert len(tries) == 3 and all(t["cost"] > 30.0 for t in tries)  # each scored: in collision
    assert [t["delta_m"] for t in tries] == pytest.approx([0.001, 0.0015, 0.002])
