"""The fast path: a stored plan, polished on the new task, else the full pipeline.

A plan can cost one batch of episodes and one polish instead of a search.
[`plan_fast`][optimizers.learn.fast.plan_fast] is [`plan`][optimizers.planning.planner.plan] with
a [`PlanLibrary`][optimizers.learn.library.PlanLibrary] as its policy and a pipeline that
stops after the warm start's polish:

1. The library scores its stored plans nearest to the task (`NEAREST`) on the task
   itself, in one batch of episodes (the env's certified check), and proposes the fastest
   feasible one.
2. The pipeline scores it at its own via points.  When it is feasible and within the
   pipeline's gate (1.5x the bang-bang bound, `REFINE_WITHIN`), it is polished.
3. When the polish certifies a faster plan, that is the plan: ``Plan.source`` and
   ``result.json["source"]`` are ``"fast path"``, and no search runs.
4. Otherwise (no stored plan feasible, beyond the gate, a polish that gains nothing) the
   full pipeline runs from there, as ``plan`` would; ``Plan.settings["fast_path"]`` says why.

Every plan is re-checked by PyBullet every 1 ms, as every plan is.

What the stored plans cover (`library_for`):

* sphere tasks, up to 3 spheres: the random-task library,
  ``models/ppo_cloned/expert_plans.jsonl`` (1,011 pipeline plans);
* cells, up to 6 obstacles of any kind (boxes, cylinders, spheres, walls): the random-cell
  library, ``models/cell_library/expert_plans.jsonl`` (393 plans).

A tool or a pose end is planned the same way: the proposals are scored on the task as it
is, with its tool, so a stored plan is only used where it holds.  Outside the libraries
(more obstacles, a pose end with several inverse kinematics branches, whose probes are
the full pipeline's own) the full pipeline plans, and ``settings["fast_path"]`` says so.

Why not ``plan(..., fast=True)``: the libraries belong to this layer, above the planner,
which must not import upward; ``plan_fast`` takes ``plan``'s own arguments.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from aubo_env.scenario.scenario import Scenario, as_scenario
from optimizers.learn.library import PlanLibrary

MODELS = Path(__file__).resolve().parents[2] / "models"
SPHERE_LIBRARY = MODELS / "ppo_cloned" / "expert_plans.jsonl"
CELL_LIBRARY = MODELS / "cell_library" / "expert_plans.jsonl"
#: Stored plans scored on a task, the nearest first.
NEAREST = 64


@lru_cache(maxsize=4)
def _library(path: str, nearest: int | None) -> PlanLibrary:
    return PlanLibrary.load(path, nearest=nearest)


def library_for(scenario: Scenario, nearest: int | None = NEAREST) -> tuple[PlanLibrary | None, str]:
    """The library whose stored plans cover ``scenario``, and in words which; (None, why)
    when none does (module docstring)."""
    kinds = {o.kind for o in scenario.obstacles}
    if len(scenario.branch_choices()) > 1:
        return None, ("a pose end with a choice of inverse kinematics branches: their probes are the full "
                      "pipeline's")
    if kinds <= {"sphere"} and len(scenario.obstacles) <= 3:
        path, what = SPHERE_LIBRARY, "the random-task library (spheres)"
    elif len(scenario.obstacles) <= 6:
        path, what = CELL_LIBRARY, "the random-cell library"
    else:
        return None, f"{len(scenario.obstacles)} obstacles, more than the stored cells' 6"
    if not path.is_file():
        return None, f"{path} is not there"
    return _library(str(path), nearest), what


def plan_fast(scenario: Scenario | str | dict | None = None, budget: int | None = None, seed: int = 0,
              **plan_kwargs):
    """Plan by the fast path (module docstring), falling back to the full pipeline; the
    arguments are [`plan`][optimizers.planning.planner.plan]'s (the default pipeline's only:
    no ``optimizer`` or ``policy``).  ``Plan.settings["fast_path"]``: ``{"library", "taken",
    "why"}``."""
    import dataclasses

    from optimizers.planning.planner import plan
    from optimizers.planning.setup import planner_setup

    for key in ("optimizer", "policy"):
        if key in plan_kwargs:
            raise ValueError(f"plan_fast plans with the default pipeline and a stored plan: {key} is "
                             "plan()'s")
    scenario = as_scenario(scenario)
    library, what = library_for(scenario)
    if library is None:
        result = plan(scenario, budget=budget, seed=seed, **plan_kwargs)
        result.settings["fast_path"] = {"library": None, "taken": False, "why": f"not covered: {what}"}
        return result
    pipeline, _ = planner_setup("pipeline", scenario, plan_kwargs.get("num_via_points"),
                                plan_kwargs.get("timing", "min_feasible"),
                                clearance_margin=plan_kwargs.get("clearance_margin"),
                                self_margin=plan_kwargs.get("self_margin"))
    pipeline.stop_after_warm = True
    result = plan(scenario, pipeline, budget, seed, policy=library, **plan_kwargs)
    converged = result.settings.get("converged") or ""
    taken = converged.startswith("fast path") and result.source == "optimizer"
    why = converged if taken else ((result.policy or {}).get("used_as") or "the pipeline ran")
    result.settings["fast_path"] = {"library": what, "taken": taken, "why": why}
    if not taken:
        return result
    result.settings["source"] = "fast path"
    return dataclasses.replace(result, source="fast path")
