"""The cycle pipeline: one ask/tell optimiser over a whole cycle's action, leg by leg.

A cycle's legs are independent given their stops (each starts and ends at rest at a
fixed point), and its cost is the sum of theirs (`aubo_env.cycle.episode`).  So the
pipeline searches one leg's block at a time, the other legs held at their best so far:
the change in the cycle's cost is then exactly the change in that leg's.  Each leg gets a
share of the budget in proportion to its number of action values, and three stages
(`STAGES`), in the cycle's representation:

0. **The polish of the leg's base motion** (below), before its search: the base, clamped
   through its fixed knots, is often a nearly free path, and the polish with its timing
   values free takes it most of the way (the example cycle's legs 3.45 -> 1.76 s, 3.37 ->
   1.96 s, 1.91 -> 1.15 s).  A leg whose polished base is within `BOUND_WITHIN` of its
   relaxed bound ([`relaxed_bounds`][aubo_env.cycle.cycle.Cycle.relaxed_bounds]) skips its search.
1. **BKA** (the reference, pop 30), 10% of the leg's episodes, over three out-and-back
   detours per joint in each free section (peaks at phases 0.35, 0.5, 0.65, +-0.5 rad;
   mapped to the section's sine-mode coefficients) and the leg's timing values: a way
   round the obstacles, from the base motion.
2. **CMA-ES from the base motion** (pycma, twice its default popsize, sigma0 = 0.05 of its
   box, +-1 around the base), 30%, skipped when the polished base is the best (stage 3
   starts there).
3. **CMA-ES from the best so far**, the same settings, 60%: the refinement.
4. **The polish** of the leg's best (`optimizers.planning.cycle_polish`: SLSQP on its free
   sections' sine-mode values and its timing values, the lines as constraints, each clean
   solve certified by the episode), one episode per candidate, up to
   `POLISH_TRIES` a polish, two polishes' tries reserved from
   the leg's share; skipped when the search found nothing better than the polished base.

A stage ends once `STALL_BATCHES` batches in a row (`STALL_BATCHES_HELD_TIMING` under a
TCP speed limit) have not improved its leg's feasible best (converged, as the single
motion's runs stop once they agree); the budget left is not spent.

Why these stages: the docs' page on cycle legs gives the measurements.

Budget.  A leg is searched when at least one of its stages has the episodes for one
population (BKA's 30, CMA-ES's `CyclePipeline.popsize`) once its two polishes'
tries (`POLISHES_PER_LEG` x POLISH_TRIES) are kept; a stage below that is skipped.
`CyclePipeline.least_budget` is the least budget with which every leg is searched,
at it and at every budget above (the rounding of the shares is not monotone), and the
pipeline refuses any less: it never plans a leg it has not searched.

Time.  With `CyclePipeline.deadline` set (a ``time.monotonic()`` instant), each leg,
when it starts, takes the time left in proportion to its budget among the legs left, so
time a leg does not use passes on to the legs after it.  Its stages stop when its share is
spent and its best is feasible (a leg still without a feasible way keeps searching, up to
the whole deadline), `POLISH_TIME_SHARE` of the
share being left to its polish; after the deadline each remaining leg still runs one batch,
and no polish try starts.  So every leg is searched, and the best cycle found is returned;
the planner refuses one that is not feasible.

The episode scores a block that repeats across a batch once, so a batch costs about one
leg's episodes, not the whole cycle's.  It is an [`AskTell`][optimizers.search.base.AskTell] over
the cycle env's whole action box, so [`minimize`][optimizers.search.driver.minimize], executors,
checkpoints and seeds work unchanged, and any other optimiser (BKA, CMA-ES, DE, ...) can
be run over the same box instead.  Same seed, same result; the object pickles.
"""

from __future__ import annotations

import numpy as np

from aubo_env.motion.modes import bump_basis, sine_basis
from optimizers.planning.cycle_clock import LegClock
from optimizers.planning.cycle_polish import LegPolisher
from optimizers.planning.cycle_shares import (
    least_budget,
    leg_budgets,
    searches_every_leg,
    stage_budgets,
)
from optimizers.planning.pipeline import POLISH_DELTA, POLISH_DELTA_STEP, POLISH_TRIES
from optimizers.planning.polish import polish_tries
from optimizers.search.base import AskTell
from optimizers.search.bka import BlackWingedKite
from optimizers.search.peers import CMAES, import_cma

#: Each leg's stages: (kind, share of its episodes).
STAGES = (("bka-detours", 0.1), ("cmaes-base", 0.3), ("cmaes-best", 0.6))
STAGE_KINDS = ("bka-detours", "cmaes-base", "cmaes-best")
#: CMA-ES's initial step, a fraction of its box (+-1 around its centre).
SIGMA0 = 0.05
#: Half-width (rad) of the detours' coefficient box.
DETOUR_WIDTH = 0.5
#: The least batch of each stage kind: BKA's population; CMA-ES's is `CyclePipeline.popsize`.
BKA_POP = 30
#: A stage ends once this many batches in a row have not improved its leg's feasible best:
#: it has converged there (a leg still without a feasible way searches on).  With 8, six
#: of the suite's cycles planned the same times on twice the episodes (2026-12-24).
STALL_BATCHES = 4
#: The same under a TCP speed limit, where the polish holds the legs' timing values and the
#: search alone moves them: with 4 the example cycle at 1 m/s planned 12.4858 s for 11.0476.
STALL_BATCHES_HELD_TIMING = 8
#: A leg whose polished base motion is within this fraction of its relaxed bound
#: (`relaxed_bounds`) skips its search stages: little is left.
BOUND_WITHIN = 0.01
#: Polishes a leg may have: its base motion's, before the stages, and its best's, after.
POLISHES_PER_LEG = 2


class CyclePipeline(LegClock, AskTell):
    """Leg by leg: BKA over detours, CMA-ES from the base, CMA-ES from the best (see the
    module docstring).

    ``legs``: per leg, (free sections, via points per free section, the values searched as
    they are: its timing values, then its zones' moves), as `for_episode` reads them from a
    ``CycleEpisode``; ``modes_range`` (rad per unit of action) the episode's.  ``episode``
    (a ``CycleEpisode``), when given, tells under a `deadline` whether a leg's best is
    feasible; without it a leg stops at its share.  ``held_timing``: the legs' polish holds
    their timing values (a TCP speed limit), so a stage stalls later."""

    name = "cycle-pipeline"
    #: The instant (``time.monotonic()``, s) the search must end by, or None: set it before
    #: `start`, or on a resumed copy (it is not pickled: a checkpoint's instant is
    #: another process's clock).
    deadline: float | None = None

    def __init__(self, legs, modes_range: float = 1.0, sigma0: float = SIGMA0,
                 stages: tuple = STAGES, polish: LegPolisher | None = None, episode=None,
                 bounds=None, held_timing: bool = False) -> None:
        self.held_timing = bool(held_timing)
        self.legs = tuple((int(f), int(k), int(t)) for f, k, t in legs)
        if not self.legs:
            raise ValueError("a cycle has at least one leg")
        for kind, fraction in stages:
            if kind not in STAGE_KINDS or not 0 < fraction <= 1:
                raise ValueError(f"a stage is (kind in {STAGE_KINDS}, fraction in (0, 1]), "
                                 f"got {(kind, fraction)}")
        self.stages = tuple((str(k), float(f)) for k, f in stages)
        self.modes_range, self.sigma0 = float(modes_range), float(sigma0)
        #: Each leg's last stage (None: none): `LegPolisher`.
        self.polish = polish
        self.episode = episode
        #: Each leg's relaxed lower bound (s), or None: a leg whose polished base is within
        #: `BOUND_WITHIN` of it skips its stages.
        self.bounds = None if bounds is None else [float(b) for b in bounds]
        import_cma()  # its import is paid here, not mid-search

    @classmethod
    def for_episode(cls, episode, polish: bool = True, **kwargs) -> CyclePipeline:
        """The pipeline for a [`CycleEpisode`][aubo_env.cycle.episode.CycleEpisode]'s layout, each
        leg polished last on the episode's cell unless ``polish`` is False."""
        legs = [(len(layout.free), layout.k, layout.size - layout.modes_size) for layout in episode.layouts]
        polisher = LegPolisher(episode) if polish else None
        kwargs.setdefault("bounds", episode.cycle.relaxed_bounds())
        kwargs.setdefault("held_timing", episode.cycle.cell.limits.tcp_speed is not None)
        return cls(legs, episode.config.modes_range, polish=polisher, episode=episode, **kwargs)

    @property
    def block_sizes(self) -> list[int]:
        return [6 * k * f + t for f, k, t in self.legs]

    @staticmethod
    def popsize(dim: int) -> int:
        """Twice pycma's default population for ``dim`` variables."""
        return 2 * (4 + int(3 * np.log(max(dim, 1))))

    def leg_budgets(self, budget: int) -> list[int]:
        """Each leg's share of ``budget``, in proportion to its number of action values
        (a leg of two free sections gets twice one of one; the last takes the rounding)."""
        return leg_budgets(self.block_sizes, budget)

    def _polishes(self, leg: int) -> bool:
        return self.polish is not None and self.polish.polishable(leg)

    def stage_needs(self, leg: int) -> list[int | None]:
        """The least episodes each stage of leg ``leg`` runs with (one population), or None
        for a stage with nothing to search."""
        free, _, timing = self.legs[leg]
        size = self.block_sizes[leg]
        needs = []
        for kind, _ in self.stages:
            dim = 18 * free + timing if kind == "bka-detours" else size
            needs.append(None if dim == 0 else BKA_POP if kind == "bka-detours" else self.popsize(size))
        return needs

    def _shares_args(self) -> tuple:
        legs = range(len(self.legs))
        return (self.block_sizes, [self.stage_needs(leg) for leg in legs], [f for _, f in self.stages],
                [POLISHES_PER_LEG * POLISH_TRIES * self._polishes(leg) for leg in legs])

    def searches_every_leg(self, budget: int) -> bool:
        """Whether ``budget`` gives every leg with action values one stage that runs."""
        return searches_every_leg(budget, *self._shares_args())

    def least_budget(self) -> int:
        """The least budget at and above which every leg is searched (`searches_every_leg`)."""
        return least_budget(*self._shares_args())

    def check_budget(self, budget: int) -> None:
        """``ValueError`` naming the least budget when ``budget`` is below it."""
        least = self.least_budget()
        if budget < least:
            raise ValueError(f"budget {budget} is too small for the cycle pipeline over {len(self.legs)} "
                             f"legs: the least is {least} (one population of a stage for every leg, its "
                             "polish's tries kept)")

    def _setup(self) -> None:
        sizes = self.block_sizes
        if self.dim != sum(sizes):
            raise ValueError(f"the cycle's legs have {sum(sizes)} action values, the box {self.dim}")
        if not (np.all(self.lower == -1.0) and np.all(self.upper == 1.0)):
            raise ValueError("the cycle pipeline's bounds must be the env's action box [-1, 1]")
        self._edges = np.concatenate([[0], np.cumsum(sizes)])
        self._budgets = self.leg_budgets(self.budget)
        self.check_budget(self.budget)
        self._best = np.zeros(self.dim) if self.x0_unit is None else self.x0_unit * 2.0 - 1.0
        #: The evaluations done when each leg's search started.
        self.leg_starts: list[int] = []
        self._leg, self._stage = -1, len(self.stages)
        self._polish_block = None  # the leg block being polished, then its candidate while scored
        self._polish_delta, self._polish_done, self._polished = POLISH_DELTA, False, -1
        #: Each leg's polish tries: the leg, its clearance at the samples (m), its work, the
        #: cycle's cost with it and whether it was faster than the leg's best (accepted).
        self.polish_record: list[dict] = []
        #: Per leg: which stages stalled (`STALL_BATCHES`), and whether its polished
        #: base motion was within `BOUND_WITHIN` of its bound (its stages skipped).
        self.leg_record: list[dict] = []
        self._polish_of = None  # "base" while the base motion is polished, else "best"
        #: Under a deadline, each leg's time: its share (s), the seconds it searched and why
        #: its stages ended ("budget", "its time share", "the time limit").
        self.time_record: list[dict] = []
        self._leg_end = self._leg_clock = self._stage_end = None
        self._leg_cut = False  # whether time ended this leg's stages: then it is not polished
        self._feasible_at = None  # (leg best, whether feasible): the episode asked once a best
        self._next()

    # -- the detours' map: stage-1 coordinates z -> the leg's block ------------------------
    def _detour_block(self, z: np.ndarray) -> np.ndarray:
        free, k, timing = self.legs[self._leg]
        n = len(z)
        block = np.empty((n, 6 * k * free + timing))
        to_modes = self._to_modes  # (K, 3)
        for f in range(free):
            b = z[:, f * 18:(f + 1) * 18].reshape(n, 3, 6)
            block[:, f * 6 * k:(f + 1) * 6 * k] = np.einsum("kb,nbj->nkj", to_modes, b).reshape(n, -1)
        block[:, 6 * k * free:] = z[:, 18 * free:]
        return np.clip(block, -1.0, 1.0)

    def _next(self) -> None:
        """Start the next stage (or leg) that fits its budget."""
        self._sub = None
        while True:
            if self._stage + 1 >= len(self.stages):
                if self.deadline is not None and self._leg >= 0:
                    self._end_stages("budget")
                if self._polish_next(POLISH_DELTA):
                    return
                self._leg += 1
                self._stage = -1
                if self._leg >= len(self.legs):
                    self.batch_size = self.budget + 1  # nothing left: minimize stops
                    return
                budget = self._budgets[self._leg]
                self._leg_best = np.inf
                reserve = POLISHES_PER_LEG * POLISH_TRIES * self._polishes(self._leg)
                self._stage_budgets = stage_budgets(budget, [f for _, f in self.stages], reserve)
                lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
                self._leg_base = self._best[lo:hi].copy()
                self.leg_starts.append(int(self.evaluations))
                needs = self.stage_needs(self._leg)
                self._runnable = [j for j, (n, b) in enumerate(zip(needs, self._stage_budgets, strict=True))
                                  if n is not None and b >= n]
                self._leg_end, self._leg_cut = None, False
                self._base_polished = None
                self.leg_record.append({"leg": self._leg + 1, "stalled": []})
                if self.deadline is not None:
                    self._share_time()
                if self._polish_base():
                    return
            self._stage += 1
            kind = self.stages[self._stage][0]
            size = self.block_sizes[self._leg]
            free, _, timing = self.legs[self._leg]
            budget = self._stage_budgets[self._stage]
            need = self.stage_needs(self._leg)[self._stage]
            seed = int(self.rng.integers(2**31))
            lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
            if kind == "bka-detours":
                dim = 18 * free + timing
                sub = BlackWingedKite(pop=BKA_POP)
                # Sine-mode coefficients of a detour: bump_basis @ b = sine_basis @ c, solved for c.
                k = self.legs[self._leg][1]
                to_modes = np.linalg.solve(sine_basis(k), bump_basis(k))
                self._to_modes = to_modes * DETOUR_WIDTH / self.modes_range
            else:  # centred on the base or the best so far: pycma starts at the middle of its box
                dim = size
                sub = CMAES(popsize=self.popsize(size), sigma0=self.sigma0)
                self._center = (self._leg_base if kind == "cmaes-base" else self._best[lo:hi]).copy()
            if need is None or budget < need:
                continue
            if kind == "cmaes-base" and self._base_polished is not None:
                continue  # the polished base is the best's centre already: one search from it
            sub.start(np.tile([-1.0, 1.0], (dim, 1)), seed, budget)
            self._sub = sub
            self.batch_size = sub.batch_size
            self._stall = 0
            self._stage_end = None
            if self.deadline is not None:
                self._share_stage()
            return

    def _polish_next(self, delta: float) -> bool:
        """After a leg's last stage: its next batch is one polish candidate of its best
        block (worked out when asked), if it has one to polish and the budget room."""
        leg = self._leg
        if (self.polish is None or leg < 0 or self._polished >= leg or not np.isfinite(self._leg_best)
                or not self.polish.polishable(leg) or self.evaluations + 1 > self.budget
                or self._past_deadline() or self._leg_cut):
            return False
        lo, hi = self._edges[leg], self._edges[leg + 1]
        if self._base_polished is not None and np.array_equal(self._best[lo:hi], self._base_polished):
            return False  # the stages found nothing better: the polished base stands as it is
        self._polish_block, self._polish_delta, self.batch_size = self._best[lo:hi].copy(), float(delta), 1
        self._polish_done, self._polish_of = False, "best"
        return True

    def _polish_base(self) -> bool:
        """At a leg's start: its next batch is one polish candidate of its base motion (the
        block it starts from), before its stages, if it has one to polish."""
        leg = self._leg
        if (self.polish is None or not self.polish.polishable(leg) or self.evaluations + 1 > self.budget
                or self._past_deadline()):
            return False
        self._polish_block, self._polish_delta, self.batch_size = self._leg_base.copy(), POLISH_DELTA, 1
        self._polish_done, self._polish_of = False, "base"
        return True

    def _ask_polish(self) -> np.ndarray:
        leg = self._leg

        def candidate_of(block, delta):
            return self.polish.candidate(leg, block, delta)

        candidate = polish_tries(candidate_of, self._polish_block, self._polish_delta, self._leg_tries(),
                                 POLISH_TRIES, POLISH_DELTA_STEP, self.polish_record,
                                 {"leg": leg, "of": self._polish_of})
        lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
        self._polish_done = candidate is None  # then the best (or the base) is asked again (one episode)
        if candidate is None:
            self._polish_block = self._polish_block if self._polish_of == "base" else self._best[lo:hi].copy()
        else:
            self._polish_block = candidate
        rows = self._best.copy()
        rows[lo:hi] = self._polish_block
        return (rows[None] + 1.0) / 2.0

    def _tell_polish(self, f: float) -> None:
        """A faster candidate is the leg's best; one the episode refuses is polished again
        with more clearance kept, up to `POLISH_TRIES`."""
        self.polish_record[-1]["cost"] = f
        self.polish_record[-1]["accepted"] = bool(f < self._leg_best)
        block, self._polish_block = self._polish_block, None
        lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
        base = self._polish_of == "base"
        if f < self._leg_best:
            self._leg_best, self._best[lo:hi] = f, block
            if base:  # the stages start from the polished base (CMA-ES's centre) and judge by it
                self._leg_base, self._base_polished = block.copy(), block.copy()
        elif (not self._polish_done and self._leg_tries() < POLISH_TRIES
              and self.evaluations + 1 <= self.budget and not self._past_deadline()):
            self._polish_block = block
            self._polish_delta = self.polish_record[-1]["delta_m"] + POLISH_DELTA_STEP
            self.batch_size = 1
            return
        self._polish_of = None
        if base:
            if self._near_bound():  # little is left to gain: the leg's stages are skipped
                self.leg_record[-1]["within_bound"] = True
                self._stage = len(self.stages) - 1
                self._polished = self._leg
            self._next()
            return
        self._polished = self._leg
        self._next()

    def _near_bound(self) -> bool:
        """Whether this leg's best is feasible and within `BOUND_WITHIN` of its
        relaxed bound (by the episode's own time of it)."""
        if self.bounds is None or self.episode is None or not self._leg_feasible():
            return False
        lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
        block = self._best[lo:hi].astype(np.float32).astype(float)  # what the env receives
        took = float(self.episode.evaluate_leg(self._leg, block[None])["duration"][0])
        return took <= (1.0 + BOUND_WITHIN) * self.bounds[self._leg]

    def _leg_tries(self) -> int:
        return sum(r["leg"] == self._leg and r.get("of") == self._polish_of for r in self.polish_record)

    @property
    def leg(self) -> int:
        """The index of the leg being searched (the number of legs when done)."""
        return self._leg if self._sub is not None or self._polish_block is not None else len(self.legs)

    def _ask_unit(self) -> np.ndarray:
        if self._polish_block is not None:
            return self._ask_polish()
        self._z = self._sub.ask()
        if self.stages[self._stage][0] == "bka-detours":
            block = self._detour_block(self._z)
        else:
            block = np.clip(self._center + self._z, -1.0, 1.0)
        rows = np.tile(self._best, (len(self._z), 1))
        lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
        rows[:, lo:hi] = block
        return (rows + 1.0) / 2.0

    def _tell_unit(self, unit: np.ndarray, f: np.ndarray) -> None:
        if self._polish_block is not None:
            self._tell_polish(float(f[0]))
            return
        i = int(np.argmin(f))
        self._stall += 1
        if f[i] < self._leg_best:  # the best over every stage of this leg
            self._leg_best, self._stall = float(f[i]), 0
            lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
            self._best[lo:hi] = unit[i, lo:hi] * 2.0 - 1.0
        self._sub.tell(self._z, f)
        sub = self._sub
        stall = STALL_BATCHES_HELD_TIMING if self.held_timing else STALL_BATCHES
        if self._stall >= stall and self._leg_feasible():  # converged: the next stage
            self.leg_record[-1]["stalled"].append(self.stages[self._stage][0])
            self._next()
            return
        why = self._time_up()
        if why == "its stage's share":  # the leg's next stage, with its share of the leg's time left
            self._next()
        elif why is not None:  # this leg's stages end: the next leg
            self._leg_cut = True
            self._end_stages(why)
            self._stage = len(self.stages) - 1
            self._next()
        elif sub.evaluations + sub.batch_size > sub.budget:
            self._next()

    def _leg_feasible(self) -> bool:
        """Whether this leg's best block is feasible, by the episode (True without one)."""
        if self.episode is None:
            return True
        key = (self._leg, self._leg_best)
        if self._feasible_at is None or self._feasible_at[0] != key:
            lo, hi = self._edges[self._leg], self._edges[self._leg + 1]
            block = self._best[lo:hi].astype(np.float32).astype(float)  # what the env receives
            self._feasible_at = (key, bool(self.episode.evaluate_leg(self._leg, block[None])["feasible"][0]))
        return self._feasible_at[1]

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("deadline", None)  # another process's clock: a resumed run sets its own
        state["_leg_end"] = state["_leg_clock"] = state["_stage_end"] = None
        return state
