"""One episode = one whole cycle: decode every leg's action block, build the splines,
check, score.  The batched core of ``AuboCycle-v0`` and of the optimisers' objective.

Action (each entry in [-1, 1]): the legs' blocks one after another.  A leg's block holds,
for each of its free sections (between two fixed knots, [`aubo_env.cycle`][aubo_env.cycle]), 6K values:
the sine-mode coefficients ``c = modes_range * a`` (K, 6) rad added to its K via points,
``via_k = base_k + sum_m sin(m pi s_k) / m^2 c[m]`` (as the single motion's
``action="modes"``, `aubo_env.motion.modes`).  The base motion (`LegLayout`) runs
along the polyline of the leg's fixed knots at the rest-to-rest bang-bang progress of the
whole leg, so it starts and ends at rest and crosses each pass point at speed.  Then, when
the leg has more than one section, one timing value per section: its segments' base times
times ``timing_ratio ** a_j``.  Last, six values for each pass point with a fly-by zone
(`aubo_env.cycle.zones`): its knot moves by ``Zone.scale * a`` rad from the point, and
the base of the free sections beside it with it (in proportion to their progress).  The
whole leg is then scaled to the least time within the velocity and acceleration limits
(its time follows from the limits); the pass points' velocities are the spline's, free,
not zero.  The all-zero action is every leg's base motion; for a leg from stop to stop
with nothing between, the leg is exactly the single motion's ``action="modes"`` spline.

Score.  A leg is feasible when its spline is (the certified clearance check of every link,
the tool, the floor and the arm's own pairs, the joint limits;
[`Episode.score`][aubo_env.rollout.episode.Episode.score]) and the
TCP stays within ``line_slack * tolerance`` of each approach and retreat line at
``line_samples`` instants per line segment (the planner re-checks every 1 ms against the
full tolerance).  ``cost = sum over legs of (its time if feasible, else T + penalty) +
the dwells``, with ``T = sum of max_leg_duration`` over legs, so every feasible cycle (cost
= the cycle time) beats every infeasible one; ``reward = -cost``.  Legs are independent
given their stops, so each leg's block is scored once per distinct value in a batch.

With a jerk limit in the cell's limits every leg has smooth stops at both ends
(`aubo_env.motion.stops`: two knots more, solved for zero acceleration there), and a
TCP speed limit holds on every leg, as in a single motion
([`Episode.score`][aubo_env.rollout.episode.Episode.score]); the legs'
splines then have the two stop knots among theirs (`leg_knot` finds a cycle point's).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aubo_env.check.continuous import ClearanceCheck
from aubo_env.cycle.cycle import Cycle
from aubo_env.cycle.legs import Leg, anchor_knots, tcp_positions
from aubo_env.cycle.zones import ZONE_SLACK
from aubo_env.geometry.tool import tcp_frame
from aubo_env.motion.modes import phases, rest_to_rest, sine_basis
from aubo_env.motion.stops import given_knot_index, stop_fractions, user_segment
from aubo_env.motion.trajectory import CubicTrajectory, bang_bang_time, spline_coefficients
from aubo_env.rollout.episode import Episode, EpisodeConfig, validate_actions


@dataclass(frozen=True)
class CycleConfig:
    """How a cycle's actions become legs and how they are scored (module docstring)."""

    num_via_points: int = 4
    modes_range: float = 1.0
    timing_ratio: float = 3.0
    max_leg_duration: float = 10.0
    check: ClearanceCheck = field(default_factory=ClearanceCheck)
    collision_penalty: float = 1.0
    penetration_weight: float = 10.0
    limit_penalty: float = 1.0
    limit_weight: float = 10.0
    line_weight: float = 100.0
    line_samples: int = 4
    line_slack: float = 0.8

    def __post_init__(self) -> None:
        if int(self.num_via_points) != self.num_via_points or self.num_via_points < 1:
            raise ValueError(f"num_via_points must be a whole number >= 1, got {self.num_via_points}")
        for name in ("modes_range", "max_leg_duration", "line_slack"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        if not (np.isfinite(self.timing_ratio) and self.timing_ratio > 1):
            raise ValueError(f"timing_ratio must be a number above 1, got {self.timing_ratio}")
        if self.line_slack > 1:
            raise ValueError(f"line_slack must be at most 1 (a fraction of the tolerance), "
                             f"got {self.line_slack}")
        if int(self.line_samples) != self.line_samples or self.line_samples < 1:
            raise ValueError(f"line_samples must be a whole number >= 1, got {self.line_samples}")


def _rest_to_rest_time(progress: np.ndarray) -> np.ndarray:
    """The inverse of `rest_to_rest`: the time fraction at which the
    bang-bang progress reaches ``progress`` (0..1)."""
    c = np.clip(progress, 0.0, 1.0)
    return np.where(c < 0.5, np.sqrt(c / 2.0), 1.0 - np.sqrt((1.0 - c) / 2.0))


class LegLayout:
    """Where a leg's values sit in its action block, and its fixed parts.

    The base motion runs along the polyline of the leg's fixed knots at the rest-to-rest
    bang-bang progress of the whole leg (distance measured as the time the slowest joint
    needs at its top speed): each fixed knot gets the time fraction at which that progress
    reaches it, the free sections' via points sit at equal time steps between their ends,
    and every segment's time is its share of that timeline.  The pass points are then
    crossed at the speed the whole leg's profile has there, and the line knots (placed for
    a uniform start or stop, `line_knots`) match it."""

    def __init__(self, leg: Leg, config: CycleConfig, limits) -> None:
        self.leg = leg
        k = int(config.num_via_points)
        self.k = k
        a = leg.anchors
        self.free = [j for j, (kind, _, _) in enumerate(leg.sections) if kind == "free"]
        self.num_sections = len(leg.sections)
        self.modes_size = 6 * k * len(self.free)
        #: Where the timing values end; the zoned knots' values (6 each) follow them.
        self.timing_end = self.modes_size + (self.num_sections if self.num_sections > 1 else 0)
        self.zone_anchors = sorted(leg.zones)
        self.size = self.timing_end + 6 * len(self.zone_anchors)
        self.basis = sine_basis(k)
        self.anchor_knot = anchor_knots(leg, k)
        self.num_knots = int(self.anchor_knot[-1]) + 1
        gaps = np.maximum((np.abs(np.diff(a, axis=0)) / limits.velocity).max(axis=1), 1e-9)
        progress = np.concatenate([[0.0], np.cumsum(gaps)]) / gaps.sum()
        tau = _rest_to_rest_time(progress)  # (A,) time fraction at each fixed knot
        knot_tau = np.empty(self.num_knots)
        knot_tau[self.anchor_knot] = tau
        self.base_via = {}
        #: {free section: [(zone slot, (K,) weight of its shift on each via point)]}.
        self.zone_weights: dict = {}
        for j, (kind, first, last) in enumerate(leg.sections):
            if kind != "free":
                continue
            k0 = self.anchor_knot[first]
            steps = tau[first] + phases(k) * (tau[last] - tau[first])
            knot_tau[k0 + 1:k0 + 1 + k] = steps
            along = (rest_to_rest(steps) - progress[first]) / max(progress[last] - progress[first], 1e-12)
            self.base_via[j] = a[first] + along[:, None] * (a[last] - a[first])
            # A zoned end moves the section's base with it: (via point, zone slot, weight).
            for slot, anchor in enumerate(self.zone_anchors):
                if anchor in (first, last):
                    self.zone_weights.setdefault(j, []).append(
                        (slot, along if anchor == last else 1.0 - along))
        total = max(bang_bang_time(a[0], a[-1], limits.velocity, limits.acceleration), 1e-3)
        #: Each segment's base time (s), and which section it belongs to.
        self.base_durations = np.maximum(np.diff(knot_tau), 1e-6) * total
        self.segment_section = np.empty(self.num_knots - 1, dtype=int)
        for j, (_, first, last) in enumerate(leg.sections):
            self.segment_section[self.anchor_knot[first]:self.anchor_knot[last]] = j
        #: With a jerk limit, where the leg's stop knots sit (the shares (2,) of its end
        #: segments, set by the limits for its base motion: one choice per leg); else None.
        self.stop_shares = None
        if limits.jerk is not None:
            base = self.decode(np.zeros((1, self.size)), config, limits)
            self.stop_shares = stop_fractions(*base, limits)[0]

    def decode(self, block: np.ndarray, config: CycleConfig, limits) -> tuple[np.ndarray, np.ndarray]:
        """Knots (N, M+2, 6) rad and segment times (N, M+1) s of action blocks (N, size)."""
        n, k = block.shape[0], self.k
        a = self.leg.anchors
        knots = np.empty((n, self.num_knots, 6))
        shifts = self.zone_shifts(block)
        if self.num_sections > 1:
            scale = config.timing_ratio ** block[:, self.modes_size:self.timing_end]
            durations = self.base_durations[None] * scale[:, self.segment_section]
        else:
            durations = np.broadcast_to(self.base_durations, (n, self.num_knots - 1)).copy()
        free_slot = 0
        for j, (kind, first, last) in enumerate(self.leg.sections):
            k0, k1 = self.anchor_knot[first], self.anchor_knot[last]
            if kind == "free":
                knots[:, k0] = a[first]
                c = config.modes_range * block[:, free_slot * 6 * k:(free_slot + 1) * 6 * k].reshape(n, k, 6)
                free_slot += 1
                via = self.base_via[j][None] + np.einsum("km,nmj->nkj", self.basis, c)
                for slot, weight in self.zone_weights.get(j, ()):
                    via = via + weight[None, :, None] * shifts[:, slot, None]
                knots[:, k0 + 1:k1] = np.clip(via, -limits.position, limits.position)
            else:
                knots[:, k0:k1] = a[first:last]
        knots[:, -1] = a[-1]
        for slot, anchor in enumerate(self.zone_anchors):
            knots[:, self.anchor_knot[anchor]] = np.clip(a[anchor] + shifts[:, slot], -limits.position,
                                                         limits.position)
        return knots, durations

    def zone_shifts(self, block: np.ndarray) -> np.ndarray:
        """Each zoned knot's move (N, Z, 6) rad from its point: ``Zone.scale`` times its
        action values."""
        values = block[:, self.timing_end:].reshape(len(block), -1, 6)
        scales = np.array([self.leg.zones[a].scale for a in self.zone_anchors]).reshape(-1, 6)
        return values * scales[None]

    def zone_ratio(self, knots: np.ndarray) -> np.ndarray:
        """The largest share (N,) of its zone any zoned knot of ``knots`` (N, M+2, 6) uses
        (`Zone.ratio`; 0 without zones)."""
        worst = np.zeros(knots.shape[0])
        for anchor in self.zone_anchors:
            worst = np.maximum(worst, self.leg.zones[anchor].ratio(knots[:, self.anchor_knot[anchor]]))
        return worst

    def line_deviation(self, knots: np.ndarray, durations: np.ndarray, tcp: np.ndarray, samples: int
                       ) -> np.ndarray:
        """Largest TCP distance (N,) m from each approach/retreat line, at ``samples``
        instants inside each line segment, over the leg's lines (the ratio to each line's
        tolerance: ``deviation / tolerance``).  ``knots`` may be the leg's spline with smooth
        stops (two knots more): its pieces of the line's segments are sampled then."""
        n = knots.shape[0]
        worst = np.zeros(n)
        if not self.leg.lines:
            return worst
        coeffs = spline_coefficients(knots, durations)
        frac = (np.arange(samples) + 0.5) / samples
        smooth = knots.shape[1] == self.num_knots + 2
        for line in self.leg.lines:
            first, last = line.first_knot, line.first_knot + line.segments
            segs = np.arange(self.anchor_knot[first], self.anchor_knot[last])
            if smooth:
                segs = np.flatnonzero(np.isin(user_segment(self.num_knots - 1), segs))
            c = coeffs[:, segs]  # (N, S, 4, 6)
            tau = durations[:, segs][:, :, None] * frac[None, None]  # (N, S, F)
            t = tau[..., None]
            q = (c[:, :, None, 0] + t * (c[:, :, None, 1] + t * (c[:, :, None, 2] + t * c[:, :, None, 3])))
            worst = np.maximum(worst, distance_to_segment(tcp_positions(q, tcp), line.begin, line.end)
                               .reshape(n, -1).max(axis=1) / line.tolerance)
        return worst


def distance_to_segment(points: np.ndarray, begin: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Distances (...) m of ``points`` (..., 3) from the segment ``begin``-``end``."""
    axis = end - begin
    u = np.clip(((points - begin) @ axis) / float(axis @ axis), 0.0, 1.0)
    return np.linalg.norm(points - begin - u[..., None] * axis, axis=-1)


class CycleEpisode:
    """Scores batches of whole-cycle actions: ``evaluate(actions)`` -> dict of arrays."""

    def __init__(self, cycle: Cycle, config: CycleConfig = CycleConfig()) -> None:
        self.cycle, self.config = cycle, config
        limits = cycle.cell.limits
        self.layouts = [LegLayout(leg, config, limits) for leg in cycle.legs]
        self.slices, start = [], 0
        for layout in self.layouts:
            self.slices.append(slice(start, start + layout.size))
            start += layout.size
        self.action_size = start
        leg_config = EpisodeConfig(num_via_points=0, check=config.check,
                                   collision_penalty=config.collision_penalty,
                                   penetration_weight=config.penetration_weight,
                                   limit_penalty=config.limit_penalty,
                                   limit_weight=config.limit_weight, max_duration=config.max_leg_duration)
        self.leg_episode = Episode(cycle.cell, leg_config)
        self.tcp = tcp_frame(cycle.cell.tool)
        self.time_limit = config.max_leg_duration * len(cycle.legs)

    def validate(self, actions: np.ndarray) -> np.ndarray:
        """float32 actions (N, D) -> float64; ValueError naming a bad value (as the single env)."""
        return validate_actions(actions, self.action_size)

    def evaluate_leg(self, i: int, block: np.ndarray) -> dict[str, np.ndarray]:
        """Score action blocks (N, size) of leg ``i``: the single-motion keys of
        [`Episode.score`][aubo_env.rollout.episode.Episode.score] plus ``line_ratio`` (deviation / tolerance)
        and ``cost``."""
        cfg, layout = self.config, self.layouts[i]
        knots, durations = layout.decode(block, cfg, self.cycle.cell.limits)
        out = self.leg_episode.score(knots, durations, time_limit=cfg.max_leg_duration,
                                     stop_shares=layout.stop_shares)
        ratio = layout.line_deviation(out["knots"], out["durations"], self.tcp, cfg.line_samples)
        off_line = ratio > cfg.line_slack
        penalty = np.where(out["feasible"], 0.0, -out["reward"] - cfg.max_leg_duration)
        penalty = penalty + off_line * (cfg.limit_penalty + cfg.line_weight * (ratio - cfg.line_slack))
        out["feasible"] = out["feasible"] & ~off_line
        out["line_ratio"] = ratio
        if layout.zone_anchors:
            zone = layout.zone_ratio(knots)
            off_zone = zone > ZONE_SLACK
            penalty = penalty + off_zone * (cfg.limit_penalty + cfg.line_weight * (zone - ZONE_SLACK))
            out["feasible"] = out["feasible"] & ~off_zone
            out["zone_ratio"] = zone
        else:
            out["zone_ratio"] = np.zeros(len(block))
        out["cost"] = np.where(out["feasible"], out["duration"], self.time_limit + penalty)
        return out

    def evaluate(self, actions: np.ndarray) -> dict[str, np.ndarray]:
        """Score a batch.  Keys: reward, duration (the cycle time, s), feasible, collision,
        min_clearance, floor_clearance, self_clearance (m), limit_ratio, position_ratio,
        line_ratio (each the worst over the legs), leg_duration, leg_feasible (N, legs) and
        ``legs``: each leg's (knots, durations)."""
        actions = self.validate(actions)
        legs = []
        for i, sl in enumerate(self.slices):
            block = actions[:, sl]
            unique, inverse = np.unique(block, axis=0, return_inverse=True)
            out = self.evaluate_leg(i, unique)
            legs.append({key: value[inverse.reshape(-1)] for key, value in out.items()})
        cost = sum(leg["cost"] for leg in legs) + self.cycle.dwell_s
        stack = {key: np.stack([leg[key] for leg in legs], axis=1)
                 for key in ("duration", "feasible", "collision", "min_clearance", "floor_clearance",
                             "self_clearance", "limit_ratio", "position_ratio", "line_ratio", "zone_ratio")}
        feasible = stack["feasible"].all(axis=1)
        return {
            "reward": -cost,
            "duration": stack["duration"].sum(axis=1) + self.cycle.dwell_s,
            "feasible": feasible,
            "collision": stack["collision"].any(axis=1),
            **{key: stack[key].min(axis=1) for key in ("min_clearance", "floor_clearance", "self_clearance")},
            **{key: stack[key].max(axis=1) for key in ("limit_ratio", "position_ratio", "line_ratio",
                                                       "zone_ratio")},
            "leg_duration": stack["duration"],
            "leg_feasible": stack["feasible"],
            "legs": [(leg["knots"], leg["durations"]) for leg in legs],
        }

    def trajectory(self, result: dict, index: int = 0) -> CycleTrajectory:
        """The whole cycle of one evaluated action."""
        return CycleTrajectory(self.cycle, [CubicTrajectory(k[index], d[index]) for k, d in result["legs"]])


def sample_pieces(pieces: list[tuple], duration: float, t: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Angles, velocities, accelerations (len(t), 6) at times ``t`` (s, clipped to
    [0, ``duration``]) of a motion in ``pieces``: each (kind, start s, length s, what), a
    ``"rest"`` holding the angles ``what`` (6,) rad, any other kind the spline ``what``."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    q, qd, qdd = (np.zeros((len(t), 6)) for _ in range(3))
    starts = np.array([p[1] for p in pieces])
    which = np.clip(np.searchsorted(starts, np.clip(t, 0.0, duration), side="right") - 1, 0, len(pieces) - 1)
    for i, (kind, begin, _, what) in enumerate(pieces):
        rows = which == i
        if not rows.any():
            continue
        if kind == "rest":
            q[rows] = what
        else:
            q[rows], qd[rows], qdd[rows] = what.sample(t[rows] - begin)
    return q, qd, qdd


class CycleTrajectory:
    """The legs one after another, the arm resting at each stop for its dwell.

    A stop's dwell comes on arrival, except the first point of an open cycle's, which comes
    before the first leg (the arm starts there).  ``events``: (time s, point index) of every
    arrival at a cycle point, stops and pass points, in order.  ``stop_events``: (time s,
    point index, name) of each stop's ``events``, at its arrival (the start of its dwell;
    a closed cycle's first stop at the end, where its dwell is)."""

    def __init__(self, cycle: Cycle, legs: list[CubicTrajectory]) -> None:
        self.cycle, self.legs = cycle, list(legs)
        pieces, events, t = [], [], 0.0
        first = cycle.points[0]
        events.append((0.0, first.index))
        if not cycle.closed and first.dwell_s > 0:
            pieces.append(("rest", t, first.dwell_s, first.q))
            t += first.dwell_s
        for leg, traj in zip(cycle.legs, self.legs, strict=True):
            pieces.append(("leg", t, traj.duration, traj))
            for anchor, point in sorted(leg.points.items()):
                if anchor == 0:
                    continue
                knot = leg_knot(leg, anchor, traj, cycle.cell.limits.smooth_stops)
                events.append((t + float(traj.breakpoints[knot]), point))
            t += traj.duration
            stop = cycle.points[leg.points[len(leg.anchors) - 1]]
            if stop.dwell_s > 0:
                pieces.append(("rest", t, stop.dwell_s, stop.q))
                t += stop.dwell_s
        self.pieces, self.events, self.duration = pieces, events, t
        # Each stop's arrival; a closed cycle's first stop is arrived at at the end (its dwell is there).
        arrivals = [(t_s, i) for k, (t_s, i) in enumerate(events)
                    if cycle.points[i].kind == "stop" and (k > 0 or not cycle.closed)]
        self.stop_events = [(float(t_s), int(i), name) for t_s, i in arrivals
                            for name in cycle.points[i].events]

    def __eq__(self, other: object) -> bool:
        """The same motion: equal legs (knots and durations, bit for bit), the same rests
        (start s, length s, pose rad) and the same arrivals at the cycle's points."""
        if not isinstance(other, CycleTrajectory):
            return NotImplemented
        if self.legs != other.legs or self.events != other.events or len(self.pieces) != len(other.pieces):
            return False
        for mine, theirs in zip(self.pieces, other.pieces, strict=True):
            if mine[:3] != theirs[:3]:
                return False
            if mine[0] == "rest" and not np.array_equal(mine[3], theirs[3]):
                return False
        return True

    __hash__ = None  # mutable arrays inside

    @property
    def leg_durations(self) -> list[float]:
        return [traj.duration for traj in self.legs]

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Angles, velocities, accelerations (len(t), 6) at times ``t`` (s) of the cycle."""
        return sample_pieces(self.pieces, self.duration, t)

    def point_index(self, t: np.ndarray) -> np.ndarray:
        """The index of the last cycle point passed (or reached) at each time ``t`` (s)."""
        times = np.array([e[0] for e in self.events])
        points = np.array([e[1] for e in self.events])
        k = np.searchsorted(times, np.asarray(t, dtype=float) + 1e-12, side="right") - 1
        return points[np.clip(k, 0, len(points) - 1)]


def leg_knot(leg: Leg, anchor: int, trajectory: CubicTrajectory, smooth_stops: bool = False) -> int:
    """The knot index of ``anchor`` in a leg's spline (every free section holds the same
    number of via points); ``smooth_stops``: the spline has the two stop knots of a jerk
    limit (`aubo_env.motion.stops`) among its knots."""
    free = sum(kind == "free" for kind, _, _ in leg.sections)
    count = len(trajectory.knots) - (2 if smooth_stops else 0)
    k = (count - len(leg.anchors)) // max(1, free)
    index = int(anchor_knots(leg, k)[anchor])
    return int(given_knot_index(count)[index]) if smooth_stops else index
