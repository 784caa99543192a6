"""The main job: plan a collision-free, time-optimal cubic trajectory for a scenario.

``plan()`` runs an optimiser over the episode objective, replays the best float32 action
through the env, re-checks it with PyBullet's exact geometry at a fine time step, and
returns everything a report needs.  ``write_outputs()`` writes ``result.json``,
``trajectory.csv`` (250 Hz, ready for a controller) and the plots, each atomically.
"""

from __future__ import annotations

import json
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from aubo_env.files import atomic_write_text
from aubo_env.scenario import Scenario, as_scenario
from aubo_env.trajectory import CubicTrajectory, bang_bang_time, direct_cubic

from .driver import OptimizeResult, make_optimizer, minimize
from .objective import EpisodeObjective

CSV_RATE_HZ = 250.0
EXACT_DT = 0.001  # s between PyBullet re-checks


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
    direct_clearance: float
    settings: dict
    retimed: object | None = None  # a TOPP-RA re-timing of the same path (no longer cubic)
    retimed_exact_clearances: np.ndarray | None = None

    @property
    def output(self):
        """The trajectory the files describe: the re-timed one when asked for, else the cubic."""
        return self.retimed if self.retimed is not None else self.trajectory

    @property
    def peak_ratios(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak |qd| / vmax and |qdd| / amax per joint."""
        vel, acc = self.trajectory.peaks()
        return vel / self.scenario.limits.velocity, acc / self.scenario.limits.acceleration


def plan(scenario: Scenario | str | dict | None = None, optimizer: str = "bka", budget: int = 30_030,
         seed: int = 0, num_via_points: int = 2, timing: str = "min_feasible",
         clearance_margin: float = 0.0, executor: Executor | None = None, progress: bool = True,
         retime: str | None = None, checkpoint: str | Path | None = None, resume: bool = False) -> Plan:
    """Optimise, replay, re-check.  Raises :class:`PlanningError` when nothing feasible is found.

    ``retime="toppra"`` also re-times the best path time-optimally with TOPP-RA (the
    files then describe that trajectory, which is no longer cubic)."""
    if retime not in (None, "toppra"):
        raise ValueError(f"retime must be None or 'toppra', got {retime!r}")
    scenario = as_scenario(scenario)
    settings = {"optimizer": make_optimizer(optimizer).name, "budget": int(budget), "seed": int(seed),
                "num_via_points": int(num_via_points), "timing": timing,
                "clearance_margin": float(clearance_margin)}
    env_kwargs = {"num_via_points": num_via_points, "timing": timing, "clearance_margin": clearance_margin}
    objective = EpisodeObjective("AuboTrajectory-v0", scenario, **env_kwargs)
    result = minimize(objective, objective.bounds, optimizer, budget, seed, executor, progress,
                      checkpoint=checkpoint, resume=resume)
    action = np.asarray(result.x, dtype=np.float32)
    env = gym.make("AuboTrajectory-v0", scenario=scenario, **env_kwargs).unwrapped
    settings["time_limit_s"] = env.config.time_limit
    try:
        env.reset(seed=seed)
        _, _, _, _, info = env.step(action)
        if not info["feasible"]:
            why = "collides" if info["collision"] else "breaks the limits"
            raise PlanningError(
                f"no feasible trajectory found within {result.evaluations} evaluations: the best "
                f"({info['duration']:.3f} s) {why}, min clearance {info['min_clearance']:.4f} m, "
                f"limit ratio {info['limit_ratio']:.3f}. Try a larger --budget or more via points.")
        trajectory = info.pop("trajectory")
        exact = env.exact_clearances(trajectory, dt=EXACT_DT)
        retimed = retimed_exact = None
        if retime == "toppra":
            from aubo_env.retime import retime_toppra

            retimed = retime_toppra(trajectory, scenario.limits)
            retimed_exact = env.exact_clearances(retimed, dt=EXACT_DT)
            if retimed_exact.min() < clearance_margin - 1e-6:
                raise PlanningError(f"the TOPP-RA re-timing leaves the path: clearance "
                                    f"{retimed_exact.min():.5f} m; not written")
    finally:
        env.close()
    if exact.min() < clearance_margin - 1e-6:
        raise PlanningError(f"PyBullet's exact check finds clearance {exact.min():.5f} m below the "
                            f"margin {clearance_margin} m; the trajectory is not written")
    limits = scenario.limits
    direct = direct_cubic(scenario.start, scenario.goal, limits.velocity, limits.acceleration)
    direct_info = EpisodeObjective("AuboTrajectory-v0", scenario, num_via_points=0).episode.evaluate(
        np.zeros(1, np.float32))
    return Plan(scenario, result, action, info, trajectory, exact,
                bang_bang_time(scenario.start, scenario.goal, limits.velocity, limits.acceleration),
                direct.duration, float(direct_info["min_clearance"][0]), settings, retimed, retimed_exact)


def summary(p: Plan) -> str:
    """The human-readable report of a plan."""
    vel, acc = p.peak_ratios
    exact = p.exact_clearances
    lines = [
        f"scenario            {p.scenario.name}: {len(p.scenario.obstacles)} obstacle(s)",
        f"optimiser           {p.settings['optimizer']}, {p.result.evaluations} evaluations, "
        f"seed {p.settings['seed']}",
        f"motion time         {p.trajectory.duration:.4f} s",
        "verdict             feasible: collision-free and within the joint limits",
        f"min clearance       {p.info['min_clearance']:.4f} m to obstacles (certified), "
        f"floor {p.info['floor_clearance']:.4f} m, self {p.info['self_clearance']:.4f} m",
        f"PyBullet re-check   every {EXACT_DT * 1e3:.0f} ms: obstacle {exact[0]:.4f} m, "
        f"floor {exact[1]:.4f} m, self {exact[2]:.4f} m -> collision-free",
        f"peak velocity       {vel.max():.3f} of the limit (joint {int(vel.argmax()) + 1})",
        f"peak acceleration   {acc.max():.3f} of the limit (joint {int(acc.argmax()) + 1})",
        f"lower bound         {p.bound_s:.4f} s (each joint alone, bang-bang at its limits); "
        f"ours is {p.trajectory.duration / p.bound_s:.3f}x",
        f"direct cubic        {p.direct_s:.4f} s, collides (clearance {p.direct_clearance:.4f} m)"
        if p.direct_clearance < 0 else f"direct cubic        {p.direct_s:.4f} s, collision-free",
    ]
    if p.retimed is not None:
        lines.append(f"TOPP-RA re-timing   {p.retimed.duration:.4f} s on the same path "
                     f"(cubic / TOPP-RA = {p.trajectory.duration / p.retimed.duration:.3f}); "
                     f"PyBullet: {p.retimed_exact_clearances.min():.4f} m; the files hold this one, "
                     "no longer cubic")
    return "\n".join(lines)


def write_outputs(p: Plan, out: str | Path, plots: bool = True) -> list[Path]:
    """Write result.json, trajectory.csv and the PNG plots into ``out``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    vel, acc = p.peak_ratios
    record = {
        **p.settings,
        "scenario": p.scenario.to_dict(),
        "evaluations": p.result.evaluations,
        "duration_s": p.output.duration,
        "cubic": p.retimed is None,
        "cubic_duration_s": p.trajectory.duration,
        "retimed": None if p.retimed is None else "toppra",
        "feasible": bool(p.info["feasible"]),
        "min_clearance_m": p.info["min_clearance"],
        "floor_clearance_m": p.info["floor_clearance"],
        "self_clearance_m": p.info["self_clearance"],
        "exact_clearance_m": dict(zip(("obstacle", "floor", "self"), map(float, p.exact_clearances),
                                      strict=True)),
        "peak_velocity_ratio": vel.tolist(),
        "peak_acceleration_ratio": acc.tolist(),
        "bang_bang_bound_s": p.bound_s,
        "direct_cubic_s": p.direct_s,
        "action": p.action.astype(float).tolist(),
        "via_points_rad": p.trajectory.via_points.tolist(),
        "segment_durations_s": p.trajectory.durations.tolist(),
        "history": [[int(e), float(f)] for e, f in p.result.history],
    }
    paths = [out / "result.json", out / "trajectory.csv"]
    atomic_write_text(paths[0], json.dumps(record, indent=2) + "\n")
    traj = p.output
    t = np.arange(0.0, traj.duration, 1.0 / CSV_RATE_HZ)
    t = np.append(t, traj.duration) if traj.duration - t[-1] > 1e-9 else t
    q, qd, qdd = traj.sample(t)
    header = "t," + ",".join(f"{k}{j}" for k in ("q", "qd", "qdd") for j in range(1, 7))
    rows = np.column_stack([t, q, qd, qdd])
    body = "\n".join(",".join(f"{v:.9g}" for v in row) for row in rows)
    atomic_write_text(paths[1], header + "\n" + body + "\n")
    if plots:
        from . import report

        paths += report.plot_all(p, out)
    return paths
