"""The budget counts every episode (the branch probes' too), the probes checkpoint and
resume, one progress bar counts them all, a time limit stops the search with the best plan
found, and BLAS keeps to one thread in the search loop."""

import numpy as np
import pytest

import aubo_env  # noqa: F401
from optimizers.planning.planner import plan
from optimizers.report.summary import summary
from optimizers.search.driver import minimize

#: The example cell's gripper on a simple two-pose task: four branch choices to probe.
POSE_TASK = {
    "name": "pose task", "link_radius": 0.05,
    "start_pose": {"xyz": [0.45, -0.25, 0.35], "rpy_deg": [180, 0, 0]},
    "goal_pose": {"xyz": [0.35, 0.45, 0.30], "rpy_deg": [180, 0, 90]},
    "obstacles": [{"center": [0.55, 0.15, 0.30], "radius": 0.08}],
}


class CountingBar:
    """A stand-in for tqdm that adds up what it is told."""

    def __init__(self, *args, **kwargs) -> None:
        self.n = 0

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix(self, *args, **kwargs) -> None:
        pass

    def close(self) -> None:
        pass


def test_the_budget_holds_the_probes_and_one_bar_counts_every_episode(monkeypatch):
    import tqdm.auto

    bars = []
    monkeypatch.setattr(tqdm.auto, "tqdm", lambda *a, **k: bars.append(CountingBar()) or bars[-1])
    p = plan(POSE_TASK, "pipeline", 6_060, 0, progress=True)
    probes = p.ik["probe_episodes"]
    assert len(p.ik["probes"]) > 1 and probes > 0  # it probed
    assert p.evaluations == p.result.evaluations + probes <= 6_060
    assert len(bars) == 1 and bars[0].n == p.evaluations


def test_the_probes_resume_from_their_checkpoints(tmp_path, monkeypatch):
    """A run killed in its second probe (after that probe's first checkpoint) resumes from
    the checkpoints and ends with the very plan of the run that was not killed; the finished
    first probe is read, not rerun.  Without the polish, whose first probe would leave the
    others' bounds above it (nothing left to kill)."""
    from helpers import unpolished

    from optimizers.planning import branches

    unpolished(monkeypatch)
    whole = plan(POSE_TASK, "pipeline", 6_060, 0, progress=False)
    checkpoint = tmp_path / "checkpoint.pkl"
    real, calls = branches.minimize, []

    def dies_in_the_second_probe(*args, **kwargs):
        calls.append(kwargs["checkpoint"])
        if len(calls) == 2:
            kwargs["callback"] = lambda opt: (_ for _ in ()).throw(KeyboardInterrupt)
            kwargs["checkpoint_every"] = 1
        return real(*args, **kwargs)

    monkeypatch.setattr(branches, "minimize", dies_in_the_second_probe)
    with pytest.raises(KeyboardInterrupt):
        plan(POSE_TASK, "pipeline", 6_060, 0, progress=False, checkpoint=checkpoint)
    assert calls[0].exists() and calls[1].exists()  # the first probe saved done, the second after a batch
    monkeypatch.setattr(branches, "minimize", real)
    evaluated = []
    from optimizers.search.objective import EpisodeObjective

    original = EpisodeObjective.__call__
    monkeypatch.setattr(EpisodeObjective, "__call__",
                        lambda self, x: evaluated.append(len(x)) or original(self, x))
    resumed = plan(POSE_TASK, "pipeline", 6_060, 0, progress=False, checkpoint=checkpoint, resume=True)
    np.testing.assert_array_equal(resumed.action, whole.action)
    assert resumed.ik["probes"] == whole.ik["probes"]
    first_probe = whole.ik["probes"][0]["episodes"]
    # The first probe is read back, not rerun: the resumed run evaluates less than the whole.
    assert sum(evaluated) <= whole.evaluations - first_probe + 1  # + 1: the direct cubic


def test_a_time_limit_stops_the_search_with_the_best_plan_found():
    p = plan(None, "pipeline", 30_030, 0, progress=False, time_limit=2.0)
    assert p.result.stopped == "time limit" and p.result.evaluations < 30_030
    assert "time limit" in p.settings["stopped"]
    assert p.info["feasible"] and "stopped early" in summary(p)


def test_minimize_stops_at_its_deadline_by_the_clock(monkeypatch):
    """On a clock read once a batch that moves 1 s each time, a deadline 3.5 s away lets the
    first batch run (it is not timed) and then those starting at 0, 1, 2 and 3 s; one
    already past lets the first alone."""
    import time

    clock = iter(np.arange(0.0, 100.0, 1.0))
    monkeypatch.setattr(time, "monotonic", lambda: float(next(clock)))
    result = minimize(lambda x: (x**2).sum(axis=1), np.tile([-1.0, 1.0], (3, 1)), "random", 10_000, 0,
                      progress=False, deadline=3.5)
    assert result.stopped == "time limit" and result.evaluations == 5 * 100  # random search: batches of 100
    late = minimize(lambda x: (x**2).sum(axis=1), np.tile([-1.0, 1.0], (3, 1)), "random", 10_000, 0,
                    progress=False, deadline=-1.0)
    assert late.evaluations == 100


def test_blas_keeps_to_one_thread_in_the_search_loop():
    from threadpoolctl import threadpool_info

    seen = []

    def objective(x):
        seen.extend(lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas")
        return (x**2).sum(axis=1)

    minimize(objective, np.tile([-1.0, 1.0], (3, 1)), "random", 60, 0, progress=False)
    assert seen and set(seen) == {1}


def test_a_polish_past_its_deadline_ends_at_its_first_step():
    """The time limit reaches the polish: with its deadline already past, a solve stops at
    its first callback and no second solve starts; without one, the same polish solves on."""
    import time

    from aubo_env.scenario.scenario import as_scenario
    from optimizers.planning.polisher import Polisher

    scenario = as_scenario(None)
    polisher = Polisher(scenario, 6, 0.001)
    detour = np.zeros((6, 6))
    detour[:, 1] = -0.6 * np.sin(np.pi * np.arange(1, 7) / 7)  # the shoulder back, round the sphere
    _, free = polisher.candidate(detour, 0.002)
    _, late = polisher.candidate(detour, 0.002, deadline=time.monotonic())
    assert free.solves > 1 and free.iterations > 5
    assert late.solves == 1 and late.iterations <= 1


def test_the_driver_hands_its_deadline_to_the_pipelines_polish():
    import time

    from optimizers.planning.setup import make_pipeline
    from optimizers.search.objective import EpisodeObjective

    objective = EpisodeObjective("AuboTrajectory-v0", None, num_via_points=6, timing="min_feasible",
                                 clearance_margin=0.001)
    seen = []
    deadline = time.monotonic() + 3600.0
    minimize(objective, objective.bounds, make_pipeline(None), 124, 0, progress=False, deadline=deadline,
             callback=lambda opt: seen.append(opt.polish_deadline))
    assert seen and set(seen) == {deadline}
