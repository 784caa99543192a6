"""The fast path against the full pipeline on fresh tasks.

    python benchmarks/run.py --only fast

Fresh tasks, drawn once for this table after every choice of the fast path was made
(`optimizers.learn.fast`: its libraries, ``NEAREST`` = 64 stored plans a task, the
pipeline's own gate), and named by no other figure, test or choice: 100 random sphere
tasks (``random_scenario``, seeds `SPHERE_SEEDS`) and 50 random cells (``cell=True``,
6 obstacles at most, seeds `CELL_SEEDS`).  Each planned by ``plan`` (the full pipeline,
its defaults, seed 0) and by ``plan_fast``, in one process after a warm-up of each:
strict (PyBullet every 1 ms: the planner refuses otherwise), the motion time's ratio
fast / full (median, with a 95% bootstrap interval), CPU seconds of each plan
(``time.process_time`` of the call; the random task is drawn before the clock starts, as
a caller holds its task: drawing one costs a few hundredths of a second, which the tables
before 2026-12-24 counted in the plan), and how often the fast path was taken.
Resumable: a line per task in ``results/fast_path.jsonl``.
"""

from __future__ import annotations

import time

import numpy as np
from common import RESULTS, ResultLog

#: Drawn once for this table (2026-12-24), never used for a choice.
SPHERE_SEEDS = range(500_000, 500_100)
CELL_SEEDS = range(500_100, 500_150)
BOOTSTRAP = 10_000


def task(seed: int, cell: bool):
    from aubo_env.scenario.random_tasks import random_scenario

    rng = np.random.default_rng(seed)
    return random_scenario(rng, 6, cell=True) if cell else random_scenario(rng)


def one(seed: int, cell: bool) -> dict:
    from optimizers.learn.fast import plan_fast
    from optimizers.planning.planner import PlanningError, plan

    row = {"seed": seed, "cell": cell}
    for name, planner in (("full", plan), ("fast", plan_fast)):
        scenario = task(seed, cell)  # built before the clock starts: a plan's caller has its task
        cpu = time.process_time()
        try:
            p = planner(scenario, seed=0, progress=False)
            row[name] = {"s": p.trajectory.duration, "source": p.source, "episodes": p.evaluations}
        except PlanningError as error:
            row[name] = {"s": None, "error": str(error)[:200]}
        row[name]["cpu_s"] = time.process_time() - cpu
    row["taken"] = row["fast"].get("source") == "fast path"
    return row


def interval(values: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """A 95% bootstrap interval of the median of ``values``."""
    draws = rng.choice(values, (BOOTSTRAP, len(values)), replace=True)
    return tuple(float(v) for v in np.percentile(np.median(draws, axis=1), [2.5, 97.5]))


def summarise(rows: list[dict], label: str) -> list[str]:
    both = [r for r in rows if r["full"]["s"] is not None and r["fast"]["s"] is not None]
    ratio = np.array([r["fast"]["s"] / r["full"]["s"] for r in both])
    low, high = interval(ratio, np.random.default_rng(0)) if len(ratio) else (np.nan, np.nan)
    cpu = {k: np.array([r[k]["cpu_s"] for r in rows]) for k in ("full", "fast")}
    taken = [r for r in rows if r["taken"]]
    taken_cpu = np.median([r["fast"]["cpu_s"] for r in taken]) if taken else np.nan
    strict = {k: sum(r[k]["s"] is not None for r in rows) for k in ("full", "fast")}
    share = 100 * len(taken) / len(rows)
    return [f"| {label} | {len(rows)} | {strict['full']} | {strict['fast']} | {len(taken)} ({share:.0f}%) | "
            f"{np.median(ratio):.4f} [{low:.4f}, {high:.4f}] | {ratio.max():.4f} | "
            f"{np.median(cpu['full']):.2f} | {np.median(cpu['fast']):.2f} | {taken_cpu:.2f} | "
            f"{np.median(cpu['full'] / cpu['fast']):.1f}x |"]


def run(quick: bool = False) -> str:
    from optimizers.learn.fast import plan_fast
    from optimizers.planning.planner import plan

    plan(task(1, False), budget=300, seed=0, progress=False)  # warm-up: imports, tables
    plan_fast(task(2, True), seed=0, progress=False)
    log = ResultLog(RESULTS / ("fast_path_quick.jsonl" if quick else "fast_path.jsonl"))
    sets = (("sphere tasks", SPHERE_SEEDS[:2] if quick else SPHERE_SEEDS, False),
            ("cells", CELL_SEEDS[:2] if quick else CELL_SEEDS, True))
    lines = []
    for label, seeds, cell in sets:
        rows = []
        for seed in seeds:
            key = f"{'cell' if cell else 'sphere'}|{seed}"
            rows.append(log.get(key) or log.add(key, one(seed, cell)))
            print(f"fast path: {key} done", flush=True)
        lines += summarise(rows, label)
    return ("Fresh tasks (module docstring: seeds 500000-500099 sphere tasks, 500100-500149 cells, drawn "
            "once for this table), each planned by the full pipeline and by the fast path, seed 0, CPU "
            "seconds of the plan call (the task drawn before the clock starts) in one process after a"
            " warm-up. Every plan of either is strict (PyBullet every 1 ms) "
            "or refused.\n\n"
            "| tasks | count | full: strict | fast: strict | fast path taken | time fast / full, median "
            "[95% interval] | worst ratio | CPU full, median (s) | CPU fast, median (s) | CPU fast where "
            "taken, median (s) | CPU full / fast, median |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n" + "\n".join(lines) + "\n\n"
            "Where the fast path is not taken (no stored plan feasible, or beyond the pipeline's gate of "
            "1.5x the bang-bang bound, or a polish that gains nothing), the full pipeline's runs follow, "
            "its warm start one more candidate.")
