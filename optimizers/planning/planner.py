"""The plan itself: optimise, replay the best action through the env, re-check with PyBullet.

[`plan`][optimizers.planning.planner.plan] runs an optimiser over the episode objective (choosing the inverse
kinematics branches first when the ends are poses, `branches`), replays the best
float32 action through the env, re-checks it with PyBullet's exact geometry every
[`EXACT_DT`][optimizers.planning.planner.EXACT_DT] s, measures its jerk and TCP speed at the same rate
(`motion_check`: a jerk or TCP speed limit it breaks fails the plan), and returns a
[`Plan`][optimizers.planning.planner.Plan]: everything the summary (`summary`) and the files (`outputs`) need.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from aubo_env import __version__
from aubo_env.check.collision import CLEARANCE_KINDS
from aubo_env.geometry.tool import tcp_frame
from aubo_env.motion.trajectory import CubicTrajectory, bang_bang_time, direct_cubic
from aubo_env.scenario.scenario import Scenario, as_scenario
from optimizers.planning.branches import choose_branches
from optimizers.planning.motion_check import motion_recheck
from optimizers.planning.pipeline import PlanPipeline
from optimizers.planning.proposal import (
    Policy,
    pipeline_warm_start,
    pipeline_warm_start_record,
    policy_proposal,
)
from optimizers.planning.setup import default_budget, planner_setup
from optimizers.planning.verdict import by_kind, infeasible_reason, near_contact_end
from optimizers.search.base import AskTell
from optimizers.search.bka import BlackWingedKite
from optimizers.search.driver import OptimizeResult, make_optimizer, minimize
from optimizers.search.objective import EpisodeObjective

EXACT_DT = 0.001  # s between PyBullet re-checks
#: How closely PyBullet's distances agree with the analytic ones (m, tested on 1000 poses):
#: a re-check below the margin by less than that is rounding, not a miss.
PYBULLET_AGREEMENT = 1e-4
#: How far above every pose's a minimum of the planner's re-check may read (m); whether a
#: plan keeps its margins stays exact (`lowest_clearances`).  Chosen on six random tasks'
#: fast-path plans (seeds 400000-400005, in no reported table): exact, 0.1, 0.5 and 1 mm
#: asked 16,193, 15,708, 10,195 and 6,900 queries, every plan the same; 0.5 mm is half the
#: smallest default margin (1 mm).
RECHECK_TOLERANCE = 5e-4
#: Samples for the peak rates of a trajectory without exact peaks (a TOPP-RA re-timing).
PEAK_SAMPLES = 20_001


def recheck_settings(margins: np.ndarray) -> dict:
    """The planner's re-check settings (`exact_clearances`' keywords) for the obstacle,
    floor and self ``margins`` (3,) m: minima to `RECHECK_TOLERANCE`, exact at the very
    threshold its verdict uses, the margins less `PYBULLET_AGREEMENT`."""
    return {"tolerance": RECHECK_TOLERANCE, "margins": np.asarray(margins, dtype=float) - PYBULLET_AGREEMENT}


class PlanningError(RuntimeError):
    """No feasible trajectory: the scenario cannot be planned within the budget."""


@dataclass
class Plan:
    scenario: Scenario
    result: OptimizeResult
    action: np.ndarray  # float32, exactly what the env scored
    info: dict
    trajectory: CubicTrajectory
    exact_clearances: np.ndarray  # obstacle, floor, self (m), PyBullet every EXACT_DT s
    bound_s: float  # bang-bang lower bound
    direct_s: float  # the direct rest-to-rest cubic's least time
    direct_clearance: float  # its smallest clearance (m), obstacle, floor or self
    settings: dict
    retimed: object | None = None  # a TOPP-RA re-timing of the same path (no longer cubic)
    retimed_exact_clearances: np.ndarray | None = None
    direct_clearance_kind: str = "obstacle"
    policy: dict | None = None  # what a policy proposed (``plan(policy=...)``), and whether it won
    source: str = "optimizer"  # whose action: "optimizer", "policy", "direct cubic" or "branch probe"
    ik: dict | None = None  # which inverse kinematics branches the pose ends took, and why
    direct_feasible: bool = False  # the direct cubic, under the plan's own episode settings and margins
    optimizer_s: float | None = None  # the optimiser's best feasible time (s), None: nothing feasible
    retiming: dict | None = None  # with retime="toppra": both times, and which one the files hold
    #: Wall and CPU seconds per stage of the plan: {stage: [wall, cpu]}.
    timing: dict = field(default_factory=dict)
    #: The output's jerk and TCP speed every EXACT_DT s (`motion_check.motion_recheck`).
    motion_check: dict | None = None

    @property
    def evaluations(self) -> int:
        """Every episode the plan used: the search's and the branch probes'."""
        return int(self.result.evaluations) + int((self.ik or {}).get("probe_episodes", 0))

    @property
    def output(self):
        """The trajectory the files describe: the re-timed one when asked for, else the cubic."""
        return self.retimed if self.retimed is not None else self.trajectory

    @property
    def output_exact_clearances(self) -> np.ndarray:
        """PyBullet's obstacle, floor and self clearance minima (m) of
        [`output`][optimizers.planning.planner.Plan.output]."""
        return self.retimed_exact_clearances if self.retimed is not None else self.exact_clearances

    @property
    def peak_ratios(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak |qd| / vmax and |qdd| / amax per joint, of the cubic (exact)."""
        return peak_ratios(self.trajectory, self.scenario.limits)

    @property
    def output_peak_ratios(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak |qd| / vmax and |qdd| / amax per joint, of [`output`][optimizers.planning.planner.Plan.output]
        (exact for the
        cubic; from `PEAK_SAMPLES` samples for a re-timing)."""
        return peak_ratios(self.output, self.scenario.limits)


def peak_ratios(trajectory, limits) -> tuple[np.ndarray, np.ndarray]:
    """Peak |qd| / vmax and |qdd| / amax per joint: exact for a cubic (``.peaks()``), else
    from `PEAK_SAMPLES` uniform samples."""
    if hasattr(trajectory, "peaks"):
        vel, acc = trajectory.peaks()
    else:
        _, qd, qdd = trajectory.sample(np.linspace(0.0, trajectory.duration, PEAK_SAMPLES))
        vel, acc = np.abs(qd).max(axis=0), np.abs(qdd).max(axis=0)
    return vel / limits.velocity, acc / limits.acceleration


def require_toppra() -> None:
    """ImportError, with the install line, unless ``toppra`` can be imported."""
    try:
        found = importlib.util.find_spec("toppra") is not None
    except (ImportError, ValueError):  # a broken or blocked install
        found = False
    if not found:
        raise ImportError("--retime toppra needs toppra, which is not installed: pip install toppra "
                          "(or pip install -e '.[retime]')")


#: The optimisers that place ``x0`` in their first batch (a warm start); the others ignore it.
WARM_STARTABLE = (BlackWingedKite,)


def _optimizer_settings(optimizer) -> dict:
    """The hyperparameters of an optimiser (name or instance), as plain data, for the run key."""
    opt = make_optimizer(optimizer)
    started = {"lower", "upper", "dim", "x0_unit", "seed", "budget", "rng", "best_x", "best_f",
               "evaluations", "history", "batch_size"}
    plain = (int, float, str, bool, tuple, list, np.ndarray, np.number)
    return {k: v for k, v in sorted(vars(opt).items())
            if not k.startswith("_") and k not in started and isinstance(v, plain)}


def plan(scenario: Scenario | str | dict | None = None, optimizer: str | AskTell = "pipeline",
         budget: int | None = None, seed: int = 0, num_via_points: int | None = None,
         timing: str = "min_feasible", clearance_margin: float | None = None,
         executor: Executor | None = None, progress: bool = True, retime: str | None = None,
         checkpoint: str | Path | None = None, resume: bool = False,
         callback: Callable[[AskTell], object] | None = None, policy: Policy | None = None,
         self_margin: float | None = None, time_limit: float | None = None) -> Plan:
    """Optimise, replay, re-check.  Raises [`PlanningError`][optimizers.planning.planner.PlanningError] when
    nothing feasible is found.

    ``optimizer``: ``"pipeline"`` (the default, `optimizers.planning.pipeline`), a name in
    [`OPTIMIZERS`][optimizers.search.driver.OPTIMIZERS] or an [`AskTell`][optimizers.search.base.AskTell]
    instance.
    ``num_via_points`` and ``clearance_margin`` (m, to the obstacles and the floor, for the
    arm and its tool) default per planner (`PLANNER_DEFAULTS`: 6
    via points and 1 mm for the pipeline, 2 and 0 for the others); ``self_margin`` (m,
    between the arm's own links and the tool) defaults to 0.  ``retime="toppra"`` also re-times
    the best path with TOPP-RA (time-optimal on its grid of path points, then stretched to
    keep the limits between them, so it can come out slower than a cubic already at its
    limits); when the re-timing is the faster of the two the files describe it (no longer
    cubic), else the cubic, and ``Plan.retiming`` says which and by how much.
    ``callback`` goes to [`minimize`][optimizers.search.driver.minimize]: called with the optimiser
    after each batch.

    The direct rest-to-rest cubic (no via point, the least time within the limits) is
    scored under the same episode settings and margins: when it is feasible and faster than
    the optimiser's best (and the policy's), it is the plan (``Plan.source == "direct
    cubic"``, ``Plan.optimizer_s`` the optimiser's best), so a small budget never returns
    a motion slower than one known to be free.

    ``checkpoint`` / ``resume``: the checkpoint records everything that defines the run
    (the scenario, the env settings, the optimiser and its settings, seed, budget, the
    package version, a warm start), and resuming refuses one of another run.

    ``budget`` (default per planner, `default_budget`: 3,030 for
    the pipeline, 30,030 for the others) counts every episode: the inverse kinematics branch
    probes of pose ends (`branches`; each checkpointed beside ``checkpoint``, on the
    same progress bar) take their share and the winning branch the rest.  ``time_limit`` (s): no batch starts
    later than that after the call; the plan is then the best strict one found so far (the
    re-check and the files follow), and ``settings["stopped"]`` says so.

    ``policy`` (a Stable-Baselines3 ``.zip`` or a loaded model, needs the rl extra): its
    deterministic action for this scenario, in one forward pass, warm-starts the optimiser
    when the two plan the same action vector and the optimiser takes warm starts (BKA);
    otherwise (the pipeline, other via points) it is only evaluated.  Either way, when the
    policy's own trajectory is feasible and faster than the optimiser's, it is the plan
    (``Plan.source == "policy"``); ``Plan.policy`` says what it proposed and how it was used."""
    if retime not in (None, "toppra"):
        raise ValueError(f"retime must be None or 'toppra', got {retime!r}")
    if time_limit is not None and not (np.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit}")
    if retime == "toppra":
        require_toppra()  # now, not after the optimisation
    deadline = None if time_limit is None else time.monotonic() + float(time_limit)
    scenario = as_scenario(scenario)
    if retime == "toppra" and (scenario.limits.jerk is not None or scenario.limits.tcp_speed is not None):
        raise ValueError("retime 'toppra' keeps only the velocity and acceleration limits; this scenario "
                         "limits the jerk or the TCP speed too: plan it without retime")
    budget = default_budget(optimizer) if budget is None else int(budget)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=int(budget), desc="plan", unit="eval", leave=False, disable=None)
    try:
        return _plan(scenario, optimizer, budget, seed, num_via_points, timing, clearance_margin, executor,
                     bar, retime, checkpoint, resume, callback, policy, self_margin, deadline, time_limit)
    finally:
        if bar is not None:
            bar.close()


class _Stopwatch:
    """Wall and CPU seconds, added up per named stage."""

    def __init__(self) -> None:
        self.seconds: dict[str, list[float]] = {}
        self.mark()

    def mark(self) -> None:
        self._wall, self._cpu = time.perf_counter(), time.process_time()

    def lap(self, name: str) -> None:
        """The time since the last mark or lap goes to ``name``."""
        wall, cpu = time.perf_counter(), time.process_time()
        total = self.seconds.setdefault(name, [0.0, 0.0])
        total[0] += wall - self._wall
        total[1] += cpu - self._cpu
        self._wall, self._cpu = wall, cpu


def _plan(scenario, optimizer, budget, seed, num_via_points, timing, clearance_margin, executor, bar, retime,
          checkpoint, resume, callback, policy, self_margin, deadline, time_limit) -> Plan:
    watch = _Stopwatch()
    ik_record = probe_best = None
    choices = scenario.branch_choices()
    if len(choices) > 1:  # one choice needs no probe
        scenario, ik_record, probe_best = choose_branches(
            scenario, choices, optimizer, budget, seed, num_via_points, timing, clearance_margin, executor,
            self_margin, checkpoint=checkpoint, resume=resume, bar=bar, deadline=deadline)
        watch.lap("branch probes")
    search_budget = int(budget) - (ik_record or {}).get("probe_episodes", 0)
    optimizer, env_kwargs = planner_setup(optimizer, scenario, num_via_points, timing, clearance_margin,
                                          self_margin)
    if probe_best is not None and isinstance(optimizer, PlanPipeline):
        optimizer.known_costs = (float(probe_best[1]),)  # its runs may stop when they plan it again
    margins = np.array([env_kwargs["clearance_margin"]] * 2 + [env_kwargs["self_margin"]])
    settings = {"optimizer": make_optimizer(optimizer).name, "budget": int(budget), "seed": int(seed),
                **env_kwargs}
    objective = EpisodeObjective("AuboTrajectory-v0", scenario, **env_kwargs)
    x0 = policy_action = policy_kwargs = policy_record = None
    if policy is not None:
        policy_action, policy_kwargs, policy_record = policy_proposal(policy, scenario, env_kwargs)
        policy_motion = policy_record.pop("trajectory")
        opt = make_optimizer(optimizer)
        if isinstance(opt, PlanPipeline):
            # The policy's motion sampled at the pipeline's via points: polished first when
            # it is a good feasible plan, its time one the runs may plan again to stop.
            x0 = pipeline_warm_start(policy_motion, scenario, opt.num_via, opt.via_range)
            policy_record["used_as"] = "warm start of the pipeline"  # what became of it: below
        elif (policy_action.size != objective.dim or policy_kwargs["timing"] != env_kwargs["timing"]
              or policy_kwargs.get("action", "via_points") != "via_points"):
            policy_record["used_as"] = (f"evaluated only: the policy plans {policy_kwargs['num_via_points']} "
                                        f"via points ({policy_kwargs['timing']}), the optimiser "
                                        f"{env_kwargs['num_via_points']} ({env_kwargs['timing']})")
        elif not isinstance(opt, WARM_STARTABLE):
            policy_record["used_as"] = f"evaluated only: {opt.name} takes no warm start"
        else:
            x0 = policy_action.astype(float)
            policy_record["used_as"] = f"warm start: one individual of {opt.name}'s first population"
    run_key = {"scenario": {k: v for k, v in scenario.to_dict().items() if k != "name"},
               "env": env_kwargs, "optimizer": settings["optimizer"],
               "optimizer_settings": _optimizer_settings(optimizer), "seed": int(seed),
               "budget": int(budget), "version": __version__, "x0": x0}
    stage = [0]  # the pipeline's stage when the batch was asked (the told one may move it on)
    live = []  # the optimiser that ran (on resume, minimize's own copy from the checkpoint)

    def timed(opt) -> None:
        live[:1] = [opt]
        stages = getattr(opt, "stage_names", None)
        watch.lap(f"search: {stages[stage[0]]}" if stages and stage[0] < len(stages) else "search")
        stage[0] = getattr(opt, "stage", 0)
        if callback is not None:
            callback(opt)

    watch.lap("setup")
    result = minimize(objective, objective.bounds, optimizer, search_budget, seed, executor, progress=False,
                      checkpoint=checkpoint, resume=resume, callback=timed, x0=x0, run_key=run_key,
                      deadline=deadline, bar=bar)
    if x0 is not None and isinstance(opt, PlanPipeline):
        policy_record.update(pipeline_warm_start_record(result.history[0][1], opt,
                                                        objective.episode.config.time_limit))
    if live and getattr(live[0], "polish", None) is not None:  # each polish try: its work and cost
        settings["polish"] = list(live[0].polish_record)
    if live and isinstance(live[0], PlanPipeline):  # each run's best, and why the runs ended early
        settings["runs"] = list(live[0].run_record)
        if live[0].converged:
            settings["converged"] = live[0].converged
    source = "optimizer"
    if probe_best is not None and probe_best[1] < result.f:  # the winning branch's probe did better
        result = dataclasses.replace(result, x=probe_best[0], f=probe_best[1])
        source = "branch probe"
    if result.stopped:
        settings["stopped"] = (f"{result.stopped}: the search stopped {time_limit:g} s in, after "
                               f"{result.evaluations} of its {search_budget} evaluations")
    action = np.asarray(result.x, dtype=np.float32)
    limit = objective.episode.config.time_limit
    optimizer_s = float(result.f) if result.f <= limit else None
    best_s = optimizer_s
    if policy_record is not None:
        policy_record["optimizer_duration_s"] = optimizer_s
        wins = policy_record["feasible"] and (optimizer_s is None
                                              or policy_record["duration_s"] < optimizer_s)
        policy_record["chosen"] = bool(wins)
        if wins:
            source, action, env_kwargs = "policy", policy_action, policy_kwargs
            settings = {**settings, **policy_kwargs}
            best_s = policy_record["duration_s"]
    # The direct cubic under this plan's own margins and check: the motion a user can
    # always have, so no plan may be slower than it when it is free.
    direct_action = np.zeros(1, np.float32)
    direct_kwargs = {**{k: v for k, v in env_kwargs.items() if k not in ("action", "modes_range")},
                     "num_via_points": 0, "timing": "min_feasible"}
    direct_info = EpisodeObjective("AuboTrajectory-v0", scenario, **direct_kwargs).episode.evaluate(
        direct_action[None])
    direct_feasible = bool(direct_info["feasible"][0])
    if direct_feasible and (best_s is None or float(direct_info["duration"][0]) < best_s):
        source, action, env_kwargs = "direct cubic", direct_action, direct_kwargs
        settings = {**settings, **direct_kwargs}
        if policy_record is not None:
            policy_record["chosen"] = False
    settings["source"] = source
    env = gym.make("AuboTrajectory-v0", scenario=scenario, **env_kwargs).unwrapped
    settings["time_limit_s"] = env.config.time_limit
    try:
        env.reset(seed=seed)
        _, _, _, _, info = env.step(action)
        if not info["feasible"]:
            why = infeasible_reason(info, env_kwargs)
            hint = near_contact_end(scenario, info, env_kwargs) or "Try a larger --budget or more via points."
            raise PlanningError(f"no feasible trajectory found within {result.evaluations} evaluations: "
                                f"the best ({info['duration']:.3f} s) {why}. {hint}")
        trajectory = info.pop("trajectory")
        watch.lap("direct cubic and replay")
        verdict = recheck_settings(margins)
        exact = env.exact_clearances(trajectory, dt=EXACT_DT, **verdict)
        watch.lap("PyBullet re-check")
        retimed = retimed_exact = retiming = None
        if retime == "toppra":
            from aubo_env.motion.retime import retime_toppra

            candidate = retime_toppra(trajectory, scenario.limits)
            faster = candidate.duration < trajectory.duration
            retiming = {"method": "toppra", "duration_s": candidate.duration,
                        "cubic_duration_s": trajectory.duration,
                        "saved_s": trajectory.duration - candidate.duration,
                        "kept": "toppra" if faster else "cubic"}
            if faster:  # a slower re-timing is not checked: the files hold the cubic
                retimed, retimed_exact = candidate, env.exact_clearances(candidate, dt=EXACT_DT, **verdict)
                if (retimed_exact < margins - PYBULLET_AGREEMENT).any():
                    raise PlanningError(f"the TOPP-RA re-timing leaves the path: clearance "
                                        f"{retimed_exact.min():.5f} m; not written")
    finally:
        env.close()
    below = exact < margins - PYBULLET_AGREEMENT
    if below.any():
        k = int(np.argmax(below))
        raise PlanningError(f"PyBullet's exact check finds the {CLEARANCE_KINDS[k]} clearance "
                            f"{exact[k]:.5f} m below its margin {margins[k]} m; the trajectory is not "
                            "written")
    limits = scenario.limits
    motion = motion_recheck(retimed if retimed is not None else trajectory, limits, tcp_frame(scenario.tool),
                            EXACT_DT)
    if not motion["within"]:
        raise PlanningError(f"the re-check every {EXACT_DT * 1e3:g} ms finds {motion['broken']}; the "
                            "trajectory is not written")
    watch.lap("jerk and TCP speed re-check")
    direct_s = float(direct_info["duration"][0])  # the episode's, with every limit
    if limits.jerk is None and limits.tcp_speed is None:  # the seed's cubic, as it always was
        direct_s = direct_cubic(scenario.start, scenario.goal, limits.velocity, limits.acceleration).duration
    direct_clearances = [float(v[0]) for v in by_kind(direct_info).values()]
    kind = int(np.argmin(direct_clearances))
    return Plan(scenario, result, action, info, trajectory, exact,
                bang_bang_time(scenario.start, scenario.goal, limits.velocity, limits.acceleration),
                direct_s, direct_clearances[kind], settings, retimed, retimed_exact,
                CLEARANCE_KINDS[kind], policy_record, source, ik_record, direct_feasible, optimizer_s,
                retiming, {name: [round(w, 4), round(c, 4)] for name, (w, c) in watch.seconds.items()},
                motion)
