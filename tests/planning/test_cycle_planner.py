"""The cycle planner's time limit and refusals (optimizers/planning/cycle_planner.py).

Facts are independent of the code under test: shares worked out by hand on a clock that
moves one second a batch, the episodes each search ran.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from helpers import three_point_cycle

from optimizers.planning.cycle_planner import plan_cycle
from optimizers.search.objective import EpisodeObjective


@pytest.fixture
def clock(monkeypatch):
    """time.monotonic, moved one second by each batch an episode objective scores; ``searched``
    holds the legs whose blocks each batch varies."""
    now = [0.0]
    searched = []
    monkeypatch.setattr(time, "monotonic", lambda: now[0])
    score = EpisodeObjective.__call__

    def timed(self, x):
        now[0] += 1.0
        searched.append({i for i, sl in enumerate(self.episode.slices)
                         if len(x) > 1 and np.ptp(x[:, sl], axis=0).max() > 0})
        return score(self, x)

    monkeypatch.setattr(EpisodeObjective, "__call__", timed)
    return searched


def test_the_time_limit_is_shared_by_the_legs_and_a_strict_cycle_comes_back(clock, monkeypatch):
    """20 s, the default 20,020 episodes over legs of 50 and 24 values: 13,527 and 6,493
    episodes (floor(20,020 x 50/74) and the rest), so leg 1 has 20 x 13,527/20,020 = 13.51 s
    and leg 2 what leg 1 leaves.  Both are searched, and the cycle is re-checked and strict.
    The legs made to search on (no stop at their bound or when converged)."""
    from optimizers.planning import cycle_pipeline

    monkeypatch.setattr(cycle_pipeline, "BOUND_WITHIN", -1.0)
    monkeypatch.setattr(cycle_pipeline, "STALL_BATCHES", 10**9)
    plan = plan_cycle(three_point_cycle(), progress=False, time_limit=20.0)
    shares = plan.settings["time_shares"]
    assert [r["leg"] for r in shares] == [1, 2]
    assert shares[0]["share_s"] == pytest.approx(20 * 13_527 / 20_020, abs=1e-4)
    assert shares[1]["share_s"] == pytest.approx(20 - np.ceil(0.9 * shares[0]["share_s"]), abs=1.0)
    assert plan.info["feasible"] and plan.result.stopped == "time limit"
    assert plan.settings["stopped"].startswith("time limit: leg 1 stopped at its share")
    assert 0 < plan.settings["leg_starts"][1] < plan.evaluations < 20_020
    assert plan.exact_clearances.min() >= 0
    assert set().union(*clock) == {0, 1}
    # A leg cut by time: its base polished (before its search), not its best (a rough start is slow).
    assert plan.settings["polish"] and {r["of"] for r in plan.settings["polish"]} == {"base"}


def test_a_leg_at_its_bound_stops_and_leaves_its_time_to_the_next(clock):
    """The three-point cycle's legs are free: each one's polished base motion is within 1%
    of its relaxed bound, so its search is skipped, and leg 2's share is the 20 s less the
    batches leg 1 took (one a polish try); the cycle within 1.05x its bound."""
    plan = plan_cycle(three_point_cycle(), progress=False, time_limit=20.0)
    shares = plan.settings["time_shares"]
    tried = sum(r["leg"] == 0 for r in plan.settings["polish"])
    assert tried >= 1 and shares[1]["share_s"] == pytest.approx(20.0 - tried, abs=1e-9)
    assert plan.evaluations == len(plan.settings["polish"]) and len(clock) == plan.evaluations
    assert plan.result.stopped is None
    assert plan.cycle_time <= 1.05 * plan.relaxed_bound_s


def test_a_leg_that_overruns_the_limit_leaves_the_others_one_batch_and_the_refusal_says_time(clock):
    """The test cycle's base motions run through its sphere: in 3 s (3 batches: its base's
    polish try, then two of its search) leg 1 finds no way round and searches to the end;
    leg 2 still runs its one batch, and the planner refuses, pointing at the time limit."""
    from test_cycle import cycle_data

    from optimizers.planning.planner import PlanningError

    with pytest.raises(PlanningError, match=r"no feasible cycle found within the 3 s time limit \(\d+ "
                                            r"evaluations\): leg.* infeasible .* Try a longer --time-limit$"):
        plan_cycle(cycle_data(), progress=False, time_limit=3.0)
    assert [legs for legs in clock] == [set(), {0}, {0}, {1}]  # the polish try varies no block


def test_the_branch_probes_take_a_quarter_of_the_time_limit(clock, monkeypatch):
    """Near ties probed (the band opened): on a 40 s limit the probes end at 10 s, after the
    first probe's ten batches: its first leg's base polish try (one episode) and nine BKA
    batches of 30; the winner's legs share the 30 s left by their budgets."""
    from test_cycle import _pass_pose_cycle

    from optimizers.planning import branches, cycle_pipeline

    monkeypatch.setattr(branches, "CYCLE_PROBE_BAND", np.inf)
    monkeypatch.setattr(cycle_pipeline, "STALL_BATCHES", 10**9)  # the time alone ends each stage
    plan = plan_cycle(_pass_pose_cycle(obstacles=[]), budget=16_000, progress=False, time_limit=40.0)
    assert plan.ik["probe_episodes"] == 1 + 9 * 30
    budgets = plan.settings["leg_budgets"]
    assert sum(budgets) == 16_000 - 271
    first = plan.settings["time_shares"][0]["share_s"]
    assert first == pytest.approx(30 * budgets[0] / sum(budgets), abs=1e-4)
    assert [r["leg"] for r in plan.settings["time_shares"]] == [1, 2] and plan.info["feasible"]


def test_a_dwell_beyond_what_the_cost_can_resolve_is_refused_naming_it():
    data = three_point_cycle()
    data["cycle"][2]["dwell_s"] = 1e7
    with pytest.raises(ValueError, match=r"the cycle's dwells total 1e\+07 s, more than the 1e\+06 s a "
                                         r"cycle can be planned with \(cycle\[2\] \(place\)\.dwell_s is "
                                         r"1e\+07 s\)"):
        plan_cycle(data, budget=400, progress=False)


def test_a_converged_search_stops_long_before_its_budget(monkeypatch):
    """The three-point cycle's legs searched (no skip at the bound): once `STALL_BATCHES`
    batches in a row have not improved a leg's feasible best, its stage ends; the default 20,020 episodes are
    far from spent, and the cycle is as near its relaxed bound as the skip's."""
    from optimizers.planning import cycle_pipeline

    monkeypatch.setattr(cycle_pipeline, "BOUND_WITHIN", -1.0)
    plan = plan_cycle(three_point_cycle(), progress=False)
    assert plan.evaluations < 20_020 // 4
    assert plan.cycle_time <= 1.05 * plan.relaxed_bound_s
