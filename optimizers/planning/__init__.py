"""The main job: plan a collision-free, time-optimal cubic trajectory for a scenario.

One room per job: :mod:`.core` plans (optimise, replay, re-check with PyBullet),
:mod:`.branches` chooses the inverse kinematics branches of pose ends, :mod:`.policy`
scores a trained policy's proposal, :mod:`.summary` reports, :mod:`.outputs` writes
``result.json``, ``trajectory.csv`` (250 Hz, ready for a controller), its sidecar
``trajectory.json`` and the plots.
"""

from .branches import PROBE_BUDGET, choose_branches
from .core import (
    EXACT_DT,
    PEAK_SAMPLES,
    PYBULLET_AGREEMENT,
    WARM_STARTABLE,
    Plan,
    PlanningError,
    peak_ratios,
    plan,
    require_toppra,
)
from .outputs import (
    CSV_COLUMNS,
    CSV_RATE_HZ,
    DATA_FILES,
    PLOT_FILES,
    trajectory_sidecar,
    write_failure,
    write_outputs,
)
from .summary import summary

__all__ = ["CSV_COLUMNS", "CSV_RATE_HZ", "DATA_FILES", "EXACT_DT", "PEAK_SAMPLES", "PLOT_FILES",
           "PROBE_BUDGET", "PYBULLET_AGREEMENT", "WARM_STARTABLE", "Plan", "PlanningError", "choose_branches",
           "peak_ratios", "plan", "require_toppra", "summary", "trajectory_sidecar", "write_failure",
           "write_outputs"]
