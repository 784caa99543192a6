"""The 1 ms re-check's cost: PyBullet measuring every pose against measuring only the poses
that can hold a minimum (:mod:`aubo_env.check.recheck`), on the committed example plans.

    python benchmarks/run.py --only recheck

The exact ways give the same minima, bit for bit (the table says so for each plan); the
planner's reads each within its tolerance (the table gives how far) and the margins exactly.
Each ratio is of two CPU times measured in this process.
"""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import numpy as np

from aubo_env.check.recheck import STRIDE
from aubo_env.envs.trajectory_env import AuboTrajectoryEnv
from aubo_env.motion.trajectory import CubicTrajectory
from optimizers.planning.planner import RECHECK_TOLERANCE, recheck_settings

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
        planner = recheck_settings([result["clearance_margin"]] * 2 + [result["self_margin"]])
        times, minima, queries = {}, {}, {}
        for key, every, stride, within in (("every", True, STRIDE, {}), (OLD_STRIDE, False, OLD_STRIDE, {}),
                                           (STRIDE, False, STRIDE, {}), ("planner", False, STRIDE, planner)):
            env.every_pose, env.recheck_stride = every, stride
            check = functools.partial(env.exact_clearances, **within)
            times[key], minima[key] = _cpu(check, trajectory, 1 if quick else 3)
            queries[key] = env.recheck_queries
        env.close()
        poses = int(np.ceil(trajectory.duration / DT)) + 1
        same = all(np.array_equal(minima["every"], minima[k]) for k in (OLD_STRIDE, STRIDE))
        above = 1e3 * float((minima["planner"] - minima["every"]).max())
        rows.append(f"| {name} | {poses} | {1e3 * times['every']:.1f} | {1e3 * times[OLD_STRIDE]:.1f} | "
                    f"{queries[OLD_STRIDE]:,} | {1e3 * times[STRIDE]:.1f} | {queries[STRIDE]:,} | "
                    f"{'yes' if same else 'NO'} | {1e3 * times['planner']:.1f} | {queries['planner']:,} | "
                    f"{above:.4f} | {times[OLD_STRIDE] / times['planner']:.2f}x |")
    return ("CPU ms of one re-check at 1 ms (the least of 3): every pose; the branch and bound from "
            f"every {OLD_STRIDE}th pose (the default before 2026-12-24) and every {STRIDE}th, with its "
            f"PyBullet queries; and the planner's, from every {STRIDE}th to within "
            f"{RECHECK_TOLERANCE * 1e3:g} mm of each minimum and exactly at the margins.\n\n"
            f"| plan | poses | every pose (ms) | from every {OLD_STRIDE}th (ms) | its queries | "
            f"from every {STRIDE}th (ms) | its queries | same minima as every pose | the planner's (ms) | "
            f"its queries | its largest reading above every pose's (mm) | {OLD_STRIDE}th / the planner's |\n"
            "|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|\n" + "\n".join(rows) + "\n")


if __name__ == "__main__":
    print(run())
