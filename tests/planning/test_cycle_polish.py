"""The polish of a cycle's legs (optimizers/planning/cycle_polish.py) and the cycle pipeline's use of it.

Facts are independent of the code under test: the episode's own decoding of a block,
PyBullet's distances every millisecond, the TCP's distance from each line every
millisecond, and the same pipeline without its polish.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_cycle import cycle_data

from aubo_env.check.continuous import ClearanceCheck
from aubo_env.cycle.cycle import resolve_cycle
from aubo_env.cycle.episode import CycleConfig, CycleEpisode
from aubo_env.cycle.passages import sampled_line_deviations
from aubo_env.motion.trajectory import CubicTrajectory
from optimizers.planning.cycle_polish import LegPolisher

MARGIN = 0.001
#: Each polished leg's time over its start's from the 4,500-episode search, at most (0.3644
#: and 0.5539 measured, 4.6886 -> 1.7086 s and 3.2490 -> 1.7997 s).
LEG_RATIOS = (0.370, 0.560)


def _episode(data: dict) -> CycleEpisode:
    """The test cycle's episode as the tests plan it: 6 via points a section, MARGIN."""
    config = CycleConfig(num_via_points=6, check=ClearanceCheck(margin=MARGIN))
    return CycleEpisode(resolve_cycle(data), config)


@pytest.fixture(scope="module")
def episode():
    return _episode(cycle_data())


def _run(budget: int, polish: bool):
    from optimizers.planning.cycle_pipeline import CyclePipeline
    from optimizers.search.driver import minimize
    from optimizers.search.objective import EpisodeObjective

    objective = EpisodeObjective("AuboCycle-v0", cycle_data(), num_via_points=6, clearance_margin=MARGIN)
    opt = CyclePipeline.for_episode(objective.episode, polish=polish)
    return minimize(objective, objective.bounds, opt, budget, 0, progress=False), opt, objective


@pytest.fixture(scope="module")
def unpolished():
    """The cycle pipeline without its polish at 3,000 episodes (its second leg not yet
    clear: the polish at half the episodes must do better)."""
    return _run(3_000, polish=False)[0]


@pytest.fixture(scope="module")
def feasible_search(episode):
    """The cycle pipeline without its polish at 4,500 episodes: every leg a feasible way
    round, by the episode's own verdict."""
    result = _run(4_500, polish=False)[0]
    for i in range(len(episode.layouts)):
        block = np.asarray(result.x, dtype=float)[episode.slices[i]]
        assert episode.evaluate_leg(i, block[None])["feasible"][0], f"leg {i} of the search is not feasible"
    return result


def test_the_legs_map_is_its_decoding(episode):
    """The polish's affine map of a leg gives the knots the episode decodes: with a fly-by
    zone's knot free (a row of its own) or held (in the offset) too."""
    data = cycle_data()
    data["cycle"][1]["zone_joints_deg"] = 4
    zoned = CycleEpisode(resolve_cycle(data))
    rng = np.random.default_rng(0)
    for ep in (episode, zoned):
        for layout in ep.layouts:
            block = rng.uniform(-0.3, 0.3, layout.size)
            knots, _ = layout.decode(block[None], ep.config, ep.cycle.cell.limits)
            for free in (True, False):
                knot_map, z, _ = LegPolisher._map(layout, knots[0], block, ep.config.modes_range, free)
                np.testing.assert_allclose(knot_map.knots(z), knots[0], atol=1e-12)
    assert sum(len(layout.zone_anchors) for layout in zoned.layouts) == 1


def test_a_polished_leg_is_clear_by_pybullet_and_on_its_lines_every_millisecond(episode, feasible_search):
    """From the search's feasible legs: each polished leg is feasible, faster than its
    start by what was measured (`LEG_RATIOS`), clear of the margin by PyBullet at 1 ms,
    within its lines' tolerance at 1 ms, its timing values (searched too) inside their box."""
    import gymnasium as gym

    polisher = LegPolisher(episode)
    cell = episode.cycle.cell
    check = gym.make("AuboTrajectory-v0", scenario=cell).unwrapped
    legs = []
    try:
        for i, layout in enumerate(episode.layouts):
            block = np.asarray(feasible_search.x, dtype=float)[episode.slices[i]]
            before = episode.evaluate_leg(i, block[None])
            polished, stats = polisher.candidate(i, block)
            assert polished is not None and stats.solves >= 1
            assert np.all(np.abs(polished[layout.modes_size:]) < 1.0)  # timing searched, in its box
            after = episode.evaluate_leg(i, polished[None])
            assert after["feasible"][0]
            assert after["cost"][0] < LEG_RATIOS[i] * before["cost"][0]
            traj = CubicTrajectory(after["knots"][0], after["durations"][0])
            exact = check.exact_clearances(traj, dt=0.001)
            assert exact[0] >= MARGIN - 2e-4 and exact[1] >= MARGIN - 2e-4 and exact[2] >= 0.0
            legs.append(traj)
    finally:
        check.close()
    lines = sampled_line_deviations(episode.cycle, legs, dt=0.001)
    assert lines and all(line["deviation_m"] <= line["tolerance_m"] for line in lines)


def test_the_polished_cycle_pipeline_beats_the_unpolished_at_twice_the_episodes(unpolished, feasible_search):
    """At 1,500 episodes the polished pipeline plans a feasible cycle (6.6673 s) where the
    unpolished one at 3,000 has none (its cost 25.4009: a leg still off its way), and comes
    within 1.5% of the unpolished at 4,500 (6.6015 s; 1.0100 measured)."""
    polished, opt, objective = _run(1_500, polish=True)
    assert polished.f < unpolished.f - 18.5  # s: 18.73 measured
    assert polished.f < 1.015 * feasible_search.f
    assert polished.evaluations <= 1_500
    assert {r["leg"] for r in opt.polish_record} == set(range(len(objective.episode.layouts)))
    assert objective.episode.evaluate(np.asarray(polished.x, np.float32)[None])["feasible"][0]


def test_a_polish_called_directly_is_the_same_on_one_and_two_blas_threads(episode, unpolished, monkeypatch):
    """The polish keeps BLAS to one thread itself, as the planner's loop does: inside it
    threadpoolctl sees one BLAS thread whatever the caller set, and from the 3,000-episode
    search's second leg (not clear yet, a solve on the edge of stalling) a process on one
    BLAS thread and one on two get the same candidate and the same work."""
    from threadpoolctl import threadpool_info, threadpool_limits

    import optimizers.planning.polish as polish

    seen, inner = [], polish._polish_map

    def counting(*args):
        seen.extend(lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas")
        return inner(*args)

    monkeypatch.setattr(polish, "_polish_map", counting)
    block = np.asarray(unpolished.x, dtype=float)[episode.slices[1]]
    results = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            results.append(LegPolisher(episode).candidate(1, block))
    assert seen and set(seen) == {1}
    (one, one_stats), (two, two_stats) = results
    assert (one is None) == (two is None)
    if one is not None:
        np.testing.assert_array_equal(one, two)
    assert one_stats.trials == two_stats.trials and one_stats.iterations == two_stats.iterations


def test_a_leg_polish_the_episode_refuses_leaves_the_legs_search_best(monkeypatch, episode):
    """Every leg polish candidate off its way (each sine mode at +1: far off the lines):
    the episode refuses each, and the cycle pipeline keeps each leg's search best, so at
    4,500 episodes it plans a feasible cycle as the unpolished one does, with no candidate
    in it."""
    from optimizers.planning import cycle_polish

    def refused(self, leg, block, delta=0.001):
        out = np.asarray(block, dtype=float).copy()
        out[:self.episode.layouts[leg].modes_size] = 1.0
        return out, cycle_polish.PolishStats()

    monkeypatch.setattr(cycle_polish.LegPolisher, "candidate", refused)
    result, opt, objective = _run(4_500, polish=True)
    assert opt.polish_record and all(r["cost"] > objective.episode.time_limit for r in opt.polish_record)
    x = np.asarray(result.x, dtype=np.float32)
    assert objective.episode.evaluate(x[None])["feasible"][0]
    for i, layout in enumerate(episode.layouts):
        assert not np.all(x[episode.slices[i]][:layout.modes_size] == 1.0)


def test_a_leg_polish_stays_inside_the_action_box():
    """Free cell, sine modes of only 0.2 rad (modes_range): from the base motion (far off
    its lines) the polish of the first leg runs to the edge of the action box [-1, 1] and
    stops there, so that the action's clip leaves its path alone: the block as the env
    takes it (clipped) is the polished one, feasible."""
    episode = CycleEpisode(resolve_cycle(cycle_data(obstacles=[])), CycleConfig(modes_range=0.2))
    block = np.zeros(episode.layouts[0].size)
    assert not episode.evaluate_leg(0, block[None])["feasible"][0]
    polished, _ = LegPolisher(episode).candidate(0, block)
    assert polished is not None and np.abs(polished).max() > 0.999  # at the box's edge
    clipped = np.clip(polished, -1.0, 1.0)
    np.testing.assert_array_equal(clipped, polished)
    assert episode.evaluate_leg(0, clipped[None])["feasible"][0]


def test_the_polish_with_the_timing_values_free_beats_the_via_points_alone():
    """The example cycle's third leg (place's retreat, a free section, home), from its base
    motion (infeasible): with its timing values searched too, the polish plans it in 1.1450
    s, where the via points alone, the timing held, give 1.2065 s (measured); both
    feasible by the episode."""
    from pathlib import Path

    from aubo_env.cycle.cycle import Cycle

    episode = CycleEpisode(Cycle.load(Path(__file__).resolve().parents[2] / "examples" / "cycle.yaml"))
    block = np.zeros(episode.layouts[2].size)
    assert not episode.evaluate_leg(2, block[None])["feasible"][0]
    times = []
    for timed in (True, False):
        polished, _ = LegPolisher(episode, timed=timed).candidate(2, block)
        out = episode.evaluate_leg(2, polished[None])
        assert out["feasible"][0]
        times.append(float(out["duration"][0]))
    assert times[0] < 1.150 and times[1] > 1.200


def test_a_legs_polish_goes_on_from_a_cut_solves_clean_best(episode, feasible_search, monkeypatch):
    """Every solve cut at 10 SLSQP iterations (each ends at its cap, a failed solve): the
    leg's polish, as the pipeline makes it, starts its next solve at the last one's clean
    best, and ends faster than one that restarts each solve from the same start
    (``resume=False``): 1.7867 s against 2.1124 s measured (0.846), by the episode.  Under
    a TCP speed limit, where the polish holds the timing, it restarts as the single
    motion's does: the same candidate either way."""
    import optimizers.planning.polish as polish

    monkeypatch.setattr(polish, "MAX_ITER", 10)
    block = np.asarray(feasible_search.x, dtype=float)[episode.slices[0]]
    cost = {}
    for polisher in (LegPolisher(episode), LegPolisher(episode, resume=False)):
        found, _ = polisher.candidate(0, block)
        assert found is not None
        cost[polisher.resume] = episode.evaluate_leg(0, found[None])["cost"][0]
    assert cost[True] < 0.9 * cost[False]
    data = cycle_data()
    data["limits"] = {**data.get("limits", {}), "tcp_speed": 1.0}
    limited = _episode(data)
    found = [LegPolisher(limited, resume=resume).candidate(0, block) for resume in (True, False)]
    assert found[0][0] is not None and np.array_equal(found[0][0], found[1][0])
