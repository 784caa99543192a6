"""CPU seconds of one plan, per task, against the issue's targets; and whether each plan is
still the committed one, bit for bit.

    python benchmarks/run.py --only cpu            # writes benchmarks/results/plan_cpu.md
    python benchmarks/run.py --only cpu --quick    # the paper task only, one plan each, nothing written
    python benchmarks/plan_cpu.py --baseline main  # the same, against another commit

Each task is planned as its committed plan was, seed 0: the paper task (``plan(None)``), the
work cell (``plan(path, clearance_margin=0.01)``, the ``--margin 0.01`` of its committed
command; the default margin plans the same motion time with another action), the shelf
(``plan(path)``) and the example cycle (``plan_cycle(path)``).  CPU
time is ``time.process_time`` around one plan in a warm process (imports and tables paid
by a first plan), the median of `REPEATS`.

Two worker processes plan: this tree, and ``--baseline`` (default ``main``) checked out in
a temporary git worktree.  They take turns plan by plan, so a change of the machine's load
falls on both alike; the ratio is baseline / this tree.  "committed" says whether this
tree's plan has the action and the motion time of ``benchmarks/results/<task>/result.json``
bit for bit.
The load average is printed: on a shared machine, CPU seconds rise with it (the cores'
caches and turbo are shared), so compare ratios, not seconds, across tables.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
REPEATS = 3

#: Each task: its committed result folder, its scenario, the issue's CPU target (s), and the
#: settings its committed plan was made with (`replan.EXAMPLES`: the work cell's --margin).
TASKS = {
    "paper task": ("main_job", None, 0.25, {}),
    "work cell": ("work_cell", "examples/work_cell.yaml", 1.0, {"clearance_margin": 0.01}),
    "shelf": ("shelf", "examples/shelf.yaml", 3.0, {}),
    "example cycle": ("cycle", "examples/cycle.yaml", 10.0, {}),
}

#: The worker: reads a task a line, plans it, writes one JSON line (CPU s, motion time s, the
#: float32 action as floats, and where its code came from).  Run in the tree under test
#: (``python -c`` puts the working directory first on sys.path, before PYTHONPATH).
WORKER = r"""
import json, sys, time
import numpy as np
import optimizers
from optimizers.planning.planner import plan
from optimizers.planning.cycle_planner import plan_cycle

for line in sys.stdin:
    name, path, cycle, kwargs = json.loads(line)
    began = time.process_time()
    if cycle:
        p = plan_cycle(path, seed=0, progress=False, **kwargs)
    else:
        p = plan(path, seed=0, progress=False, **kwargs)
    cpu = time.process_time() - began
    print(json.dumps({"cpu": cpu, "motion_s": float(p.trajectory.duration), "code": optimizers.__file__,
                      "action": np.asarray(p.action).astype(float).tolist()}), flush=True)
"""


class Worker:
    """A Python process planning with the code of ``tree`` (a folder holding aubo_env and
    optimizers)."""

    def __init__(self, tree: Path) -> None:
        self.tree = Path(tree).resolve()
        env = {**os.environ, "PYTHONPATH": str(self.tree), "OMP_NUM_THREADS": "1"}
        self.process = subprocess.Popen([sys.executable, "-c", WORKER], cwd=self.tree, env=env, text=True,
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE)

    def plan(self, task: str) -> dict:
        _, path, _, kwargs = TASKS[task]
        path = None if path is None else str(ROOT / path)  # this tree's example, whoever plans it
        self.process.stdin.write(json.dumps([task, path, task == "example cycle", kwargs]) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError(f"the worker planning {task} died (exit {self.process.wait()})")
        out = json.loads(line)
        if not Path(out["code"]).resolve().is_relative_to(self.tree):
            raise RuntimeError(f"the worker of {self.tree} ran the code of {out['code']}")
        return out

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def committed(task: str) -> dict:
    folder = TASKS[task][0]
    result = json.loads((RESULTS / folder / "result.json").read_text())
    motion = result.get("cycle_time_s", result.get("duration_s"))
    return {"motion_s": float(motion), "action": result["action"]}


def baseline_tree(ref: str, where: Path) -> Path:
    """``ref`` checked out (detached) under ``where``: the baseline's code."""
    tree = where / "baseline"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(tree), ref],
                   check=True)
    return tree


def measure(tasks: list[str], repeats: int, baseline: str | None) -> tuple[list[dict], str | None]:
    """Per task: this tree's and the baseline's CPU seconds (lists), this tree's last plan."""
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = baseline_tree(baseline, Path(tmp)) if baseline else None
        try:
            commit = None
            if base_tree is not None:
                commit = subprocess.run(["git", "-C", str(base_tree), "rev-parse", "--short", "HEAD"],
                                        check=True, capture_output=True, text=True).stdout.strip()
            workers = {"here": Worker(ROOT)}
            if base_tree is not None:
                workers["base"] = Worker(base_tree)
            rows = []
            try:
                for task in tasks:
                    for w in workers.values():  # warm: imports, tables, the model's caches
                        w.plan(task)
                    times = {k: [] for k in workers}
                    last = {}
                    for turn in range(repeats):
                        # In turns, each first every other time: the same load on both.
                        order = list(workers.items())
                        for k, w in (order if turn % 2 == 0 else order[::-1]):
                            last[k] = w.plan(task)
                            times[k].append(last[k]["cpu"])
                    rows.append({"task": task, "times": times, "plan": last["here"],
                                 "base_plan": last.get("base")})
            finally:
                for w in workers.values():
                    w.close()
        finally:
            if base_tree is not None:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base_tree)],
                               check=False)
    return rows, commit


def table(rows: list[dict], commit: str | None) -> str:
    lines = ["| task | CPU per plan (s) | baseline CPU (s) | baseline / this | target (s) | motion time (s) "
             "| committed, bit for bit |", "|---|---:|---:|---:|---:|---:|---|"]
    for row in rows:
        task, plan = row["task"], row["plan"]
        here = statistics.median(row["times"]["here"])
        base = statistics.median(row["times"]["base"]) if "base" in row["times"] else None
        ref = committed(task)
        same = plan["action"] == ref["action"] and plan["motion_s"] == ref["motion_s"]
        lines.append(f"| {task} | {here:.2f} | {'-' if base is None else f'{base:.2f}'} | "
                     f"{'-' if base is None else f'{base / here:.2f}x'} | {TASKS[task][2]:g} | "
                     f"{plan['motion_s']:.4f} | {'yes' if same else 'NO'} |")
    load = os.getloadavg()
    against = f"baseline {commit}" if commit else "no baseline"
    return (f"CPU seconds (`time.process_time`) of one plan, median of {len(rows[0]['times']['here'])} "
            f"after a warm-up plan, seed 0, the committed plans' settings; {against}, planned in turns "
            f"with this tree in a second process; load average {load[0]:.1f} / {load[1]:.1f} / "
            f"{load[2]:.1f} (1, 5, 15 min) on {os.cpu_count()} cores at the end.\n\n"
            + "\n".join(lines) + "\n")


def run(quick: bool = False, baseline: str | None = "main") -> str:
    tasks = ["paper task"] if quick else list(TASKS)
    rows, commit = measure(tasks, 1 if quick else REPEATS, baseline)
    return table(rows, commit)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="the paper task only, one plan each")
    parser.add_argument("--baseline", default="main",
                        help="a git commit or branch to compare with ('' for none)")
    args = parser.parse_args(argv)
    print(run(args.quick, args.baseline or None))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
