"""The main job's wall time and memory, as a user runs it: ``aubo-kite optimize`` in a
fresh process (imports, optimisation, PyBullet re-check, files and plots), as the budget
and the number of via points grow, and the paper's BKA alone.  The first row is the default run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import markdown_table


def _one(budget: int, optimizer: str, via: int | None) -> list:
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "optimizers.cli", "optimize", "--quiet", "--out", out,
                   "--budget", str(budget), "--optimizer", optimizer]
        if via is not None:
            command += ["--via-points", str(via)]
        start = time.perf_counter()
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(child.pid, 0)
        seconds = time.perf_counter() - start
        child.returncode = os.waitstatus_to_exitcode(status)
        if child.returncode != 0:
            raise RuntimeError(child.stderr.read().decode())
        result = json.loads((Path(out) / "result.json").read_text())
    ratio = result["duration_s"] / result["bang_bang_bound_s"]
    return [budget, optimizer, result["num_via_points"], f"{seconds:.1f}", f"{usage.ru_maxrss / 1024:.0f}",
            f"{result['duration_s']:.4f}", f"{ratio:.3f}"]


def run(quick: bool = False) -> str:
    grid = ([(3030, "pipeline", None)] if quick else
            [(30_030, "pipeline", None), (3030, "pipeline", None), (60_030, "pipeline", None),
             (30_030, "pipeline", 4), (30_030, "pipeline", 8), (30_030, "bka", None)])
    rows = [_one(budget, optimizer, via) for budget, optimizer, via in grid]
    return markdown_table(["budget", "planner", "via points", "wall time (s)", "peak memory (MiB, RSS)",
                           "motion time (s)", "/ bang-bang bound"], rows)
