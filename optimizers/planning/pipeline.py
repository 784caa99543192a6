"""The planning pipeline: BKA over a few smooth detours, CMA-ES over the whole spline, an SLSQP polish.

[`PlanPipeline`][optimizers.planning.pipeline.PlanPipeline] is one ask/tell optimiser (an
[`AskTell`][optimizers.search.base.AskTell],
so [`minimize`][optimizers.search.driver.minimize], executors, checkpoints and seeds work as for
any other) over the action box of a fixed fine episode: K = 6 via points,
``timing="min_feasible"`` with every timing value 0 (equal segment times, the whole motion
scaled to the least time within the limits) and a 1 mm clearance margin
([`pipeline_env_kwargs`][optimizers.planning.pipeline.pipeline_env_kwargs]).

Representation.  Via point k sits at phase ``s_k = k / (K+1)``, at

    q_k = start + rr(s_k) (goal - start) + sum_b B[k, b] c[b, :]          (rad)

with ``rr`` the rest-to-rest bang-bang progress and ``B`` a basis of smooth deformations
(`aubo_env.motion.modes`): detours ``bump(s, p)`` peaking at p = 0.35, 0.5, 0.65
for the global stage, sine modes m = 1..K scaled 1/m^2 for the refinement.  The action is
``(q_k - line_k) / via_range``, clipped to [-1, 1]; the map is affine.

Runs and stages.  The budget is split into `RESTARTS` runs, each from the base
motion; the fastest run's plan is kept, and the runs stop once one plans the best time
found before it again (within `AGREE`; a branch probe's plan counts).  Each run:

1. **BKA** (the authors' reference form, pop 30) over the 18 detour coefficients, box
   +-0.5 rad around the base: the global search, which picks the way round the obstacles.
2. **CMA-ES** (pycma, twice its default population) over the K x 6 sine coefficients,
   box +-1 rad / m^2 around stage 1's best: it settles the way round.
3. **SLSQP polish** (`Polisher`): the least time along that
   way round.  Its candidate is scored by the episode like any other action; one the
   episode refuses is polished again keeping 0.5 mm more (`POLISH_TRIES` a run).

Why each stage, and what the alternatives measured, is on the docs' pipeline page.
Everything is deterministic given the seed (stage seeds come from the pipeline's own
generator; pycma's global-generator draws are checkpointed by ``minimize``), and the
object pickles.
"""

from __future__ import annotations

import numpy as np

from aubo_env.motion.modes import base_offsets, bump_basis, sine_basis
from optimizers.planning.polish import polish_tries
from optimizers.planning.polisher import Polisher
from optimizers.search.base import AskTell
from optimizers.search.bka import BlackWingedKite
from optimizers.search.peers import CMAES, import_cma

#: Fine via points of the default episode.
NUM_VIA_POINTS = 6
#: The fewest via points the pipeline plans: its detours and sine modes move via points.
MIN_VIA_POINTS = 1
#: Clearance margin (m) of the default episode: the optimum touches the obstacle.
CLEARANCE_MARGIN = 0.001
#: A warm start within this factor of the bang-bang bound is polished before the runs (a
#: slower one is only scored: polishing a slow way round gives a slow plan, at the polish's
#: cost in seconds).  Our plans of random tasks end 1.02-1.05x the bound, the paper task's
#: 1.16x; a policy's motion at twice the bound had found a slow way round
#: (benchmarks/results/warm_start.md).
REFINE_WITHIN = 1.5

#: Independent runs of the default pipeline (`make_pipeline`),
#: each with an equal share of the budget, polished; the best is kept.  With the polish a
#: short run plans as well as a long one along its way round, and which way round a run
#: finds varies with the seed.  Measured at 3,030 episodes, seeds 0-4, medians: hard-06 1.3528 s
#: in one run, 1.2496 s in three; hard-07 1.4036 and 1.3949 s (``benchmarks/results/
#: plan_quality.md`` has today's figures).  Without the polish a short run ends far up
#: CMA-ES's valley, and the default is one run.
RESTARTS = 3

#: The default pipeline's runs stop once a run ends within this fraction of the best time
#: planned before it (by an earlier run, or by a probe of the same task,
#: `PlanPipeline.known_costs`): the same plan found twice from independent starts.
#: Measured on the plan-quality tasks (95 plans, seeds as ``benchmarks/plan_quality.py``'s
#: default rows, 5 cm capsules and the fitted arm, 3 runs each, replayed): at 1e-5 the rule
#: ends 37 of the 270 runs early and changes three plans, by at most 0.04% (the fitted arm's
#: paper task, seed 0: 0.70103 s for 0.70073 s); at 1e-4 hard-06's seed 0 stops at 1.3536 s
#: where its third run plans 1.3271 s.
AGREE = 1e-5

#: Candidates the polish may offer (each one episode): the first keeps POLISH_DELTA (m) above the
#: margins at the samples; one the certified check refuses, again with POLISH_DELTA_STEP more.
POLISH_TRIES = 3
POLISH_DELTA, POLISH_DELTA_STEP = 0.001, 0.0005


def pipeline_env_kwargs(num_via_points: int = NUM_VIA_POINTS,
                        clearance_margin: float = CLEARANCE_MARGIN, self_margin: float = 0.0) -> dict:
    """The env / [`EpisodeObjective`][optimizers.search.objective.EpisodeObjective] keyword arguments the
    pipeline needs: K via points, ``timing="min_feasible"``, the margins (m)."""
    return {"num_via_points": int(num_via_points), "timing": "min_feasible",
            "clearance_margin": float(clearance_margin), "self_margin": float(self_margin)}


class PlanPipeline(AskTell):
    """BKA over smooth detours, then CMA-ES over all sine modes (see the module docstring).

    ``start``, ``goal`` (6,) rad: the task's, for the base motion.  ``stages``: a tuple of
    (kind, fraction, half-width) with kind ``"bka-bumps"`` or ``"cmaes-sines"``,
    ``fraction`` of a run's budget, ``half-width`` (rad) of the coefficient box.
    ``via_range`` (rad) must be the env's (default pi/2).  ``polish``: the last stage of each
    run (`Polisher`, or None); ``restarts``: the runs the budget
    is split into, each from the base motion, the best kept.  The caller's bounds must be
    the env's action box, (7K+1) x [-1, 1].
    """

    name = "pipeline"
    #: End after a taken warm start's polish when it gains (the fast path, `optimizers.learn.fast`).
    stop_after_warm: bool = False
    #: A ``time.monotonic()`` instant at which a polish ends its solves (the driver's deadline).
    polish_deadline: float | None = None

    def __init__(self, start: np.ndarray, goal: np.ndarray, num_via_points: int = NUM_VIA_POINTS,
                 stages: tuple = (("bka-bumps", 0.3, 0.5), ("cmaes-sines", 0.7, 1.0)),
                 via_range: float = np.pi / 2, pop: int = 30, refine_below: float = np.inf,
                 polish: Polisher | None = None, restarts: int = 1,
                 agree: float | None = None, feasible_up_to: float = np.inf) -> None:
        self.start_q = np.asarray(start, dtype=float).copy()
        self.goal_q = np.asarray(goal, dtype=float).copy()
        if self.start_q.shape != (6,) or self.goal_q.shape != (6,):
            raise ValueError("start and goal must have shape (6,)")
        if int(num_via_points) != num_via_points or num_via_points < MIN_VIA_POINTS:
            raise ValueError(f"num_via_points must be a whole number >= {MIN_VIA_POINTS}, "
                             f"got {num_via_points}")
        for kind, fraction, width in stages:
            if kind not in ("bka-bumps", "cmaes-sines"):
                raise ValueError(f"unknown stage kind {kind!r}")
            if not (0 < fraction <= 1 and width > 0):
                raise ValueError(f"stage {kind}: fraction must be in (0, 1], half-width > 0")
        self.num_via = int(num_via_points)
        self.stages = tuple((str(k), float(f), float(w)) for k, f, w in stages)
        if any(kind == "cmaes-sines" for kind, _, _ in self.stages):
            import_cma()  # its import is paid here, not mid-search
        self.via_range, self.pop = float(via_range), int(pop)
        #: A warm start ``x0`` scoring at or below this (s) is polished before the runs
        #: (`_tell_warm`); `make_pipeline` sets it to a
        #: feasible plan within `REFINE_WITHIN` of the bang-bang bound.
        self.refine_below = float(refine_below)
        #: The last stage, after the search: a gradient polish of the best (None: none).
        self.polish = polish
        if int(restarts) != restarts or restarts < 1:
            raise ValueError(f"restarts must be a whole number >= 1, got {restarts}")
        #: Independent runs of the stages (each with its share of the budget, from the base
        #: motion, polished), the best of them kept.
        self.restarts = int(restarts)
        if agree is not None and not (np.isfinite(agree) and agree >= 0):
            raise ValueError(f"agree must be None or a fraction >= 0, got {agree}")
        #: Runs stop once one ends within this fraction of the best time planned before it
        #: (`AGREE`; None: every run runs).
        self.agree = None if agree is None else float(agree)
        #: The highest cost (s) of a feasible plan (the episode's T_max): runs agree only on
        #: feasible plans.
        self.feasible_up_to = float(feasible_up_to)
        #: Times (s) of plans of this very task already found by another search of this
        #: pipeline (a branch probe): a run that plans one again ends the search (so does a
        #: run that plans a polished warm start's time again).
        self.known_costs: tuple = ()
        if polish is not None and polish.num_via != self.num_via:
            raise ValueError(f"the polish plans {polish.num_via} via points, the pipeline {self.num_via}")

    @property
    def stage_names(self) -> list[str]:
        """The stages' kinds in order, the polish last when there is one."""
        return [kind for kind, _, _ in self.stages] + (["sqp-polish"] if self.polish is not None else [])

    def takes_warm_start(self, cost: float) -> bool:
        """Whether a warm start scoring ``cost`` (s) is taken (polished before the runs,
        its time one the runs may plan again to stop): at or below
        [`refine_below`][optimizers.planning.pipeline.PlanPipeline.refine_below]."""
        return bool(cost <= self.refine_below)

    @property
    def took_warm_start(self) -> bool:
        """Whether this search took its warm start
        ([`takes_warm_start`][optimizers.planning.pipeline.PlanPipeline.takes_warm_start])."""
        return bool(self._warm_taken)

    # -- the map from stage coordinates to actions ---------------------------------------
    def stage_basis(self, kind: str) -> np.ndarray:
        """(K, b) basis of a stage kind."""
        return bump_basis(self.num_via) if kind == "bka-bumps" else sine_basis(self.num_via)

    def actions(self, offsets: np.ndarray) -> np.ndarray:
        """Via-point offsets from the straight line (n, K, 6) rad -> actions (n, 7K+1)."""
        n = offsets.shape[0]
        a = np.zeros((n, 7 * self.num_via + 1))
        a[:, : 6 * self.num_via] = np.clip(offsets.reshape(n, -1) / self.via_range, -1.0, 1.0)
        return a

    def _offsets(self, z: np.ndarray) -> np.ndarray:
        """Stage coordinates z (n, b*6) in [-1, 1] -> offsets (n, K, 6) rad."""
        coef = z.reshape(len(z), -1, 6) * self._width
        return self._center[None] + np.einsum("kb,nbj->nkj", self._basis, coef)

    # -- AskTell -------------------------------------------------------------------------
    def _setup(self) -> None:
        if self.dim != 7 * self.num_via + 1:
            raise ValueError(f"the pipeline plans {self.num_via} via points: the action box has "
                             f"{7 * self.num_via + 1} dimensions, got {self.dim}")
        if not (np.all(self.lower == -1.0) and np.all(self.upper == 1.0)):
            raise ValueError("the pipeline's bounds must be the env's action box [-1, 1]")
        self._runs = self.run_budgets(self.budget)
        self._run = 0
        self._budgets = self.stage_budgets(self._runs[0])
        self._stage = -1
        self._stage_evals = 0
        self._center = base_offsets(self.start_q, self.goal_q, self.num_via)
        self._best_offsets = self._center.copy()
        self._own_best_f = np.inf
        self._z = None
        self._warm, self._warm_taken = None, False
        self._warm_cost = np.inf  # a taken warm start's time once polished: the runs may plan it again
        self._polish_offsets = None  # what the polish starts from, then its candidate while scored
        self._polish_delta, self._polish_done = POLISH_DELTA, False
        self._polish_first = False  # a taken warm start is polished before the runs
        #: Each polish try: its clearance at the samples (m), its cost and its work.
        self.polish_record: list[dict] = []
        #: Each run's best time (s; inf: none feasible) and the evaluations when it ended.
        self.run_record: list[dict] = []
        #: Why the runs ended before the budget, or None.
        self.converged: str | None = None
        if self.x0_unit is not None:  # a warm start: first scored alone (see _tell_warm)
            self._warm = self.x0_unit[: 6 * self.num_via].reshape(self.num_via, 6) * 2.0 - 1.0
            self._warm = self._warm * self.via_range
            self._sub, self.batch_size = None, 1
            return
        self._next_stage()
        if self._sub is None:
            least, every = self.least_budgets()
            raise ValueError(f"budget {self.budget} is too small for the pipeline: the least budget is "
                             f"{least} (one batch of a stage; every stage runs from {every})")

    def run_budgets(self, budget: int, runs: int | None = None) -> list[int]:
        """Each run's share of ``budget`` evaluations (equal; the first ones take one more
        each for the rounding); ``runs`` defaults to
        [`restarts`][optimizers.planning.pipeline.PlanPipeline.restarts]."""
        runs = self.restarts if runs is None else int(runs)
        each, extra = divmod(int(budget), runs)
        return [each + 1] * extra + [each] * (runs - extra)

    def stage_budgets(self, budget: int) -> list[int]:
        """Each search stage's share of one run's ``budget`` evaluations (the last takes the
        rounding), after the polish's `POLISH_TRIES` when there is one."""
        if self.polish is not None:
            budget = max(int(budget) - POLISH_TRIES, 0)
        fractions = np.array([f for _, f, _ in self.stages])
        budgets = np.floor(budget * fractions / fractions.sum()).astype(int)
        budgets[-1] = budget - budgets[:-1].sum()
        return [int(b) for b in budgets]

    def stage_batch(self, kind: str) -> int:
        """Evaluations in one batch (population) of a stage of ``kind``."""
        if kind == "bka-bumps":
            return self.pop
        dim = self.stage_basis(kind).shape[1] * 6
        return 2 * (4 + int(3 * np.log(dim)))  # twice pycma's default

    def least_budgets(self) -> tuple[int, int]:
        """The least budget with which a stage runs a batch (a stage whose share is below
        one batch is skipped), and the least with which every stage does (in the first run:
        a later one may have one episode less)."""
        batches = [self.stage_batch(kind) for kind, _, _ in self.stages]
        least = every = None
        budget = 0
        while every is None:  # each share grows without bound with the budget: this ends
            budget += 1
            fits = [b >= n for b, n in zip(self.stage_budgets(self.run_budgets(budget)[0]), batches,
                                           strict=True)]
            least = least or (budget if any(fits) else None)
            every = budget if all(fits) else None
        return least, every

    def _make_sub(self, kind: str) -> AskTell:
        if kind == "bka-bumps":
            return BlackWingedKite(pop=self.stage_batch(kind))
        return CMAES(popsize=self.stage_batch(kind), sigma0=0.3)

    def _next_stage(self) -> None:
        """Start the next stage that fits its budget, centred on the best so far."""
        self._sub = None
        while self._stage + 1 < len(self.stages):
            self._stage += 1
            kind, _, width = self.stages[self._stage]
            self._center = self._best_offsets.copy()
            self._basis = self.stage_basis(kind)
            self._width = width
            dim = self._basis.shape[1] * 6
            sub = self._make_sub(kind)
            seed = int(self.rng.integers(2**31))
            budget = self._budgets[self._stage]
            x0 = None if self._stage == 0 else np.zeros(dim)
            try:
                sub.start(np.tile([-1.0, 1.0], (dim, 1)), seed, budget, x0)
            except ValueError:  # the stage's budget is below one population: skip it
                continue
            self._sub = sub
            self.batch_size = sub.batch_size
            return
        # The run's search is over (this runs once, after its last stage): polish what it found.
        if self.polish is not None and np.isfinite(self._own_best_f):
            self._polish_next(self._best_offsets, POLISH_DELTA)
            return
        self._end_run()

    def _end_run(self) -> None:
        """Start the next run from the base motion, or end: after the last run, or once a
        run has planned the best time found before it again
        ([`agree`][optimizers.planning.pipeline.PlanPipeline.agree]).  The best of the
        runs needs no keeping here: it is the base class's ``best_x``, over every evaluation
        told."""
        cost = float(self._own_best_f)
        feasible = self.feasible_up_to
        earlier = {"a branch probe": min((c for c in self.known_costs if c <= feasible), default=np.inf),
                   "the warm start": self._warm_cost if self._warm_cost <= feasible else np.inf,
                   "an earlier run": min((r["cost"] for r in self.run_record if r["cost"] <= feasible),
                                         default=np.inf)}
        self.run_record.append({"run": self._run, "cost": cost, "evaluations": int(self.evaluations)})
        self._run += 1
        by = min(earlier, key=earlier.get)  # the first of equals, in the order above
        best = earlier[by]
        if (self.agree is not None and self._run < len(self._runs) and np.isfinite(best)
                and abs(cost - best) <= self.agree * best):
            self.converged = (f"run {self._run} of {len(self._runs)} planned {cost:.4f} s, within "
                              f"{self.agree:g} of {by}'s {best:.4f} s: the runs stopped after "
                              f"{self.evaluations} of {self.budget} evaluations")
            self._run = len(self._runs)
        if self._run < len(self._runs):
            self._start_run()
            return
        self.batch_size = self.budget + 1  # nothing left: minimize stops

    def _start_run(self) -> None:
        """Run `_run` from the base motion, with its share of the budget."""
        self._stage = -1
        self._center = base_offsets(self.start_q, self.goal_q, self.num_via)
        self._best_offsets, self._own_best_f = self._center.copy(), np.inf
        self._budgets = self.stage_budgets(self._runs[self._run])
        self._next_stage()

    def _polish_next(self, offsets: np.ndarray, delta: float) -> None:
        """The next batch is one polish candidate: ``offsets`` (K, 6) rad polished keeping
        ``delta`` m above the margins at the samples (worked out when asked, so that its
        seconds count as the polish's)."""
        if self.evaluations + 1 > self.budget:  # no room for it, nor for another run
            self._run = len(self._runs) - 1
            self._end_run()
            return
        self._polish_offsets, self._polish_delta, self.batch_size = offsets, float(delta), 1

    def _ask_unit(self) -> np.ndarray:
        if self._warm is not None:  # the warm start, alone
            return (self.actions(self._warm[None]) + 1.0) / 2.0
        if self._polish_offsets is not None:  # the polish's candidate, alone
            tag = {"run": self._run, **({"of": "warm start"} if self._polish_first else {})}
            candidate_of = self.polish.candidate if self.polish_deadline is None else (
                lambda offsets, delta: self.polish.candidate(offsets, delta, deadline=self.polish_deadline))
            candidate = polish_tries(candidate_of, self._polish_offsets, self._polish_delta,
                                     self._run_tries(), POLISH_TRIES, POLISH_DELTA_STEP, self.polish_record,
                                     tag)
            # No candidate: the best is asked again (one episode), and the polish ends.
            self._polish_offsets = self._best_offsets if candidate is None else candidate
            self._polish_done = candidate is None
            return (self.actions(self._polish_offsets[None]) + 1.0) / 2.0
        self._z = self._sub.ask()
        return (self.actions(self._offsets(self._z)) + 1.0) / 2.0

    def _tell_warm(self, f: float) -> None:
        """After the warm start's own score.  The runs are then the cold pipeline's own
        (the same seeds and shares; the warm start's episodes come off the last run's), so
        the warm start can only add a plan to theirs.  A taken one (a feasible plan at or
        below [`refine_below`][optimizers.planning.pipeline.PlanPipeline.refine_below]) is first polished, on
        its own way round, and its time
        joins the times the runs may plan again to stop
        ([`agree`][optimizers.planning.pipeline.PlanPipeline.agree]): a good warm start
        is at its least time in a few episodes, and the first run that plans it again ends
        the search.  Measured on the held-out tasks of ``benchmarks/results/warm_start.md``:
        the plan library's 26 taken warm starts were within 1% of the cold run's final time
        at their second episode and ended the search in half the cold runs' episodes
        (version 0.3.1 refined the polished warm start with the whole budget instead)."""
        taken = self.takes_warm_start(f)
        self._runs = self.run_budgets(self.budget)
        spent = 1 + (POLISH_TRIES if taken and self.polish is not None else 0)
        self._runs[-1] = max(self._runs[-1] - spent, 0)
        self._budgets = self.stage_budgets(self._runs[0])
        self._warm_taken = taken
        if taken:
            self._warm_cost = float(f)
        if taken and self.polish is not None:
            self._own_best_f, self._best_offsets = float(f), self._warm
            self._warm, self._polish_first = None, True
            self._polish_next(self._best_offsets, POLISH_DELTA)
            return
        self._warm = None
        self._next_stage()

    def _tell_unit(self, unit: np.ndarray, f: np.ndarray) -> None:
        if self._warm is not None:
            self._tell_warm(float(f[0]))
            return
        if self._polish_offsets is not None:
            self._tell_polish(float(f[0]))
            return
        i = int(np.argmin(f))
        if f[i] < self._own_best_f:  # the same rule as the base class's best_x
            self._own_best_f = float(f[i])
            self._best_offsets = self._offsets(self._z[i : i + 1])[0]
        self._sub.tell(self._z, f)
        self._z = None
        sub = self._sub
        if sub.evaluations + sub.batch_size > sub.budget:
            self._next_stage()

    def _tell_polish(self, f: float) -> None:
        """A faster candidate is the plan; one that is not (the certified check found it
        short of a margin between the samples) is polished again with more clearance kept,
        up to `POLISH_TRIES` candidates."""
        self.polish_record[-1]["cost"] = f
        offsets, self._polish_offsets = self._polish_offsets, None
        if f < self._own_best_f:
            self._own_best_f, self._best_offsets = f, offsets
        elif not self._polish_done and self._run_tries() < POLISH_TRIES:
            self._polish_next(offsets, self.polish_record[-1]["delta_m"] + POLISH_DELTA_STEP)
            return
        if self._polish_first:  # the warm start's polish: its time is known, now the runs
            self._polish_first, self._polish_done = False, False
            gained = self._own_best_f < self._warm_cost
            self._warm_cost = min(self._warm_cost, self._own_best_f)
            if self.stop_after_warm and gained:  # then nothing is left: minimize stops
                self.converged = (f"fast path: the warm start polished to {self._own_best_f:.4f} s in "
                                  f"{self.evaluations} evaluations; no run")
                self.batch_size = self.budget + 1
                return
            self._start_run()
            return
        self._end_run()

    def _run_tries(self) -> int:
        """This run's polish tries so far (a warm start's own polish counted apart)."""
        of = "warm start" if self._polish_first else None
        return sum(r["run"] == self._run and r.get("of") == of for r in self.polish_record)

    @property
    def stage(self) -> int:
        """Index of the running stage in
        [`stage_names`][optimizers.planning.pipeline.PlanPipeline.stage_names] (their number when done)."""
        if self._sub is not None:
            return self._stage
        if self._polish_offsets is not None:
            return len(self.stages)
        return len(self.stage_names)
