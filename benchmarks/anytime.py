"""Anytime planning: the best strict plan within a time limit.

    python benchmarks/run.py --only anytime

The paper task, the README work cell (``examples/work_cell.yaml``) and the shelf
(``examples/shelf.yaml``), each planned by the default pipeline and by the fast path
(`optimizers.learn.fast`; seed 0) with
``time_limit`` 0.05, 0.1, 0.25 and 1 s, and without one: the motion time of the plan,
or why there is none; the episodes it used; and the wall seconds of the whole call (the
limit bounds the search: no batch starts after it; the 1 ms re-check and the replay
follow).  In one process, after a warm-up plan of each task, so imports and caches are
paid before.  Wall time, as a service sees it: the load average is printed, as the
machine may be shared.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASKS = (("paper task", None), ("work cell", ROOT / "examples" / "work_cell.yaml"),
         ("shelf", ROOT / "examples" / "shelf.yaml"))
LIMITS = (0.05, 0.1, 0.25, 1.0, None)


def _timed(planner, task, limit, quick: bool) -> tuple[str, object, float]:
    """(motion time or why none, episodes, wall s) of one call."""
    from optimizers.planning.planner import PlanningError

    wall = time.perf_counter()
    try:
        p = planner(task, seed=0, progress=False, time_limit=limit, budget=600 if quick else None)
        tag = " (fast path)" if p.source == "fast path" else ""
        outcome, episodes = f"{p.trajectory.duration:.4f}{tag}", p.evaluations
    except PlanningError:
        outcome, episodes = "none strict in time", "-"
    return outcome, episodes, time.perf_counter() - wall


def run(quick: bool = False) -> str:
    from aubo_env.scenario.scenario import as_scenario
    from optimizers.learn.fast import library_for, plan_fast
    from optimizers.planning.planner import plan

    tasks = TASKS[:1] if quick else TASKS
    limits = (0.1, None) if quick else LIMITS
    rows, covered = [], []
    for name, task in tasks:
        plan(task, budget=300, seed=99, progress=False)  # warm-up: imports, tables, the task's caches
        plan_fast(task, budget=300, seed=99, progress=False)
        covered.append(f"{name}: {library_for(as_scenario(task))[1]}")
        for limit in limits:
            full, fast = _timed(plan, task, limit, quick), _timed(plan_fast, task, limit, quick)
            rows.append(f"| {name} | {'none' if limit is None else f'{limit:g}'} | {full[0]} | {full[1]} | "
                        f"{full[2]:.2f} | {fast[0]} | {fast[1]} | {fast[2]:.2f} |")
    return (f"The default pipeline (`plan`) and the fast path (`plan_fast`), seed 0, in one process after a "
            f"warm-up plan of each task; wall seconds; load average {os.getloadavg()[0]:.1f} on "
            f"{os.cpu_count()} cores at the end. 'none strict in time': the search found no strict plan "
            "before its limit (the planner refuses rather than return one that is not). The fast path's "
            f"stored plans: {'; '.join(covered)}.\n\n"
            "| task | time limit (s) | plan: motion time (s) | episodes | wall of the call (s) | plan_fast: "
            "motion time (s) | episodes | wall of the call (s) |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|\n" + "\n".join(rows) + "\n")

if __name__ == "__main__":
    print(run())
