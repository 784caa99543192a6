"""``AuboTrajectory-v0``, ``AuboTrajectoryRandom-v0``, ``AuboTrajectoryRandomCell-v0``: one
whole cubic joint trajectory of the AUBO-i5 an episode
([`AuboTrajectoryEnv`][aubo_env.envs.trajectory_env.AuboTrajectoryEnv])."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from aubo_env.check.continuous import ClearanceCheck
from aubo_env.check.recheck import STRIDE, channel_arms, lowest_clearances, step_bounds
from aubo_env.check.sim import UNLIMITED_REACH
from aubo_env.envs.display import NoDisplayError
from aubo_env.envs.observation import (  # noqa: F401  (the names users import from here)
    CENTER_SCALE,
    HALF_SIZE_SCALE,
    KIND_ORDER,
    RADIUS_SCALE,
    SLOT_SIZES,
    observation_size,
    observe,
    observed_ends,
    obstacle_kinds_of,
    slot_count,
)
from aubo_env.envs.rendering import MotionRendering
from aubo_env.motion.trajectory import CubicTrajectory
from aubo_env.rollout.episode import Episode, EpisodeConfig
from aubo_env.scenario.random_tasks import random_scenario
from aubo_env.scenario.scenario import Scenario, as_scenario
from aubo_env.scenario.task_batches import TaskSource

__all__ = ["INFO_KEYS", "RECHECK_REACH", "AuboTrajectoryEnv", "NoDisplayError", "episode_config", "info_of"]


def episode_config(num_via_points: int = 2, timing: str = "min_feasible",
                   collision_model: str = "capsules", clearance_margin: float = 0.0,
                   self_margin: float = 0.0, **weights: Any) -> EpisodeConfig:
    """The [`EpisodeConfig`][aubo_env.rollout.episode.EpisodeConfig] for the env's keyword arguments (margins
    in m)."""
    return EpisodeConfig(num_via_points=num_via_points, timing=timing,
                         collision_model=collision_model,
                         check=ClearanceCheck(margin=clearance_margin, self_margin=self_margin), **weights)


class AuboTrajectoryEnv(MotionRendering, gym.Env[np.ndarray, np.ndarray]):
    """Plan one whole collision-free, time-optimal cubic joint trajectory of the AUBO-i5.

    ## Description

    The arm must go from the task's start to its goal (joint angles, rad) without any link
    or its tool touching an obstacle (spheres, boxes, cylinders, half-space walls), the
    floor or itself, within the joint limits, in the least time.  One episode is one step:
    the action is the whole trajectory, a clamped cubic spline (rest at both ends) through
    K via points.  The links are the scenario's envelope: capsules fitted to the real arm,
    or uniform ones of its ``link_radius`` (the random tasks and the paper's: 5 cm).

    Three ids: ``AuboTrajectory-v0``, one fixed task (the paper's, or ``scenario=``);
    ``AuboTrajectoryRandom-v0``, a new random task of 1-3 spheres at each reset, half of
    them on the direct motion's path; ``AuboTrajectoryRandomCell-v0``, a new random work cell
    at each reset (a side table, a wall half the time, boxes, cylinders, spheres; 1-6
    obstacles).

    ## Action Space

    ``action="via_points"`` (the default): ``Box(-1, 1, (7K + 1,), float32)``; K = 2 gives 15.

    | Index | Action | Unit of one action | Range |
    |-------|--------|--------------------|-------|
    | 6k .. 6k+5 (k < K) | via point k's offset, joints 1-6 | ``via_range`` rad (pi/2) | [-1, 1] |
    | 6K .. 7K | segment j's time, log-uniform | ``segment_time_range`` s (0.05-5) | [-1, 1] |

    Via point k is ``start + (k+1)/(K+1) (goal - start) + via_range * a``, clipped to the
    joint limits; segment j lasts ``h_min (h_max / h_min) ** ((a + 1) / 2)`` s.  With
    ``timing="min_feasible"`` (the default) only the times' ratios count: the path is
    scaled to the least time within the velocity and acceleration limits.

    ``action="modes"``: ``Box(-1, 1, (6K,), float32)``, the sine-mode coefficients ``c =
    modes_range * a`` (K, 6) rad of the rest-to-rest base motion: ``via_k = line_k + base_k +
    sum_m sin(m pi s_k) / m^2 c[m]``, equal segment times, ``timing="min_feasible"`` only (the
    planning pipeline's representation; the all-zero action is the base motion).  An action
    outside [-1, 1], NaN or of the wrong shape raises ``ValueError`` naming the value; actions
    are rounded to float32 before they are scored (`aubo_env.rollout.episode`).

    ## Observation Space

    ``Box(-1, 1, (12 + S * max_obstacles,), float32)``, the task; it does not change within
    an episode.  Ids: 27 (``AuboTrajectory-v0``, ``AuboTrajectoryRandom-v0``), 108
    (``AuboTrajectoryRandomCell-v0``).

    | Index | Observation | Scale | Layout |
    |-------|-------------|-------|--------|
    | 0-5 | start joint angles | / pi rad | both |
    | 6-11 | goal joint angles | / pi rad | both |
    | 12+5i .. +2 | sphere i's centre x, y, z | / 2 m | ``"spheres"`` (S = 5) |
    | 12+5i+3 | sphere i's radius | / 0.5 m | ``"spheres"`` |
    | 12+5i+4 | 1 if slot i holds a sphere | - | ``"spheres"`` |
    | 12+16i .. +3 | kind one-hot: sphere, box, cylinder, plane | - | ``"all"`` (S = 16) |
    | 12+16i+4 .. +6 | centre x, y, z | / 2 m | ``"all"`` |
    | 12+16i+7 .. +9 | half sizes | / 1 m | ``"all"`` |
    | 12+16i+10 .. +15 | the obstacle frame's x and z axes | - | ``"all"`` |

    In the ``"all"`` layout a plane's centre is its point nearest the base; half sizes are
    r, r, r for a sphere, the half edges for a box, r, r and the half length for a
    cylinder, zeros for a plane; a cylinder's z axis is its axis, a plane's its normal, a
    sphere's frame the world's.
    Empty slots are zeros; values beyond [-1, 1] are clipped.  The layout
    (``obstacle_kinds``) is fixed for the env's life: ``"spheres"`` by default for
    ``random_scenarios``, else the smallest that holds the scenario.

    ## Rewards

    With T = ``max_duration`` (default (K + 1) x 5 s = 15 s for K = 2):

    | Case | Reward |
    |------|--------|
    | feasible | ``-duration`` (s), at least -T |
    | infeasible | ``-T - P_collision - P_limits`` |

    ``P_collision = collision_penalty + penetration_weight * depth`` when a clearance falls
    below its margin, else 0; ``P_limits = limit_penalty + limit_weight * excess`` when a
    limit is broken, else 0.
    ``depth`` (m) is the largest shortfall of a clearance below its margin (obstacles and
    the floor against ``clearance_margin``, the arm's own pairs against ``self_margin``);
    ``excess`` is the sum of the amounts by which the velocity/acceleration ratio, the
    position ratio and duration / T exceed 1.  Defaults: ``collision_penalty`` 1,
    ``penetration_weight`` 10 per m, ``limit_penalty`` 1, ``limit_weight`` 10.  So every
    feasible trajectory beats every infeasible one, and among infeasible ones a near miss
    beats a deep collision whatever their times.  Clearances come from the certified
    continuous-time check (`aubo_env.check.continuous`).

    ## Starting State

    The task: the fixed scenario, or with ``random_scenarios`` a new random task at each
    reset, drawn from the env's generator (``reset(seed=...)``): starts and goals uniform
    within +-(170, 100, 150, 170, 170, 170) deg, obstacles as in
    `aubo_env.scenario.random_tasks`, ends at least 5 cm from every obstacle and clear
    of the floor and the arm.  Tasks are drawn in batches (`aubo_env.scenario.task_batches`);
    ``batched_tasks=False`` draws one ``random_scenario`` a reset instead, the stream of
    aubo-kite 0.6.2.  ``reset(options={"scenario": ...})`` sets the task (a Scenario, a file or a
    mapping) for this and the following resets.

    ## Episode End

    Terminated after the one step; never truncated.

    ## Info

    ``reset``: ``{}``.  ``step``: ``duration`` (s), ``collision`` (bool), ``min_clearance``,
    ``floor_clearance``, ``self_clearance`` (m, the smallest over the motion), ``limit_ratio``
    (largest ``|qd| / vmax`` or ``|qdd| / amax``), ``position_ratio`` (largest ``|q| /
    qmax``), ``feasible`` (bool), ``trajectory``
    ([`CubicTrajectory`][aubo_env.motion.trajectory.CubicTrajectory], after scaling).

    ## Arguments

    ```python
    gym.make("AuboTrajectory-v0", scenario=None, random_scenarios=False, max_obstacles=None,
             obstacle_kinds=None, num_via_points=2, timing="min_feasible", action="via_points",
             modes_range=1.0, collision_model="capsules", clearance_margin=0.0, self_margin=0.0,
             collision_penalty=1.0, penetration_weight=10.0, limit_penalty=1.0, limit_weight=10.0,
             via_range=pi / 2, segment_time_range=(0.05, 5.0), max_duration=None,
             batched_tasks=True, render_mode=None, render_instants=5)
    ```

    ``scenario``: a [`Scenario`][aubo_env.scenario.scenario.Scenario], a JSON/YAML path or a mapping (default
    the paper's).
    ``random_scenarios``: a new random task at each reset (``obstacle_kinds="all"``: a
    random work cell).  ``max_obstacles``: the observation's obstacle slots (3 for random
    tasks, else enough for the scenario, at least 3).  ``timing``: ``"min_feasible"`` (the
    least time within the limits) or ``"optimize"`` (durations from the action, violations
    penalised).  ``collision_model``: ``"capsules"`` or the seed's ``"joint_points"``.
    ``clearance_margin`` (m, to obstacles and the floor) and ``self_margin`` (m, between the
    arm's own parts).  ``render_mode``: ``"rgb_array"`` or ``"human"``
    (`aubo_env.envs.rendering`: the task after a reset, the motion's
    ``render_instants`` instants overlaid after a step).

    ``"human"`` opens PyBullet's GUI window, which needs an X display: without one
    construction raises [`NoDisplayError`][aubo_env.envs.display.NoDisplayError] (PyBullet would end the
    process), and an
    instance's ``metadata["render_modes"]`` lists ``"human"`` only where a display answers,
    so that ``gymnasium.utils.env_checker.check_env(env.unwrapped)`` passes on a headless
    machine.  ``check_env(env.unwrapped, skip_render_check=True)`` skips rendering anywhere;
    ``xvfb-run`` gives a headless machine a display.

    ## Version History

    * v0 (after aubo-kite 0.6.2): the vector env follows Gymnasium's conventions (per-sub-env seeds
      ``seed + i``, ``autoreset_mode``, info masks); random tasks are drawn in batches, the
      same distribution as before in another stream (``batched_tasks=False``: the old one);
      ``rgb_array`` shows the task and the motion.  Spaces and rewards unchanged.
    * v0 (aubo-kite 0.6.2 and before): the spaces and rewards above.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 4}

    def __init__(self, scenario: Scenario | str | dict | None = None, *, random_scenarios: bool = False,
                 max_obstacles: int | None = None, obstacle_kinds: str | None = None,
                 batched_tasks: bool = True, render_mode: str | None = None, render_instants: int = 5,
                 **config: Any) -> None:
        self._set_rendering(render_mode, render_instants)
        self.config = episode_config(**config)
        self.random_scenarios = bool(random_scenarios)
        self.scenario = as_scenario(scenario)
        self.max_obstacles = slot_count(max_obstacles, self.scenario, self.random_scenarios)
        if obstacle_kinds is None:
            obstacle_kinds = "spheres" if self.random_scenarios else obstacle_kinds_of(self.scenario)
        observation_size(1, obstacle_kinds)  # a bad name raises here
        self.obstacle_kinds = obstacle_kinds
        self.batched_tasks = bool(batched_tasks)
        self._tasks = TaskSource(self.max_obstacles, cell=obstacle_kinds == "all")
        self.episode = Episode(self.scenario, self.config)
        self._task_obs = self._observe(self.scenario)  # refuses a scenario its slots cannot hold
        self.action_space = spaces.Box(-1.0, 1.0, (self.config.action_size,), np.float32)
        self.observation_space = spaces.Box(
            -1.0, 1.0, (observation_size(self.max_obstacles, obstacle_kinds),), np.float32)
        self._scene = None
        self._shown = ("task", self.scenario.start, self.scenario.goal)

    def _observe(self, scenario: Scenario) -> np.ndarray:
        return observe(scenario, self.max_obstacles, self.obstacle_kinds)

    def _cell(self) -> Scenario:
        return self.scenario

    def _set_scenario(self, scenario: Scenario) -> None:
        self._task_obs = self._observe(scenario)  # the task's: the same until the next one
        self.scenario = scenario
        self.episode = Episode(scenario, self.config)
        self._new_cell(scenario)

    def _next_task(self) -> Scenario:
        cell = self.obstacle_kinds == "all"
        if self.batched_tasks:
            return self._tasks.next(self.np_random)
        return random_scenario(self.np_random, self.max_obstacles, cell=cell)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"scenario"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; the only option is 'scenario'")
        if "scenario" in options:
            self._set_scenario(as_scenario(options["scenario"]))
        elif self.random_scenarios:
            self._set_scenario(self._next_task())
        self._show_task(self.scenario.start, self.scenario.goal)
        return self._task_obs.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if np.ndim(action) != 1:
            raise ValueError(f"step takes one action of shape {self.action_space.shape}, "
                             f"got {np.shape(action)}")
        return self._outcome(self.episode.evaluate(np.asarray(action)[None]), 0)

    def _outcome(self, result: dict[str, np.ndarray], i: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        """The step's return for item ``i`` of a batched
        [`Episode.evaluate`][aubo_env.rollout.episode.Episode.evaluate] result on
        this env's task (the vector env scores many sub-envs' actions in one call)."""
        info = info_of(result, i)
        info["trajectory"] = self.episode.trajectory(result, i)
        self._show_motion(info["trajectory"])
        return self._task_obs.copy(), float(result["reward"][i]), True, False, info

    @staticmethod
    def batch_key(env: AuboTrajectoryEnv) -> tuple:
        """Sub-envs with equal keys score their actions in one
        [`Episode.evaluate`][aubo_env.rollout.episode.Episode.evaluate] call."""
        return (id(env.scenario), env.config)

    # -- PyBullet: exact checks ------------------------------------------------------------
    def exact_clearances(self, trajectory: CubicTrajectory, dt: float = 0.002, tolerance: float = 0.0,
                         margins=None) -> np.ndarray:
        """Obstacle, floor and self clearance minima (m) from PyBullet's geometry every ``dt`` s.

        PyBullet is asked only for pairs within `RECHECK_REACH` of each other (a
        pair farther apart costs it a full distance query for nothing); a kind whose minimum
        is not within it is measured again with no such limit.  The poses that cannot hold a
        minimum (`lowest_clearances`: the parts' speed bounds
        how far a clearance falls between two measured poses) are not measured: the minima
        are every pose's ([`every_pose`][aubo_env.envs.trajectory_env.AuboTrajectoryEnv.every_pose] measures
        them all, the benchmarks' baseline).  ``tolerance`` (m) with ``margins`` (3,) m, the
        obstacle, floor and self margins: each minimum may read up to ``tolerance`` above
        every pose's, and whether it is at least its margin is still exact (the planner's
        verdict, at a fraction of the queries: `lowest_clearances`)."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt}")
        times = np.append(np.arange(0.0, trajectory.duration, dt), trajectory.duration)
        q, qd, qdd = trajectory.sample(times)
        bounds, self.recheck_queries = None, 0
        if not self.every_pose:
            probes = self.scene.probes()
            bounds = []
            for _, channels in probes:
                arms = channel_arms(channels, self.scene.envelope, self.scenario.tool)
                bounds.append(step_bounds(times, qd, qdd, arms, self.scenario.limits.acceleration))
            bounds = (probes, bounds)
        within = {"tolerance": tolerance, "margins": margins}  # refused by `lowest_clearances` when bad
        lowest = self._lowest_clearances(q, RECHECK_REACH, bounds, **within)
        far = lowest >= RECHECK_REACH
        far[0] &= bool(self.scenario.obstacles)  # no obstacle: nothing to measure at any reach
        if far.any():
            lowest[far] = self._lowest_clearances(q, UNLIMITED_REACH, bounds, far, **within)[far]
        return lowest

    #: Measure every pose in `exact_clearances` (True), or only those that can hold a
    #: minimum (False, the default: the same minima, a fraction of PyBullet's calls).
    every_pose: bool = False
    #: The poses between the branch and bound's first measured ones (the same minima at any;
    #: `STRIDE`, or the benchmark's baseline) and the PyBullet queries of the last one.
    recheck_stride: int = STRIDE
    recheck_queries: int = 0

    def _lowest_clearances(self, q: np.ndarray, reach: float, bounds: tuple | None,
                           wanted=(True, True, True), tolerance: float = 0.0, margins=None) -> np.ndarray:
        scene = self.scene
        if bounds is not None:
            probes, steps = bounds
            calls = [scene.prober(query, channels, reach) for query, channels in probes]
            kinds = [[kind for kind, *_ in channels] for _, channels in probes]
            held = {name for name, *_ in scene.tool_bodies}
            tool = [bool(held.intersection(query[:2])) for query, _ in probes]
            lowest, queries = lowest_clearances(lambda i, held: scene.set_joint_angles(q[i], held), calls,
                                                steps, kinds, reach, self.recheck_stride, wanted, tool,
                                                tolerance=tolerance, margins=margins)
            self.recheck_queries += queries
            return lowest
        lowest = np.full(3, np.inf)
        for pose in q:
            scene.set_joint_angles(pose)
            lowest = np.minimum(lowest, scene.clearances(reach))
        return lowest


#: PyBullet's re-check measures pairs of bodies within this (m) of each other first
#: (``getClosestPoints``' distance): a pair farther apart costs a full query for nothing
#: (with the batched check, the work cell's re-check took 0.76 x 0.5.0's in
#: ``benchmarks/results/main_job.md``; the minima are the same bit for bit), and a kind
#: whose minimum lies beyond it is measured again within `UNLIMITED_REACH`.
RECHECK_REACH = 0.3

#: The per-episode figures an env reports in ``info`` (the vector env batches them).
INFO_KEYS = ("duration", "collision", "min_clearance", "floor_clearance", "self_clearance",
             "limit_ratio", "position_ratio", "feasible")


def info_of(result: dict[str, np.ndarray], i: int) -> dict[str, Any]:
    """The info dict of item ``i`` of a batched
    [`Episode.evaluate`][aubo_env.rollout.episode.Episode.evaluate] result."""
    return {key: result[key][i].item() for key in INFO_KEYS}
