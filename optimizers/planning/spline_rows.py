"""The clamped cubic spline as linear maps of its knots, in normalised time: the rows the
polish's constraints are made of (`SplineRows`), the free coordinates that place
the knots (`KnotMap`), and a cycle leg's straight-line rows (`LineRows`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aubo_env.motion.stops import stop_durations, stop_map
from aubo_env.motion.trajectory import spline_coefficients

#: Joint positions beyond this fraction of their limit at a sample are constrained there.
POSITION_NEAR = 0.9
#: Kept inside a position limit (rad) at those samples: the spline bulges between them.
POSITION_SLACK = 1e-3

__all__ = ["KnotMap", "LineRows", "RowSet", "SplineRows", "TimedRows", "TimingMap"]


class SplineRows:
    """The clamped cubic spline through N knots, each segment a fixed fraction of the motion
    time (equal by default: N = K+2 knots), in normalised time u in [0, 1], as rows of
    linear maps of the knots: ``q(u) = rows @ knots``.

    ``smooth_stops``: the spline with smooth stops of a jerk limit
    (`aubo_env.motion.stops`), its two stop knots a linear map of the N given ones, at
    the shares ``stop_fraction`` of the end segments (one, or (2,) the first's and the
    last's; default the longest); its segments (``segments``, ``h``, ``edges``) are then its
    K+3, the rows still of the N knots."""

    def __init__(self, num_via_points: int, fractions: np.ndarray | None = None,
                 smooth_stops: bool = False, stop_fraction=None) -> None:
        k = int(num_via_points)
        if fractions is None:
            self.segments = k + 1
            self.h = np.full(k + 1, 1.0 / (k + 1))
            self.edges = np.arange(k + 2) * (1.0 / (k + 1))
        else:
            f = np.asarray(fractions, dtype=float)
            if f.shape != (k + 1,) or not np.all(f > 0):
                raise ValueError(f"fractions must be {k + 1} positive shares of the motion time, got {f}")
            self.segments, self.h = k + 1, f / f.sum()
            self.edges = np.concatenate([[0.0], np.cumsum(self.h)])
            self.edges[-1] = 1.0
        self._uniform = fractions is None and not smooth_stops
        # The segments between the N given knots, whatever smooth stops add inside the ends.
        self.knot_h, self.knot_edges = self.h, self.edges
        if smooth_stops:
            shares = None if stop_fraction is None else np.asarray(stop_fraction, dtype=float).reshape(1, -1)
            expand = stop_map(self.h, shares)  # (K+4, K+2)
            self.h = stop_durations(self.h[None], shares)[0]
            self.segments = k + 3
            self.edges = np.concatenate([[0.0], np.cumsum(self.h)])
            self.edges[-1] = 1.0
            eye = np.eye(k + 4)[None]
            self._c = np.einsum("sik,kn->sin", spline_coefficients(eye, self.h[None])[0], expand)
        else:
            eye = np.eye(k + 2)[None]  # each knot alone: the spline is linear in them
            self._c = spline_coefficients(eye, self.h[None])[0]  # (K+1, 4, K+2)

    @classmethod
    def of_limits(cls, num_via_points: int, fractions: np.ndarray | None, limits,
                  stop_shares: np.ndarray | None = None) -> SplineRows:
        """The rows of the episode's spline under ``limits``: with a jerk limit, with smooth
        stops at ``stop_shares`` (2,) of the end segments (the episode's own; default
        `STOP_FRACTION`)."""
        return cls(num_via_points, fractions, limits.jerk is not None, stop_shares)

    def _segment(self, u: np.ndarray) -> np.ndarray:
        if self._uniform:
            return np.minimum((u / self.h[0]).astype(int), self.segments - 1)
        return np.clip(np.searchsorted(self.edges, u, side="right") - 1, 0, self.segments - 1)

    def position_velocity(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows (len(u), K+2) of q and dq/du at normalised times ``u``."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        seg = self._segment(u)
        t = (u - (seg * self.h[0] if self._uniform else self.edges[seg]))[:, None]
        c = self._c[seg]
        q = c[:, 0] + t * (c[:, 1] + t * (c[:, 2] + t * c[:, 3]))
        qd = c[:, 1] + t * (2.0 * c[:, 2] + 3.0 * t * c[:, 3])
        return q, qd

    def acceleration_ends(self) -> np.ndarray:
        """Rows (2 (K+1), K+2) of d2q/du2 at both ends of every segment: its extremes, since
        it is linear on each."""
        c, h = self._c, self.h[:, None]
        return np.stack([2.0 * c[:, 2], 2.0 * c[:, 2] + 6.0 * h * c[:, 3]], axis=1).reshape(-1, c.shape[-1])

    def jerk_rows(self) -> np.ndarray:
        """Rows (segments, K+2) of d3q/du3 on every segment: constant on each."""
        return 6.0 * self._c[:, 3]

    def velocity_peaks(self, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where each joint's velocity peaks inside each segment (the vertex of its
        quadratic, clipped to the segment) as rows of dq/du there, (K+1, 6, K+2), and those
        velocities (K+1, 6).  By the envelope theorem the rows are also the peaks'
        gradients in the knots: the peak's own move does not change it to first order."""
        c = self._c  # (S, 4, K+2)
        a = np.einsum("sik,kj->sij", c, knots)  # (S, 4, 6) each joint's coefficients
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(a[:, 3] != 0.0, -a[:, 2] / (3.0 * a[:, 3]), 0.0)
        t = np.clip(t, 0.0, self.h[:, None])[:, :, None]  # (S, 6, 1)
        rows = c[:, None, 1] + 2.0 * t * c[:, None, 2] + 3.0 * t**2 * c[:, None, 3]
        return rows, np.einsum("sjk,kj->sj", rows, knots)

    def grid(self, per_segment: int) -> np.ndarray:
        """``per_segment`` equal steps in every segment, both ends included."""
        n = int(per_segment)
        if self._uniform:
            return np.linspace(0.0, 1.0, self.segments * n + 1)
        steps = self.edges[:-1, None] + self.h[:, None] * (np.arange(n) / n)[None]
        return np.append(steps.ravel(), 1.0)


@dataclass
class KnotMap:
    """The knots (N, 6) rad as an affine map of P free rows z (P, 6): ``offset + basis @ z``
    (``offset`` (N, 6), ``basis`` (N, P)).  `inner`: the inner knots free, the ends
    fixed; a cycle leg's map frees its sections' sine-mode coefficients instead."""

    offset: np.ndarray
    basis: np.ndarray

    @classmethod
    def inner(cls, knots: np.ndarray) -> KnotMap:
        knots = np.asarray(knots, dtype=float)
        offset = np.zeros_like(knots)
        offset[[0, -1]] = knots[[0, -1]]
        return cls(offset, np.eye(len(knots))[:, 1:-1])

    def knots(self, z: np.ndarray) -> np.ndarray:
        return self.offset + self.basis @ z


@dataclass
class LineRows:
    """The TCP kept within ``room`` (m) of the segment ``begin``-``end`` (3,) m at the
    instants ``local`` (fractions of their segment's time) of the spline's ``segments``; a
    zone's ball is the segment of one point; ``tcp`` (4, 4) its frame in the flange's.
    ``deviation`` may be another measure of the joint angles (a zone's: distance over its
    radius, or the tool's turn over its angle)."""

    segments: np.ndarray
    local: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    room: float
    tcp: np.ndarray
    measure: object = None
    #: How far (in the measure's unit) a polished path may miss ``room`` at these instants
    #: and still be offered to the episode's own check.
    give: float = 0.0

    def instants(self, rows: SplineRows) -> np.ndarray:
        """The normalised times u of the instants, on the segments between ``rows``' given
        knots (smooth stops' extra knots split the end segments, not these times)."""
        return rows.knot_edges[self.segments] + rows.knot_h[self.segments] * self.local

    def deviation(self, q: np.ndarray) -> np.ndarray:
        """Distances (...) m from the segment of the TCP at joint angles (..., 6) rad (or the
        ``measure`` of them)."""
        if self.measure is not None:
            return self.measure(q)
        from aubo_env.cycle.episode import distance_to_segment
        from aubo_env.cycle.legs import tcp_positions

        return distance_to_segment(tcp_positions(q, self.tcp), self.begin, self.end)


@dataclass
class TimingMap:
    """Segment shares as a function of timing values w (W,): segment i lasts ``base[i] *
    ratio ** w[section[i]]``, normalised to 1 (a cycle leg's timing values,
    `aubo_env.cycle.episode`); w within ``low``..``high``, from ``w0``."""

    base: np.ndarray
    section: np.ndarray
    ratio: float
    w0: np.ndarray
    low: np.ndarray
    high: np.ndarray

    def fractions(self, w: np.ndarray) -> np.ndarray:
        d = self.base * self.ratio ** np.asarray(w, dtype=float)[self.section]
        return d / d.sum()


class RowSet:
    """The rows a polish reads, at one set of segment shares, each worked out when first
    asked: the spline's own (`spline`), velocity at its knots (`knot`),
    acceleration at its segment ends (`acc`), position on a grid (`grid`) and a
    dense grid (`dense`, at `u_dense`), and at each line's instants
    (`lines`); `kept` holds any other, by name."""

    def __init__(self, spline: SplineRows, lines, grid_samples: int, dense_samples: int) -> None:
        self.spline, self._lines = spline, lines
        self._samples = (int(grid_samples), int(dense_samples))
        self._kept: dict = {}

    def kept(self, name, make):
        """The rows ``make()`` under ``name``, worked out once."""
        if name not in self._kept:
            self._kept[name] = make()
        return self._kept[name]

    @property
    def knot(self) -> np.ndarray:
        return self.kept("knot", lambda: self.spline.position_velocity(self.spline.grid(1))[1])

    @property
    def acc(self) -> np.ndarray:
        return self.kept("acc", self.spline.acceleration_ends)

    @property
    def jerk(self) -> np.ndarray:
        return self.kept("jerk", self.spline.jerk_rows)

    @property
    def grid(self) -> np.ndarray:
        return self.kept("grid", lambda: self.rows_at(self.spline.grid(self._samples[0])))

    @property
    def u_dense(self) -> np.ndarray:
        return self.kept("u_dense", lambda: self.spline.grid(self._samples[1]))

    @property
    def dense(self) -> np.ndarray:
        return self.kept("dense", lambda: self.rows_at(self.u_dense))

    @property
    def lines(self) -> list:
        return self.kept("lines", lambda: [self.rows_at(line.instants(self.spline)) for line in self._lines])

    def rows_at(self, u: np.ndarray) -> np.ndarray:
        return self.spline.position_velocity(u)[0]


class TimedRows:
    """`RowSet` at the segment shares of timing values w (``timing`` a
    `TimingMap`; the last few kept), or one fixed set (``timing`` the fractions, or
    None: equal)."""

    def __init__(self, num_via_points: int, timing, lines, grid_samples: int, dense_samples: int,
                 smooth_stops: bool = False, stop_shares=None) -> None:
        self.k, self.lines = int(num_via_points), tuple(lines)
        self.smooth_stops, self.stop_shares = bool(smooth_stops), stop_shares
        self.samples = (int(grid_samples), int(dense_samples))
        self.timing = timing if isinstance(timing, TimingMap) else None
        self._fixed = None if self.timing is not None else self._build(timing)
        self._kept: dict = {}

    def _build(self, fractions) -> RowSet:
        return RowSet(SplineRows(self.k, fractions, self.smooth_stops, self.stop_shares), self.lines,
                      *self.samples)

    def at(self, w: np.ndarray) -> RowSet:
        if self.timing is None:
            return self._fixed
        key = np.asarray(w, dtype=float).tobytes()
        if key not in self._kept:
            if len(self._kept) >= 64:
                self._kept.pop(next(iter(self._kept)))
            self._kept[key] = self._build(self.timing.fractions(w))
        return self._kept[key]


def _near_limits(q_knots, grid_rows, lim) -> tuple[np.ndarray, np.ndarray]:
    """The (sample, joint) pairs of a solve's position rows: where a joint comes beyond
    `POSITION_NEAR` of its limit."""
    return np.nonzero(np.abs(grid_rows @ q_knots) > POSITION_NEAR * lim.position)


def _joint_rows(q_knots, knot_rows, grid_rows, acc_rows, lim, near=None, jerk_rows=None) -> tuple:
    """The linear limit constraints of a solve as rows of the knots, one joint each: (rows
    (n, K+2), joint (n,), limit (n,), power of T (n,)), meaning ``|rows @ q[:, joint]| <=
    limit T^power``.  Velocity at the knots (a segment's inner peak is the nonlinear
    ``peaks`` constraint); acceleration at every segment end (exact: linear on each);
    position where a joint comes near its limit (a spline may overshoot a knot; ``near``:
    those (sample, joint) pairs, else `_near_limits` of ``q_knots``); with
    ``jerk_rows``, the jerk of every segment (exact: constant on each)."""
    vel_r = np.repeat(knot_rows, 6, axis=0)
    vel_j = np.tile(np.arange(6), len(knot_rows))
    acc_r = np.repeat(acc_rows, 6, axis=0)
    acc_j = np.tile(np.arange(6), len(acc_rows))
    near_at, near_j = _near_limits(q_knots, grid_rows, lim) if near is None else near
    pos_r = grid_rows[near_at]
    r = np.concatenate([vel_r, acc_r, pos_r])
    j = np.concatenate([vel_j, acc_j, near_j]).astype(int)
    limit = np.concatenate([lim.velocity[vel_j], lim.acceleration[acc_j],
                            lim.position[near_j] - POSITION_SLACK])
    power = np.concatenate([np.ones(vel_j.size), np.full(acc_j.size, 2.0), np.zeros(near_j.size)])
    if jerk_rows is not None:
        jerk_j = np.tile(np.arange(6), len(jerk_rows))
        r, j = np.concatenate([r, np.repeat(jerk_rows, 6, axis=0)]), np.concatenate([j, jerk_j])
        limit = np.concatenate([limit, lim.jerk[jerk_j]])
        power = np.concatenate([power, np.full(jerk_j.size, 3.0)])
    # Every row, even far from its limit: leaving those out (below half their limit) let the
    # solves break them by up to 2x and doubled the solves needed.
    return r, j, limit, power
