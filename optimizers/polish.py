"""A gradient polish of a planned spline: SLSQP on the via points and the motion time.

The pipeline's episode scores a clamped cubic spline through K via points at equal segment
times, scaled to the least time within the limits.  In normalised time u in [0, 1] the
path q(u) does not depend on that time T, and it is *linear* in the via points V.  So the
least-time problem near a plan is a small smooth program in (V, T):

    minimise T
    subject to  |q'_j(u)| <= vmax_j T        (velocity: linear in V and T)
                |q''_j(u_k)| <= amax_j T^2   (acceleration, exact at the segment ends)
                c_i(q(u_s)) >= m_i + delta   (clearance of each kind i at sampled u_s)

with the clearances of :meth:`~aubo_env.collision.CollisionModel.clearances` (the
certified check's own distances: capsules, tool, spheres, boxes, cylinders, planes, own
pairs) and their gradients by forward differences in the joint angles (one batched call
for all seven).  Semi-infinite constraints are handled by constraint generation: after
each solve the path is sampled densely, and the local minima that break the margin join
the sampled set for the next solve; a trust region (a box around the last solution, halved
when a solve fails or jumps) keeps the linearisation honest.

It is a local method: it keeps the search's way round the obstacles and finds the least
time along it.  CMA-ES does the same by sampling, and needs thousands of episodes for it
(the valley it follows is long, narrow and curved); SLSQP, told where the active
constraints are, needs tens of iterations.  The result is a candidate, not a verdict: the
pipeline scores it with the certified episode like any other action, and keeps it only
when it is feasible and faster (:class:`~optimizers.pipeline.PlanPipeline`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from aubo_env.trajectory import spline_coefficients

#: Clearance (m) kept above each margin at the sampled instants: between samples and in the
#: certified check's bound (exact to about half its 2 mm tolerance) the path may come closer.
DELTA = 0.001
#: Half-width (rad) of the first trust region around the start, per via-point coordinate.
TRUST = 0.3
#: Solves (each SLSQP run, then the dense check) at most.
OUTER = 8
#: SLSQP iterations per solve at most.
MAX_ITER = 40
#: Samples per segment: of the clearance constraints to start with, of the velocity peaks'
#: search and of the dense check.
CLEARANCE_SAMPLES, VELOCITY_SAMPLES, DENSE_SAMPLES = 12, 24, 64
#: A solve is clean when the dense check finds at least this fraction of ``delta`` above
#: every margin (and every joint within its limit): a candidate for the certified check.
CLEAN = 0.5
#: Sampled clearances farther than this (m) above their margin are left out of a solve.
NEAR = 0.05
#: Joint positions beyond this fraction of their limit at a sample are constrained there.
POSITION_NEAR = 0.9
#: Kept inside a position limit (rad) at those samples: the spline bulges between them.
POSITION_SLACK = 1e-3
_EPS = 1e-6  # rad, the forward-difference step


@dataclass
class PolishStats:
    """What a polish cost: SLSQP iterations, solves, configurations whose clearances were
    computed, wall seconds."""

    iterations: int = 0
    solves: int = 0
    configurations: int = 0
    seconds: float = 0.0

    def to_dict(self) -> dict:
        return {"iterations": self.iterations, "solves": self.solves, "configurations": self.configurations,
                "seconds": round(self.seconds, 4)}


class SplineRows:
    """The clamped cubic spline through K+2 knots at equal segment times, in normalised time
    u in [0, 1], as rows of linear maps of the knots: ``q(u) = rows @ knots``."""

    def __init__(self, num_via_points: int) -> None:
        k = int(num_via_points)
        self.segments, self.h = k + 1, 1.0 / (k + 1)
        eye = np.eye(k + 2)[None]  # each knot alone: the spline is linear in them
        self._c = spline_coefficients(eye, np.full((1, k + 1), self.h))[0]  # (K+1, 4, K+2)

    def position_velocity(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows (len(u), K+2) of q and dq/du at normalised times ``u``."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        seg = np.minimum((u / self.h).astype(int), self.segments - 1)
        t = (u - seg * self.h)[:, None]
        c = self._c[seg]
        q = c[:, 0] + t * (c[:, 1] + t * (c[:, 2] + t * c[:, 3]))
        qd = c[:, 1] + t * (2.0 * c[:, 2] + 3.0 * t * c[:, 3])
        return q, qd

    def acceleration_ends(self) -> np.ndarray:
        """Rows (2 (K+1), K+2) of d2q/du2 at both ends of every segment: its extremes, since
        it is linear on each."""
        c, h = self._c, self.h
        return np.stack([2.0 * c[:, 2], 2.0 * c[:, 2] + 6.0 * h * c[:, 3]], axis=1).reshape(-1, c.shape[-1])

    def grid(self, per_segment: int) -> np.ndarray:
        return np.linspace(0.0, 1.0, self.segments * int(per_segment) + 1)


def polish(scenario, knots: np.ndarray, margins: np.ndarray, box: tuple | None = None, delta: float = DELTA,
           trust: float = TRUST, outer: int = OUTER) -> tuple[np.ndarray | None, PolishStats]:
    """The least-time spline near ``knots`` (K+2, 6) rad that keeps ``margins`` (obstacle,
    floor, self; m) plus ``delta`` at every sampled instant and at a dense check: its knots
    (K+2, 6), or None when no solve passed the dense check.  ``box``: (low, high) (K, 6) rad
    the via points must stay in (the episode's action box).  Deterministic."""
    from scipy.optimize import minimize as scipy_minimize  # its import is a second: paid when used

    began = time.perf_counter()
    stats = PolishStats()
    knots = np.asarray(knots, dtype=float)
    k = knots.shape[0] - 2
    model, lim = scenario.collision, scenario.limits
    need = np.asarray(margins, dtype=float)[np.asarray(model.public_index, dtype=int)]  # per kind
    rows = SplineRows(k)
    start, goal = knots[0], knots[-1]
    n_z = 6 * k + 1  # the via points, then T
    u_vel = rows.grid(VELOCITY_SAMPLES)
    grid_rows, vel_rows = rows.position_velocity(u_vel)
    acc_rows = rows.acceleration_ends()
    u_dense = rows.grid(DENSE_SAMPLES)
    dense_rows, _ = rows.position_velocity(u_dense)
    vmax, amax, qmax = lim.velocity, lim.acceleration, lim.position
    low = np.tile(-lim.position, k)
    high = np.tile(lim.position, k)
    if box is not None:
        low, high = np.maximum(low, np.ravel(box[0])), np.minimum(high, np.ravel(box[1]))

    def full(z: np.ndarray) -> np.ndarray:
        return np.vstack([start, z[:-1].reshape(k, 6), goal])

    def least_time(q_knots: np.ndarray) -> float:
        return float(max((np.abs(vel_rows @ q_knots) / vmax).max(),
                         np.sqrt((np.abs(acc_rows @ q_knots) / amax).max())))

    def clearances(q: np.ndarray, needed: np.ndarray | None = None) -> np.ndarray:  # q (6, M)
        stats.configurations += q.shape[1]
        return model.clearances(q, needed)

    u_set = rows.grid(CLEARANCE_SAMPLES)
    z = np.concatenate([np.clip(knots[1:-1].ravel(), low, high), [least_time(knots)]])
    best = None
    for _ in range(int(outer)):
        q_knots = full(z)
        # This solve's limit rows (velocity, acceleration, position: _joint_rows) and the
        # sampled instants whose clearance is near its margin.
        rows_of, joint_of, limit_of, power_of = _joint_rows(rows, q_knots, u_vel, vel_rows, grid_rows,
                                                            acc_rows, lim)
        pos_rows, _ = rows.position_velocity(u_set)
        sampled = clearances((pos_rows @ q_knots).T)
        kind, which = np.nonzero(sampled - (need + delta)[:, None] < NEAR)
        c_rows = pos_rows[which]
        index = np.arange(kind.size)
        # Each row's own kind only: a cell's kinds (tool against boxes, links against
        # cylinders...) are most of the cost, and a row needs one.
        own = np.zeros((model.num_kinds, kind.size), dtype=bool)
        own[kind, index] = True
        own7 = np.tile(own, (1, 7))

        def limits_fun(z, r=rows_of, j=joint_of, bound=limit_of, power=power_of):
            value = np.einsum("nk,nk->n", r, full(z)[:, j].T)
            room = bound * z[-1] ** power
            return np.concatenate([room - value, room + value])

        def limits_jac(z, r=rows_of, j=joint_of, bound=limit_of, power=power_of):
            jac = np.zeros((2, j.size, n_z))
            n = np.arange(j.size)
            for k_via in range(k):
                jac[0, n, 6 * k_via + j] = -r[:, k_via + 1]
            jac[1, :, :-1] = -jac[0, :, :-1]
            jac[:, :, -1] = bound * power * z[-1] ** np.maximum(power - 1, 0)
            return jac.reshape(-1, n_z)

        def clearance_fun(z, c_rows=c_rows, kind=kind, index=index, own=own):
            return clearances((c_rows @ full(z)).T, own)[kind, index] - need[kind] - delta

        def clearance_jac(z, c_rows=c_rows, kind=kind, index=index, own7=own7):
            q = (c_rows @ full(z)).T
            n = kind.size
            moved = np.concatenate([q] + [q + _EPS * np.eye(6)[:, [j]] for j in range(6)], axis=1)
            c = clearances(moved, own7)[kind]
            moves = [c[index, (j + 1) * n + index] - c[index, index] for j in range(6)]
            grad = np.stack(moves, axis=1) / _EPS
            jac = np.zeros((n, n_z))
            jac[:, :-1] = (c_rows[:, 1:-1, None] * grad[:, None, :]).reshape(n, -1)
            return jac

        centre = z[:-1]
        bounds = list(zip(np.maximum(low, centre - trust), np.minimum(high, centre + trust), strict=True))
        result = scipy_minimize(lambda z: (z[-1], np.eye(n_z)[-1]), z, jac=True, method="SLSQP",
                                bounds=bounds + [(1e-3, None)],
                                constraints=[{"type": "ineq", "fun": limits_fun, "jac": limits_jac},
                                             {"type": "ineq", "fun": clearance_fun, "jac": clearance_jac}],
                                options={"maxiter": MAX_ITER, "ftol": 1e-10})
        stats.iterations += int(result.nit)
        stats.solves += 1
        new = result.x.copy()
        new[-1] = least_time(full(new))
        path = dense_rows @ full(new)
        dense = clearances(path.T) - need[:, None]
        worst = float(dense.min())
        ok = worst >= CLEAN * delta and bool(np.all(np.abs(path) <= qmax))
        if ok and (best is None or new[-1] < best[1]):
            best = (full(new), float(new[-1]))
        if not ok:  # the dense minima below the margin join the sampled instants
            lowest = (dense <= np.roll(dense, 1, axis=1)) & (dense <= np.roll(dense, -1, axis=1))
            dips = (dense < delta) & lowest
            u_set = np.unique(np.concatenate([u_set, u_dense[np.nonzero(dips)[1]]]))
        if not result.success or new[-1] > 1.2 * z[-1]:
            trust *= 0.5
            continue
        settled = ok and abs(new[-1] - z[-1]) < 1e-4 * z[-1]
        z = new
        if settled:
            break
    stats.seconds = time.perf_counter() - began
    return (None if best is None else best[0]), stats


class Polisher:
    """The last stage of :class:`~optimizers.pipeline.PlanPipeline`: :func:`polish` of its
    best via points on the task's own model and margins (obstacle and floor
    ``clearance_margin``, own pairs ``self_margin``; m), inside the env's action box
    (``via_range`` rad around the line)."""

    def __init__(self, scenario, num_via_points: int, clearance_margin: float, self_margin: float = 0.0,
                 via_range: float = np.pi / 2) -> None:
        self.scenario, self.num_via = scenario, int(num_via_points)
        self.margins = np.array([clearance_margin, clearance_margin, self_margin], dtype=float)
        fractions = np.arange(1, self.num_via + 1) / (self.num_via + 1)
        self.line = scenario.start + fractions[:, None] * (scenario.goal - scenario.start)
        self.via_range = float(via_range)

    def candidate(self, offsets: np.ndarray, delta: float) -> tuple[np.ndarray | None, PolishStats]:
        """The polished via-point offsets (K, 6) rad from the line, or None, and the work."""
        sc = self.scenario
        knots = np.vstack([sc.start, self.line + offsets, sc.goal])
        # Just inside the action box, so that the action's clipping leaves the path alone.
        room = self.via_range * (1.0 - 1e-6)
        box = (self.line - room, self.line + room)
        polished, stats = polish(sc, knots, self.margins, box=box, delta=delta)
        return (None if polished is None else polished[1:-1] - self.line), stats


def _joint_rows(rows: SplineRows, q_knots, u_vel, vel_rows, grid_rows, acc_rows, lim) -> tuple:
    """The limit constraints of a solve as rows of the knots, one joint each: (rows (n, K+2),
    joint (n,), limit (n,), power of T (n,)), meaning ``|rows @ q[:, joint]| <= limit T^power``.
    Velocity where each joint's |q'| peaks on each segment now and at the knots (the peaks
    move little within a trust region); acceleration at every segment end (exact: linear on
    each); position where a joint comes near its limit (a spline may overshoot a knot)."""
    speed = np.abs(vel_rows @ q_knots)  # (U, 6)
    seg = np.minimum((u_vel / rows.h).astype(int), rows.segments - 1)
    # Every joint at every joint's peak: a peak that moves within the trust region is then
    # still held near where another joint's was.
    peaks = np.concatenate([np.flatnonzero(seg == s)[np.argmax(speed[seg == s], axis=0)]
                            for s in range(rows.segments)])
    at = np.unique(np.concatenate([peaks, np.searchsorted(u_vel, rows.grid(1))]))
    vel_r = np.repeat(vel_rows[at], 6, axis=0)
    vel_j = np.tile(np.arange(6), at.size)
    acc_r = np.repeat(acc_rows, 6, axis=0)
    acc_j = np.tile(np.arange(6), len(acc_rows))
    near_at, near_j = np.nonzero(np.abs(grid_rows @ q_knots) > POSITION_NEAR * lim.position)
    pos_r = grid_rows[near_at]
    r = np.concatenate([vel_r, acc_r, pos_r])
    j = np.concatenate([vel_j, acc_j, near_j]).astype(int)
    limit = np.concatenate([lim.velocity[vel_j], lim.acceleration[acc_j],
                            lim.position[near_j] - POSITION_SLACK])
    power = np.concatenate([np.ones(vel_j.size), np.full(acc_j.size, 2.0), np.zeros(near_j.size)])
    # Every row, even far from its limit: leaving those out (below half their limit) let the
    # solves break them by up to 2x and doubled the solves needed.
    return r, j, limit, power
