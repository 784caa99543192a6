"""Clearances against PyBullet's own geometry, the seed's joint-point blind spot, and
the continuous-time guarantee."""

import numpy as np
import pytest

from aubo_env.collision import (
    ClearanceCheck,
    Sphere,
    configuration_clearances,
    segment_segment_distance,
    trajectory_clearances,
)
from aubo_env.robot import JointLimits, forward_kinematics
from aubo_env.sim import BulletScene
from aubo_env.trajectory import direct_cubic, peak_rates

LIMITS = JointLimits()


@pytest.fixture(scope="module")
def scene():
    s = BulletScene(0.05)
    yield s
    s.close()


def test_pybullet_frames_and_clearances_agree_on_1000_random_poses(scene):
    rng = np.random.default_rng(2024)
    spheres = [Sphere((0.3, 0.7, 0.2), 0.1), Sphere((-0.4, 0.1, 0.6), 0.15)]
    scene.set_obstacles(spheres)
    q = rng.uniform(-np.pi, np.pi, (1000, 6))
    ours = configuration_clearances(q, spheres, 0.05)
    for i in range(len(q)):
        scene.set_joint_angles(q[i])
        np.testing.assert_allclose(scene.link_origins(), forward_kinematics(q[i]), atol=1e-6)
        np.testing.assert_allclose(scene.clearances(), ours[i], atol=1e-4)
    # The sample covers contact and clearance of every kind.
    assert (ours[:, 0] < 0).any() and (ours[:, 0] > 0).any()
    assert (ours[:, 1] < 0).any() and (ours[:, 2] < 0).any()


def test_link_middle_in_the_obstacle_is_caught_by_capsules_and_missed_by_joint_points(scene):
    q = np.zeros(6)
    elbow, shoulder = forward_kinematics(q)[3], forward_kinematics(q)[2]
    middle = 0.5 * (elbow + shoulder)
    sphere = Sphere(tuple(middle + [0.13, 0.0, 0.0]), 0.10)  # 2 cm into the upper arm's capsule
    capsules = configuration_clearances(q, [sphere], 0.05, "capsules")[0]
    points = configuration_clearances(q, [sphere], 0.05, "joint_points")[0]
    assert capsules == pytest.approx(-0.02, abs=1e-9)
    assert points > 0.05
    scene.set_obstacles([sphere])
    scene.set_joint_angles(q)
    assert scene.clearances()[0] == pytest.approx(-0.02, abs=1e-4)


def test_left_out_self_pairs_cannot_meet():
    """Base vs upper arm, forearm, first wrist link: >= 12.15 cm apart at every pose;
    forearm end to frame 5 is always 10.25 cm, one capsule diameter."""
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, (20000, 6))
    o = np.moveaxis(forward_kinematics(q), 0, -1)  # (7, 3, M)
    for seg in (2, 3, 4):
        d = segment_segment_distance(o[0], o[1], o[seg], o[seg + 1], 0.0985,
                                     np.linalg.norm(o[seg + 1] - o[seg], axis=0)[0])
        assert d.min() >= 0.1215 - 1e-9
    np.testing.assert_allclose(np.linalg.norm(o[5] - o[4], axis=0), 0.1025, atol=1e-12)


def brief_contact(depth):
    """A fast base sweep whose flange grazes a small sphere for well under 1% of the motion."""
    start = np.array([-1.5, np.pi / 2, 0, 0, 0, 0])
    goal = np.array([1.5, np.pi / 2, 0, 0, 0, 0])
    traj = direct_cubic(start, goal, LIMITS.velocity, LIMITS.acceleration)
    t_touch = traj.duration * 20.5 / 49  # half-way between two of 50 uniform samples
    flange = forward_kinematics(traj.sample([t_touch])[0][0])[-1]
    outward = np.array([flange[0], flange[1], 0.0]) / np.hypot(flange[0], flange[1])
    sphere = Sphere(tuple(flange + outward * (0.05 + 0.02 - depth)), 0.02)
    return traj, sphere


def pybullet_obstacle_clearances(scene, traj, sphere, samples=20001):
    """Ground truth: PyBullet's obstacle clearance at ``samples`` instants of the motion."""
    scene.set_obstacles([sphere])
    exact = []
    for pose in traj.sample(np.linspace(0, traj.duration, samples))[0]:
        scene.set_joint_angles(pose)
        exact.append(scene.clearances()[0])
    return np.array(exact)


def certified(traj, sphere, model="capsules"):
    coeffs, durations = traj.coefficients[None], traj.durations[None]
    vel, _ = peak_rates(coeffs, durations)
    return trajectory_clearances(coeffs, durations, vel, [sphere], 0.05, model)[0]


def test_brief_contact_between_samples_is_caught(scene):
    traj, sphere = brief_contact(depth=0.001)
    exact = pybullet_obstacle_clearances(scene, traj, sphere)  # every 1/20000 of the motion
    assert exact.min() < 0
    assert (exact < 0).mean() < 1 / 100  # brief: under 1% of the motion time
    uniform = configuration_clearances(traj.sample(np.linspace(0, traj.duration, 50))[0], [sphere], 0.05)
    assert uniform[:, 0].min() > 0  # 50 uniform samples miss it
    assert certified(traj, sphere)[0] < 0  # the certified check does not


def test_free_motion_gets_a_tight_lower_bound_and_contact_a_real_penetration(scene):
    for depth in (-0.003, -0.02, 0.004, 0.03):
        traj, sphere = brief_contact(depth=depth)
        lowest = pybullet_obstacle_clearances(scene, traj, sphere).min()
        ours = certified(traj, sphere)[0]
        if lowest > 0:  # certified: a lower bound, and a tight one
            assert lowest - ClearanceCheck().spacing <= ours <= lowest + 1e-6
            assert ours >= 0
        else:  # in contact: the deepest sampled penetration, which really happens
            assert lowest - 1e-6 <= ours < 0


def test_batch_equals_one_at_a_time():
    rng = np.random.default_rng(3)
    from aubo_env.trajectory import CubicTrajectory

    trajs = [CubicTrajectory(rng.uniform(-2, 2, (4, 6)), rng.uniform(0.3, 1.0, 3)) for _ in range(12)]
    coeffs = np.stack([t.coefficients for t in trajs])
    durations = np.stack([t.durations for t in trajs])
    vel, _ = peak_rates(coeffs, durations)
    spheres = [Sphere((0.3, 0.7, 0.2), 0.1)]
    batch = trajectory_clearances(coeffs, durations, vel, spheres, 0.05)
    single = np.concatenate([trajectory_clearances(coeffs[i:i + 1], durations[i:i + 1], vel[i:i + 1],
                                                   spheres, 0.05) for i in range(12)])
    np.testing.assert_array_equal(batch, single)


@pytest.mark.parametrize("kwargs, message", [
    ({"center": (0, 0), "radius": 0.1}, "shape"),
    ({"center": (0, 0, np.nan), "radius": 0.1}, "finite"),
    ({"center": (0, 0, 0), "radius": -0.1}, "radius"),
])
def test_bad_spheres_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Sphere(**kwargs)


def test_shipped_urdf_is_the_generated_one_and_other_radii_agree_with_pybullet():
    from aubo_env.urdf import SHIPPED, build_urdf

    assert SHIPPED.read_text() == build_urdf()
    spheres = [Sphere((0.3, 0.7, 0.2), 0.1)]
    scene = BulletScene(0.035)
    scene.set_obstacles(spheres)
    q = np.random.default_rng(9).uniform(-np.pi, np.pi, (200, 6))
    ours = configuration_clearances(q, spheres, 0.035)
    for i in range(len(q)):
        scene.set_joint_angles(q[i])
        np.testing.assert_allclose(scene.clearances(), ours[i], atol=1e-4)
    scene.close()


def test_interval_motion_bounds_cover_the_real_motion_of_every_frame_origin():
    """The bound (s0 + s1) h / 2 + A h^2 / 4, for the whole arm and for the forearm (frames
    0..4), against the path length that forward kinematics gives for each frame origin,
    densely sampled, on random intervals."""
    from aubo_env.collision import _Polynomials, _spheres
    from aubo_env.robot import FOREARM_LEVER_ARMS, LEVER_ARMS
    from aubo_env.trajectory import CubicTrajectory

    rng = np.random.default_rng(11)
    spheres = _spheres([Sphere((0.3, 0.7, 0.2), 0.1)])
    tightest = np.full(2, np.inf)
    for _ in range(40):
        traj = CubicTrajectory(rng.uniform(-2.5, 2.5, (4, 6)), rng.uniform(0.2, 0.8, 3))
        k = int(rng.integers(0, 3))
        h_seg = traj.durations[k]
        t0, t1 = np.sort(rng.uniform(0, h_seg, 2))
        if rng.random() < 0.3:
            t0, t1 = 0.0, h_seg
        c = traj.coefficients[k]
        peak_acc = np.maximum(np.abs(2 * c[2]), np.abs(2 * c[2] + 6 * c[3] * h_seg))
        speeds = _Polynomials(traj.coefficients[None]).clearances(
            np.array([k, k]), np.array([t0, t1]), spheres, 0.05, "capsules")[4:]  # (2 bounds, 2 ends)
        dt = t1 - t0
        slopes = np.array([peak_acc @ LEVER_ARMS, peak_acc @ FOREARM_LEVER_ARMS])
        bounds = 0.5 * speeds.sum(axis=1) * dt + 0.25 * slopes * dt**2
        start = traj.durations[:k].sum()
        q = traj.sample(start + np.linspace(t0, t1, 4001))[0]
        path = np.linalg.norm(np.diff(forward_kinematics(q), axis=0), axis=2).sum(axis=0)  # (7,)
        real = np.array([path.max(), path[:5].max()])
        assert np.all(real <= bounds + 1e-12)
        tightest = np.minimum(tightest, bounds / np.maximum(real, 1e-12))
    assert np.all(tightest < 2.0)  # bounds, and not loose ones


@pytest.mark.parametrize("seed", range(12))
def test_verdict_is_exact_for_a_sphere_grazing_the_arm(seed):
    """Grow a sphere until the densely sampled motion (20,001 poses) comes within
    ``gap`` of it: a gap of -1 mm must be caught, one of +1.5 mm (above half the 2 mm
    tolerance) must be certified free."""
    from aubo_env.episode import Episode, EpisodeConfig
    from aubo_env.scenario import random_scenario

    rng = np.random.default_rng(100 + seed)
    while True:  # a motion clear of the floor and of itself, so only the sphere decides
        task = random_scenario(rng, max_obstacles=1)
        episode = Episode(task, EpisodeConfig(num_via_points=1))
        action = rng.uniform(-0.6, 0.6, (1, episode.config.action_size)).astype(np.float32)
        traj = episode.trajectory(episode.evaluate(action))
        dense = traj.sample(np.linspace(0, traj.duration, 20001))[0]
        sphere = task.obstacles[0]
        exact = configuration_clearances(dense, [sphere], 0.05)
        if exact[:, 1:].min() > 0.01 and sphere.radius + exact[:, 0].min() > 0.02:
            break
    lowest = exact[:, 0].min()
    for gap, free in ((-0.001, False), (0.0015, True)):
        grown = Sphere(sphere.center, sphere.radius + lowest - gap)
        assert configuration_clearances(dense, [grown], 0.05)[:, 0].min() == pytest.approx(gap, abs=1e-9)
        ours = certified(traj, grown)[0]
        assert (ours >= 0) == free, (gap, ours)
        if free:  # a lower bound of the motion's clearance
            assert ours <= gap + 1e-9
        else:  # the deepest sampled penetration: one that really happens
            assert gap - 1e-9 <= ours


def test_joint_point_model_over_a_motion_matches_its_dense_joint_distances():
    """The seed's model through the certified check: joint points 1..6 from forward
    kinematics at 20,001 instants, distances to the sphere computed here.  Only motions
    clear of the floor (a motion in contact anywhere reports sampled minima)."""
    from aubo_env.scenario import paper_scenario
    from aubo_env.trajectory import CubicTrajectory

    task = paper_scenario()
    sphere = task.obstacles[0]
    rng = np.random.default_rng(21)
    seen = []
    while len(seen) < 8 or set(seen) != {"free", "contact"}:
        via = task.start + rng.uniform(-0.8, 0.8, 6)
        traj = CubicTrajectory(np.stack([task.start, via, task.goal]), rng.uniform(0.4, 0.9, 2))
        q = traj.sample(np.linspace(0, traj.duration, 20001))[0]
        if configuration_clearances(q, [sphere], 0.05, "joint_points")[:, 1].min() < 0.01:
            continue
        points = forward_kinematics(q)[:, 1:]
        dense = (np.linalg.norm(points - np.array(sphere.center), axis=2) - sphere.radius - 0.05).min()
        ours = certified(traj, sphere, "joint_points")[0]
        if dense > 0.002:
            assert 0 <= ours <= dense + 1e-9
            seen.append("free")
        elif dense < -0.001:
            assert dense - 1e-9 <= ours < 0
            seen.append("contact")
