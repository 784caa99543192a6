"""What the envs render: the task after a reset, the motion after a step.

``render_mode="rgb_array"``: one image (360, 480, 3) uint8 from PyBullet's TinyRenderer,
the same size after a reset and after a step (so that a video of an env's frames holds
together).  After a reset it shows the task: the arm at the start, solid, and at the goal,
faint.  After a step it shows the motion just scored as ``render_instants`` instants
equally spaced in time from its start to its end, overlaid: the earliest faintest, the end
solid (onion skin); where the arm covers the scene at every instant (the base) the scene
shows the first.  ``render_mode="human"`` opens PyBullet's GUI window (an X display is
needed: `aubo_env.envs.display`), shows the task at a reset and plays the motion in
real time at a step.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

from aubo_env.check.scene_pool import give_scene, take_scene
from aubo_env.check.sim import BulletScene
from aubo_env.envs.display import NoDisplayError, display_problem, render_modes_here
from aubo_env.scenario.scenario import Scenario

__all__ = ["FAINTEST", "MotionRendering", "overlay"]

#: The opacity of the earliest instant overlaid (the last is opaque).
FAINTEST = 0.25
#: Frames a second at which the human mode plays a motion.
PLAY_FPS = 30


def overlay(scene: BulletScene, poses: np.ndarray, opacity: np.ndarray) -> np.ndarray:
    """The scene with the arm at each of ``poses`` (K, 6) rad, drawn in order over it with
    ``opacity`` (K,) in [0, 1]: an RGB image (H, W, 3) uint8."""
    images, arms = [], []
    for q in poses:
        scene.set_joint_angles(q)
        rgb, arm = scene.render_layers()
        images.append(rgb)
        arms.append(arm)
    rgb, arm = np.stack(images).astype(float), np.stack(arms)
    # The scene behind the arm: each pixel from the first instant at which the arm is elsewhere.
    first_clear = np.argmax(~arm, axis=0)
    out = np.take_along_axis(rgb, first_clear[None, ..., None], axis=0)[0]
    for image, mask, alpha in zip(rgb, arm, opacity, strict=True):
        out[mask] = (1.0 - alpha) * out[mask] + alpha * image[mask]
    return np.round(out).astype(np.uint8)


class MotionRendering:
    """``render()``, ``close()`` and pickling for an env whose step is one motion.

    The env calls `_set_rendering` in its constructor, `_show_task` at a reset and
    `_show_motion` at a step; `_cell` is the scenario whose arm, tool and obstacles the
    scene holds."""

    render_mode: str | None
    render_instants: int
    _scene: BulletScene | None = None
    _shown: tuple = ()

    def _cell(self) -> Scenario:
        raise NotImplementedError

    def _set_rendering(self, render_mode: str | None, render_instants: int) -> None:
        """``render_mode`` and ``render_instants`` checked and set, and this instance's
        ``metadata``: "human" only where PyBullet's window can open."""
        modes = type(self).metadata["render_modes"]
        if render_mode not in (None, *modes):
            raise ValueError(f"render_mode must be one of {modes} or None, got {render_mode!r}")
        if render_mode == "human" and (problem := display_problem()) is not None:
            raise NoDisplayError(problem)
        self.metadata = {**type(self).metadata, "render_modes": render_modes_here(modes)}
        self.render_mode, self.render_instants = render_mode, render_instants_of(render_instants)

    @property
    def scene(self) -> BulletScene:
        """The env's own PyBullet scene, on first use: a closed env's headless one of the same
        arm, tool and floor when one is kept (`aubo_env.check.scene_pool`), else a new one
        (a GUI one in human mode)."""
        if self._scene is None:
            gui = self.render_mode == "human"
            if gui and (problem := display_problem()) is not None:  # the display went away since
                raise NoDisplayError(problem)
            cell = self._cell()
            if gui:
                self._scene = BulletScene(cell.collision.envelope, cell.tool, gui=True,
                                          floor_z=cell.collision.floor_z)
            else:  # a closed env's headless scene of the same arm, tool and floor, if kept
                self._scene = take_scene(cell.collision.envelope, cell.tool, cell.collision.floor_z)
            self._scene.set_obstacles(cell.obstacles)
        return self._scene

    def _new_cell(self, cell: Scenario) -> None:
        """The env's cell changed to ``cell``: the scene follows (a new arm or tool: a new one)."""
        if self._scene is None:
            return
        if self._scene.serves(cell.collision.envelope, cell.tool, cell.collision.floor_z):
            self._scene.set_obstacles(cell.obstacles)
        else:
            give_scene(self._scene)
            self._scene = None

    def _show_task(self, start: np.ndarray, goal: np.ndarray) -> None:
        self._shown = ("task", start, goal)
        if self.render_mode == "human":
            self.render()

    def _show_motion(self, trajectory) -> None:
        self._shown = ("motion", trajectory)
        if self.render_mode == "human":
            self.render()

    def render(self) -> np.ndarray | None:
        """The task or the last motion (`aubo_env.envs.rendering`): an RGB image
        (360, 480, 3) uint8 in ``rgb_array`` mode, None in ``human`` mode (the GUI shows it)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._shown[0] == "task":
            poses, opacity = np.stack([self._shown[2], self._shown[1]]), np.array([FAINTEST, 1.0])
        else:
            trajectory = self._shown[1]
            times = np.linspace(0.0, trajectory.duration, self.render_instants)
            poses = trajectory.sample(times)[0]
            opacity = np.linspace(FAINTEST, 1.0, self.render_instants)
        if self.render_mode == "rgb_array":
            return overlay(self.scene, poses, opacity)
        if self._shown[0] == "task":
            self.scene.set_joint_angles(self._shown[1])
        else:  # play it in real time
            trajectory = self._shown[1]
            for t in np.append(np.arange(0.0, trajectory.duration, 1.0 / PLAY_FPS), trajectory.duration):
                self.scene.set_joint_angles(trajectory.sample([t])[0][0])
                time.sleep(1.0 / PLAY_FPS)
        return None

    def close(self) -> None:
        if self._scene is not None:
            give_scene(self._scene)  # kept for the next env of the same arm (or closed)
            self._scene = None
        super().close()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_scene"] = None  # a live PyBullet client never travels; the copy makes its own
        return state


def render_instants_of(value: int) -> int:
    """``render_instants`` checked: a whole number >= 2."""
    if int(value) != value or value < 2:
        raise ValueError(f"render_instants must be a whole number >= 2, got {value}")
    return int(value)
