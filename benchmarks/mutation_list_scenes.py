"""The mutations of the kept PyBullet scenes (`aubo_env.check.scene_pool`): a kept scene
must read as a new one, and never serve two envs at once."""

from __future__ import annotations

from mutation import Mutation

POOL_TESTS = ("tests/check/test_scene_pool.py",)
SCENE_MUTATIONS = [
    Mutation("a taken scene keeps its last user's obstacles", "aubo_env/envs/rendering.py",
             "            self._scene.set_obstacles(cell.obstacles)\n        return self._scene\n",
             "        return self._scene\n", POOL_TESTS),
    Mutation("a closed env's scene stays live under its old reference", "aubo_env/check/sim.py",
             "        handed.uses = self.uses + 1\n        self.client = self._calls = None\n",
             "        handed.uses = self.uses + 1\n", POOL_TESTS),
    Mutation("a scene with a probe body in it is kept", "aubo_env/check/scene_pool.py",
             "    return set(scene.bodies) == expected\n", "    return True\n", POOL_TESTS),
    Mutation("any kept scene serves any arm and tool", "aubo_env/check/scene_pool.py",
             "            if scene.envelope == envelope and scene.tool == tool and scene.floor_z == float(floor_z):\n",
             "            if True:\n", POOL_TESTS),
    Mutation("a forked child uses its parent's kept scenes", "aubo_env/check/scene_pool.py",
             "    if os.getpid() != _pid:\n", "    if False:\n", POOL_TESTS),
]
