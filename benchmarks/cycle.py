"""Whole cycles: the example cycle planned jointly (fly-by points) against the same cycle
planned leg by leg with the single-motion planner, stopping at every point.

    python benchmarks/run.py --only cycle

* **Joint**: :func:`~optimizers.planning.cycle_planner.plan_cycle` on ``examples/cycle.yaml``
  at ``BUDGET`` episodes, seeds 0-4: the cycle time, every leg strict (PyBullet at 1 ms,
  the planner raises otherwise), each line's largest deviation at 1 ms.
* **Stop at every point**: the same points, the arm resting at each pass point and at the
  far end of each approach and retreat line.  Each free motion between two of them is
  planned by today's single-motion pipeline (:func:`~optimizers.planning.planner.plan`, its
  defaults) with an equal share of the same ``BUDGET``; each line is its own rest-to-rest
  motion along the line (knots at the rest-to-rest profile, timed by the limits, its
  deviation sampled at 1 ms).  Dwells as in the joint cycle.
* **Planning cost**: the joint cycle's wall time over that of one single motion (the
  work cell's pick to place, ``examples/work_cell.yaml``) planned at the cycle's budget per
  leg, in the same process; and its CPU seconds (``time.process_time``, after a warm-up
  plan) and the episodes it used (it stops when converged).
* **The relaxed bound** (:meth:`~aubo_env.cycle.cycle.Cycle.relaxed_bounds`): each joint
  alone through its values at the legs' fixed knots, stopping where it turns back, plus the
  dwells; the cycle time's ratio to it, beside today's stop-to-stop bound.
* **The three-point cycle** (``tests/helpers.py::three_point_cycle``: a closed joint-space
  cycle, a pass point, a 0.2 s dwell), default settings: its ratio and CPU seconds.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import markdown_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CYCLE = ROOT / "examples" / "cycle.yaml"
ONE_LEG = ROOT / "examples" / "work_cell.yaml"
BUDGET = 30_030
SEEDS = (0, 1, 2, 3, 4)


def _line_motion(cycle, line) -> tuple[float, float]:
    """A line as its own rest-to-rest motion: (its least time s, largest deviation m at 1 ms)."""
    import dataclasses

    from aubo_env.cycle.episode import CycleConfig, LegLayout
    from aubo_env.cycle.legs import Leg, line_knots
    from aubo_env.cycle.passages import sampled_deviation
    from aubo_env.geometry.tool import tcp_frame
    from aubo_env.motion.modes import rest_to_rest
    from aubo_env.motion.trajectory import CubicTrajectory
    from aubo_env.rollout.episode import Episode, EpisodeConfig

    cell, point = cycle.cell, cycle.points[line.point]
    knots, _ = line_knots({"index": point.index, line.kind: getattr(point, line.kind)}, point.q, line.kind,
                          cell.limits, cell.collision, cell.tool, progress=rest_to_rest)
    alone = dataclasses.replace(line, first_knot=0, segments=len(knots) - 1)
    leg = Leg(0, knots, (("line", 0, len(knots) - 1),), np.zeros(len(knots), bool), {}, (alone,))
    k, d = LegLayout(leg, CycleConfig(), cell.limits).decode(np.zeros((1, 0)), CycleConfig(), cell.limits)
    out = Episode(cell, EpisodeConfig(num_via_points=0)).score(k, d)
    assert out["feasible"][0], "a line motion alone is infeasible"
    traj = CubicTrajectory(out["knots"][0], out["durations"][0])
    return traj.duration, sampled_deviation(leg, alone, traj, tcp_frame(cell.tool))[0]


def stop_everywhere(cycle, budget: int, seed: int) -> dict:
    """The cycle with a stop at every point and line end, each free motion planned alone."""
    import dataclasses

    from optimizers.planning.planner import plan

    free = [(leg.anchors[a], leg.anchors[b]) for leg in cycle.legs for kind, a, b in leg.sections
            if kind == "free"]
    share = budget // len(free)
    times, bounds = [], []
    for start, goal in free:
        task = dataclasses.replace(cycle.cell, start=start, goal=goal, name="leg")
        p = plan(task, budget=share, seed=seed, progress=False)
        times.append(p.trajectory.duration)
        bounds.append(p.bound_s)
    lines = [_line_motion(cycle, line) for leg in cycle.legs for line in leg.lines]
    total = sum(times) + sum(t for t, _ in lines) + cycle.dwell_s
    return {"cycle_s": total, "free_s": times, "line_s": [t for t, _ in lines],
            "line_deviation_m": max((d for _, d in lines), default=0.0), "bounds_s": bounds,
            "motions": len(free) + len(lines)}


def one_seed(seed: int, budget: int = BUDGET) -> dict:
    from aubo_env.cycle.cycle import Cycle
    from aubo_env.cycle.legs import anchor_knots
    from optimizers.planning.cycle_planner import plan_cycle
    from optimizers.planning.planner import plan

    cycle = Cycle.load(CYCLE)
    plan_cycle(cycle, budget=600, seed=99, progress=False)  # warm-up: imports, caches
    wall, cpu = time.perf_counter(), time.process_time()
    joint = plan_cycle(cycle, budget=budget, seed=seed, progress=False)
    joint_wall, joint_cpu = time.perf_counter() - wall, time.process_time() - cpu
    wall = time.perf_counter()
    plan(ONE_LEG, budget=budget // len(cycle.legs), seed=seed, progress=False)
    leg_wall = time.perf_counter() - wall
    baseline = stop_everywhere(cycle, budget, seed)
    k = joint.settings["num_via_points"]
    lines_s = sum(float(traj.durations[anchor_knots(leg, k)[line.first_knot]:
                                       anchor_knots(leg, k)[line.first_knot + line.segments]].sum())
                  for leg, traj in zip(cycle.legs, joint.trajectory.legs, strict=True) for line in leg.lines)
    accepted = [r for r in joint.settings.get("polish", []) if r.get("accepted")]
    return {"seed": seed, "joint_s": joint.trajectory.duration, "legs_s": joint.trajectory.leg_durations,
            "joint_lines_s": lines_s, "polished_legs": len(accepted),
            "polish_s": sum(r["seconds"] for r in joint.settings.get("polish", [])),
            "bounds_s": joint.leg_bounds, "dwell_s": cycle.dwell_s,
            "worst_line_mm": max(line["deviation_m"] for line in joint.lines) * 1e3,
            "tolerance_mm": min(line["tolerance_m"] for line in joint.lines) * 1e3,
            "exact_min_mm": float(joint.exact_clearances[:, :2].min()) * 1e3,
            "margin_mm": joint.settings["clearance_margin"] * 1e3,
            "joint_wall_s": joint_wall, "leg_wall_s": leg_wall, "baseline": baseline,
            "joint_cpu_s": joint_cpu, "evaluations": joint.evaluations, "relaxed_s": joint.relaxed_bound_s}


def three_points(seed: int = 0) -> dict:
    """The three-point cycle at default settings: its time, relaxed bound and CPU seconds."""
    sys.path.insert(0, str(ROOT / "tests"))
    from helpers import three_point_cycle

    from optimizers.planning.cycle_planner import plan_cycle

    plan_cycle(three_point_cycle(), seed=99, progress=False)  # warm-up
    cpu = time.process_time()
    plan = plan_cycle(three_point_cycle(), seed=seed, progress=False)
    return {"seed": seed, "cycle_s": plan.cycle_time, "relaxed_s": plan.relaxed_bound_s,
            "bound_s": plan.bound_s, "cpu_s": time.process_time() - cpu, "evaluations": plan.evaluations}


def smaller_budget(budget: int, seed: int = 0) -> dict:
    """The joint cycle alone at a smaller ``budget``: what a stop before the budget would
    cost, its legs still improving at the end of their shares."""
    from optimizers.planning.cycle_planner import plan_cycle

    wall = time.perf_counter()
    joint = plan_cycle(CYCLE, budget=budget, seed=seed, progress=False)
    return {"kind": "smaller budget", "seed": seed, "joint_s": joint.trajectory.duration,
            "legs_s": joint.trajectory.leg_durations, "joint_wall_s": time.perf_counter() - wall}


def budget_table(log, done: dict, version: str, workers: int) -> str:
    """Seed 0's joint cycle at the whole budget, half of it and a third (logged, resumable)."""
    import json

    from aubo_env.files.atomic import append_line, read_json_lines

    smaller = (BUDGET // 2, BUDGET // 3)
    have = {r["budget"]: r for r in read_json_lines(log)
            if r.get("kind") == "smaller budget" and r.get("version") == version and r["seed"] == 0}
    todo = [b for b in smaller if b not in have]
    with ProcessPoolExecutor(workers) as pool:
        for budget, row in zip(todo, pool.map(smaller_budget, todo), strict=True):
            have[budget] = {**row, "budget": budget, "version": version}
            append_line(log, json.dumps(have[budget]))
    rows = [[f"{BUDGET:,}", f"{done[0]['joint_s']:.4f}", " + ".join(f"{t:.3f}" for t in done[0]["legs_s"]),
             f"{done[0]['joint_wall_s']:.1f}"]]
    rows += [[f"{b:,}", f"{have[b]['joint_s']:.4f}", " + ".join(f"{t:.3f}" for t in have[b]["legs_s"]),
              f"{have[b]['joint_wall_s']:.1f}"] for b in smaller]
    return markdown_table(["budget (episodes)", "joint cycle (s)", "its legs (s)", "joint wall (s)"], rows)


def run(quick: bool = False, workers: int = 2) -> str:
    """The table; each seed's result is logged to ``cycle.jsonl`` as it completes, and a
    rerun takes the logged ones (same budget and package version) instead of planning again."""
    import json

    from common import RESULTS

    from aubo_env import __version__
    from aubo_env.files.atomic import append_line, read_json_lines

    seeds = SEEDS[:1] if quick else SEEDS
    budget = 1_500 if quick else BUDGET
    log = RESULTS / "cycle.jsonl"
    done = {r["seed"]: r for r in read_json_lines(log)
            if r.get("budget") == budget and r.get("version") == __version__}
    todo = [s for s in seeds if s not in done]
    with ProcessPoolExecutor(workers) as pool:
        for seed, row in zip(todo, pool.map(one_seed, todo, [budget] * len(todo)), strict=True):
            done[seed] = {**row, "budget": budget, "version": __version__}
            append_line(log, json.dumps(done[seed]))
    rows = [done[s] for s in seeds]
    table = []
    for r in rows:
        b = r["baseline"]
        relaxed = (f"{r['relaxed_s']:.4f}", f"{r['joint_s'] / r['relaxed_s']:.3f}",
                   f"{r['joint_cpu_s']:.1f}", f"{r['evaluations']:,}") if "relaxed_s" in r else ("",) * 4
        table.append([r["seed"], f"{r['joint_s']:.4f}", " + ".join(f"{t:.3f}" for t in r["legs_s"]),
                      *relaxed, f"{b['cycle_s']:.4f}", f"{1 - r['joint_s'] / b['cycle_s']:.1%}",
                      f"{r['exact_min_mm']:.1f} (margin {r['margin_mm']:.0f})",
                      f"{r['worst_line_mm']:.2f} of {r['tolerance_mm']:.0f}",
                      f"{r['joint_wall_s']:.1f}", f"{r['leg_wall_s']:.1f}",
                      f"{r['joint_wall_s'] / r['leg_wall_s']:.2f}"])
    r0 = rows[0]
    gains = [1 - r["joint_s"] / r["baseline"]["cycle_s"] for r in rows]
    text = [f"Cycle `examples/cycle.yaml` (3 legs, 2 pass points, 4 approach/retreat lines of 8 cm, "
            f"{r0['dwell_s']:.1f} s of dwell), {budget:,} episodes a plan, "
            f"seeds {', '.join(map(str, seeds))}; "
            "the baseline stops at every point and line end, its "
            f"{r0['baseline']['motions']} motions planned one at a time with the same {budget:,} episodes "
            "in all.",
            "",
            markdown_table(["seed", "joint cycle (s)", "its legs (s)", "relaxed bound (s)", "ratio to it",
                            "joint CPU (s)", "episodes used", "stop at every point (s)",
                            "fly-by gain",
                            "PyBullet min clearance, obstacles and floor (mm)", "worst line deviation (mm)",
                            "joint wall (s)", "one leg's wall (s)", "wall ratio"], table),
            "",
            f"Median fly-by gain {np.median(gains):.1%} (min {min(gains):.1%}, max {max(gains):.1%}). "
            f"The legs' bang-bang bounds (stop to stop, rest to rest, each leg alone): "
            f"{' + '.join(f'{b:.3f}' for b in r0['bounds_s'])} = {sum(r0['bounds_s']):.3f} s, plus "
            f"{r0['dwell_s']:.1f} s of dwell = {sum(r0['bounds_s']) + r0['dwell_s']:.3f} s: a lower bound of "
            "any cycle through these stops. 'one leg's wall': today's single-motion pipeline on "
            f"`examples/work_cell.yaml` at {budget // 3:,} episodes (the cycle's budget per leg), "
            "same process."]
    if all("joint_lines_s" in r for r in rows):
        def med(values):
            return float(np.median(list(values)))

        b0 = r0["baseline"]
        free_s = med(sum(r["baseline"]["free_s"]) for r in rows)
        free_ratio = med(sum(r["baseline"]["free_s"]) / sum(r["baseline"]["bounds_s"]) for r in rows)
        lines_s = med(r["joint_lines_s"] for r in rows)
        rest_s = med(sum(r["legs_s"]) - r["joint_lines_s"] for r in rows)
        text += ["", "Where the time goes (medians over the seeds): the baseline's "
                 f"{len(b0['free_s'])} free motions take {free_s:.3f} s, {free_ratio:.3f}x their own "
                 f"bang-bang bounds (little is left to gain there); its {len(b0['line_s'])} line motions "
                 f"{sum(b0['line_s']):.3f} s; the dwell {r0['dwell_s']:.1f} s. The joint cycle spends "
                 f"{lines_s:.3f} s on its lines and {rest_s:.3f} s on the rest of its legs. Its legs' polish "
                 f"(accepted on {med(r['polished_legs'] for r in rows):.0f} of {len(r0['legs_s'])} legs)"
                 f" took {med(r['polish_s'] for r in rows):.1f} s of its wall."]
    seeds3 = (0,) if quick else SEEDS
    with ProcessPoolExecutor(workers) as pool:
        three = list(pool.map(three_points, seeds3))
    text += ["", "The relaxed bound: the joints through their values at the legs' fixed knots (pass "
             "points, line knots), each stopping where it turns back, all at a knot at one instant, "
             "plus the dwells; 'ratio to it' is the cycle time over it. 'joint CPU': time.process_time "
             "of one plan after a warm-up plan, same process. The three-point cycle "
             "(tests/helpers.py::three_point_cycle, default settings):", "",
             markdown_table(["seed", "cycle (s)", "relaxed bound (s)", "ratio", "stops' bound (s)", "CPU (s)",
                             "episodes used"],
                            [[r["seed"], f"{r['cycle_s']:.4f}", f"{r['relaxed_s']:.4f}",
                              f"{r['cycle_s'] / r['relaxed_s']:.4f}", f"{r['bound_s']:.4f}",
                              f"{r['cpu_s']:.2f}", f"{r['evaluations']:,}"] for r in three])]
    if not quick:
        text += ["", "Seed 0's joint cycle at a smaller budget (the same pipeline, each leg's share in "
                 "proportion; a leg stops earlier when its search has converged):", "",
                 budget_table(log, done, __version__, workers)]
    return "\n".join(text)


if __name__ == "__main__":
    print(run(quick="--quick" in sys.argv))
