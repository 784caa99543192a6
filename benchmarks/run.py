"""Run the benchmarks and write their tables under benchmarks/results/.

    python benchmarks/run.py            # full size
    python benchmarks/run.py --quick    # tiny sizes, a smoke run
    python benchmarks/run.py --only rescore   # the kept models' figures; exit 1 when one moved
    python benchmarks/run.py --only replan    # the committed examples planned again; exit 1 when one moved
    python benchmarks/run.py --only cycle-suite   # every cycle of examples/cycles/, default settings
    python benchmarks/run.py --only cpu       # CPU seconds a plan, against main's code and the targets
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: the figures are per core
sys.path.insert(0, str(Path(__file__).resolve().parent))

import anytime  # noqa: E402
import bka_quality  # noqa: E402
import cell_library  # noqa: E402
import cycle  # noqa: E402
import cycle_suite  # noqa: E402
import cycle_zones  # noqa: E402
import env_speed  # noqa: E402
import fast_path  # noqa: E402
import gap  # noqa: E402
import jerk_tcp  # noqa: E402
import league  # noqa: E402
import main_job  # noqa: E402
import plan_cpu  # noqa: E402
import plan_many_speed  # noqa: E402
import plan_quality  # noqa: E402
import polish_cap  # noqa: E402
import recheck_speed  # noqa: E402
import replan  # noqa: E402
import rescore_policy  # noqa: E402
import selector_threshold  # noqa: E402
import throughput  # noqa: E402
import warm_start  # noqa: E402
from common import RESULTS  # noqa: E402

from aubo_env.files.atomic import atomic_write_text  # noqa: E402
from optimizers.app.allocator import tune_allocator  # noqa: E402


def write(name: str, text: str) -> None:
    RESULTS.mkdir(exist_ok=True)
    atomic_write_text(RESULTS / f"{name}.md", text + "\n")


def emit(name: str, text: str, quick: bool) -> None:
    """Print a benchmark's tables; write them to ``results/<name>.md`` unless a smoke run."""
    print(text, flush=True)
    if not quick:
        write(name, text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="tiny sizes (smoke test), nothing written")
    parser.add_argument("--only", choices=("throughput", "plans", "quality", "main", "gap", "league", "warm",
                                           "cycle", "cycle-suite", "cells", "threshold", "cap", "rescore",
                                           "replan", "envs", "recheck", "many", "jerk", "zones", "anytime",
                                           "fast", "cpu"),
                        help="run one benchmark")
    parser.add_argument("--full", action="store_true",
                        help="the league at the standard CEC budgets and 30 runs (days on two cores)")
    args = parser.parse_args(argv)
    moved = False
    tune_allocator()  # as the command line does; throughput also measures the default
    if args.quick:  # a smoke run must not mix tiny results into the resumable logs
        import tempfile

        import common
        common.RESULTS = bka_quality.RESULTS = gap.RESULTS = league.RESULTS = Path(tempfile.mkdtemp())
        plan_quality.RESULTS = warm_start.RESULTS = polish_cap.RESULTS = jerk_tcp.RESULTS = common.RESULTS
    if args.only in (None, "throughput"):
        rows = throughput.run(batch=60 if args.quick else 1000, min_time=0.05 if args.quick else 2.0)
        text = ("## Trajectory evaluations per second (one core)\n\n" + throughput.table(rows)
                + "\n\n### Scaling\n\n" + throughput.scaling(60 if args.quick else 1000,
                                                           0.05 if args.quick else 2.0))
        emit("throughput", text, args.quick)
    if args.only in (None, "plans"):
        text = ("## Plan quality: time, strictness, reliability per task and planner\n\n"
                + plan_quality.run(args.quick)
                + "\n\n### The same tasks with the real arm's envelope (the default pipeline)\n\n"
                + plan_quality.run_fitted(args.quick))
        emit("plan_quality", text, args.quick)
    if args.only in (None, "main"):
        text = ("## The main job: wall time, CPU time and memory (paper scenario), and its stages\n\n"
                + main_job.run(args.quick))
        emit("main_job", text, args.quick)
    if args.only in (None, "cycle"):
        text = ("## Whole cycles: fly-by points against a stop at every point\n\n" + cycle.run(args.quick))
        emit("cycle", text, args.quick)
    if args.only in (None, "cycle-suite"):
        text = ("## The cycle suite: each cycle against its relaxed bound and a stop at every point\n\n"
                + cycle_suite.run(args.quick))
        emit("cycle_suite", text, args.quick)
    if args.only in (None, "gap"):
        text = "## The gap to the limit\n\n" + gap.run(args.quick)
        emit("gap", text, args.quick)
    if args.only in (None, "league"):
        mode = "quick" if args.quick else "full" if args.full else "reduced"
        text = "## The optimiser league: CEC-2022\n\n" + league.run(mode)
        emit(f"league_{mode}", text, args.quick)
    if args.only in (None, "quality"):
        text = bka_quality.run(quick=args.quick)
        emit("quality", text, args.quick)
    # The benchmarks of the kept policies, which need the RL extra (optional).
    for only, name, title, run in (
            ("warm", "warm_start",
             "## The kept random-task policies, one pass and as the pipeline's warm start", warm_start.run),
            ("threshold", "selector_threshold",
             "## The plan selectors' likely form on validation tasks: feasibility against time",
             selector_threshold.run)):
        if args.only not in (None, only):
            continue
        if importlib.util.find_spec("stable_baselines3") is None:
            print(f"{only}: skipped, needs the RL extra (pip install -e '.[rl]')", flush=True)
        else:
            emit(name, f"{title}\n\n" + run(args.quick), args.quick)
    if args.only in (None, "cap"):
        text = ("## The polish's cap on a solve's trial points: held-out random tasks with and without it\n\n"
                + polish_cap.run(args.quick))
        emit("polish_cap", text, args.quick)
    if args.only in (None, "rescore"):  # the kept models' committed figures, which need the RL extra
        if importlib.util.find_spec("stable_baselines3") is None:
            print("rescore: skipped, needs the RL extra (pip install -e '.[rl]')", flush=True)
        else:
            text, moved = rescore_policy.run(args.quick)
            emit("kept_models", "## The kept models' held-out figures, re-scored\n\n" + text, args.quick)
            if moved:
                print("rescore: a kept figure moved (see the table): find why, then "
                      "python benchmarks/rescore_policy.py --update", file=sys.stderr, flush=True)
    if args.only in (None, "jerk"):
        text = ("## Jerk and TCP speed limits: the time they cost\n\n" + jerk_tcp.run(args.quick))
        emit("jerk_tcp", text, args.quick)
    if args.only in (None, "cells"):
        text = ("## A plan library for random work cells, one pass and as the pipeline's warm start\n\n"
                + cell_library.run(args.quick))
        emit("cell_library", text, args.quick)
    if args.only in (None, "replan"):  # every committed example planned again, in fresh processes
        text, replan_moved = replan.run(args.quick)
        emit("replan", "## The committed examples planned again, on this machine's arithmetic and others\n\n"
             + text, args.quick)
        if replan_moved:
            print("replan: a committed example plans otherwise here (see the table)",
                  file=sys.stderr, flush=True)
        moved = moved or replan_moved
    for only, name, title, run in (  # each: its --only, its table's file, its heading, its run
            ("envs", "env_speed", "## The envs' speed: reset, step, episodes and PPO steps a second",
             env_speed.run),
            ("recheck", "recheck_speed", "## The 1 ms re-check: every pose against the poses that can hold "
             "a minimum", recheck_speed.run),
            ("many", "plan_many", "## plan_many: plans a second on 1 and 2 worker processes",
             plan_many_speed.run),
            ("zones", "cycle_zones", "## Fly-by zones on the example cycle: passing near, not through",
             cycle_zones.run),
            ("anytime", "anytime", "## Anytime: the best strict plan within a time limit", anytime.run),
            ("fast", "fast_path", "## The fast path: a stored plan polished, against the full pipeline, on "
             "fresh tasks", fast_path.run),
            ("cpu", "plan_cpu", "## CPU seconds a plan: this tree against main's code, and the targets",
             plan_cpu.run)):
        if args.only in (None, only):
            emit(name, f"{title}\n\n" + run(args.quick), args.quick)
    return 1 if moved else 0


if __name__ == "__main__":
    raise SystemExit(main())
