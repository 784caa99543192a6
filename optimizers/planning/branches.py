"""Which inverse kinematics branches the ends given as poses take: brief probes, least bound first."""

from __future__ import annotations

from concurrent.futures import Executor

from aubo_env.scenario import Scenario

from ..driver import minimize
from ..objective import EpisodeObjective
from ..pipeline import planner_setup

#: The probe budget of each inverse kinematics branch when none is named: a tenth of the
#: run's, at least this many episodes (the pipeline's stages need about 3,000).
PROBE_BUDGET = 3_030


def choose_branches(scenario: Scenario, choices: list, optimizer, budget: int, seed: int,
                    num_via_points: int | None, timing: str, clearance_margin: float | None,
                    executor: Executor | None = None, self_margin: float | None = None
                    ) -> tuple[Scenario, dict]:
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
        opt, env_kwargs = planner_setup(opt, variant, num_via_points, timing, clearance_margin, self_margin)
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
