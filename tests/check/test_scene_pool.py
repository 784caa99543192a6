"""Kept PyBullet scenes: a closed env's scene serves the next env of the same arm, and reads
what a new scene of that env's cell reads."""

import multiprocessing

import gymnasium as gym
import numpy as np
import pybullet
import pytest

from aubo_env.check import scene_pool
from aubo_env.check.sim import BulletScene
from aubo_env.motion.trajectory import direct_cubic
from aubo_env.scenario.random_tasks import random_scenario
from aubo_env.scenario.scenario import as_scenario


@pytest.fixture(autouse=True)
def _empty_pool():
    scene_pool.clear()
    yield
    scene_pool.clear()


def _env(scenario):
    return gym.make("AuboTrajectory-v0", scenario=scenario).unwrapped


def _fresh_clearances(scenario, poses):
    """PyBullet's clearances of ``poses`` in a scene of its own, made for ``scenario``."""
    scene = BulletScene(scenario.collision.envelope, scenario.tool, floor_z=scenario.collision.floor_z)
    try:
        scene.set_obstacles(scenario.obstacles)
        out = []
        for q in poses:
            scene.set_joint_angles(q)
            out.append(scene.clearances())
        return np.array(out)
    finally:
        scene.close()


@pytest.mark.parametrize("cell", [False, True])
def test_a_kept_scene_reads_what_a_new_scene_of_the_next_cell_reads(cell):
    rng = np.random.default_rng(17)
    first, second = (random_scenario(rng, 6, cell=cell) for _ in range(2))
    assert first.obstacles != second.obstacles
    before = _env(first)
    kept_client = before.scene.client
    before.close()
    assert scene_pool.kept_scenes() == 1
    after = _env(second)
    try:
        assert after.scene.client is kept_client  # the same PyBullet client, not a new one
        poses = rng.uniform(-np.pi, np.pi, (30, 6))
        read = []
        for q in poses:
            after.scene.set_joint_angles(q)
            read.append(after.scene.clearances())
        assert np.array(read).tolist() == _fresh_clearances(second, poses).tolist()
        # and the env's own 1 ms re-check, as a new env's
        motion = after.scenario
        direct = direct_cubic(motion.start, motion.goal, motion.limits.velocity, motion.limits.acceleration)
        kept_minima = after.exact_clearances(direct, dt=0.001)
    finally:
        after.close()
    scene_pool.clear()
    new = _env(second)
    try:
        assert new.exact_clearances(direct, dt=0.001).tolist() == kept_minima.tolist()
    finally:
        new.close()


def test_a_closed_envs_old_reference_fails_rather_than_reads_the_next_envs_world():
    env = _env(as_scenario(None))
    old = env.scene
    env.close()
    assert old.client is None
    with pytest.raises(AttributeError):
        old.set_joint_angles(np.zeros(6))


def test_another_tool_or_floor_gets_a_new_scene():
    plain = as_scenario(None)
    gripper = as_scenario("examples/work_cell.yaml")
    env = _env(plain)
    kept = env.scene.client
    env.close()
    other = _env(gripper)
    try:
        assert other.scene.client is not kept
        assert len(other.scene.tool_bodies) == len(gripper.tool.shapes)
    finally:
        other.close()
    assert scene_pool.kept_scenes() == 2
    scene_pool.clear()
    # The same arm, another tool or floor only: still a new scene each.
    bare = BulletScene(0.05)
    client = bare.client
    scene_pool.give_scene(bare)
    for tool, floor_z in ((gripper.tool, 0.0), (None, -0.1)):
        taken = scene_pool.take_scene(0.05, tool, floor_z)
        assert taken.client is not client
        assert (len(taken.tool_bodies), taken.floor_z) == (len(tool.shapes) if tool else 0, floor_z)
        taken.close()
    assert scene_pool.take_scene(0.05, None, 0.0).client is client


def test_a_scene_with_a_probe_body_or_past_its_uses_is_closed_not_kept(monkeypatch):
    scene = BulletScene(0.05)
    scene.add_capsule("probe", (0.3, 0, 0.2), (0.3, 0, 0.4), 0.02)
    client = scene.client
    scene_pool.give_scene(scene)
    assert scene_pool.kept_scenes() == 0 and scene.client is None
    with pytest.raises(pybullet.error, match="Not connected"):
        client.getNumBodies()  # disconnected
    monkeypatch.setattr(scene_pool, "MAX_USES", 2)
    scene = BulletScene(0.05)
    for _ in range(2):
        scene_pool.give_scene(scene)
        scene = scene_pool.take_scene(0.05, None, 0.0)
    assert scene.uses == 2
    scene_pool.give_scene(scene)
    assert scene_pool.kept_scenes() == 0


def test_at_most_max_kept_scenes_are_kept_the_oldest_closed_first(monkeypatch):
    monkeypatch.setattr(scene_pool, "MAX_KEPT", 2)
    scenes = [BulletScene(radius) for radius in (0.04, 0.05, 0.06)]
    clients = [s.client for s in scenes]
    for s in scenes:
        scene_pool.give_scene(s)
    assert scene_pool.kept_scenes() == 2
    with pytest.raises(pybullet.error, match="Not connected"):
        clients[0].getNumBodies()
    assert scene_pool.take_scene(0.06, None, 0.0).client is clients[2]


def _child_counts(queue):
    scene_pool.give_scene(BulletScene(0.05))
    queue.put(scene_pool.kept_scenes())


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="no fork here")
def test_a_forked_child_does_not_use_its_parents_kept_scenes():
    for radius in (0.04, 0.05):
        scene_pool.give_scene(BulletScene(radius))
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_child_counts, args=(queue,))
    child.start()
    count = queue.get(timeout=60)
    child.join(60)
    assert count == 1  # its own scene only
    assert scene_pool.kept_scenes() == 2
