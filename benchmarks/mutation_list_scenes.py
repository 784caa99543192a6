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
             "            if scene.serves(envelope, tool, floor_z):\n", "            if True:\n", POOL_TESTS),
    Mutation("a scene serves any tool", "aubo_env/check/sim.py",
             "        return self.envelope == envelope and self.tool == tool and self.floor_z == float(floor_z)\n",
             "        return self.envelope == envelope and self.floor_z == float(floor_z)\n", POOL_TESTS),
    Mutation("a forked child uses its parent's kept scenes", "aubo_env/check/scene_pool.py",
             "    if os.getpid() != _pid:\n", "    if False:\n", POOL_TESTS),
]
