"""Mutation check: would the tests notice a weakened guarantee?

Each mutation replaces one exact line of the code by a weaker one in a fresh copy of the
repository (the files ``git ls-files`` lists, as they are in the work tree, and new files
not yet ignored), then runs the tests named for it.  A mutation the tests fail on is
*killed*; one they pass is *survived*, and the script exits 1.  The unmutated copy runs the
same tests first: they must pass there, or the verdicts would mean nothing (exit 2).

    python benchmarks/mutations.py                 # all of them
    python benchmarks/mutations.py --list
    python benchmarks/mutations.py --only "resume ignores the checkpoint"

Adding a mutation is one entry in ``MUTATIONS``.  Its old text must occur exactly once in
its file, or the script stops: it never tests an unchanged copy by accident.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    name: str
    path: str  # relative to the repository root
    old: str  # an exact text, found exactly once in the file
    new: str
    tests: tuple[str, ...]  # test files (or node ids) that must fail with it


COLLISION_TESTS = ("tests/test_collision.py",)
MUTATIONS = [
    Mutation("interval travel bound D halved", "aubo_env/continuous.py",
             "    return np.minimum(peak_speed * (2.0 * half), travel)\n",
             "    return 0.5 * np.minimum(peak_speed * (2.0 * half), travel)\n",
             COLLISION_TESTS),
    Mutation("lever arms stop at the forearm's end (the wrist and the floor bounded as the forearm)",
             "aubo_env/envelope.py",
             "            out[m - 1] = float(SEGMENT_LENGTHS[m:link].sum()) + reach\n",
             "            out[m - 1] = float(SEGMENT_LENGTHS[m:min(link, 4)].sum()) + reach\n",
             COLLISION_TESTS),
    Mutation("self pairs seen from a joint too far on (the old L = 2 -> 1)", "aubo_env/collision.py",
             "        first_joint = first_link + 1\n",
             "        first_joint = first_link + 2\n", COLLISION_TESTS),
    Mutation("a link's own joint moves none of its points (the fold bound without joint 5)",
             "aubo_env/envelope.py",
             "            out[m - 1] = float(np.hypot(points[:, 0], points[:, 1]).max(initial=0.0))\n",
             "            out[m - 1] = 0.0\n", COLLISION_TESTS),
    Mutation("wrist fold pair (3, 5) skipped", "aubo_env/envelope.py",
             "UNIFORM_SELF_PAIRS = ((0, 5), (1, 3), (1, 4), (1, 5), (2, 4), (2, 5), (3, 5))\n",
             "UNIFORM_SELF_PAIRS = ((0, 5), (1, 3), (1, 4), (1, 5), (2, 4), (2, 5))\n",
             COLLISION_TESTS + ("tests/test_scenario.py",)),
    Mutation("PyBullet re-check asks only the planner's old pair list", "aubo_env/sim.py",
             "for i, j in NON_ADJACENT_LINK_PAIRS if (i, j) not in self.envelope.overlapping]\n",
             "for i, j in ((0, 5), (1, 3), (1, 4), (1, 5), (2, 4), (2, 5))]\n",
             COLLISION_TESTS),
    Mutation("resume ignores the checkpoint", "optimizers/driver.py",
             "        opt = _load_checkpoint(checkpoint, opt, run_key)\n",
             "        _load_checkpoint(checkpoint, opt, run_key)  # validated, then a fresh start\n",
             ("tests/test_optimizers.py", "tests/test_main_job.py")),
    Mutation("no interior extrema in peak_positions", "aubo_env/trajectory.py",
             "        peak = np.maximum(peak, np.abs(position(tau)))\n",
             "        pass  # only the segment ends count\n",
             ("tests/test_trajectory.py",)),
    Mutation("x0 not in BKA's initial population", "optimizers/bka.py",
             "                population[0] = self.x0_unit\n",
             "                pass  # the warm start is dropped\n",
             ("tests/test_optimizers.py",)),
    # Boxes, cylinders and walls against the arm (aubo_env/collision.py).
    Mutation("boxes, cylinders and walls measured on each part's first link only", "aubo_env/collision.py",
             "            nearest = np.minimum(nearest, self._shapes(a, b, radii, lengths, cull))\n",
             "            nearest = np.minimum(nearest, self._shapes(a[:, :1], b[:, :1], radii[:1], lengths[:1], cull))\n",
             ("tests/test_cells.py", "tests/test_obstacles.py")),
    Mutation("base column's distance to the obstacles ignored", "aubo_env/collision.py",
             "        self._fixed_obstacle = self._capsules_obstacle_constant(fixed)\n",
             "        self._fixed_obstacle = _FAR + 0.0 * self._capsules_obstacle_constant(fixed)\n",
             # test_cells' and test_obstacles' shapes never come near the base column: only
             # the box at its foot in test_pose_goals does.
             ("tests/test_cells.py", "tests/test_obstacles.py", "tests/test_pose_goals.py")),
    Mutation("walls skipped by the continuous check where a box or cylinder is present", "aubo_env/collision.py",
             "        if self._has_planes:\n",
             "        if self._has_planes and self._balls is None:\n",
             ("tests/test_cells.py",)),
    # The shapes' exact distances (aubo_env/obstacles.py).
    Mutation("box depth of an entering segment dropped", "aubo_env/obstacles.py",
             "    if touching.size:\n",
             "    if False:  # a segment inside the box reads as touching it\n",
             ("tests/test_obstacles.py", "tests/test_cells.py")),
    Mutation("box half size 5 % too large along z", "aubo_env/obstacles.py",
             "        return 0.5 * np.array(self.size)\n",
             "        return 0.5 * np.array(self.size) * np.array([1.0, 1.0, 1.05])\n",
             ("tests/test_obstacles.py", "tests/test_cells.py")),
    Mutation("cylinder bisection cut to 8 steps", "aubo_env/obstacles.py",
             "        steps = max(0, math.ceil(math.log2(longest / CYLINDER_TOLERANCE)) - 1)"
             " if longest > 0.0 else 0\n",
             "        steps = min(8, max(0, math.ceil(math.log2(longest / CYLINDER_TOLERANCE)) - 1))\n",
             ("tests/test_obstacles.py", "tests/test_cells.py")),
    # Ends given as poses (aubo_env/pose_goals.py, scenario.py, optimizers/planning/branches.py).
    Mutation("IK candidates in collision kept", "aubo_env/pose_goals.py",
             "        if clearance.min() < 0:\n",
             "        if False:  # no collision filter\n",
             ("tests/test_pose_goals.py",)),
    Mutation("default IK branch the one with the largest bound", "aubo_env/scenario.py",
             "    bound, pick = combos[0]\n",
             "    bound, pick = combos[-1]\n",
             ("tests/test_pose_goals.py",)),
    Mutation("branch probing skips the choices that could win", "optimizers/planning/branches.py",
             "        if best is not None and least >= best[0]:\n",
             "        if best is not None and least < best[0]:\n",
             ("tests/test_pose_goals.py",)),
    Mutation("branch probing takes the first feasible probe", "optimizers/planning/branches.py",
             "        if found is not None and (best is None or found < best[0]):\n",
             "        if found is not None and best is None:\n",
             ("tests/test_pose_goals.py",)),
    # The continuous check's stand-in for far boxes and cylinders must stay a lower bound.
    Mutation("bounding capsule of a box half as wide", "aubo_env/cell_shapes.py",
             "        radius = float(np.linalg.norm(np.delete(half_sizes, k)))\n",
             "        radius = 0.5 * float(np.linalg.norm(np.delete(half_sizes, k)))\n",
             ("tests/test_cells.py",)),
    # Many pairs a call (issue 19, version 0.6.0).
    Mutation("the tool's boxes measured against the first shape of the cell only", "aubo_env/cell_shapes.py",
             "            theirs = tuple(a[..., s] for a in self.box)\n",
             "            theirs = tuple(a[..., np.zeros_like(s)] for a in self.box)\n",
             ("tests/test_cell_shapes.py",)),
    Mutation("a pair of boxes' edges all measured against the fixed box's size", "aubo_env/distances.py",
             "                            np.broadcast_to(half[:, None], (3, edges, n)).reshape(3, -1)], axis=1)\n",
             "                            np.broadcast_to(b_half[:, None], (3, edges, n)).reshape(3, -1)], axis=1)\n",
             ("tests/test_cell_shapes.py", "tests/test_tool.py")),
    Mutation("the arm's capsules measured against the first box of the cell only", "aubo_env/cell_shapes.py",
             "            on = shapes[k]\n", "            on = np.zeros_like(shapes[k])\n",
             ("tests/test_cell_shapes.py",)),
    Mutation("every tool box against the arm sized as the first", "aubo_env/collision.py",
             "            half = np.concatenate([np.broadcast_to(h[:, None], (3, m)) for _, _, h in frames], axis=1)\n",
             "            half = np.concatenate([np.broadcast_to(frames[0][2][:, None], (3, m)) for _ in frames], axis=1)\n",
             ("tests/test_cell_shapes.py",)),
    Mutation("the re-check's kinds beyond its reach not measured again", "aubo_env/envs/trajectory_env.py",
             "            lowest[far] = self._lowest_clearances(q, UNLIMITED_REACH)[far]\n",
             "            lowest[far] = lowest[far]\n", ("tests/test_cell_shapes.py",)),
    # Plans in about a second, and the comparison's policy rows (issues 19 and 20).
    Mutation("a stalled polish solve never stopped", "optimizers/polish.py",
             "        if trials[0] > MAX_TRIALS:\n", "        if False:\n",
             ("tests/test_polish.py::test_a_stalled_solve_stops_after_its_trial_points",)),
    Mutation("pycma loaded with scipy.stats", "optimizers/peers.py",
             '    if "cma" in sys.modules or "scipy.stats" in sys.modules or threading.active_count() > 1:\n',
             "    if True:\n",
             ("tests/test_optimizers.py::test_pycma_loads_without_scipy_stats_and_searches_the_same",)),
    Mutation("a cell library observing its cells as the sphere tasks' layout", "optimizers/library.py",
             "        index = self.candidates(observe(scenario, self.slots, self.kinds))\n",
             "        index = self.candidates(observe(scenario, 3))\n",
             ("tests/test_library.py::test_a_cell_library_proposes_the_fastest_feasible_of_its_plans_on_a_new_cell",)),
    Mutation("a policy's logged rows kept whatever its bytes", "optimizers/compare.py",
             '    return f"sha256:{digest.hexdigest()[:16]}"\n', '    return "sha256:"\n',
             ("tests/test_library.py::test_the_comparison_has_rows_for_a_policy_one_pass_and_warm_started",)),
    # The tool, the fitted envelope and the margins (issue 17).
    Mutation("the tool's shapes left out of the continuous check between samples (no reach)",
             "aubo_env/collision.py",
             '                add("obstacle: tool", 0, lever_arms(tool_points, 6), "tool_obstacle", None)\n',
             '                add("obstacle: tool", 0, lever_arms(tool_points[:0], 6), "tool_obstacle", None)\n',
             ("tests/test_tool.py", "tests/test_collision.py")),
    Mutation("the TCP offset ignored in inverse kinematics", "aubo_env/pose_goals.py",
             "        pose = tool.flange_for(pose)\n",
             "        pass  # the TCP pose taken for the flange's\n", ("tests/test_tool.py",)),
    Mutation("the TCP offset applied twice in inverse kinematics", "aubo_env/pose_goals.py",
             "        pose = tool.flange_for(pose)\n",
             "        pose = tool.flange_for(tool.flange_for(pose))\n", ("tests/test_tool.py",)),
    Mutation("the mesh fit shrunk by 5 mm", "aubo_env/envelope.py",
             '            capsules.append(Capsule(link["link"], tuple(c["a"]), tuple(c["b"]), c["radius"]))\n',
             '            capsules.append(Capsule(link["link"], tuple(c["a"]), tuple(c["b"]), c["radius"] - 0.005))\n',
             ("tests/test_envelope_fit.py",)),
    Mutation("the obstacle margin applied to the arm's own pairs again", "aubo_env/continuous.py",
             "        return np.array([self.margin, self.margin, self.self_margin])\n",
             "        return np.array([self.margin, self.margin, max(self.margin, self.self_margin)])\n",
             ("tests/test_tool.py",)),
    Mutation("any horizontal plane taken for the table, however high", "aubo_env/collision.py",
             "            and obstacle.point[2] <= 1e-12)\n",
             "            and obstacle.point[2] <= 1.0)\n", ("tests/test_cells.py",)),
    # The RL baseline's representation, warm start and loading (issue 20).
    Mutation("the pipeline ignores its warm start", "optimizers/pipeline.py",
             "        if self.x0_unit is not None:  # a warm start: first scored alone (see _tell_warm)\n",
             "        if False:  # the warm start is dropped\n", ("tests/test_modes_and_warm_start.py",)),
    Mutation("any feasible warm start taken, a slow way round too", "optimizers/pipeline.py",
             "REFINE_WITHIN = 1.5\n", "REFINE_WITHIN = 1e9\n", ("tests/test_modes_and_warm_start.py",)),
    Mutation("a polished warm start's time not one the runs may plan again", "optimizers/pipeline.py",
             "            self._warm_cost = min(self._warm_cost, self._own_best_f)\n",
             "            self._warm_cost = np.inf\n", ("tests/test_modes_and_warm_start.py",)),
    Mutation("the runs after a warm start share what it left", "optimizers/pipeline.py",
             "        self._runs[-1] = max(self._runs[-1] - spent, 0)\n",
             "        self._runs = self.run_budgets(self.budget - spent)\n", ("tests/test_modes_and_warm_start.py",)),
    Mutation("the plan library proposes its nearest plan, not its fastest feasible one", "optimizers/library.py",
             "    best = int(np.argmin(times)) if feasible.any() else 0\n",
             "    best = 0\n", ("tests/test_library.py", "tests/test_selector.py")),
    Mutation("the PyBullet re-check skips the tool against the arm's far links", "aubo_env/sim.py",
             "        checked = {k - 1 for k in CHECKED_LINKS}\n",
             "        checked = {k - 1 for k in CHECKED_LINKS[:1]}\n", ("tests/test_tool.py",)),
    Mutation("two boxes' merged edges measured against one box", "aubo_env/distances.py",
             "        sizes = np.concatenate([np.broadcast_to(shape.half_size[:, None], (3, n)),\n",
             "        sizes = np.concatenate([np.broadcast_to(half[:, None], (3, n)),\n",
             ("tests/test_tool.py", "tests/test_cell_shapes.py")),
    Mutation("the modes action without the rest-to-rest base", "aubo_env/modes.py",
             "    return base_offsets(start, goal, k)[None] + np.einsum(\"km,nmj->nkj\", sine_basis(k), coefficients)\n",
             "    return np.einsum(\"km,nmj->nkj\", sine_basis(k), coefficients)\n",
             ("tests/test_modes_and_warm_start.py",)),
    Mutation("a policy's algorithm read from its file name again", "optimizers/rl.py",
             "    algo = algorithm_of(path)\n",
             "    algo = Path(path).stem.split(\"_\")[0]\n", ("tests/test_modes_and_warm_start.py",)),
    Mutation("a policy's kept env settings ignored (a modes policy read as raw via points)",
             "optimizers/planning/policy.py",
             "    trained = dict(getattr(policy, \"aubo_env_kwargs\", None) or {})\n",
             "    trained = {}\n", ("tests/test_imitation.py",)),
    # The budget, the probes and the clock (issue 19).
    Mutation("branch probes outside the budget again", "optimizers/planning/core.py",
             "    search_budget = int(budget) - (ik_record or {}).get(\"probe_episodes\", 0)\n",
             "    search_budget = int(budget)\n", ("tests/test_budget_and_time.py",)),
    Mutation("branch probes resumed without their checkpoints", "optimizers/planning/branches.py",
             "checkpoint=probe_checkpoint(checkpoint, index), resume=resume, run_key=key,",
             "checkpoint=probe_checkpoint(checkpoint, index), resume=False, run_key=key,",
             ("tests/test_budget_and_time.py",)),
    Mutation("the time limit ignored", "optimizers/driver.py",
             "            if deadline is not None and batches and time.monotonic() >= deadline:\n",
             "            if False:  # no deadline\n", ("tests/test_budget_and_time.py",)),
    Mutation("BLAS left to its own threads in the search loop", "optimizers/driver.py",
             "    blas = threadpool_limits(limits=1, user_api=\"blas\")\n",
             "    blas = threadpool_limits(limits=None, user_api=\"blas\")\n", ("tests/test_budget_and_time.py",)),
    # The observation of the all-kinds layout: a box's half sizes are its size / 2.
    Mutation("observation gives a box's full size as its half sizes", "aubo_env/envs/trajectory_env.py",
             '"box": lambda o: 0.5 * np.asarray(o.size),',
             '"box": lambda o: np.asarray(o.size),',
             ("tests/test_cells.py",)),
    # Guarantees of issue 21 that no test held.
    Mutation("a box accepts NaN or inf in its size", "aubo_env/obstacles.py",
             "        if not np.all(np.isfinite(size)) or np.any(size <= 0.0):\n",
             "        if np.any(size <= 0.0):  # NaN and inf are not <= 0: they pass\n",
             ("tests/test_obstacles.py",)),
    Mutation("an orientation given twice (rpy_deg and rpy) is taken", "aubo_env/files.py",
             "    if len(given) > 1:\n",
             "    if False:  # the first of the keys given wins\n",
             ("tests/test_pose_goals.py", "tests/test_obstacles.py")),
    Mutation("a checkpoint with no run key is resumed as this run", "optimizers/driver.py",
             '        stored = state.get("run_key")\n',
             '        stored = state.get("run_key") or run_key  # an older checkpoint taken as this run\'s\n',
             ("tests/test_optimizers.py",)),
    Mutation("the pipeline's CMA-ES stage starts from the base motion", "optimizers/pipeline.py",
             "            self._center = self._best_offsets.copy()\n",
             "            self._center = base_offsets(self.start_q, self.goal_q, self.num_via)\n",
             ("tests/test_pipeline.py",)),
    # Whole cycles (issue 18).
    Mutation("the approach and retreat lines left out of the search", "aubo_env/cycle_episode.py",
             "        off_line = ratio > cfg.line_slack\n",
             "        off_line = ratio > np.inf\n", ("tests/test_cycle.py",)),
    Mutation("an approach line along the tool's +z instead of into it", "aubo_env/cycle_legs.py",
             "    far = pose[:3, 3] - d * z\n",
             "    far = pose[:3, 3] + d * z\n", ("tests/test_cycle.py",)),
    Mutation("the dwells left out of the cycle time", "aubo_env/cycle_episode.py",
             "        cost = sum(leg[\"cost\"] for leg in legs) + self.cycle.dwell_s\n",
             "        cost = sum(leg[\"cost\"] for leg in legs)\n", ("tests/test_cycle.py",)),
    Mutation("the cycle pipeline searches the first leg only", "optimizers/cycle_pipeline.py",
             "                if self._leg >= len(self.legs):\n",
             "                if self._leg >= min(1, len(self.legs)):\n", ("tests/test_cycle.py",)),
    Mutation("a repeated leg block's score given to the wrong rows", "aubo_env/cycle_episode.py",
             "            legs.append({key: value[inverse.reshape(-1)] for key, value in out.items()})\n",
             "            legs.append({key: value[np.sort(inverse.reshape(-1))] for key, value in out.items()})\n",
             ("tests/test_cycle.py",)),
    Mutation("the cycle's first branch probe taken as the winner (the probe loop cycles share)",
             "optimizers/planning/branches.py",
             "        if found is not None and (best is None or found < best[0]):\n",
             "        if found is not None and best is None:\n",
             ("tests/test_cycle.py",)),
    Mutation("an objective's cached episode shared by a cycle's branch assignments", "optimizers/objective.py",
             "                   repr(getattr(self.scenario, \"pick\", None)), repr(sorted(",
             "                   repr(sorted(", ("tests/test_cycle.py",)),
    # The polish (issue 19).
    Mutation("the polish's clearance gradients of the wrong sign", "optimizers/polish.py",
             "            grad = np.stack(moves, axis=1) / _EPS\n",
             "            grad = -np.stack(moves, axis=1) / _EPS\n", ("tests/test_polish.py",)),
    Mutation("the polish stage never starts", "optimizers/pipeline.py",
             "        if self.polish is not None and np.isfinite(self._own_best_f):\n",
             "        if False and np.isfinite(self._own_best_f):\n", ("tests/test_polish.py",)),
    Mutation("the polish's spline rows with the wrong velocity", "optimizers/polish.py",
             "        qd = c[:, 1] + t * (2.0 * c[:, 2] + 3.0 * t * c[:, 3])\n",
             "        qd = c[:, 1] + t * (c[:, 2] + 3.0 * t * c[:, 3])\n", ("tests/test_polish.py",)),
    Mutation("the cycle legs' polish without their approach and retreat lines", "optimizers/cycle_polish.py",
             "                              fractions=fractions, lines=tuple(lines), certify=certify)\n",
             "                              fractions=fractions, lines=(), certify=certify)\n", ("tests/test_cycle_polish.py",)),
    Mutation("the cycle legs' polish never starts", "optimizers/cycle_pipeline.py",
             "                if self._polish_next(POLISH_DELTA):\n",
             "                if False:\n", ("tests/test_cycle_polish.py",)),
    Mutation("the cycle legs' polish with equal segment times", "optimizers/cycle_polish.py",
             "        fractions = durations[0] / durations[0].sum()\n",
             "        fractions = np.full(durations.shape[1], 1.0 / durations.shape[1])\n",
             ("tests/test_cycle_polish.py",)),
    Mutation("the polish's solves not certified by the caller's check", "optimizers/polish.py",
             "        if ok and certify is not None and not certify(new[:-1].reshape(n_free, 6)):\n",
             "        if False:\n", ("tests/test_polish.py", "tests/test_cycle_polish.py")),
    Mutation("the pipeline's runs after the first skipped", "optimizers/pipeline.py",
             "        if self._run < len(self._runs):\n",
             "        if False:\n", ("tests/test_polish.py",)),
    Mutation("the polish without its segments' inner velocity peaks", "optimizers/polish.py",
             "                       {\"type\": \"ineq\", \"fun\": peaks_fun, \"jac\": peaks_jac},\n",
             "", ("tests/test_polish.py",)),
    Mutation("the polish's velocity peaks at the segments' starts", "optimizers/polish.py",
             "        t = np.clip(t, 0.0, self.h[:, None])[:, :, None]  # (S, 6, 1)\n",
             "        t = 0.0 * np.clip(t, 0.0, self.h[:, None])[:, :, None]  # (S, 6, 1)\n", ("tests/test_polish.py",)),
    # The plan selector (optimizers/selector.py, aubo_env/envs/wrappers.py).
    Mutation("a stored plan's index steps the env with the first plan", "aubo_env/envs/wrappers.py",
             "        return self.plans[int(index[0])]\n",
             "        return self.plans[0]\n", ("tests/test_selector.py",)),
    Mutation("the selector fitted to the infeasible plans", "optimizers/selector.py",
             "    return feasible.astype(np.float32), feasible.any(axis=1)\n",
             "    return (~feasible).astype(np.float32), feasible.any(axis=1)\n", ("tests/test_selector.py",)),
    Mutation("a kept chunk of scores scored again", "optimizers/selector.py",
             "    todo = [c for c in chunks if not _kept(folder, c, mark)]\n",
             "    todo = list(chunks)\n", ("tests/test_selector.py",)),
    Mutation("a selector's zip loaded as a plain policy", "optimizers/rl.py",
             "    if getattr(model, \"aubo_stored_plans\", None) is not None:  # a selector over stored plans\n",
             "    if False:\n", ("tests/test_selector.py",)),
    Mutation("a kept chunk of scores read back for other plans", "optimizers/selector.py",
             "                and data[\"seeds\"].tolist() == chunk)\n",
             "                or data[\"seeds\"].tolist() == chunk)\n", ("tests/test_selector.py",)),
    Mutation("the CMA-ES box transformation without its quadratic margin at 0", "optimizers/peers.py",
             "    y[idx] = lb + (y[idx] - (lb - al)) ** 2 / 4 / al\n",
             "    y[idx] = np.maximum(y[idx], lb)\n", ("tests/test_optimizers.py",)),
    Mutation("CMA-ES without the maximal step its bounds set", "optimizers/peers.py",
             "        options.update({\"maxstd\": MAXSTD_BOUNDRANGE} if self._batched else {\"bounds\": [0.0, 1.0]})\n",
             "        options.update({} if self._batched else {\"bounds\": [0.0, 1.0]})\n",
             ("tests/test_optimizers.py",)),
    Mutation("the likely selector takes the most likely plan whatever its threshold", "optimizers/selector.py",
             "            if likely.size:\n                times = motion_times(",
             "            if likely.size and False:\n                times = motion_times(",
             ("tests/test_selector.py::test_a_likely_selector_takes_the_fastest_of_its_likely_plans",)),
    Mutation("motion times left at the actions' own segment times (never scaled to the limits)",
             "aubo_env/episode.py",
             "    return timed(knots, durations, limits, config.timing)[1].sum(axis=1)\n",
             "    return durations.sum(axis=1)\n",
             ("tests/test_trajectory.py::test_motion_times_are_the_least_times_within_the_limits",)),
    Mutation("the polish left to the process's BLAS threads", "optimizers/polish.py",
             '    with threadpool_limits(limits=1, user_api="blas"):\n',
             '    with threadpool_limits(limits=None, user_api="blas"):\n',
             ("tests/test_cycle_polish.py::test_a_polish_called_directly_is_the_same_on_one_and_two_blas_threads",)),
]


class MutationError(RuntimeError):
    """A mutation that cannot be applied: its old text is not found exactly once."""


def copy_repository(dest: Path) -> None:
    """The tracked and the new (not ignored) files of the work tree, as they are now."""
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                            cwd=ROOT, capture_output=True, check=True).stdout.decode().split("\0")
    for name in filter(None, listed):
        source = ROOT / name
        if source.is_file():  # a tracked file deleted in the work tree is skipped
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)


def apply(mutation: Mutation, tree: Path, dry_run: bool = False) -> None:
    """Mutate the copy in ``tree`` (with ``dry_run``, only check that it can be done)."""
    file = tree / mutation.path
    if not file.is_file():
        raise MutationError(f"{mutation.name!r}: {mutation.path} does not exist")
    text = file.read_text()
    count = text.count(mutation.old)
    if count != 1:
        raise MutationError(f"{mutation.name!r}: the old text occurs {count} times in {mutation.path} "
                            f"(needs exactly 1): {mutation.old!r}")
    if not dry_run:
        file.write_text(text.replace(mutation.old, mutation.new))


def environment(tree: Path) -> dict[str, str]:
    # The copy first on the path, for the tests and for every subprocess they start: the
    # project's editable install would otherwise bring back the unmutated code.
    path = os.pathsep.join(filter(None, [str(tree), os.environ.get("PYTHONPATH")]))
    env = dict(os.environ, PYTHONPATH=path, PYTHONDONTWRITEBYTECODE="1")
    probe = "import aubo_env, optimizers; print(aubo_env.__file__); print(optimizers.__file__)"
    where = subprocess.run([sys.executable, "-c", probe], cwd=tree.parent, env=env, capture_output=True,
                           text=True)
    if where.returncode != 0 or any(not Path(p).resolve().is_relative_to(tree.resolve())
                                    for p in where.stdout.split()):
        raise MutationError(f"the copy in {tree} does not import its own packages: "
                            f"{where.stdout}{where.stderr}")
    return env


def run_tests(tree: Path, tests: tuple[str, ...]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests],
                          cwd=tree, env=environment(tree), capture_output=True, text=True)


def last_lines(done: subprocess.CompletedProcess, n: int = 15) -> str:
    return "\n".join((done.stdout + done.stderr).strip().splitlines()[-n:])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    parser.add_argument("--only", action="append", metavar="NAME", help="run this mutation (repeatable)")
    args = parser.parse_args(argv)
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name}  [{m.path}; {' '.join(m.tests)}]")
        return 0
    selected = MUTATIONS
    if args.only:
        names = {m.name for m in MUTATIONS}
        unknown = [n for n in args.only if n not in names]
        if unknown:
            parser.error(f"unknown mutation(s) {unknown}; --list shows {sorted(names)}")
        selected = [m for m in MUTATIONS if m.name in args.only]

    with tempfile.TemporaryDirectory(prefix="aubo_mutations_") as tmp:
        pristine = Path(tmp) / "pristine"
        copy_repository(pristine)
        for m in selected:  # every old text is checked before anything runs
            apply(m, pristine, dry_run=True)
        tests = tuple(dict.fromkeys(t for m in selected for t in m.tests))
        baseline = run_tests(pristine, tests)
        if baseline.returncode != 0:
            print(f"the unmutated copy fails its tests ({' '.join(tests)}):\n{last_lines(baseline)}",
                  file=sys.stderr)
            return 2
        rows = []
        for m in selected:
            tree = Path(tmp) / "mutant"
            shutil.copytree(pristine, tree)
            apply(m, tree)
            done = run_tests(tree, m.tests)
            shutil.rmtree(tree)
            # pytest exits 1 when tests fail; anything else (a collection error, no tests)
            # is no verdict at all.
            verdict = {0: "survived", 1: "killed"}.get(done.returncode,
                                                       f"error (pytest exit {done.returncode})")
            rows.append((m.name, m.path, verdict))
            if verdict != "killed":
                print(f"{m.name}: {verdict}\n{last_lines(done)}", file=sys.stderr)
    width = max(len(r[0]) for r in rows), max(len(r[1]) for r in rows)
    print(f"{'mutation':<{width[0]}}  {'file':<{width[1]}}  verdict")
    for name, path, verdict in rows:
        print(f"{name:<{width[0]}}  {path:<{width[1]}}  {verdict}")
    return 0 if all(r[2] == "killed" for r in rows) else 1


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except MutationError as error:
        raise SystemExit(f"mutations: {error}") from None
