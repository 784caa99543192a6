"""The re-check's branch and bound: the minima of every pose, from a fraction of the poses."""

import gymnasium as gym
import numpy as np
import pytest

from aubo_env.check.recheck import SLACK, channel_arms, lowest_clearances, step_bounds
from aubo_env.envs.trajectory_env import AuboTrajectoryEnv
from aubo_env.motion.trajectory import CubicTrajectory, direct_cubic
from aubo_env.scenario.random_tasks import random_scenario
from aubo_env.scenario.scenario import as_scenario


def _every_and_pruned(scenario, trajectory):
    env = gym.make("AuboTrajectory-v0", scenario=scenario).unwrapped
    try:
        every = AuboTrajectoryEnv.every_pose
        AuboTrajectoryEnv.every_pose = True
        full = env.exact_clearances(trajectory, dt=0.001)
        AuboTrajectoryEnv.every_pose = every
        return full, env.exact_clearances(trajectory, dt=0.001)
    finally:
        env.close()


def _wavy(scenario, seed):
    """A motion from start to goal through two random via points (rad), at the limits."""
    rng = np.random.default_rng(seed)
    via = scenario.start + rng.uniform(0.2, 0.8, (2, 1)) * (scenario.goal - scenario.start)
    via = via + rng.normal(0.0, 0.3, via.shape)
    knots = np.vstack([scenario.start, via, scenario.goal])
    slow = CubicTrajectory(knots, np.full(3, 1.0))
    vel, acc = slow.peaks()
    factor = max((vel / scenario.limits.velocity).max(), np.sqrt((acc / scenario.limits.acceleration).max()))
    return slow.scaled(float(factor))


@pytest.mark.parametrize("seed", [3, 11])
def test_random_tasks_and_cells_give_every_poses_minima_bit_for_bit(seed):
    for cell in (False, True):
        scenario = random_scenario(np.random.default_rng(seed), 6 if cell else 3, cell=cell)
        full, pruned = _every_and_pruned(scenario, _wavy(scenario, seed))
        assert pruned.tolist() == full.tolist()


def test_the_work_cell_with_its_gripper_gives_every_poses_minima_bit_for_bit():
    scenario = as_scenario("examples/work_cell.yaml")
    scenario = scenario.with_branches(scenario.branch_choices()[0][1], "test")
    full, pruned = _every_and_pruned(scenario, _wavy(scenario, 5))
    assert pruned.tolist() == full.tolist()
    limits = scenario.limits
    direct = direct_cubic(scenario.start, scenario.goal, limits.velocity, limits.acceleration)
    full, pruned = _every_and_pruned(scenario, direct)  # through the conveyor: contact found the same
    assert full[0] < 0 and pruned.tolist() == full.tolist()


def test_each_kinds_smallest_channel_is_the_scenes_own_clearance():
    from aubo_env.check.sim import BulletScene
    from aubo_env.geometry.obstacles import Sphere

    scenario = as_scenario("examples/work_cell.yaml")
    own = BulletScene(scenario.collision.envelope, scenario.tool)
    own.set_obstacles(scenario.obstacles + (Sphere((0.16, 0.0, 0.05), 0.03),))  # beside the base
    try:
        rng = np.random.default_rng(7)
        for q in rng.uniform(-np.pi, np.pi, (40, 6)):
            own.set_joint_angles(q)
            lowest = np.full(3, 1.0e6)
            for query, channels in own.probes():
                values = own.probe(query, channels, 0.3)
                for (kind, *_), v in zip(channels, values, strict=True):
                    lowest[kind] = min(lowest[kind], v)
            assert lowest.tolist() == own.clearances(0.3).tolist()
    finally:
        own.close()


def _brute(values):
    return values.min(axis=0)


def test_the_search_finds_a_dip_narrower_than_its_stride_and_a_flat_minimum():
    m = 1001
    t = np.arange(m)
    # Three channels of kinds 0, 0, 2: a narrow V dip (slope 1e-3 a step), a flat line, a slow wave.
    values = np.stack([0.05 + 1e-3 * np.abs(t - 517.0) - 0.0, np.full(m, 0.2),
                       0.01 + 0.005 * np.sin(t / 90.0)], axis=1)
    steps = np.tile([[1e-3], [1e-3], [0.005 / 90.0]], (1, m - 1))
    measured = []
    low, queries = lowest_clearances(lambda i, tool: measured.append(i), [lambda: values[measured[-1]]],
                                     [steps], [[0, 0, 2]], 0.3)
    assert low.tolist() == [values[:, :2].min(), 1.0e6, values[:, 2].min()]
    assert queries < m / 2  # far from the dip and the wave's trough, stretches are left out


def test_the_minima_do_not_depend_on_the_stride():
    m = 1500
    t = np.arange(m)
    values = np.stack([0.03 + 1e-3 * np.abs(t - 1203.0), 0.2 + 0.01 * np.cos(t / 40.0),
                       0.02 + 0.004 * np.sin(t / 70.0)], axis=1)
    steps = np.tile([[1e-3], [0.01 / 40.0], [0.004 / 70.0]], (1, m - 1))
    for stride in (1, 7, 16, 128, 10**6):
        measured = []
        low, _ = lowest_clearances(lambda i, tool, seen=measured: seen.append(i),
                                   [lambda seen=measured: values[seen[-1]]], [steps], [[0, 1, 2]], 0.3,
                                   stride=stride)
        assert low.tolist() == values.min(axis=0).tolist(), stride


def test_a_query_of_unwanted_kinds_only_is_never_made():
    m = 400
    t = np.arange(m)
    obstacle = (0.05 + 1e-3 * np.abs(t - 77.0))[:, None]
    asked = {"obstacle": 0, "self": 0}
    at = [0]

    def probe(name, values):
        def measure():
            asked[name] += 1
            return values[at[0]]
        return measure

    steps = np.full((1, m - 1), 1e-3)
    low, _ = lowest_clearances(lambda i, tool: at.__setitem__(0, i),
                               [probe("obstacle", obstacle), probe("self", obstacle + 0.01)],
                               [steps, steps], [[0], [2]], 0.3, wanted=(True, False, False))
    assert low[0] == obstacle.min()
    assert asked["self"] == 0 and asked["obstacle"] > 0


def _dip(tolerance, margins, slope=1e-3, centre=517.0, m=1001):
    """A V dip to 9.9 mm at pose ``centre`` (``slope`` m a pose, as fast as the bound
    allows), searched with ``tolerance`` and ``margins``: the minimum read and the queries."""
    values = (0.0099 + slope * np.abs(np.arange(m) - centre))[:, None]
    at = [0]
    return lowest_clearances(lambda i, tool: at.__setitem__(0, i), [lambda: values[at[0]]],
                             [np.full((1, m - 1), slope)], [[0]], 0.3, tolerance=tolerance, margins=margins)


@pytest.mark.parametrize("slope, centre", [(1e-3, 517.0), (2e-4, 300.0), (1.5e-4, 517.0)])
def test_a_tolerance_reads_each_minimum_within_it_for_fewer_queries(slope, centre):
    exact, exact_queries = _dip(0.0, None, slope, centre)
    low, queries = _dip(5e-4, [-1.0, -1.0, -1.0], slope, centre)
    assert exact[0] == 0.0099
    assert 0.0099 <= low[0] <= 0.0099 + 5e-4
    assert queries < exact_queries


def test_a_tolerance_keeps_the_margin_verdict_exact():
    # The margin 10 mm lies within the tolerance above the 9.9 mm minimum: a search that
    # stopped within the tolerance reads 10.2 mm here, and would pass a plan that breaks it.
    low, _ = _dip(5e-4, [0.01, -1.0, -1.0], slope=1e-4)
    assert low[0] < 0.01
    with pytest.raises(ValueError, match="margins"):
        _dip(5e-4, None)
    with pytest.raises(ValueError, match="tolerance must be .* got -0.001"):
        _dip(-1e-3, [0.01, -1.0, -1.0])


def test_the_tolerant_recheck_of_random_motions_reads_within_the_tolerance():
    for seed in (3, 11):
        scenario = random_scenario(np.random.default_rng(seed), 3)
        trajectory = _wavy(scenario, seed)
        env = gym.make("AuboTrajectory-v0", scenario=scenario).unwrapped
        try:
            exact = env.exact_clearances(trajectory, dt=0.001)
            asked = env.recheck_queries
            margins = exact + np.array([2e-4, -1.0, -1.0])  # the obstacle's margin within the tolerance
            tolerant = env.exact_clearances(trajectory, dt=0.001, tolerance=5e-4, margins=margins - 1.0)
            fewer = env.recheck_queries
            verdict = env.exact_clearances(trajectory, dt=0.001, tolerance=5e-4, margins=margins)
        finally:
            env.close()
        assert (exact <= tolerant).all() and (tolerant <= exact + 5e-4).all()
        assert fewer < asked
        assert verdict[0] < margins[0]  # below its margin, found, though within the tolerance of it


def test_a_bound_slower_than_the_motion_can_miss_the_minimum():
    # The same dip, but the bound claims a tenth of the true slope: the search skips it.
    m = 1001
    t = np.arange(m)
    values = (0.05 + 1e-3 * np.abs(t - 517.0))[:, None]
    measured = []
    low, _ = lowest_clearances(lambda i, tool: measured.append(i), [lambda: values[measured[-1]]],
                               [np.full((1, m - 1), 1e-4)], [[0]], 0.3)
    assert low[0] > values.min() + SLACK


def test_the_bases_arms_are_zero_and_the_floor_leaves_joint_one_out():
    scenario = random_scenario(np.random.default_rng(0))
    env = gym.make("AuboTrajectory-v0", scenario=scenario).unwrapped
    try:
        layout = [c for _, channels in env.scene.probes() for c in channels]
        arms = channel_arms(layout, env.scene.envelope)
    finally:
        env.close()
    parts = [(kind, part) for kind, part, _ in layout]
    assert arms[parts.index((0, ("link", 0)))].tolist() == [0.0] * 6  # the base never moves
    floor = [n for n, (kind, _) in enumerate(parts) if kind == 1]
    assert floor and all(arms[n][0] == 0.0 for n in floor)
    assert arms[parts.index((0, ("link", 3)))][0] > 0.5  # joint 1 swings the forearm round


def test_step_bounds_hold_on_the_motions_own_point_speeds():
    """No sampled clearance change of a random pose path exceeds its step bound."""
    scenario = random_scenario(np.random.default_rng(4))
    trajectory = _wavy(scenario, 4)
    env = gym.make("AuboTrajectory-v0", scenario=scenario).unwrapped
    try:
        probes = env.scene.probes()
        times = np.append(np.arange(0.0, trajectory.duration, 0.001), trajectory.duration)
        q, qd, qdd = trajectory.sample(times)
        for query, channels in probes:
            bounds = step_bounds(times, qd, qdd, channel_arms(channels, env.scene.envelope),
                                 scenario.limits.acceleration)
            values = []
            for pose in q[::5][:200]:
                env.scene.set_joint_angles(pose)
                values.append(env.scene.probe(query, channels, 10.0))
            change = np.abs(np.diff(np.array(values), axis=0))  # over 5 steps each
            allowed = np.add.reduceat(bounds, np.arange(0, bounds.shape[1], 5), axis=1)[:, :len(change)].T
            assert (change <= allowed + 1e-9).all(), query
    finally:
        env.close()
