"""Plan a whole cycle: optimise every leg as one episode, replay, re-check with PyBullet.

[`plan_cycle`][optimizers.planning.cycle_planner.plan_cycle] is [`plan`][optimizers.planning.planner.plan] for
a [`Cycle`][aubo_env.cycle.cycle.Cycle]:
the same driver (checkpoints, seeds, executors, ``time_limit``), over the ``AuboCycle-v0``
episode, by default with the leg-by-leg `CyclePipeline`.
The best action is replayed, each leg re-checked by PyBullet every
[`EXACT_DT`][optimizers.planning.planner.EXACT_DT] s and
each approach and retreat line sampled at the same rate against its tolerance, and each
fly-by zone's passage re-checked (`aubo_env.cycle.passages`); a miss of any raises
[`PlanningError`][optimizers.planning.planner.PlanningError] and nothing is written.

Under a ``time_limit`` the cycle pipeline shares the time among the legs
(`cycle_pipeline`): every leg is searched, and the best cycle
found comes back, or a [`PlanningError`][optimizers.planning.planner.PlanningError] saying the limit ran out
before every leg
had a feasible way.  The branch probes, when a cycle has near ties, take at most
`CYCLE_PROBE_SHARE` of the limit, as of the budget.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aubo_env import __version__
from aubo_env.check.collision import CLEARANCE_KINDS
from aubo_env.cycle.cycle import Cycle, as_cycle
from aubo_env.cycle.episode import CycleTrajectory
from aubo_env.cycle.passages import sampled_line_deviations, sampled_zone_passages
from aubo_env.envs.cycle_env import AuboCycleEnv
from aubo_env.envs.trajectory_env import AuboTrajectoryEnv
from aubo_env.geometry.tool import tcp_frame
from optimizers.planning.branches import CYCLE_PROBE_SHARE, choose_cycle_branches
from optimizers.planning.cycle_pipeline import CyclePipeline
from optimizers.planning.motion_check import motion_recheck
from optimizers.planning.pipeline import CLEARANCE_MARGIN
from optimizers.planning.planner import EXACT_DT, PYBULLET_AGREEMENT, PlanningError, recheck_settings
from optimizers.planning.setup import kept_margins
from optimizers.search.base import AskTell
from optimizers.search.driver import OptimizeResult, make_optimizer, minimize
from optimizers.search.objective import EpisodeObjective

#: Default episodes per leg of the cycle pipeline.
BUDGET_PER_LEG = 10_010
#: Via points per free section (between two fixed knots) of a leg.
NUM_VIA_POINTS = 4
#: The most dwell (s) a cycle may hold in all.  Its cost adds the dwells to the legs' times
#: in float64: at 1e6 s a step of that sum is 1.2e-10 s, beyond about 4e6 s the search
#: could no longer see a nanosecond gain of a leg (and at 1e16 s none at all).
MAX_DWELL_S = 1e6


@dataclass
class CyclePlan:
    """A planned cycle: what the summary and the files need.  The attribute names the
    single-motion plots read (``output``, ``scenario``, ``retimed``, ``bound_s``...) are
    here too, so they draw a cycle unchanged."""

    cycle: Cycle
    result: OptimizeResult
    action: np.ndarray  # float32, exactly what the env scored
    info: dict
    trajectory: CycleTrajectory
    exact_clearances: np.ndarray  # (legs, 3) obstacle, floor, self (m), PyBullet every EXACT_DT s
    lines: list  # each approach/retreat line's largest deviation (m) every EXACT_DT s
    leg_bounds: list  # each leg's rest-to-rest bang-bang bound (s)
    settings: dict
    timing: dict = field(default_factory=dict)
    source: str = "optimizer"  # whose action: "optimizer", or "branch probe" when the winner's probe was best
    ik: dict | None = None  # the branch probes' record, when the cycle had a choice
    motion_check: dict | None = None  # the jerk and TCP speed every EXACT_DT s (motion_check.motion_recheck)
    zones: list = field(default_factory=list)  # each fly-by zone's passage (passages.sampled_zone_passages)
    retimed = None

    @property
    def scenario(self):
        return self.cycle.cell

    @property
    def output(self) -> CycleTrajectory:
        return self.trajectory

    @property
    def bound_s(self) -> float:
        """A lower bound of the cycle time (s): the legs' bang-bang bounds plus the dwells."""
        return float(sum(self.leg_bounds)) + self.cycle.dwell_s

    @property
    def relaxed_bounds(self) -> list[float]:
        """Each leg's relaxed bound (s): each joint through its values at the leg's fixed
        knots, stopping where it turns back
        ([`relaxed_bounds`][aubo_env.cycle.cycle.Cycle.relaxed_bounds])."""
        return self.cycle.relaxed_bounds()

    @property
    def relaxed_bound_s(self) -> float:
        """The relaxed lower bound of the cycle time (s): the legs' relaxed bounds plus the
        dwells.  At least [`bound_s`][optimizers.planning.cycle_planner.CyclePlan.bound_s]; the ratio of the
        cycle time to it says how good
        the cycle is."""
        return float(sum(self.relaxed_bounds)) + self.cycle.dwell_s

    @property
    def cycle_time(self) -> float:
        """The time (s) of one whole cycle: the legs' times plus the dwells."""
        return float(self.trajectory.duration)

    @property
    def optimizer_s(self) -> float:
        return self.trajectory.duration

    @property
    def evaluations(self) -> int:
        """Every episode the plan used: the search's and the branch probes'."""
        return int(self.result.evaluations) + int((self.ik or {}).get("probe_episodes", 0))


def fixed_knots(cycle: Cycle) -> tuple[np.ndarray, list[str]]:
    """Every leg's fixed knots (N, 6) rad (its stops, pass points and line knots), and what
    each is, for messages."""
    names = []
    for leg in cycle.legs:
        for a in range(len(leg.anchors)):
            point = leg.points.get(a)
            names.append(cycle.points[point].label if point is not None
                         else f"approach or retreat line knot {a} of leg {leg.index + 1}")
    return np.concatenate([leg.anchors for leg in cycle.legs]), names


def _cut_words(cut: list[dict]) -> str:
    """Which legs' searches the time cut, in words ("leg 1 stopped at its share; legs 2 and 3
    stopped at the end")."""
    parts = []
    for why, words in (("its time share", "at its share"), ("the time limit", "at the end")):
        legs = [str(r["leg"]) for r in cut if r["ended"] == why]
        if legs:
            named = legs[0] if len(legs) == 1 else ", ".join(legs[:-1]) + " and " + legs[-1]
            parts.append(f"leg{'s' if len(legs) > 1 else ''} {named} stopped "
                         + (words if len(legs) == 1 else words.replace("its share", "their shares")))
    return "; ".join(parts)


def plan_cycle(cycle: Cycle | str | Path | dict | None, optimizer: str | AskTell = "pipeline",
               budget: int | None = None, seed: int = 0, num_via_points: int = NUM_VIA_POINTS,
               clearance_margin: float | None = None, self_margin: float | None = None,
               executor: Executor | None = None, progress: bool = True, checkpoint: str | Path | None = None,
               resume: bool = False, time_limit: float | None = None) -> CyclePlan:
    """Plan a cycle; raises [`PlanningError`][optimizers.planning.planner.PlanningError] when no cycle is
    feasible.

    ``optimizer``: ``"pipeline"`` (the leg-by-leg `CyclePipeline`), a name of
    [`OPTIMIZERS`][optimizers.search.driver.OPTIMIZERS] or an [`AskTell`][optimizers.search.base.AskTell].
    ``budget``: episodes in
    all (default `BUDGET_PER_LEG` per leg); the pipeline refuses one below its
    `least_budget`.  Margins in m; ``time_limit`` in s: the search's,
    shared among the legs (module docstring)."""
    cycle = as_cycle(cycle)
    if time_limit is not None and not (np.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit}")
    if cycle.dwell_s > MAX_DWELL_S:
        longest = max(cycle.points, key=lambda p: p.dwell_s)
        raise ValueError(f"the cycle's dwells total {cycle.dwell_s:g} s, more than the {MAX_DWELL_S:g} s a "
                         f"cycle can be planned with ({longest.label}.dwell_s is {longest.dwell_s:g} s)")
    start = time.monotonic()
    deadline = None if time_limit is None else start + float(time_limit)
    budget = BUDGET_PER_LEG * len(cycle.legs) if budget is None else int(budget)
    wall, cpu = time.perf_counter(), time.process_time()

    def settings_of(variant: Cycle) -> dict:  # the margins depend on the variant's knots
        margins = kept_margins(*fixed_knots(variant), variant.cell.collision, clearance_margin, self_margin,
                               CLEARANCE_MARGIN)
        return {"num_via_points": int(num_via_points), **margins}

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=budget, desc="cycle", unit="eval", leave=False, disable=None)
    live = []  # the optimiser that ran: on resume, minimize's own copy from the checkpoint
    ik_record = probe_best = probes = None
    try:
        # The probes take at most a quarter of the budget, and a probe that runs at least the
        # pipeline's least budget: they never leave the search below its own least.
        if len(cycle.choices) > 1:
            probes_end = None if deadline is None else start + CYCLE_PROBE_SHARE * float(time_limit)
            cycle, ik_record, probe_best = choose_cycle_branches(
                cycle, budget, seed, settings_of, optimizer, executor, checkpoint, resume, bar, probes_end)
            probes = [round(time.perf_counter() - wall, 4), round(time.process_time() - cpu, 4)]
        env_kwargs = settings_of(cycle)
        objective = EpisodeObjective("AuboCycle-v0", cycle, **env_kwargs)
        opt = make_optimizer(CyclePipeline.for_episode(objective.episode) if optimizer == "pipeline"
                             else copy.deepcopy(optimizer))
        shared = isinstance(opt, CyclePipeline) and deadline is not None  # the legs share the time
        if shared:
            opt.deadline = deadline
        search_budget = budget - (ik_record or {}).get("probe_episodes", 0)
        run_key = {"cycle": {k: v for k, v in cycle.to_dict().items() if k != "name"},
                   "branches": [p.branch for p in cycle.points], "env": env_kwargs, "optimizer": opt.name,
                   "seed": int(seed), "budget": search_budget, "version": __version__}

        def watch(o):  # a resumed copy runs on this run's clock
            live[:1] or live.append(o)
            if shared:
                o.deadline = deadline

        result = minimize(objective, objective.bounds, opt, search_budget, seed, executor, progress=False,
                          checkpoint=checkpoint, resume=resume, run_key=run_key, bar=bar, callback=watch,
                          deadline=None if shared else deadline,
                          x0=None if probe_best is None else probe_best[0])
    finally:
        if bar is not None:
            bar.close()
    source = "optimizer"
    if probe_best is not None and probe_best[1] < result.f:  # the winning branches' probe did better
        result = dataclasses.replace(result, x=probe_best[0], f=probe_best[1])
        source = "branch probe"
    search = [round(time.perf_counter() - wall, 4), round(time.process_time() - cpu, 4)]
    action = np.asarray(result.x, dtype=np.float32)
    env = AuboCycleEnv(cycle, **env_kwargs)
    _, _, _, _, info = env.step(action)
    time_record = list(live[0].time_record) if shared and live else []
    cut = [r for r in time_record if r.get("ended", "budget") != "budget"]
    if cut or (result.stopped and time_limit is not None):
        result = dataclasses.replace(result, stopped="time limit")
    if not info["feasible"]:
        bad = [i for i, ok in enumerate(info["leg_feasible"]) if not ok]
        where = (f"within the {time_limit:g} s time limit ({result.evaluations} evaluations)"
                 if result.stopped else f"within {result.evaluations} evaluations")
        hint = "a longer --time-limit" if result.stopped else "a larger --budget"
        raise PlanningError(f"no feasible cycle found {where}: leg"
                            f"{'s' if len(bad) > 1 else ''} {', '.join(str(i + 1) for i in bad)} of "
                            f"{len(cycle.legs)} infeasible (clearance {info['min_clearance']:.4f} m, floor "
                            f"{info['floor_clearance']:.4f} m, line deviation {info['line_ratio']:.2f} x its "
                            f"tolerance). Try {hint}")
    trajectory = info.pop("trajectory")
    wall, cpu = time.perf_counter(), time.process_time()
    check = AuboTrajectoryEnv(scenario=cycle.cell)
    required = np.array([env_kwargs["clearance_margin"]] * 2 + [env_kwargs["self_margin"]])
    verdict = recheck_settings(required)
    try:
        exact = np.array([check.exact_clearances(leg, dt=EXACT_DT, **verdict) for leg in trajectory.legs])
    finally:
        check.close()
    lines = sampled_line_deviations(cycle, trajectory.legs, dt=EXACT_DT)
    below = exact < required - PYBULLET_AGREEMENT
    if below.any():
        leg, k = (int(v) for v in np.argwhere(below)[0])
        raise PlanningError(f"PyBullet's exact check finds leg {leg + 1}'s {CLEARANCE_KINDS[k]} clearance "
                            f"{exact[leg, k]:.5f} m below its margin {required[k]} m; the cycle is not "
                            "written")
    for line in lines:
        if not line["within"]:
            raise PlanningError(f"cycle[{line['point']}]'s {line['kind']} leaves its line by "
                                f"{line['deviation_m'] * 1e3:.2f} mm (tolerance "
                                f"{line['tolerance_m'] * 1e3:.2f} mm)"
                                "; the cycle is not written")
    zones = sampled_zone_passages(cycle, trajectory.legs, dt=EXACT_DT)
    for zone in zones:
        if not zone["within"]:
            raise PlanningError(f"{cycle.points[zone['point']].label} misses its zone: "
                                f"{max(zone['ratio'], zone['sampled_ratio']):.3f} of it at its passage; the "
                                "cycle is not written")
    motion = motion_recheck(trajectory, cycle.cell.limits, tcp_frame(cycle.cell.tool), EXACT_DT)
    if not motion["within"]:
        raise PlanningError(f"the re-check every {EXACT_DT * 1e3:g} ms finds {motion['broken']}; the cycle "
                            "is not written")
    recheck = [round(time.perf_counter() - wall, 4), round(time.process_time() - cpu, 4)]
    settings = {"optimizer": opt.name, "budget": budget, "seed": int(seed), **env_kwargs,
                "time_limit_s": env.episode.time_limit}
    if isinstance(opt, CyclePipeline):
        settings["leg_budgets"] = opt.leg_budgets(search_budget)
        if live:  # a resumed run that had nothing left to do ran no batch: its legs' starts are unknown
            settings["leg_starts"] = list(live[0].leg_starts)
            settings["polish"] = list(live[0].polish_record)
    if time_record:
        settings["time_shares"] = time_record
    if cut:
        settings["stopped"] = (f"time limit: {_cut_words(cut)} of the {time_limit:g} s limit, after "
                               f"{result.evaluations} of the search's {search_budget} evaluations")
    elif result.stopped:
        settings["stopped"] = (f"{result.stopped}: the search stopped {time_limit:g} s in, after "
                               f"{result.evaluations} of its {budget} evaluations")
    timing = {"search": search, "PyBullet re-check": recheck}
    if probes is not None:
        timing["branch probes"] = probes  # part of the search's seconds
    return CyclePlan(cycle, result, action, info, trajectory, exact, lines, cycle.bounds(), settings, timing,
                     source, ik_record, motion, zones)
