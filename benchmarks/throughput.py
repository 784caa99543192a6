"""Full trajectory evaluations per second: batched numpy vs single env steps vs PyBullet.

A full evaluation = decode the action, build the spline, time-scale it to the limits,
exact peak checks, and the dense collision check against obstacles, floor and self.
The PyBullet path checks one configuration at a time with ``getClosestPoints``, at the
numpy check's first-pass density (no arm point moves more than 5 cm between samples).
Two workloads: an early, spread-out population and a converged one hugging the obstacle
(where the certified check refines most).
"""

from __future__ import annotations

import time

import cma
import gymnasium as gym
import numpy as np

import aubo_env  # noqa: F401
from aubo_env.collision import ClearanceCheck
from aubo_env.episode import Episode
from aubo_env.robot import LEVER_ARMS
from aubo_env.scenario import paper_scenario
from aubo_env.sim import BulletScene
from aubo_env.trajectory import peak_rates


def populations(episode: Episode, size: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    spread = rng.uniform(-0.3, 0.3, (size, episode.config.action_size))
    es = cma.CMAEvolutionStrategy(np.zeros(episode.config.action_size), 0.3,
                                  {"bounds": [-1, 1], "seed": seed + 1, "verbose": -9, "popsize": 30})
    for _ in range(100):
        x = np.array(es.ask())
        es.tell(list(x), list(-episode.evaluate(x)["reward"]))
    converged = np.clip(np.array(es.ask(size)), -1, 1)
    return {"spread": spread, "converged": converged}


def rate(fn, items: int, min_time: float) -> float:
    count, start = 0, time.perf_counter()
    while True:
        fn()
        count += items
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return count / elapsed


def pybullet_evaluate(episode: Episode, scene: BulletScene, action: np.ndarray) -> float:
    result = episode.evaluate(action)  # decoding and timing are shared; the check is PyBullet's
    traj = episode.trajectory(result)
    vel, _ = peak_rates(traj.coefficients[None], traj.durations[None])
    path = float(((vel[0] * LEVER_ARMS).sum(axis=1) * traj.durations).sum())
    samples = max(2, int(np.ceil(path / ClearanceCheck().spacing)) + 1)
    lowest = np.inf
    for pose in traj.sample(np.linspace(0, traj.duration, samples))[0]:
        scene.set_joint_angles(pose)
        lowest = min(lowest, scene.clearances().min())
    return lowest


def run(batch: int = 1000, min_time: float = 2.0) -> list[dict]:
    scenario = paper_scenario()
    episode = Episode(scenario)
    env = gym.make("AuboTrajectory-v0")
    env.reset(seed=0)
    scene = BulletScene(scenario.link_radius)
    scene.set_obstacles(scenario.obstacles)
    rows = []
    for name, actions in populations(episode, batch).items():
        actions = actions.astype(np.float32)
        small = actions[: max(4, batch // 50)]
        bullet = rate(lambda small=small: [pybullet_evaluate(episode, scene, a) for a in small],
                      len(small), min_time)
        single = rate(lambda a=actions[: batch // 5]: [env.step(x) for x in a], batch // 5, min_time)
        batched = rate(lambda a=actions: episode.evaluate(a), batch, min_time)
        rows.append({"workload": name, "pybullet": bullet, "single": single, "batched": batched})
    scene.close()
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| workload | PyBullet, one configuration at a time | single env steps | batched numpy "
             "| batched / PyBullet |", "|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['workload']} | {r['pybullet']:,.0f} /s | {r['single']:,.0f} /s "
                     f"| {r['batched']:,.0f} /s | {r['batched'] / r['pybullet']:.1f}x |")
    return "\n".join(lines)


def scaling(batch: int = 1000, min_time: float = 2.0) -> str:
    """Batched evaluations/s as via points, obstacles and sampling density grow, and on a
    process pool of 2 workers; ratios to the default configuration and to PyBullet."""
    from concurrent.futures import ProcessPoolExecutor

    from aubo_env.collision import Sphere
    from aubo_env.episode import EpisodeConfig
    from aubo_env.scenario import Scenario
    from optimizers import EpisodeObjective
    from optimizers.driver import _evaluate

    base = paper_scenario()
    extra = (Sphere((-0.35, 0.45, 0.55), 0.12), Sphere((0.5, -0.3, 0.3), 0.1))
    variants = [
        ("default: 2 via points, 1 obstacle, 5 cm spacing", base, EpisodeConfig()),
        ("1 via point", base, EpisodeConfig(num_via_points=1)),
        ("4 via points", base, EpisodeConfig(num_via_points=4)),
        ("3 obstacles", Scenario(base.start, base.goal, base.obstacles + extra), EpisodeConfig()),
        ("denser samples: 2.5 cm spacing", base,
         EpisodeConfig(check=ClearanceCheck(spacing=0.025, max_pieces=32))),
        ("sparser samples: 10 cm spacing", base,
         EpisodeConfig(check=ClearanceCheck(spacing=0.1, max_pieces=8))),
    ]
    rng = np.random.default_rng(0)
    results = []
    for name, scenario, config in variants:
        episode = Episode(scenario, config)
        actions = rng.uniform(-0.3, 0.3, (batch, config.action_size)).astype(np.float32)
        results.append((name, rate(lambda e=episode, a=actions: e.evaluate(a), batch, min_time)))
    scene = BulletScene(base.link_radius)
    scene.set_obstacles(base.obstacles)
    episode = Episode(base)
    actions = rng.uniform(-0.3, 0.3, (batch, episode.config.action_size)).astype(np.float32)
    bullet = rate(lambda: [pybullet_evaluate(episode, scene, a) for a in actions[:20]], 20, min_time)
    scene.close()
    objective = EpisodeObjective()
    with ProcessPoolExecutor(2) as pool:
        _evaluate(objective, actions[:10], pool, 2)  # warm the workers: each builds its env once
        doubled = np.tile(actions, (2, 1))
        pooled = rate(lambda: _evaluate(objective, doubled, pool, 2), 2 * batch, min_time)
    results.append(("process pool, 2 workers (batch split in two)", pooled))
    default = results[0][1]
    rows = [[name, f"{r:,.0f} /s", f"{r / default:.2f}", f"{r / bullet:.0f}x"] for name, r in results]
    rows.append(["PyBullet, one configuration at a time", f"{bullet:,.0f} /s", f"{bullet / default:.3f}",
                 "1x"])
    from common import markdown_table

    return markdown_table(["configuration (spread population)", "evaluations", "/ default", "/ PyBullet"],
                          rows)
