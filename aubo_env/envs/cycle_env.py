"""``AuboCycle-v0``: a whole cycle of the AUBO-i5 an episode
([`AuboCycleEnv`][aubo_env.envs.cycle_env.AuboCycleEnv])."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from aubo_env.check.continuous import ClearanceCheck
from aubo_env.cycle.cycle import Cycle, as_cycle
from aubo_env.cycle.episode import CycleConfig, CycleEpisode
from aubo_env.envs.rendering import MotionRendering
from aubo_env.scenario.scenario import Scenario

__all__ = ["CYCLE_INFO_KEYS", "AuboCycleEnv", "cycle_config"]

#: The per-cycle figures of ``info`` (besides the per-leg lists and the trajectory).
CYCLE_INFO_KEYS = ("duration", "feasible", "collision", "min_clearance", "floor_clearance", "self_clearance",
                   "limit_ratio", "position_ratio", "line_ratio", "zone_ratio")


def cycle_config(num_via_points: int = 4, clearance_margin: float = 0.0, self_margin: float = 0.0,
                 **settings: Any) -> CycleConfig:
    """The [`CycleConfig`][aubo_env.cycle.episode.CycleConfig] for the env's keyword arguments (margins in
    m)."""
    return CycleConfig(num_via_points=num_via_points,
                       check=ClearanceCheck(margin=clearance_margin, self_margin=self_margin), **settings)


class AuboCycleEnv(MotionRendering, gym.Env[np.ndarray, np.ndarray]):
    """Plan a whole cycle of the AUBO-i5: stops, pass points, approach and retreat lines, dwells.

    ## Description

    The arm runs the cycle's points in order (and back to the first when the cycle is
    closed), resting at each stop for its dwell, flying through each pass point, keeping
    each approach and retreat line within its tolerance, clear of the obstacles, the floor
    and itself, within the joint limits, in the least cycle time.  One episode is one step:
    the action is the whole cycle, every leg's shape and timing ([`aubo_env.cycle`][aubo_env.cycle] for
    the file, `aubo_env.cycle.episode` for the decoding).  The task is fixed for the
    env's life (``scenario=``; default the paper task as a closed cycle of two stops).

    ## Action Space

    ``Box(-1, 1, (D,), float32)``, the legs' blocks one after another (D = 48 for the paper
    cycle: two legs of one free section, K = 4).

    | Block part | Action | Unit of one action | Range |
    |------------|--------|--------------------|-------|
    | 6K values a free section | its K via points' sine-mode coefficients | ``modes_range`` rad | [-1, 1] |
    | 1 value a section (2+ in the leg) | its times' factor ``timing_ratio ** a`` | - | [-1, 1] |
    | 6 values a zoned pass point | its knot's move ``Zone.scale * a`` from the point | rad | [-1, 1] |

    A section's via points are ``via_k = base_k + sum_m sin(m pi s_k) / m^2 c[m]`` with ``c =
    modes_range * a`` (K, 6) rad, clipped to the joint limits.
    The base motion (the all-zero action) runs along the polyline of the leg's fixed knots at
    rest-to-rest bang-bang progress; each leg is then scaled to the least time within the
    velocity and acceleration limits.  Values outside [-1, 1], NaN or a wrong shape raise
    ``ValueError``.

    ## Observation Space

    ``Box(-1, 1, (6 P,), float32)``, the cycle's P points; constant for the env's life.

    | Index | Observation | Scale |
    |-------|-------------|-------|
    | 6p .. 6p+5 | point p's joint angles (a pose point: its chosen inverse-kinematics branch) | / pi rad |

    ## Rewards

    With T = ``max_leg_duration`` x the number of legs (10 s a leg):

    | Case | Reward |
    |------|--------|
    | feasible cycle | ``-cycle time`` (s): the legs' times plus the dwells |
    | otherwise | ``-(dwells + the sum of the legs' costs)`` |

    A feasible leg costs its time; an infeasible one T plus its penalties: the single
    motion's ([`AuboTrajectoryEnv`][aubo_env.envs.trajectory_env.AuboTrajectoryEnv], with
    ``max_leg_duration`` as its T) and, off its lines, ``limit_penalty + line_weight *
    (line_ratio - line_slack)``.
    Every feasible cycle beats every infeasible one.  ``line_ratio``: the TCP's largest
    distance from an approach or retreat line over its tolerance, at ``line_samples``
    instants a line segment; a leg keeps its lines when it is at most ``line_slack`` (0.8).
    A fly-by zone's knot off its zone (``zone_ratio`` above ``ZONE_SLACK``, 0.9, of it)
    costs the same way, with ``zone_ratio - ZONE_SLACK`` (`aubo_env.cycle.zones`).

    ## Starting State

    The cycle (fixed): the observation above, the same at every reset.

    ## Episode End

    Terminated after the one step; never truncated.

    ## Info

    ``reset``: ``{}``.  ``step``: ``duration`` (the cycle time, s), ``feasible``,
    ``collision``, ``min_clearance``, ``floor_clearance``, ``self_clearance`` (m, the worst
    leg's), ``limit_ratio``, ``position_ratio``, ``line_ratio``, ``zone_ratio`` (the worst leg's),
    ``leg_durations`` (s, a list), ``leg_feasible`` (a list), ``trajectory``
    ([`CycleTrajectory`][aubo_env.cycle.episode.CycleTrajectory]).

    ## Arguments

    ```python
    gym.make("AuboCycle-v0", scenario=None, num_via_points=4, clearance_margin=0.0, self_margin=0.0,
             modes_range=1.0, timing_ratio=3.0, max_leg_duration=10.0, collision_penalty=1.0,
             penetration_weight=10.0, limit_penalty=1.0, limit_weight=10.0, line_weight=100.0,
             line_samples=4, line_slack=0.8, render_mode=None, render_instants=8)
    ```

    ``scenario``: a [`Cycle`][aubo_env.cycle.cycle.Cycle], a cycle file or mapping.
    ``num_via_points``: per free section.  ``render_mode``: ``"rgb_array"`` or ``"human"``,
    as the single motion's (`aubo_env.envs.rendering`): after a reset the first and
    second points, after a step ``render_instants`` instants of the whole cycle overlaid.
    ``"human"`` needs an X display ([`NoDisplayError`][aubo_env.envs.display.NoDisplayError] without
    one; an instance lists it in ``metadata["render_modes"]`` only where a display answers,
    so ``check_env(env.unwrapped)`` passes headless).

    ## Version History

    * v0 (after aubo-kite 0.6.2): takes ``render_mode``; a vector entry point
      ([`AuboCycleVectorEnv`][aubo_env.envs.vector_env.AuboCycleVectorEnv]); ``info["trajectory"]``
      compares by value.  Spaces and rewards unchanged.
    * v0 (aubo-kite 0.6.2 and before): the spaces and rewards above.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 4}

    def __init__(self, scenario: Cycle | str | dict | None = None, *, render_mode: str | None = None,
                 render_instants: int = 8, **config: Any) -> None:
        self._set_rendering(render_mode, render_instants)
        self.cycle = as_cycle(scenario)
        self.config = cycle_config(**config)
        self.episode = CycleEpisode(self.cycle, self.config)
        self.action_space = spaces.Box(-1.0, 1.0, (self.episode.action_size,), np.float32)
        self.observation_space = spaces.Box(-1.0, 1.0, (6 * len(self.cycle.points),), np.float32)
        self._scene = None
        self._shown = ("task", self.cycle.points[0].q, self.cycle.points[1].q)

    def _cell(self) -> Scenario:
        return self.cycle.cell

    def _observe(self) -> np.ndarray:
        q = np.concatenate([p.q for p in self.cycle.points]) / np.pi
        return np.clip(q, -1.0, 1.0).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; a cycle env takes none")
        self._show_task(self.cycle.points[0].q, self.cycle.points[1].q)
        return self._observe(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if np.ndim(action) != 1:
            raise ValueError(f"step takes one action of shape {self.action_space.shape}, "
                             f"got {np.shape(action)}")
        return self._outcome(self.episode.evaluate(np.asarray(action)[None]), 0)

    def _outcome(self, result: dict, i: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """The step's return for item ``i`` of a batched
        [`CycleEpisode.evaluate`][aubo_env.cycle.episode.CycleEpisode.evaluate] result."""
        info = {key: result[key][i].item() for key in CYCLE_INFO_KEYS}
        info["leg_durations"] = result["leg_duration"][i].tolist()
        info["leg_feasible"] = result["leg_feasible"][i].tolist()
        info["trajectory"] = self.episode.trajectory(result, i)
        self._show_motion(info["trajectory"])
        return self._observe(), float(result["reward"][i]), True, False, info

    @staticmethod
    def batch_key(env: AuboCycleEnv) -> tuple:
        """Sub-envs with equal keys score their actions in one
        [`CycleEpisode.evaluate`][aubo_env.cycle.episode.CycleEpisode.evaluate] call."""
        return (id(env.cycle), env.config)
