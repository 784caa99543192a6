"""The 1 ms re-check's cost: PyBullet measuring every pose against measuring only the poses
that can hold a minimum (:mod:`aubo_env.check.recheck`), on the committed example plans.

    python benchmarks/run.py --only recheck

Every way gives the same minima, bit for bit (the table says so for each plan); each ratio
is of two CPU times measured in this process.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from aubo_env.check.recheck import STRIDE
from aubo_env.envs.trajectory_env import AuboTrajectoryEnv
from aubo_env.motion.trajectory import CubicTrajectory

RESULTS = Path(__file__).resolve().parent / "results"
EXAMPLES = ("main_job", "work_cell", "shelf")
#: PyBullet's sampling step (s) of the planner's re-check.
DT = 0.001
#: The branch and bound's first stride before 2026-12-24: the same minima, more queries.
OLD_STRIDE = 16


def _cpu(check, trajectory: CubicTrajectory, repeats: int) -> tuple[float, np.ndarray]:
    """The least CPU time (s) of ``repeats`` re-checks of ``trajectory`` at :data:`DT`, and the minima."""
    best, value = np.inf, None
    for _ in range(repeats):
        start = time.process_time()
        value = check(trajectory, dt=DT)
        best = min(best, time.process_time() - start)
    return best, value


def run(quick: bool = False) -> str:
    rows = []
    for name in EXAMPLES[:1] if quick else EXAMPLES:
        result = json.loads((RESULTS / name / "result.json").read_text())
        trajectory = CubicTrajectory(result["knots_rad"], result["segment_durations_s"])
        env = AuboTrajectoryEnv(result["scenario"], clearance_margin=result["clearance_margin"])
        env.exact_clearances(trajectory, dt=DT)  # the scene built before the clock starts
        times, minima, queries = {}, {}, {}
        for every, stride in ((True, STRIDE), (False, OLD_STRIDE), (False, STRIDE)):
            env.every_pose, env.recheck_stride = every, stride
            key = "every" if every else stride
            times[key], minima[key] = _cpu(env.exact_clearances, trajectory, 1 if quick else 3)
            queries[key] = env.recheck_queries
        env.close()
        poses = int(np.ceil(trajectory.duration / DT)) + 1
        same = all(np.array_equal(minima["every"], minima[k]) for k in (OLD_STRIDE, STRIDE))
        rows.append(f"| {name} | {poses} | {1e3 * times['every']:.1f} | {1e3 * times[OLD_STRIDE]:.1f} | "
                    f"{queries[OLD_STRIDE]:,} | {1e3 * times[STRIDE]:.1f} | {queries[STRIDE]:,} | "
                    f"{times['every'] / times[STRIDE]:.1f}x | {times[OLD_STRIDE] / times[STRIDE]:.2f}x | "
                    f"{'yes' if same else 'NO'} |")
    return ("CPU ms of one re-check at 1 ms (the least of 3): every pose, and the branch and bound from "
            f"every {OLD_STRIDE}th pose (the default before 2026-12-24) and every {STRIDE}th (today's), "
            "with its PyBullet queries.\n\n"
            f"| plan | poses | every pose (ms) | from every {OLD_STRIDE}th (ms) | its queries | "
            f"from every {STRIDE}th (ms) | its queries | every pose / today's | "
            f"{OLD_STRIDE}th / {STRIDE}th | same minima |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n" + "\n".join(rows) + "\n")


if __name__ == "__main__":
    print(run())
