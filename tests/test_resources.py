"""Resources: no PyBullet client or memory leaks, safe double close, envs that travel to
subprocesses (pickling, Gymnasium's async vector env), the allocator setting."""

import pickle
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor

import gymnasium as gym
import numpy as np
import pybullet
import pytest

import aubo_env  # noqa: F401
from aubo_env.check import scene_pool

ACTION = np.zeros(15, np.float32)
ACTION[[1, 7]], ACTION[[2, 8]] = 0.6, -0.5


def rss_mib() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * 4096 / 2**20


def test_2000_envs_with_live_pybullet_clients_leak_nothing():
    def cycle():
        env = gym.make("AuboTrajectory-v0", render_mode="rgb_array")
        env.reset(seed=0)
        client = env.unwrapped.scene.client._client  # opens the env's own DIRECT client
        env.close()
        env.close()  # twice is safe
        return client

    for _ in range(50):  # warm up allocators and caches before measuring
        cycle()
    before = rss_mib()
    clients = {cycle() for _ in range(2000)}
    grown = rss_mib() - before
    assert grown < 50, f"memory grew by {grown:.1f} MiB"
    live = [c for c in clients if pybullet.getConnectionInfo(physicsClientId=c)["isConnected"]]
    assert len(live) <= scene_pool.MAX_KEPT  # the closed envs' scenes kept for the next env, no more
    assert len(clients) <= 2050 // scene_pool.MAX_USES + 2  # each client served its MAX_USES envs
    scene_pool.clear()
    assert not any(pybullet.getConnectionInfo(physicsClientId=c)["isConnected"] for c in clients)


def _step_pickled(blob: bytes) -> float:
    env = pickle.loads(blob)
    return env.step(ACTION)[1]


def test_env_pickles_and_steps_in_a_subprocess():
    env = gym.make("AuboTrajectory-v0").unwrapped
    env.reset(seed=0)
    _ = env.scene  # a live client must not travel
    with ProcessPoolExecutor(1) as pool:
        remote = pool.submit(_step_pickled, pickle.dumps(env)).result()
    assert remote == env.step(ACTION)[1]
    env.close()


def test_async_vector_env_equals_the_batched_one():
    actions = np.random.default_rng(0).uniform(-1, 1, (2, 15)).astype(np.float32)
    actions[0] = ACTION
    async_env = gym.make_vec("AuboTrajectory-v0", num_envs=2, vectorization_mode="async")
    async_env.reset(seed=0)
    _, r_async, *_ = async_env.step(actions)
    async_env.close()
    batched = gym.make_vec("AuboTrajectory-v0", num_envs=2, vectorization_mode="vector_entry_point")
    batched.reset(seed=0)
    _, r_batched, *_ = batched.step(actions)
    np.testing.assert_array_equal(r_async, r_batched)


FAULTS = """
import resource, sys
import numpy as np
from optimizers.app.allocator import tune_allocator
from aubo_env.rollout.episode import Episode
from aubo_env.scenario import paper_scenario
if sys.argv[1] == "tuned":
    assert tune_allocator()
episode = Episode(paper_scenario())
actions = np.random.default_rng(0).uniform(-0.3, 0.3, (1000, episode.config.action_size)).astype(np.float32)
episode.evaluate(actions)
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(5):
    episode.evaluate(actions)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_tuned_allocator_stops_batches_faulting_fresh_pages_in():
    faults = {}
    for mode in ("default", "tuned"):
        done = subprocess.run([sys.executable, "-c", FAULTS, mode], capture_output=True, text=True,
                              check=True)
        faults[mode] = int(done.stdout.split()[-1])
    assert faults["tuned"] * 5 < faults["default"], faults


def test_allocator_thresholds_must_be_positive():
    from optimizers.app.allocator import tune_allocator

    with pytest.raises(ValueError, match="-1"):
        tune_allocator(mmap_threshold=-1)
