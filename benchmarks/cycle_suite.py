"""The cycle suite: every cycle under ``examples/cycles/`` and the example cycle, each
planned jointly at default settings, against the same points with a stop at every one.

    python benchmarks/run.py --only cycle-suite

Each cycle (``examples/cycles/*.yaml``, then ``examples/cycle.yaml``), in a process of
its own:

* **The plan**: :func:`~optimizers.planning.cycle_planner.plan_cycle` at its default
  budget (``BUDGET_PER_LEG`` episodes a leg), seed 0, after a warm-up plan of the same
  cycle at a small budget (imports, caches); its CPU seconds (``time.process_time``) and
  the episodes it used.
* **The bounds**: the relaxed bound (``plan.relaxed_bound_s``: the joints through the legs'
  fixed knots, each stopping where it turns back, all at a knot at one instant, plus the
  dwells) and its ratio; the
  stop-to-stop bound (``plan.bound_s``).
* **Stop at every point**: ``benchmarks/cycle.py``'s ``stop_everywhere`` at the same
  budget and seed: each free motion planned alone by the single-motion pipeline, each line
  its own rest-to-rest motion.  The fly-by gain is ``1 - cycle / that``.
* **Strict**: the plan came back (the planner raises when PyBullet's 1 ms re-check or a
  line's 1 ms samples miss), and the figures say so again: PyBullet's least clearance
  at least the margin, every line's worst deviation at 1 ms within its tolerance.

Each cycle's row is logged to ``cycle_suite.jsonl`` as it completes, keyed by the file's
content (comments aside), the budget and the package version: a rerun plans only what
changed.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import markdown_table  # noqa: E402
from cycle import stop_everywhere  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "examples" / "cycles"
EXAMPLE = ROOT / "examples" / "cycle.yaml"
SEED = 0
#: The issue's goal for the median ratio of cycle time to relaxed bound.
GOAL_RATIO = 1.05
#: --quick: these cycles at this many episodes a leg (a smoke run, not a figure): joint
#: and pose points, an obstacle, lines, each code path of the table.  The others' polish
#: costs a minute or more whatever the budget.
QUICK_FILES = ("free_joints.yaml", "paper_scene.yaml", "pick_place.yaml")
QUICK_PER_LEG = 500
HEADER = ["cycle", "legs", "pass points", "lines", "cycle (s)", "relaxed bound (s)", "ratio",
          "stop-to-stop bound (s)", "stop at every point (s)", "fly-by gain", "CPU (s)", "episodes used",
          "PyBullet min clearance (mm)", "worst line deviation at 1 ms (mm)", "strict"]


def suite_files() -> list[Path]:
    """The suite's cycle files: ``examples/cycles/*.yaml`` by name, then the example cycle."""
    return sorted(SUITE.glob("*.yaml")) + [EXAMPLE]


def label(path: Path) -> str:
    """A cycle file's name in the table: its path from the repository's root."""
    return Path(path).resolve().relative_to(ROOT).as_posix()


def _least_budget(cycle) -> int:
    """The cycle pipeline's least budget for ``cycle`` (below it the planner refuses)."""
    from optimizers.planning.cycle_pipeline import CyclePipeline
    from optimizers.search.objective import EpisodeObjective

    return CyclePipeline.for_episode(EpisodeObjective("AuboCycle-v0", cycle).episode).least_budget()


def is_strict(exact_clearances, clearance_margin: float, self_margin: float, lines) -> bool:
    """Whether a planned cycle is strict, from its figures: PyBullet's obstacle and floor
    clearances (``exact_clearances`` (legs, 3) m: obstacle, floor, self) at least
    ``clearance_margin`` and its self clearance at least ``self_margin`` (m; within PyBullet's
    agreement with the model, as the planner allows), and every line's worst deviation at
    1 ms within its tolerance (``lines``: the plan's ``deviation_m``, ``tolerance_m``)."""
    from optimizers.planning.planner import PYBULLET_AGREEMENT

    exact = np.asarray(exact_clearances, dtype=float)
    return bool(exact[:, :2].min() >= clearance_margin - PYBULLET_AGREEMENT
                and exact[:, 2].min() >= self_margin - PYBULLET_AGREEMENT
                and all(line["deviation_m"] <= line["tolerance_m"] for line in lines))


def one_cycle(path: str, quick: bool = False) -> dict:
    """Plan one cycle file and its stop-at-every-point baseline; the row's figures."""
    from aubo_env.cycle.cycle import Cycle
    from optimizers.planning.cycle_planner import BUDGET_PER_LEG, plan_cycle
    from optimizers.planning.planner import PlanningError

    cycle = Cycle.load(path)
    budget = (QUICK_PER_LEG if quick else BUDGET_PER_LEG) * len(cycle.legs)
    shape = {"legs": len(cycle.legs), "pass_points": sum(p.kind == "pass" for p in cycle.points),
             "lines": sum(len(leg.lines) for leg in cycle.legs), "budget": budget}
    if not quick:  # the warm-up: a small plan of the same cycle, whose imports and caches the
        # figure must not pay.  Four times the least, as the branch probes take a quarter of it.
        plan_cycle(cycle, budget=max(4 * _least_budget(cycle), 600), seed=99, progress=False)
    cpu = time.process_time()
    try:
        plan = plan_cycle(cycle, budget=budget, seed=SEED, progress=False)
    except PlanningError as error:  # a miss is a row that says so, not a crash
        return {**shape, "error": str(error), "cpu_s": time.process_time() - cpu}
    cpu = time.process_time() - cpu
    baseline = stop_everywhere(cycle, budget, SEED)
    margin = plan.settings["clearance_margin"]
    exact_min = float(plan.exact_clearances[:, :2].min())
    worst = max(plan.lines, key=lambda line: line["deviation_m"] / line["tolerance_m"], default=None)
    strict = is_strict(plan.exact_clearances, margin, plan.settings["self_margin"], plan.lines)
    return {**shape, "cycle_s": plan.cycle_time, "relaxed_s": plan.relaxed_bound_s, "bound_s": plan.bound_s,
            "stop_everywhere_s": baseline["cycle_s"], "baseline_motions": baseline["motions"],
            "cpu_s": cpu, "evaluations": plan.evaluations, "exact_min_mm": exact_min * 1e3,
            "margin_mm": margin * 1e3,
            "worst_line_mm": None if worst is None else worst["deviation_m"] * 1e3,
            "tolerance_mm": None if worst is None else worst["tolerance_m"] * 1e3, "strict": bool(strict)}


def _key(path: Path, quick: bool, version: str) -> str:
    """What a logged row stands for: the file's content (its mapping: a comment edited plans
    nothing again), the size of the run, the version."""
    from aubo_env.files.readers import read_mapping

    content = json.dumps(read_mapping(path), sort_keys=True)
    digest = hashlib.sha256(content.encode()).hexdigest()[:16]
    return f"{label(path)}|{digest}|{'quick' if quick else 'default'}|{version}"


def _size(path: Path) -> int:
    """A cycle's size to plan: its fixed knots over all legs (more knots, more work)."""
    from aubo_env.cycle.cycle import Cycle

    return sum(len(leg.anchors) for leg in Cycle.load(path).legs)


def _row(name: str, r: dict) -> list:
    shape = [f"`{name}`", r["legs"], r["pass_points"], r["lines"]]
    if "error" in r:
        return shape + ["no plan"] + [""] * 5 + [f"{r['cpu_s']:.1f}", "", "", "", "no"]
    line = ("no line" if r["worst_line_mm"] is None
            else f"{r['worst_line_mm']:.2f} of {r['tolerance_mm']:.0f}")
    return shape + [f"{r['cycle_s']:.4f}", f"{r['relaxed_s']:.4f}", f"{r['cycle_s'] / r['relaxed_s']:.3f}",
                    f"{r['bound_s']:.4f}", f"{r['stop_everywhere_s']:.4f}",
                    f"{1 - r['cycle_s'] / r['stop_everywhere_s']:.1%}", f"{r['cpu_s']:.1f}",
                    f"{r['evaluations']:,}", f"{r['exact_min_mm']:.1f} (margin {r['margin_mm']:.0f})", line,
                    "yes" if r["strict"] else "no"]


def run(quick: bool = False, workers: int = 2) -> str:
    """The suite's table and its summary; rows logged as they complete, a rerun resumes."""
    from common import RESULTS, ResultLog

    from aubo_env import __version__

    files = [p for p in suite_files() if p.name in QUICK_FILES] if quick else suite_files()
    log = ResultLog(RESULTS / "cycle_suite.jsonl")
    keys = {path: _key(path, quick, __version__) for path in files}
    todo = [path for path in files if log.get(keys[path]) is None]
    todo.sort(key=_size, reverse=True)  # the longest first: the last to finish is then a short one
    with ProcessPoolExecutor(workers) as pool:
        running = {pool.submit(one_cycle, str(path), quick): path for path in todo}
        for done in as_completed(running):
            log.add(keys[running[done]], done.result())
    rows = {path: log.get(keys[path]) for path in files}
    planned = [r for r in rows.values() if "error" not in r]
    ratios = [r["cycle_s"] / r["relaxed_s"] for r in planned]
    gains = [1 - r["cycle_s"] / r["stop_everywhere_s"] for r in planned]
    strict = sum(r.get("strict", False) for r in rows.values())
    median = float(np.median(ratios)) if ratios else float("nan")
    size = (f"{QUICK_PER_LEG:,} episodes a leg (--quick: a smoke run)" if quick
            else "the default budget (10,010 episodes a leg)")
    which = ("the quick ones of `examples/cycles/`" if quick
             else "the files of `examples/cycles/` and the example cycle")
    text = [f"{len(files)} cycles: {which}, each planned at "
            f"{size}, seed {SEED}, in a process of its own after a warm-up plan. 'stop at every point': "
            "the same points, the arm resting at each pass point and line end, each free motion planned "
            "alone by the single-motion pipeline and each line its own rest-to-rest motion, with the same "
            "budget in all (`benchmarks/cycle.py`'s `stop_everywhere`).",
            "",
            markdown_table(HEADER, [_row(label(path), rows[path]) for path in files]),
            "",
            f"Median ratio to the relaxed bound {median:.3f} (goal {GOAL_RATIO}: "
            f"{'met' if median <= GOAL_RATIO else 'not met'}); min {min(ratios, default=np.nan):.3f}, "
            f"max {max(ratios, default=np.nan):.3f}. Median fly-by gain "
            f"{np.median(gains) if gains else np.nan:.1%}. Strict plans: {strict} of {len(files)} "
            f"({'every plan strict' if strict == len(files) else 'not every plan strict'}).",
            "",
            "'relaxed bound': the joints through their values at the legs' fixed knots (pass points, "
            "line knots), each stopping where it turns back, all at a knot at one instant, plus the "
            "dwells; it ignores obstacles. "
            "'stop-to-stop bound': each leg rest to rest from stop to stop, plus the dwells. 'CPU': "
            "time.process_time of the plan. 'PyBullet min clearance': obstacles and floor, every 1 ms. "
            "'strict': PyBullet's clearances at least their margins and every line within its tolerance "
            "at every 1 ms sample."]
    return "\n".join(text)


if __name__ == "__main__":
    print(run(quick="--quick" in sys.argv))
