"""Which inverse kinematics branches the ends given as poses take: brief probes, least bound first."""

from __future__ import annotations

import copy
from concurrent.futures import Executor
from pathlib import Path

from aubo_env import __version__
from aubo_env.scenario import Scenario

from ..driver import make_optimizer, minimize
from ..objective import EpisodeObjective
from ..pipeline import planner_setup

#: The most episodes a probe of one branch choice takes (the pipeline's stages need about
#: 3,000); with many choices each takes less, so that the probes spend at most half the run's
#: budget (:func:`probe_budget`).
PROBE_BUDGET = 3_030


def probe_budget(budget: int, choices: int) -> int:
    """Episodes for each probe: at most :data:`PROBE_BUDGET`, and at most half the run's
    ``budget`` shared by the ``choices`` (every probe may have to run)."""
    return min(PROBE_BUDGET, int(budget) // (2 * max(int(choices), 1)))


def probe_checkpoint(checkpoint: str | Path | None, index: int) -> Path | None:
    """The checkpoint file of probe ``index`` beside the run's own checkpoint."""
    return None if checkpoint is None else Path(f"{checkpoint}.probe{index}")


def choose_branches(scenario: Scenario, choices: list, optimizer, budget: int, seed: int,
                    num_via_points: int | None, timing: str, clearance_margin: float | None,
                    executor: Executor | None = None, self_margin: float | None = None,
                    checkpoint: str | Path | None = None, resume: bool = False, bar=None,
                    deadline: float | None = None) -> tuple[Scenario, dict, tuple | None]:
    """The branches of the ends given as poses that plan the fastest motion: each feasible
    choice (``Scenario.branch_choices``: least bang-bang bound first, in s) is planned with
    :func:`probe_budget` episodes; a choice whose bound is at or above the best time found
    cannot win and is skipped.  ``clearance_margin`` in metres.  The probes' episodes are
    part of ``budget``: the caller gives the winner what they leave (the record counts them,
    ``probe_episodes``).  Each probe checkpoints beside ``checkpoint`` and resumes from it
    with ``resume``; ``bar`` (tqdm) counts their episodes; none starts after ``deadline``
    (``time.monotonic()``).  Returns the task at the winning branches, the record of why,
    and the winning probe's best (action, seconds), or None."""
    each = probe_budget(budget, len(choices))
    probes, best = [], None
    for index, (bound, pick) in enumerate(choices):
        row = {"branches": {end: int(b) for end, (b, _) in pick.items()}, "bound_s": bound}
        if best is not None and bound >= best[0]:
            row["probe_s"], row["skipped"] = None, f"its bound {bound:.4f} s is at or above the best probe"
            probes.append(row)
            continue
        variant = scenario.with_branches(pick, "probe")
        opt = optimizer if isinstance(optimizer, str) else copy.deepcopy(optimizer)
        opt, env_kwargs = planner_setup(opt, variant, num_via_points, timing, clearance_margin, self_margin)
        objective = EpisodeObjective("AuboTrajectory-v0", variant, **env_kwargs)
        key = {"probe": index, "scenario": {k: v for k, v in variant.to_dict().items() if k != "name"},
               "env": env_kwargs, "optimizer": make_optimizer(opt).name, "seed": int(seed),
               "budget": each, "version": __version__}
        try:
            result = minimize(objective, objective.bounds, opt, each, seed, executor, progress=False,
                              checkpoint=probe_checkpoint(checkpoint, index), resume=resume, run_key=key,
                              deadline=deadline, bar=bar)
        except ValueError as error:  # a probe budget below one batch: probing cannot tell
            if "too small" not in str(error):
                raise
            row["probe_s"], row["skipped"] = None, f"a {each}-episode probe is below one batch"
            probes.append(row)
            break
        found = result.f if result.f <= objective.episode.config.time_limit else None
        row["probe_s"], row["episodes"] = found, int(result.evaluations)
        probes.append(row)
        if found is not None and (best is None or found < best[0]):
            best = (found, pick, result.x)
        if result.stopped:
            break
    if best is None:  # no probe found a motion: the least bound gets the rest of the budget
        bound, pick = choices[0]
        why = (f"the least bang-bang bound ({bound:.4f} s) of {len(choices)} feasible choices: no "
               f"{each}-episode probe found a feasible motion")
        return scenario.with_branches(pick, why), _probe_record(each, probes), None
    fastest, pick, action = best
    tried = sum("skipped" not in r for r in probes)
    why = (f"fastest in a {each}-episode probe ({fastest:.4f} s) of {len(choices)} feasible "
           f"choices ({tried} planned, the others' bounds at or above it)")
    return scenario.with_branches(pick, why), _probe_record(each, probes), (action, fastest)


def _probe_record(each: int, probes: list) -> dict:
    return {"probe_budget": each, "probe_episodes": sum(r.get("episodes", 0) for r in probes),
            "probes": probes}
