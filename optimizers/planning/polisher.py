"""The single motion's polish stage: `polish` of the
search's best via points, inside the env's action box, each clean solve certified by the
episode's own check."""

from __future__ import annotations

import numpy as np

from optimizers.planning.polish import PolishStats, polish

__all__ = ["Polisher"]


class Polisher:
    """The last stage of [`PlanPipeline`][optimizers.planning.pipeline.PlanPipeline]: `polish` of its
    best via points on the task's own model and margins (obstacle and floor
    ``clearance_margin``, own pairs ``self_margin``; m), inside the env's action box
    (``via_range`` rad around the line), each clean solve certified by the episode's own
    check (the env's, for these margins and via points)."""

    def __init__(self, scenario, num_via_points: int, clearance_margin: float, self_margin: float = 0.0,
                 via_range: float = np.pi / 2) -> None:
        self.scenario, self.num_via = scenario, int(num_via_points)
        self.margins = np.array([clearance_margin, clearance_margin, self_margin], dtype=float)
        fractions = np.arange(1, self.num_via + 1) / (self.num_via + 1)
        self.line = scenario.start + fractions[:, None] * (scenario.goal - scenario.start)
        self.via_range = float(via_range)
        self._episode = None

    @property
    def episode(self):
        """The episode of these margins and via points (the env's), made on first use."""
        if self._episode is None:
            from aubo_env.envs.trajectory_env import episode_config
            from aubo_env.rollout.episode import Episode

            margin, _, self_margin = self.margins
            self._episode = Episode(self.scenario, episode_config(
                num_via_points=self.num_via, timing="min_feasible", clearance_margin=float(margin),
                self_margin=float(self_margin)))
        return self._episode

    def certified(self, knots: np.ndarray) -> bool:
        """Whether the episode's certified check and limits accept the spline through
        ``knots`` (K+2, 6) rad at equal segment times (scaled to the limits)."""
        durations = np.full((1, self.num_via + 1), 1.0 / (self.num_via + 1))
        return bool(self.episode.score(np.asarray(knots)[None], durations)["feasible"][0])

    def candidate(self, offsets: np.ndarray, delta: float, deadline: float | None = None
                  ) -> tuple[np.ndarray | None, PolishStats]:
        """The polished via-point offsets (K, 6) rad from the line, or None, and the work;
        ``deadline`` (``time.monotonic()``, s): its solves end then."""
        sc = self.scenario
        knots = np.vstack([sc.start, self.line + offsets, sc.goal])
        # Just inside the action box, so that the action's clipping leaves the path alone.
        room = self.via_range * (1.0 - 1e-6)
        box = (self.line - room, self.line + room)
        shares = self.episode.stop_shares if sc.limits.jerk is not None else None
        polished, stats = polish(sc, knots, self.margins, box=box, delta=delta, certify=self.certified,
                                 stop_shares=shares, deadline=deadline)
        return (None if polished is None else polished[1:-1] - self.line), stats
