"""How the cycle pipeline shares its budget and its time among the legs
(optimizers/planning/cycle_shares.py and the pipeline's use of it).

Facts are independent of the code under test: shares worked out by hand, and which leg a
batch searched read off the batch itself (the columns it varies), on a clock that moves
one second a batch.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from optimizers.planning import cycle_shares
from optimizers.planning.cycle_pipeline import CyclePipeline
from optimizers.search.driver import minimize

#: The example cycle's legs (examples/cycle.yaml): (free sections, via points, timing values),
#: 51, 52 and 26 action values.
EXAMPLE_LEGS = ((2, 4, 3), (2, 4, 4), (1, 4, 2))
#: Two legs of 24 action values and one of 50.
TIMED_LEGS = ((1, 4, 0), (1, 4, 0), (2, 4, 2))


class _Polishable:
    """A polisher that every leg has (its tries are kept from each leg's share)."""

    def polishable(self, leg: int) -> bool:
        return True


def _bowl(x: np.ndarray) -> np.ndarray:
    return ((x - 0.3) ** 2).sum(axis=1)


class _Batches:
    """An objective that records, for each batch, which legs' blocks it varies, and moves a
    fake clock one second a batch."""

    def __init__(self, sizes, clock=None) -> None:
        self.edges = np.concatenate([[0], np.cumsum(sizes)])
        self.legs: list[set[int]] = []
        self.clock = clock

    def __call__(self, x: np.ndarray) -> np.ndarray:
        varied = {i for i in range(len(self.edges) - 1)
                  if len(x) > 1 and np.ptp(x[:, self.edges[i]:self.edges[i + 1]], axis=0).max() > 0}
        self.legs.append(varied)
        if self.clock is not None:
            self.clock[0] += 1.0
        return _bowl(x)


def _run(legs, budget: int, deadline=None, clock=None, episode=None, polish=None):
    opt = CyclePipeline(legs, polish=polish, episode=episode)
    opt.deadline = deadline
    fn = _Batches(opt.block_sizes, clock)
    minimize(fn, np.tile([-1.0, 1.0], (sum(opt.block_sizes), 1)), opt, budget, 0, progress=False)
    return opt, fn


def test_the_shares_by_hand():
    # 217 episodes over 51, 52 and 26 values: floor(85.79) = 85, floor(87.47) = 87, the rest 45.
    assert cycle_shares.leg_budgets([51, 52, 26], 217) == [85, 87, 45]
    assert cycle_shares.leg_budgets([24, 0, 24], 101) == [50, 0, 51]  # a leg of no values gets none
    # 85 less the polish's 3: 82 -> floor(8.2) = 8, floor(24.6) = 24, the rest 50.
    assert cycle_shares.stage_budgets(85, (0.1, 0.3, 0.6), 3) == [8, 24, 50]
    assert cycle_shares.stage_budgets(2, (0.1, 0.3, 0.6), 3) == [0, 0, 0]
    # 30 s over budgets 10, 20, 30: the first leg a sixth, the second 20/50 of what is then left.
    assert cycle_shares.time_share(30.0, [10, 20, 30], 0) == pytest.approx(5.0)
    assert cycle_shares.time_share(28.0, [10, 20, 30], 1) == pytest.approx(11.2)  # 3 s the first did not use
    assert cycle_shares.time_share(7.5, [10, 20, 30], 2) == pytest.approx(7.5)  # the last takes the rest
    assert cycle_shares.time_share(-1.0, [10, 20, 30], 1) == 0.0


def test_the_example_cycles_least_budget_by_hand():
    """At 232 the legs of 51, 52 and 26 values get floor(91.72) = 91, floor(93.52) = 93 and
    the rest 48; the last leg's 48 less its two polishes' 6 (its base's and its best's, 3 tries
    each) leave its last stage 42 - 4 - 12 = 26, one population of pycma's for 26 values
    (2 x (4 + floor(3 ln 26)) = 26); at 231 its 47 leave 25.  Each larger budget leaves every
    leg a stage too."""
    opt = CyclePipeline(EXAMPLE_LEGS, polish=_Polishable())
    assert opt.popsize(26) == 26 and opt.least_budget() == 232
    assert not opt.searches_every_leg(231)
    assert all(opt.searches_every_leg(b) for b in range(232, 3_000))
    with pytest.raises(ValueError, match=r"budget 231 is too small for the cycle pipeline over 3 legs: "
                                         r"the least is 232"):
        opt.start(np.tile([-1.0, 1.0], (129, 1)), 0, 231)


def test_at_the_least_budget_and_above_every_leg_is_searched_and_below_it_not(monkeypatch):
    """Run, not reckoned: a leg is searched when some batch varies its block."""
    opt = CyclePipeline(EXAMPLE_LEGS)
    least = opt.least_budget()
    for budget in range(least, least + 40):
        _, fn = _run(EXAMPLE_LEGS, budget)
        assert set().union(*fn.legs) == {0, 1, 2}, budget
    monkeypatch.setattr(CyclePipeline, "check_budget", lambda self, budget: None)
    _, fn = _run(EXAMPLE_LEGS, least - 1)  # let through, it leaves a leg at its base
    assert set().union(*fn.legs) != {0, 1, 2}


@pytest.fixture
def clock(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(time, "monotonic", lambda: now[0])
    return now


def test_each_leg_and_stage_gets_its_share_of_the_time(clock, monkeypatch):
    """A deadline of 98.5 s, one second a batch, budgets 24,000, 24,000 and 50,000 (never
    the limit).  Leg 1: 98.5 x 24/98 = 24.12 s; its stages 0.1, then 0.3/0.9 and the rest of
    the time left, each ending at the first batch past its end: ceil(2.412) = 3 batches,
    ceil((24.12 - 3) / 3) = 8, ceil(24.12 - 11) = 14: 25.  Leg 2: (98.5 - 25) x 24/74 =
    23.84 s: 3, 7 and 14 batches, 24.  Leg 3: the 49.5 s left, 50 batches."""
    from optimizers.planning import cycle_pipeline

    monkeypatch.setattr(cycle_pipeline, "STALL_BATCHES", 10**9)  # the time alone ends each stage
    opt, fn = _run(TIMED_LEGS, 98_000, deadline=98.5, clock=clock)
    per_leg = [sum(legs == {i} for legs in fn.legs) for i in range(3)]
    assert per_leg == [25, 24, 50] and len(fn.legs) == 99
    # Batches of BKA's 30 and of CMA-ES's 2 x (4 + floor(3 ln 24)) = 26: leg 1 took 3 x 30 + 22 x 26.
    assert opt.leg_starts == [0, 662, 662 + 3 * 30 + 21 * 26]
    assert [r["ended"] for r in opt.time_record] == ["its time share", "its time share", "the time limit"]
    assert [r["share_s"] for r in opt.time_record] == pytest.approx([24.1224, 23.8378, 49.5], abs=1e-4)


def test_a_leg_without_a_feasible_way_searches_on_and_the_rest_get_one_batch_each(clock):
    """The episode finds leg 1 never feasible: it searches past its share up to the whole
    deadline; legs 2 and 3 then run one batch each (every leg is searched)."""

    class Episode:
        def evaluate_leg(self, leg, block):
            return {"feasible": np.array([leg != 0])}

    opt, fn = _run(TIMED_LEGS, 98_000, deadline=40.5, clock=clock, episode=Episode())
    assert [sum(legs == {i} for legs in fn.legs) for i in range(3)] == [41, 1, 1]
    assert [r["ended"] for r in opt.time_record] == ["the time limit"] * 3


def test_a_run_without_a_deadline_never_reads_the_clock(monkeypatch):
    """Same seed, same result: the time rules are off unless a deadline is set."""
    def no_clock():
        raise AssertionError("the clock was read")

    monkeypatch.setattr(time, "monotonic", no_clock)
    opt, _ = _run(TIMED_LEGS, 2_000)
    assert opt.time_record == [] and len(opt.leg_starts) == 3


def test_a_checkpoint_holds_no_deadline():
    """A pickled pipeline (a checkpoint) is read by another process, on another clock."""
    import pickle

    opt = CyclePipeline(TIMED_LEGS)
    opt.deadline = 123.0
    opt.start(np.tile([-1.0, 1.0], (98, 1)), 0, 2_000)
    copy = pickle.loads(pickle.dumps(opt))
    assert copy.deadline is None and opt.deadline == 123.0 and copy._leg_end is None


def test_a_stage_without_gain_ends_after_its_stall_and_later_under_a_tcp_limit():
    """An objective that never improves after a leg's first batch: each stage ends after
    `STALL_BATCHES` batches without gain (4), the first of each leg besides; with the legs'
    timing held by the polish (a TCP speed limit, `for_episode`), after
    `STALL_BATCHES_HELD_TIMING` (8)."""
    from test_cycle import cycle_data

    from aubo_env.cycle import CycleEpisode
    from aubo_env.cycle.cycle import resolve_cycle

    batches = {}
    for held in (False, True):
        opt = CyclePipeline(TIMED_LEGS, held_timing=held)
        seen = []
        minimize(lambda x, seen=seen: seen.append(len(x)) or np.ones(len(x)),
                 np.tile([-1.0, 1.0], (sum(opt.block_sizes), 1)), opt, 20_000, 0, progress=False)
        stages = sum(len(record["stalled"]) for record in opt.leg_record)
        assert stages >= 6 and len(opt.leg_record) == 3
        batches[held] = (len(seen) - 3) / stages  # a stage's batches without gain
    assert batches == {False: 4, True: 8}
    data = cycle_data()
    plain = CyclePipeline.for_episode(CycleEpisode(resolve_cycle(data)), polish=False)
    data["limits"] = {**data.get("limits", {}), "tcp_speed": 1.0}
    limited = CyclePipeline.for_episode(CycleEpisode(resolve_cycle(data)), polish=False)
    assert not plain.held_timing and limited.held_timing
