"""The gradient polish (optimizers/planning/polish.py) and the pipeline's polish stage.

Facts are independent of the code under test: the spline's own samples
(CubicTrajectory), PyBullet's distances every millisecond, and a search given four times
the episodes without the polish.
"""

from __future__ import annotations

import numpy as np
import pytest

from aubo_env.motion.trajectory import CubicTrajectory
from aubo_env.scenario.scenario import Scenario, as_scenario
from optimizers.planning.pipeline import pipeline_env_kwargs
from optimizers.planning.polish import PolishStats
from optimizers.planning.setup import make_pipeline
from optimizers.planning.spline_rows import SplineRows
from optimizers.search.driver import minimize
from optimizers.search.objective import EpisodeObjective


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
    # 0.6813 measured (0.7001 s against 1.0276 s): the polish does in one stage what the
    # crawl does not in 4x the episodes.
    assert short.f < 0.69 * long.f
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
    pipeline keeps what the search found, after its three tries in each of its runs."""
    from optimizers.planning import pipeline

    def colliding(self, offsets, delta):
        return np.zeros_like(offsets), PolishStats()

    # The same runs without the polish's reserved episodes: 3 runs of 510 - 3.
    unpolished, _ = _search(None, 1_521, polish=False)
    monkeypatch.setattr(pipeline.Polisher, "candidate", colliding)
    keep = []
    objective = EpisodeObjective("AuboTrajectory-v0", None, **pipeline_env_kwargs())
    result = minimize(objective, objective.bounds, make_pipeline(), 1_530, 0, progress=False,
                      callback=lambda o: keep[:1] or keep.append(o))
    assert result.f == unpolished.f  # the search's best stands
    tries = keep[0].polish_record
    assert len(tries) == 9 and all(t["cost"] > 30.0 for t in tries)  # each scored: in collision
    assert [t["run"] for t in tries] == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert [t["delta_m"] for t in tries] == pytest.approx([0.001, 0.0015, 0.002] * 3)


def test_the_velocity_peaks_are_the_splines_sampled_maxima():
    rng = np.random.default_rng(1)
    k = 4
    knots = rng.uniform(-1, 1, (k + 2, 6))
    rows = SplineRows(k)
    at, speed = rows.velocity_peaks(knots)
    traj = CubicTrajectory(knots, np.full(k + 1, 1.0 / (k + 1)))  # T = 1: d/dt = d/du
    for s in range(k + 1):
        t = np.linspace(s / (k + 1), (s + 1) / (k + 1) - 1e-12, 20_001)
        qd = traj.sample(t)[1]
        inner = np.abs(qd).max(axis=0)
        # the vertex (or an end when it lies outside): at most the sampled maximum, and the
        # maximum itself where it is inside the segment
        assert np.all(np.abs(speed[s]) <= inner * (1 + 1e-7))  # the samples are 1e-5 apart
        interior = (np.abs(qd[0]) < inner - 1e-6) & (np.abs(qd[-1]) < inner - 1e-6)
        np.testing.assert_allclose(np.abs(speed[s])[interior], inner[interior], rtol=1e-6)
        np.testing.assert_allclose(np.einsum("jk,kj->j", at[s], knots), speed[s], atol=1e-12)


def test_the_polish_reaches_the_least_time_a_grid_search_finds():
    """No obstacle, only joint 1 moving, two via points: the least time of the clamped
    spline is a 2-D problem a grid search solves with the spline's own exact peaks."""
    from aubo_env.kinematics.robot import JointLimits
    from aubo_env.motion.trajectory import min_feasible_scale, spline_coefficients
    from optimizers.planning.polish import polish

    start = np.deg2rad([0.0, 0.0, 90.0, 0.0, 90.0, 0.0])
    goal = start + np.array([2.0, 0, 0, 0, 0, 0])
    scenario = Scenario(start, goal, [], link_radius=0.05)
    lim = JointLimits()
    grid = np.linspace(0.0, 2.0, 401)
    a, b = np.meshgrid(grid, grid, indexing="ij")
    knots = np.repeat(np.stack([start, start, start, goal])[None], a.size, axis=0)
    knots[:, 1, 0] += a.ravel()
    knots[:, 2, 0] += b.ravel()
    unit = np.full((a.size, 3), 1.0)
    least = min_feasible_scale(spline_coefficients(knots, unit), unit, lim.velocity, lim.acceleration)
    line = np.stack([start, start + (goal - start) / 3, start + 2 * (goal - start) / 3, goal])
    polished, _ = polish(scenario, line, np.zeros(3))
    traj = CubicTrajectory(polished, np.full(3, 1.0))
    found = float(min_feasible_scale(traj.coefficients[None], traj.durations[None], lim.velocity,
                                     lim.acceleration)[0])
    assert found <= least.min() * (1 + 2e-4)  # the grid's step is 5 mrad: it is not exact either
    assert found >= least.min() * (1 - 2e-3)


def test_a_solve_the_callers_check_refuses_keeps_more_clearance():
    """The caller's check here is PyBullet's: at least 3 mm of obstacle clearance every
    millisecond.  The polish, told 1 mm, ends where PyBullet finds the 3 mm."""
    import gymnasium as gym

    from optimizers.planning.polish import polish

    paper = as_scenario(None)
    found, _ = _search(paper, 1_527, polish=False)
    env = gym.make("AuboTrajectory-v0", scenario=paper, **pipeline_env_kwargs()).unwrapped
    knots = env.unwrapped.episode.decode(np.asarray(found.x, np.float32)[None])[0][0]

    def pybullet_3mm(q_knots):
        traj = CubicTrajectory(q_knots, np.full(len(q_knots) - 1, 1.0))
        return bool(env.exact_clearances(traj, dt=0.001)[0] >= 0.003)

    try:
        polished, stats = polish(paper, knots, np.array([0.001, 0.001, 0.0]), certify=pybullet_3mm)
        assert polished is not None and stats.refused >= 1
        traj = CubicTrajectory(polished, np.full(len(polished) - 1, 1.0))
        assert env.exact_clearances(traj, dt=0.001)[0] >= 0.003
    finally:
        env.close()


def test_the_polish_reads_exact_clearances_within_its_band():
    """The polish's clearance calls let far shapes stand in by bounds (reading_cull): against
    the exact distances (no cull), every value within the band it reads (a margin plus
    NEAR plus CULL_ROOM) is exact, and every other one a lower bound above that band.  The
    shelf: a gripper's boxes among boards, where a box's separating-axis stand-in is live."""
    from pathlib import Path

    from optimizers.planning.polish import CULL_ROOM, NEAR, reading_cull

    sc = Scenario.load(Path(__file__).resolve().parents[2] / "examples" / "shelf.yaml")
    model = sc.collision
    rng = np.random.default_rng(3)
    s = rng.uniform(0, 1, 3000)
    q = (sc.start[:, None] + s[None] * (sc.goal - sc.start)[:, None]) + rng.normal(0, 0.25, (6, s.size))
    exact = model.clearances(q)
    for need in (0.001, 0.01):
        read = model.clearances(q, None, reading_cull(need))
        band = exact <= need + NEAR + CULL_ROOM
        assert np.array_equal(read[band], exact[band])
        assert np.all(read[~band] > need + NEAR + CULL_ROOM) and np.all(read <= exact + 1e-12)
        tool = [k for k, kind in enumerate(model.kinds) if kind.name == "obstacle: tool"][0]
        assert np.count_nonzero(band[tool]) > 100  # the tool's rows are in the band, and
        assert np.count_nonzero(read[tool] < exact[tool] - 1e-9) > 20  # stand in beyond it


def test_a_stalled_solve_stops_after_its_trial_points(monkeypatch):
    """From the straight line through the paper's obstacle the solves' line searches keep
    rejecting steps: uncapped, a solve spends more than 31 trial points; with MAX_TRIALS =
    20 each stops within one iteration's line search (SLSQP tries at most 10 points a
    search) of 20, and is counted as stalled."""
    import optimizers.planning.polish as polish_module

    paper = as_scenario(None)
    share = np.arange(1, 7) / 7
    line = np.vstack([paper.start, paper.start + share[:, None] * (paper.goal - paper.start), paper.goal])
    spent = {}
    for cap in (20, 10**9):
        monkeypatch.setattr(polish_module, "MAX_TRIALS", cap)
        _, stats = polish_module.polish(paper, line, np.array([0.001, 0.001, 0.0]))
        spent[cap] = stats
    assert max(spent[20].trials) <= 20 + 11 and spent[20].stalled >= 1
    assert max(spent[10**9].trials) > 31 and spent[10**9].stalled == 0


def _least_time(knots: np.ndarray, limits) -> float:
    """The least motion time (s) of the spline through ``knots`` at equal segment times
    within ``limits``: the episode's own timing (min_feasible_scale), not the polish's."""
    from aubo_env.motion.trajectory import min_feasible_scale

    traj = CubicTrajectory(knots, np.full(len(knots) - 1, 1.0))
    scale = min_feasible_scale(traj.coefficients[None], traj.durations[None], limits.velocity,
                               limits.acceleration)
    return float(scale[0]) * (len(knots) - 1)


@pytest.mark.parametrize("dist", [0.1, 1.0, 2.0])
def test_the_polish_returns_the_fastest_of_its_clean_solves(dist):
    """Free space, a start 1.5 rad out of its way on joints 4 and 6: the trust region lets
    each solve move 0.3 rad, so the polish reaches the short way in several clean solves,
    each faster.  The caller's check sees every clean solve (it accepts them all): the
    polish returns the fastest of them, by the episode's own timing."""
    from aubo_env.kinematics.robot import JointLimits
    from optimizers.planning.polish import polish

    start = np.deg2rad([0.0, 0.0, 90.0, 0.0, 90.0, 0.0])
    goal = start + np.array([dist, 0.0, 0.0, 0.0, 0.0, 0.0])
    scenario = Scenario(start, goal, [], link_radius=0.05)
    knots = np.vstack([start, start + np.array([[1 / 3], [2 / 3]]) * (goal - start), goal])
    knots[1:-1, 3] += 1.5
    knots[1:-1, 5] -= 1.5
    lim = JointLimits()
    seen = []
    def accept(k):  # the caller's check: records each clean solve's time, accepts it
        seen.append(_least_time(k, lim))
        return True

    polished, _ = polish(scenario, knots, np.zeros(3), certify=accept)
    assert len(seen) >= 4 and seen[0] > 1.5 * min(seen)  # the first clean solve is far from the best
    assert _least_time(polished, lim) == pytest.approx(min(seen), rel=1e-12)
    # and the best is the short way: the least time of the polish from the straight line,
    # which a grid search holds (test_the_polish_reaches_the_least_time_a_grid_search_finds)
    line = np.vstack([start, start + np.array([[1 / 3], [2 / 3]]) * (goal - start), goal])
    direct, _ = polish(scenario, line, np.zeros(3))
    assert _least_time(polished, lim) == pytest.approx(_least_time(direct, lim), rel=1e-6)


@pytest.mark.parametrize(("acceleration", "dist"), [(None, 0.2), (None, 2.0), (1.0, 0.5), (0.5, 2.0)])
def test_a_polish_from_its_own_result_ends_at_its_first_step(acceleration, dist):
    """The solve starts at the start's exact least time (the velocity peaks, the knots and
    the acceleration at the segment ends: T = sqrt(|q''(u)| / amax) for the last).  From
    a polished spline, its own optimum, one solve of at most two SLSQP iterations gives it
    back (to rounding): a start time off its least one (too short: infeasible; too long:
    not optimal) costs SLSQP iterations to correct, 5 to 34 here.  Acceleration-bound
    optima with motion times below and (low limits) above 1 s."""
    from aubo_env.kinematics.robot import JointLimits
    from optimizers.planning.polish import polish

    lim = JointLimits() if acceleration is None else JointLimits(acceleration=np.full(6, acceleration))
    start = np.deg2rad([0.0, 0.0, 90.0, 0.0, 90.0, 0.0])
    goal = start + np.array([dist, 0.3 * dist, 0.0, 0.0, 0.0, 0.0])
    scenario = Scenario(start, goal, [], link_radius=0.05, limits=lim)
    line = np.vstack([start, start + np.array([[1 / 3], [2 / 3]]) * (goal - start), goal])
    polished, _ = polish(scenario, line, np.zeros(3))
    again, stats = polish(scenario, polished, np.zeros(3))
    assert stats.solves == 1 and stats.iterations <= 2
    np.testing.assert_allclose(again, polished, atol=1e-12, rtol=0)


def test_a_resumed_polish_goes_on_from_a_cut_solves_clean_best(monkeypatch):
    """Free space, the start 1.5 rad out of its way, a trust region wider than the joints'
    range and every solve cut at 2 SLSQP iterations (each ends at its cap: a failed solve,
    two end the polish): restarted, the second solve starts where the first did and ends
    where it ended (1.44 s measured); resumed (the cycle's legs), it starts at the first's
    clean end and gets near the least time (0.73 s; 0.69 s uncut).  Times by the episode's
    own timing."""
    import optimizers.planning.polish as polish_module
    from aubo_env.kinematics.robot import JointLimits
    from optimizers.planning.spline_rows import KnotMap

    start = np.deg2rad([0.0, 0.0, 90.0, 0.0, 90.0, 0.0])
    goal = start + np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    scenario = Scenario(start, goal, [], link_radius=0.05)
    knots = np.vstack([start, start + np.array([[1 / 3], [2 / 3]]) * (goal - start), goal])
    knots[1:-1, 3] += 1.5
    knots[1:-1, 5] -= 1.5
    monkeypatch.setattr(polish_module, "MAX_ITER", 2)
    knot_map, lim = KnotMap.inner(knots), JointLimits()
    box = (np.broadcast_to(-lim.position, (2, 6)), np.broadcast_to(lim.position, (2, 6)))
    took = {}
    for resume in (False, True):
        z, stats = polish_module.polish_map(scenario, knot_map, knots[1:-1], box, np.zeros(3), trust=10.0,
                                            resume=resume)
        assert z is not None and stats.solves == 2
        took[resume] = _least_time(knot_map.knots(z), lim)
    assert took[True] < 0.6 * took[False]
