"""The main job: plan a collision-free, time-optimal cubic trajectory for a scenario.

``plan()`` runs an optimiser over the episode objective, replays the best float32 action
through the env, re-checks it with PyBullet's exact geometry at a fine time step, and
returns everything a report needs.  ``write_outputs()`` writes ``result.json``,
``trajectory.csv`` (250 Hz, ready for a controller), its sidecar ``trajectory.json``
(units, timing, conventions) and the plots, each atomically.  Every file describes the
one trajectory the CSV holds: the cubic, or its TOPP-RA re-timing with ``retime="toppra"``
(the cubic's own figures are then kept in ``result.json["cubic_spline"]``).
"""

from __future__ import annotations

import importlib.util
import json
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from aubo_env import __version__
from aubo_env.collision import CLEARANCE_KINDS
from aubo_env.files import atomic_write_text
from aubo_env.robot import forward_kinematics
from aubo_env.scenario import Scenario, as_scenario
from aubo_env.trajectory import CubicTrajectory, bang_bang_time, direct_cubic

from .base import AskTell
from .bka import BlackWingedKite
from .driver import OptimizeResult, make_optimizer, minimize
from .objective import EpisodeObjective
from .pipeline import PlanPipeline, planner_setup

CSV_RATE_HZ = 250.0
EXACT_DT = 0.001  # s between PyBullet re-checks
#: How closely PyBullet's distances agree with the analytic ones (m, tested on 1000 poses):
#: a re-check below the margin by less than that is rounding, not a miss.
PYBULLET_AGREEMENT = 1e-4
#: Samples for the peak rates of a trajectory without exact peaks (a TOPP-RA re-timing).
PEAK_SAMPLES = 20_001
#: The columns of trajectory.csv: time (s), angles (rad), velocities (rad/s), accelerations (rad/s^2).
CSV_COLUMNS = ("t_s", *(f"q{j}_rad" for j in range(1, 7)), *(f"qd{j}_rad_s" for j in range(1, 7)),
               *(f"qdd{j}_rad_s2" for j in range(1, 7)))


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
    source: str = "optimizer"  # whose action the plan is: "optimizer" or "policy"
    ik: dict | None = None  # which inverse kinematics branches the pose ends took, and why

    @property
    def output(self):
        """The trajectory the files describe: the re-timed one when asked for, else the cubic."""
        return self.retimed if self.retimed is not None else self.trajectory

    @property
    def output_exact_clearances(self) -> np.ndarray:
        """PyBullet's obstacle, floor and self clearance minima (m) of :attr:`output`."""
        return self.retimed_exact_clearances if self.retimed is not None else self.exact_clearances

    @property
    def peak_ratios(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak |qd| / vmax and |qdd| / amax per joint, of the cubic (exact)."""
        return peak_ratios(self.trajectory, self.scenario.limits)

    @property
    def output_peak_ratios(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak |qd| / vmax and |qdd| / amax per joint, of :attr:`output` (exact for the
        cubic; from :data:`PEAK_SAMPLES` samples for a re-timing)."""
        return peak_ratios(self.output, self.scenario.limits)


def peak_ratios(trajectory, limits) -> tuple[np.ndarray, np.ndarray]:
    """Peak |qd| / vmax and |qdd| / amax per joint: exact for a cubic (``.peaks()``), else
    from :data:`PEAK_SAMPLES` uniform samples."""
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


def _policy_proposal(policy, scenario: Scenario, env_kwargs: dict) -> tuple[np.ndarray, dict, dict]:
    """A policy's deterministic action for ``scenario`` (one forward pass), its episode
    settings and a record of it.  ``policy``: a ``.zip`` path (:func:`optimizers.rl.load`,
    needs the rl extra) or a loaded model (anything with ``predict`` and the two spaces)."""
    from aubo_env.envs.trajectory_env import SLOT_SIZES, observe, obstacle_kinds_of

    name = None
    if isinstance(policy, (str, Path)):
        from . import rl

        name = str(policy)
        if not Path(policy).is_file():
            raise FileNotFoundError(f"{policy}: no such policy file (a Stable-Baselines3 .zip)")
        policy = rl.load(policy)
    obs_size = int(np.prod(policy.observation_space.shape))
    act_size = int(np.prod(policy.action_space.shape))
    # The layout is read off the size: spheres-only (5 a slot) where the scenario fits it.
    layouts = [k for k, width in SLOT_SIZES.items()
               if (obs_size - 12) % width == 0 and obs_size >= 12 + width
               and (k == "all" or obstacle_kinds_of(scenario) == "spheres")]
    if not layouts or (act_size - 1) % 7:
        raise ValueError(f"the policy's spaces (observation {obs_size}, action {act_size}) are not an "
                         "AuboTrajectory env's (12 + 5 x obstacles, or 12 + 16 x obstacles of any kind; "
                         "7 x via points + 1) for this scenario")
    if len(layouts) > 1:  # 12 + 5 x 16k = 12 + 16 x 5k: the size cannot tell
        raise ValueError(f"the policy's observation ({obs_size}) fits both layouts: {(obs_size - 12) // 5} "
                         f"sphere slots or {(obs_size - 12) // 16} slots of any kind; give a scenario with "
                         "a box, cylinder or plane, or train with another number of slots")
    kinds = layouts[0]
    max_obstacles, num_via = (obs_size - 12) // SLOT_SIZES[kinds], (act_size - 1) // 7
    if len(scenario.obstacles) > max_obstacles:
        raise ValueError(f"the policy observes at most {max_obstacles} obstacles; the scenario has "
                         f"{len(scenario.obstacles)}")
    action, _ = policy.predict(observe(scenario, max_obstacles, kinds), deterministic=True)
    action = np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)
    # The policy plans its own episode: its via points, the timing it was trained with
    # (aubo-kite train: min_feasible) and this plan's margin, so the verdicts compare.
    kwargs = {"num_via_points": num_via, "timing": "min_feasible",
              "clearance_margin": env_kwargs["clearance_margin"]}
    scores = EpisodeObjective("AuboTrajectory-v0", scenario, **kwargs).episode.evaluate(action[None])
    feasible = bool(scores["feasible"][0])
    info = {k: scores[k][0].item() for k in ("collision", "limit_ratio", "min_clearance", "floor_clearance",
                                             "self_clearance")}
    record = {"path": name, "num_via_points": num_via, "action": action.astype(float).tolist(),
              "feasible": feasible, "duration_s": float(scores["duration"][0]) if feasible else None,
              "infeasible_because": None if feasible else _infeasible_reason(info, kwargs),
              "min_clearance_m": float(scores["min_clearance"][0]) if scenario.obstacles else None}
    return action, kwargs, record


def plan(scenario: Scenario | str | dict | None = None, optimizer: str | AskTell = "pipeline",
         budget: int = 30_030, seed: int = 0, num_via_points: int | None = None,
         timing: str = "min_feasible", clearance_margin: float | None = None,
         executor: Executor | None = None, progress: bool = True, retime: str | None = None,
         checkpoint: str | Path | None = None, resume: bool = False, callback=None,
         policy=None) -> Plan:
    """Optimise, replay, re-check.  Raises :class:`PlanningError` when nothing feasible is found.

    ``optimizer``: ``"pipeline"`` (the default, :mod:`optimizers.pipeline`), a name in
    :data:`~optimizers.driver.OPTIMIZERS` or an :class:`AskTell` instance.
    ``num_via_points`` and ``clearance_margin`` (m) default per planner
    (:data:`~optimizers.pipeline.PLANNER_DEFAULTS`: 6 via points and 1 mm for the pipeline,
    2 and 0 for the others).  ``retime="toppra"`` also re-times the best path
    time-optimally with TOPP-RA (the files then describe that trajectory, which is no
    longer cubic).  ``callback`` goes to :func:`~optimizers.driver.minimize`: called with
    the optimiser after each batch.

    ``checkpoint`` / ``resume``: the checkpoint records everything that defines the run
    (the scenario, the env settings, the optimiser and its settings, seed, budget, the
    package version, a warm start), and resuming refuses one of another run.

    ``policy`` (a Stable-Baselines3 ``.zip`` or a loaded model, needs the rl extra): its
    deterministic action for this scenario, in one forward pass, warm-starts the optimiser
    when the two plan the same action vector and the optimiser takes warm starts (BKA);
    otherwise (the pipeline, other via points) it is only evaluated.  Either way, when the
    policy's own trajectory is feasible and faster than the optimiser's, it is the plan
    (``Plan.source == "policy"``); ``Plan.policy`` says what it proposed and how it was used."""
    if retime not in (None, "toppra"):
        raise ValueError(f"retime must be None or 'toppra', got {retime!r}")
    if retime == "toppra":
        require_toppra()  # now, not after the optimisation
    scenario = as_scenario(scenario)
    ik_record = None
    choices = scenario.branch_choices()
    if len(choices) > 1:  # one choice needs no probe
        scenario, ik_record = choose_branches(scenario, choices, optimizer, budget, seed, num_via_points,
                                              timing, clearance_margin, executor)
    optimizer, env_kwargs = planner_setup(optimizer, scenario, num_via_points, timing, clearance_margin)
    clearance_margin = env_kwargs["clearance_margin"]
    settings = {"optimizer": make_optimizer(optimizer).name, "budget": int(budget), "seed": int(seed),
                **env_kwargs}
    objective = EpisodeObjective("AuboTrajectory-v0", scenario, **env_kwargs)
    x0 = policy_action = policy_kwargs = policy_record = None
    if policy is not None:
        policy_action, policy_kwargs, policy_record = _policy_proposal(policy, scenario, env_kwargs)
        opt = make_optimizer(optimizer)
        if isinstance(opt, PlanPipeline):
            policy_record["used_as"] = ("evaluated only: the pipeline plans in its own coordinates and "
                                        "takes no warm start")
        elif policy_action.size != objective.dim or policy_kwargs["timing"] != env_kwargs["timing"]:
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
    result = minimize(objective, objective.bounds, optimizer, budget, seed, executor, progress,
                      checkpoint=checkpoint, resume=resume, callback=callback, x0=x0, run_key=run_key)
    action = np.asarray(result.x, dtype=np.float32)
    source = "optimizer"
    limit = objective.episode.config.time_limit
    if policy_record is not None:
        optimizer_s = result.f if result.f <= limit else None
        policy_record["optimizer_duration_s"] = optimizer_s
        wins = policy_record["feasible"] and (optimizer_s is None
                                              or policy_record["duration_s"] < optimizer_s)
        policy_record["chosen"] = bool(wins)
        if wins:
            source, action, env_kwargs = "policy", policy_action, policy_kwargs
            settings = {**settings, **policy_kwargs}
    settings["source"] = source
    env = gym.make("AuboTrajectory-v0", scenario=scenario, **env_kwargs).unwrapped
    settings["time_limit_s"] = env.config.time_limit
    try:
        env.reset(seed=seed)
        _, _, _, _, info = env.step(action)
        if not info["feasible"]:
            why = _infeasible_reason(info, env_kwargs)
            raise PlanningError(f"no feasible trajectory found within {result.evaluations} evaluations: "
                                f"the best ({info['duration']:.3f} s) {why}. Try a larger --budget or "
                                "more via points.")
        trajectory = info.pop("trajectory")
        exact = env.exact_clearances(trajectory, dt=EXACT_DT)
        retimed = retimed_exact = None
        if retime == "toppra":
            from aubo_env.retime import retime_toppra

            retimed = retime_toppra(trajectory, scenario.limits)
            retimed_exact = env.exact_clearances(retimed, dt=EXACT_DT)
            if retimed_exact.min() < clearance_margin - PYBULLET_AGREEMENT:
                raise PlanningError(f"the TOPP-RA re-timing leaves the path: clearance "
                                    f"{retimed_exact.min():.5f} m; not written")
    finally:
        env.close()
    if exact.min() < clearance_margin - PYBULLET_AGREEMENT:
        raise PlanningError(f"PyBullet's exact check finds clearance {exact.min():.5f} m below the "
                            f"margin {clearance_margin} m; the trajectory is not written")
    limits = scenario.limits
    direct = direct_cubic(scenario.start, scenario.goal, limits.velocity, limits.acceleration)
    direct_info = EpisodeObjective("AuboTrajectory-v0", scenario, num_via_points=0).episode.evaluate(
        np.zeros(1, np.float32))
    direct_clearances = [float(v[0]) for v in _by_kind(direct_info).values()]
    kind = int(np.argmin(direct_clearances))
    return Plan(scenario, result, action, info, trajectory, exact,
                bang_bang_time(scenario.start, scenario.goal, limits.velocity, limits.acceleration),
                direct.duration, direct_clearances[kind], settings, retimed, retimed_exact,
                CLEARANCE_KINDS[kind], policy_record, source, ik_record)


#: The probe budget of each inverse kinematics branch when none is named: a tenth of the
#: run's, at least this many episodes (the pipeline's stages need about 3,000).
PROBE_BUDGET = 3_030


def choose_branches(scenario: Scenario, choices: list, optimizer, budget: int, seed: int,
                    num_via_points: int | None, timing: str, clearance_margin: float | None,
                    executor: Executor | None = None) -> tuple[Scenario, dict]:
    """The branches of the ends given as poses that plan the fastest motion: each feasible
    choice (``Scenario.branch_choices``: least bang-bang bound first, in s) is planned with
    a short budget (episodes); a choice whose bound is at or above the best time found
    cannot win and is skipped.  ``clearance_margin`` in metres.  The probes' episodes are
    not part of ``budget``: the record counts them (``probe_episodes``).  Returns the task
    at the winning branches and the record of why."""
    import copy

    probe_budget = min(int(budget), max(PROBE_BUDGET, int(budget) // 10))
    probes, best = [], None
    for bound, pick in choices:
        row = {"branches": {end: int(b) for end, (b, _) in pick.items()}, "bound_s": bound}
        if best is not None and bound >= best[0]:
            row["probe_s"], row["skipped"] = None, f"its bound {bound:.4f} s is at or above the best probe"
            probes.append(row)
            continue
        variant = scenario.with_branches(pick, "probe")
        opt = optimizer if isinstance(optimizer, str) else copy.deepcopy(optimizer)
        opt, env_kwargs = planner_setup(opt, variant, num_via_points, timing, clearance_margin)
        objective = EpisodeObjective("AuboTrajectory-v0", variant, **env_kwargs)
        result = minimize(objective, objective.bounds, opt, probe_budget, seed, executor, progress=False)
        found = result.f if result.f <= objective.episode.config.time_limit else None
        row["probe_s"], row["episodes"] = found, int(result.evaluations)
        probes.append(row)
        if found is not None and (best is None or found < best[0]):
            best = (found, pick)
    if best is None:  # no probe found a motion: the least bound gets the whole budget
        bound, pick = choices[0]
        why = (f"the least bang-bang bound ({bound:.4f} s) of {len(choices)} feasible choices: no "
               f"{probe_budget}-episode probe found a feasible motion")
        return scenario.with_branches(pick, why), _probe_record(probe_budget, probes)
    fastest, pick = best
    tried = sum("skipped" not in r for r in probes)
    why = (f"fastest in a {probe_budget}-episode probe ({fastest:.4f} s) of {len(choices)} feasible "
           f"choices ({tried} planned, the others' bounds at or above it)")
    return scenario.with_branches(pick, why), _probe_record(probe_budget, probes)


def _probe_record(probe_budget: int, probes: list) -> dict:
    return {"probe_budget": probe_budget, "probe_episodes": sum(r.get("episodes", 0) for r in probes),
            "probes": probes}


def _by_kind(info: dict) -> dict:
    """An episode's (or info's) clearances by kind of :data:`CLEARANCE_KINDS`; the obstacle
    one is stored as ``min_clearance``."""
    return {k: info["min_clearance" if k == "obstacle" else f"{k}_clearance"] for k in CLEARANCE_KINDS}


def _infeasible_reason(info: dict, env_kwargs: dict) -> str:
    """Why an episode is infeasible, in words that are true: a contact, a clearance below
    the margin without contact, or the limits."""
    margin = env_kwargs["clearance_margin"]
    if not info["collision"]:
        return f"breaks the joint limits (limit ratio {info['limit_ratio']:.3f})"
    clearances = _by_kind(info)
    kind = min(clearances, key=clearances.get)
    if clearances[kind] < 0:
        return f"collides ({kind} clearance {clearances[kind]:.4f} m)"
    return (f"does not collide but comes within {clearances[kind]:.4f} m ({kind}), below the "
            f"{margin:g} m margin")


def _clearance_text(clearance: float, scenario: Scenario) -> str:
    return "no obstacles" if not scenario.obstacles else f"obstacle {clearance:.4f} m"


def _kinds(sc: Scenario) -> str:
    """" (2 boxes, 1 sphere)" for a scenario with more than spheres; "" otherwise."""
    counts: dict[str, int] = {}
    for o in sc.obstacles:
        counts[o.kind] = counts.get(o.kind, 0) + 1
    if set(counts) <= {"sphere"}:
        return ""
    return " (" + ", ".join(f"{n} {k}{'es' if k == 'box' and n > 1 else 's' if n > 1 else ''}"
                            for k, n in counts.items()) + ")"


def summary(p: Plan) -> str:
    """The human-readable report of a plan (its figures are the output trajectory's, the one
    the files hold)."""
    vel, acc = p.output_peak_ratios
    exact = p.output_exact_clearances
    out = p.output
    margin = p.settings["clearance_margin"]
    sc = p.scenario
    obstacles = ("no obstacles" if not sc.obstacles
                 else f"{p.info['min_clearance']:.4f} m to obstacles")
    kind = "cubic spline" if p.retimed is None else "TOPP-RA re-timing of the cubic's path: no longer cubic"
    lines = [
        f"scenario            {sc.name}: {len(sc.obstacles) or 'no'} obstacle"
        f"{'' if len(sc.obstacles) == 1 else 's'}{_kinds(sc)}",
        f"optimiser           {p.settings['optimizer']}, {p.result.evaluations} evaluations, "
        f"seed {p.settings['seed']}",
    ]
    for end, e in sc.poses.items():
        lines.append(f"{end + ' pose':<20}{e.describe()}: {e.reason}")
    if p.policy is not None:
        pol = p.policy
        verdict = (f"{pol['duration_s']:.4f} s, feasible" if pol["feasible"]
                   else f"infeasible: it {pol['infeasible_because']}")
        best = pol["optimizer_duration_s"]
        other = "nothing feasible" if best is None else f"{best:.4f} s"
        chosen = ("the policy's trajectory is the plan" if pol["chosen"]
                  else "the optimiser's trajectory is the plan")
        lines.append(f"policy              {pol['path'] or 'given model'}: {verdict}; {pol['used_as']}; "
                     f"optimiser {other}: {chosen}")
    lines += [
        f"motion time         {out.duration:.4f} s ({kind})",
        "verdict             feasible: collision-free and within the joint limits"
        + (f", clear by the {margin:g} m margin" if margin > 0 else ""),
        f"min clearance       {obstacles}, floor {p.info['floor_clearance']:.4f} m, "
        f"self {p.info['self_clearance']:.4f} m (certified"
        + (", on the path" if p.retimed is not None else "") + ")",
        f"PyBullet re-check   every {EXACT_DT * 1e3:.0f} ms: {_clearance_text(exact[0], sc)}, "
        f"floor {exact[1]:.4f} m, self {exact[2]:.4f} m -> collision-free",
        f"peak velocity       {vel.max():.3f} of the limit (joint {int(vel.argmax()) + 1})",
        f"peak acceleration   {acc.max():.3f} of the limit (joint {int(acc.argmax()) + 1})",
        f"lower bound         {p.bound_s:.4f} s (each joint alone, bang-bang at its limits); "
        f"ours is {out.duration / p.bound_s:.3f}x",
    ]
    direct = f"direct cubic        {p.direct_s:.4f} s, "
    if p.direct_clearance < 0:
        direct += f"collides ({p.direct_clearance_kind} clearance {p.direct_clearance:.4f} m)"
    elif p.direct_clearance < margin:
        direct += (f"collision-free but below the {margin:g} m margin ({p.direct_clearance_kind} "
                   f"clearance {p.direct_clearance:.4f} m)")
    else:
        direct += "collision-free"
    lines.append(direct)
    if p.retimed is not None:
        cv, ca = p.peak_ratios
        lines.append(f"the cubic itself    {p.trajectory.duration:.4f} s (cubic / TOPP-RA = "
                     f"{p.trajectory.duration / p.retimed.duration:.3f}), peak velocity {cv.max():.3f}, "
                     f"acceleration {ca.max():.3f}; PyBullet {_clearance_text(p.exact_clearances[0], sc)}")
    return "\n".join(lines)


def _obstacle_or_none(value: float, scenario: Scenario) -> float | None:
    """An obstacle clearance, or None where there is no obstacle (not the checks' 1e6 m)."""
    return float(value) if scenario.obstacles else None


def _clearance_record(values, scenario: Scenario) -> dict:
    obstacle, floor, own = map(float, values)
    return {"obstacle": _obstacle_or_none(obstacle, scenario), "floor": floor, "self": own}


def _csv_times(duration: float) -> np.ndarray:
    """0, 1/250, 2/250, ... s before ``duration``, then ``duration`` itself."""
    t = np.arange(0.0, duration, 1.0 / CSV_RATE_HZ)
    return np.append(t[t < duration - 1e-9], duration)


def trajectory_sidecar(p: Plan, times: np.ndarray, qdd: np.ndarray) -> dict:
    """What a controller needs to know about trajectory.csv (written as trajectory.json)."""
    out = p.output
    flange = np.round(forward_kinematics(np.zeros(6))[-1], 4) + 0.0  # + 0.0: no "-0.0000"
    last_gap_ms = float(times[-1] - times[-2]) * 1e3 if len(times) > 1 else 0.0
    return {
        "file": "trajectory.csv",
        "trajectory": "clamped cubic spline" if p.retimed is None
        else "TOPP-RA re-timing of the cubic's path (not cubic)",
        "columns": list(CSV_COLUMNS),
        "units": {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2"},
        "rate_hz": CSV_RATE_HZ,
        "rows": len(times),
        "duration_s": out.duration,
        "timing": f"rows at t = k / {CSV_RATE_HZ:g} s from 0, then a last row at t = duration_s exactly: it "
                  f"is off the {1e3 / CSV_RATE_HZ:g} ms grid unless the duration is a multiple of it "
                  f"(here {last_gap_ms:.3f} ms after the row before)",
        "ends": "the arm is at rest at the first and the last row (qd = 0). qdd there is the trajectory's "
                "own one-sided value, not 0: a clamped cubic (and a TOPP-RA re-timing) starts and ends "
                "with nonzero acceleration, so the commanded acceleration steps up from 0 at t = 0 and "
                "back to 0 after the last row (a jump, unbounded jerk, at both ends)",
        "end_accelerations_rad_s2": {"first_row": qdd[0].tolist(), "last_row": qdd[-1].tolist()},
        "joint_zero": "q are this model's joint angles (modified DH, Table 1 of the paper): q = 0 is the "
                      f"upright arm, flange at ({flange[0]:.4f}, {flange[1]:.4f}, {flange[2]:.4f}) m "
                      "in the base frame (z up). Table 1's joint offsets [180, -90, 0, -90, 0, 0] deg are "
                      "inside the model (the DH angle of joint i is q_i + offset_i), not in q. Check q = 0 "
                      "against your controller's zero pose before playing the file",
        "payload": "none: no payload or tool is modelled; the limits are the arm's joint limits and the "
                   "collision envelope is the link capsules only",
        "limits": p.scenario.limits.to_dict(),
    }


def _branch_name(branch: int) -> str:
    from aubo_env.ik import BRANCH_NAMES

    return BRANCH_NAMES[branch]


def write_outputs(p: Plan, out: str | Path, plots: bool = True) -> list[Path]:
    """Write result.json, trajectory.csv, trajectory.json and the PNG plots into ``out``;
    returns the paths.  Every figure in them is of :attr:`Plan.output`, the trajectory the
    CSV holds; with a re-timing, ``result.json["cubic_spline"]`` keeps the cubic's."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = p.scenario
    vel, acc = p.output_peak_ratios
    traj = p.output
    cubic = p.retimed is None
    record = {
        **p.settings,
        "scenario": sc.to_dict(),
        "evaluations": p.result.evaluations,
        "trajectory": "cubic spline" if cubic else "TOPP-RA re-timing of the cubic's path (not cubic)",
        "duration_s": traj.duration,
        "cubic": cubic,
        "cubic_duration_s": p.trajectory.duration,
        "retimed": None if cubic else "toppra",
        "feasible": bool(p.info["feasible"]),
        # Certified lower bounds on the path (the re-timing follows the cubic's path); None:
        # no obstacle to be clear of.
        "min_clearance_m": _obstacle_or_none(p.info["min_clearance"], sc),
        "floor_clearance_m": p.info["floor_clearance"],
        "self_clearance_m": p.info["self_clearance"],
        "exact_clearance_m": _clearance_record(p.output_exact_clearances, sc),
        "peak_velocity_ratio": vel.tolist(),
        "peak_acceleration_ratio": acc.tolist(),
        "bang_bang_bound_s": p.bound_s,
        "direct_cubic_s": p.direct_s,
        "direct_cubic_clearance_m": {"kind": p.direct_clearance_kind, "value": p.direct_clearance},
        "action": p.action.astype(float).tolist(),
        "via_points_rad": p.trajectory.via_points.tolist(),
        "segment_durations_s": p.trajectory.durations.tolist() if cubic else None,
    }
    if not cubic:
        cv, ca = p.peak_ratios
        record["cubic_spline"] = {
            "duration_s": p.trajectory.duration,
            "peak_velocity_ratio": cv.tolist(),
            "peak_acceleration_ratio": ca.tolist(),
            "exact_clearance_m": _clearance_record(p.exact_clearances, sc),
            "via_points_rad": p.trajectory.via_points.tolist(),
            "segment_durations_s": p.trajectory.durations.tolist(),
        }
    if p.policy is not None:
        record["policy"] = p.policy
    if sc.poses:
        record["ik_branches"] = {
            "ends": {end: {"branch": e.branch, "name": _branch_name(e.branch), "why": e.reason,
                           "pose": e.form, "joints_rad": getattr(sc, end).tolist()}
                     for end, e in sc.poses.items()},
            **(p.ik or {})}
    record["history"] = [[int(e), float(f)] for e, f in p.result.history]
    paths = [out / "result.json", out / "trajectory.csv", out / "trajectory.json"]
    atomic_write_text(paths[0], json.dumps(record, indent=2) + "\n")
    t = _csv_times(traj.duration)
    q, qd, qdd = traj.sample(t)
    rows = np.column_stack([t, q, qd, qdd])
    body = "\n".join(",".join(f"{v:.9g}" for v in row) for row in rows)
    atomic_write_text(paths[1], ",".join(CSV_COLUMNS) + "\n" + body + "\n")
    atomic_write_text(paths[2], json.dumps(trajectory_sidecar(p, t, qdd), indent=2) + "\n")
    if plots:
        from . import report

        paths += report.plot_all(p, out)
    return paths
