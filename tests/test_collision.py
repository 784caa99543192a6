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


def certified(traj, sphere):
    coeffs, durations = traj.coefficients[None], traj.durations[None]
    vel, _ = peak_rates(coeffs, durations)
    return trajectory_clearances(coeffs, durations, vel, [sphere], 0.05)[0]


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
