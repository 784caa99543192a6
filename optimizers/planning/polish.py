"""A gradient polish of a planned spline: SLSQP on the via points and the motion time.

The pipeline's episode scores a clamped cubic spline through K via points at equal segment
times, scaled to the least time within the limits.  In normalised time u in [0, 1] the
path q(u) does not depend on that time T, and it is *linear* in the via points V.  So the
least-time problem near a plan is a small smooth program in (V, T):

    minimise T
    subject to  |q'_j(u)| <= vmax_j T        (velocity: linear in V and T)
                |q''_j(u_k)| <= amax_j T^2   (acceleration, exact at the segment ends)
                c_i(q(u_s)) >= m_i + delta   (clearance of each kind i at sampled u_s)

with the clearances of [`clearances`][aubo_env.check.collision.CollisionModel.clearances] (the
certified check's own distances: capsules, tool, spheres, boxes, cylinders, planes, own
pairs) and their gradients by forward differences in the joint angles (one batched call
for all seven).  Semi-infinite constraints are handled by constraint generation: after
each solve the path is sampled densely, and the local minima that break the margin join
the sampled set for the next solve; a trust region (a box around the last solution, halved
when a solve fails or jumps) keeps the linearisation honest, and a solve whose line
searches stall or crawl stops after `MAX_TRIALS` trial points (as a failed solve, at
its last accepted iterate).

It is a local method: it keeps the search's way round the obstacles and finds the least
time along it.  CMA-ES does the same by sampling, and needs thousands of episodes for it
(the valley it follows is long, narrow and curved); SLSQP, told where the active
constraints are, needs tens of iterations.  The result is a candidate, not a verdict: the
pipeline scores it with the certified episode like any other action, and keeps it only
when it is feasible and faster ([`PlanPipeline`][optimizers.planning.pipeline.PlanPipeline]).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from aubo_env.check.collision import CULL_SLACK
from aubo_env.geometry.tool import tcp_frame
from optimizers.planning.spline_rows import (
    KnotMap,
    RowSet,
    TimedRows,
    _joint_rows,
    _near_limits,
)
from optimizers.planning.tcp_rows import TcpRows

#: Clearance (m) kept above each margin at the sampled instants: between samples and in the
#: certified check's bound (exact to about half its 2 mm tolerance) the path may come closer.
DELTA = 0.001
#: Half-width (rad) of the first trust region around the start, per via-point coordinate.
TRUST = 0.3
#: Solves (each SLSQP run, then the dense check) at most.  Most polishes end before 8 (two
#: failed solves in a row, or settled); the shelf's branch probe was still gaining at 8:
#: with 16 it plans 0.8706 s where 8 left it at 1.0939 s (``examples/shelf.yaml``).
OUTER = 16
#: SLSQP iterations per solve at most.
MAX_ITER = 40
#: Trial points (constraint evaluations) a solve may spend before it stops at its last
#: accepted iterate, as a failed solve: a solve whose line searches stall or crawl rarely
#: leads anywhere, and costs seconds (the docs' pipeline page and
#: ``benchmarks/results/polish_cap.md`` give the measurements).
MAX_TRIALS = 120
#: Solves in a row that fail (or jump) before the polish gives up: past that the
#: linearisation is not working, and further solves spend seconds for nothing (the paper
#: task's seed 0 third run: six failed solves, 4.1 s, no candidate).
MAX_FAILURES = 2
#: Samples per segment: of the clearance constraints to start with, of the position rows
#: and of the dense check.
CLEARANCE_SAMPLES, POSITION_SAMPLES, DENSE_SAMPLES = 12, 24, 64
#: A solve is clean when the dense check finds at least this fraction of ``delta`` above
#: every margin (and every joint within its limit): a candidate for the certified check.
CLEAN = 0.5
#: Sampled clearances farther than this (m) above their margin are left out of a solve.
NEAR = 0.05
#: Clearance (m) added to ``delta`` each time the caller's check refuses a clean solve.
CERTIFY_STEP = 0.0005
#: Room (m) above ``NEAR`` within which every clearance the polish reads is exact
#: (`reading_cull`): it covers ``delta`` and the refusals' steps.
CULL_ROOM = 0.01
_EPS = 1e-6  # rad, the forward-difference step


@dataclass
class PolishStats:
    """What a polish cost: SLSQP iterations, solves, configurations whose clearances were
    computed, clean solves the caller's check refused, wall seconds; each solve's trial
    points (constraint evaluations) and how many solves `MAX_TRIALS` stopped."""

    iterations: int = 0
    solves: int = 0
    configurations: int = 0
    refused: int = 0
    seconds: float = 0.0
    trials: list = field(default_factory=list)
    stalled: int = 0

    def to_dict(self) -> dict:
        return {"iterations": self.iterations, "solves": self.solves, "configurations": self.configurations,
                "refused": self.refused, "seconds": round(self.seconds, 4), "trials": sum(self.trials),
                "stalled": self.stalled}


def reading_cull(need: float) -> float:
    """The ``cull`` (m) of the polish's clearance calls for a largest margin ``need`` (m):
    every clearance up to ``need + NEAR + CULL_ROOM`` is exact (a tool box's separating-axis
    stand-in begins ``CULL_SLACK - SEPARATION_SLACK`` below a cull, a shape's bounding ball
    or capsule at it), and every one above that is a lower bound above it.  The polish reads
    only clearances near a margin (its rows, their gradients, the dense check's dips); far
    shapes then cost a bounding-ball test instead of an exact distance (bit for bit the
    same plans on the example cells, about a fifth less polish time)."""
    return float(need) + NEAR + CULL_ROOM + CULL_SLACK


def polish(scenario, knots: np.ndarray, margins: np.ndarray, box: tuple | None = None, delta: float = DELTA,
           trust: float = TRUST, outer: int = OUTER, certify=None, stop_shares=None, deadline=None
           ) -> tuple[np.ndarray | None, PolishStats]:
    """The least-time spline near ``knots`` (K+2, 6) rad, equal segment times, that keeps
    ``margins`` (obstacle, floor, self; m) plus ``delta`` at every sampled instant and at a
    dense check: its knots (K+2, 6), or None when no solve passed the dense check.  ``box``:
    (low, high) (K, 6) rad the via points must stay in (the episode's action box; default
    the joint limits); ``certify``: None or a function of the knots, as in
    `polish_map`.  Deterministic (but for a ``deadline``, as in `polish_map`)."""
    knots = np.asarray(knots, dtype=float)
    lim = scenario.limits.position
    low, high = np.broadcast_to(-lim, knots[1:-1].shape), np.broadcast_to(lim, knots[1:-1].shape)
    if box is not None:
        low, high = np.maximum(low, box[0]), np.minimum(high, box[1])
    knot_map = KnotMap.inner(knots)
    check = None if certify is None else (lambda z: certify(knot_map.knots(z)))
    z, stats = polish_map(scenario, knot_map, knots[1:-1], (low, high), margins, delta=delta, trust=trust,
                          outer=outer, certify=check, stop_shares=stop_shares, deadline=deadline)
    return (None if z is None else knot_map.knots(z)), stats


def polish_map(scenario, knot_map: KnotMap, z0: np.ndarray, box: tuple, margins: np.ndarray,
               delta: float = DELTA, trust: float = TRUST, outer: int = OUTER,
               fractions: np.ndarray | None = None, lines: tuple = (), certify=None, timing=None,
               stop_shares=None, deadline: float | None = None, resume: bool = False) -> tuple:
    """`polish` over the free rows z (P, 6) of ``knot_map``, from ``z0``, within
    ``box`` (low, high) (P, 6); ``fractions`` (N-1,): each segment's share of the motion
    time (held; default equal); ``lines``: `LineRows` kept as constraints (checked at
    their own instants); ``stop_shares``: with a jerk limit, where the episode puts the stop
    knots ([`stop_shares`][aubo_env.rollout.episode.Episode.stop_shares]).  ``certify``: None, or a
    function of z (P, 6) saying whether the caller's own check accepts it; a solve it
    refuses keeps `CERTIFY_STEP` more clearance from then on (the certified check's
    bound is looser where points move fast, as a tool's do).  Returns the best clean z
    (P, 6), or None, and the work.

    ``timing``: a `TimingMap`, whose values w then
    join the solve (the segments' shares are ``timing.fractions(w)``, ``fractions`` unused):
    the result is then (z, w) or None, and ``certify`` takes (z, w).

    ``deadline`` (a ``time.monotonic()`` instant, s, or None): a solve still running then
    stops at its last accepted step, which is checked as any solve's end, and no solve
    starts after it (the planner's time limit).

    ``resume``: a failed solve (at its iteration or trial cap) whose end is clean and the
    best so far starts the next solve, instead of its own start (a cycle leg's polish where
    it searches the timing: `LegPolisher`).  The single motion keeps the restart: its
    committed plans and tables were measured with it.

    BLAS keeps to one thread here, as in [`minimize`][optimizers.search.driver.minimize]'s loop, which
    the pipelines call it from: SLSQP's least-squares steps round differently on two
    threads, and a solve on the edge of stalling can end elsewhere.  So a polish called
    directly gives what the planner's own gives, whatever the process's BLAS settings."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _polish_map(scenario, knot_map, z0, box, margins, delta, trust, outer, fractions, lines,
                           certify, timing, stop_shares, deadline, resume)


def _polish_map(scenario, knot_map, z0, box, margins, delta, trust, outer, fractions, lines, certify,
                timing=None, stop_shares=None, deadline=None, resume=False):
    from scipy.optimize import minimize as scipy_minimize  # its import is a second: paid when used

    began = time.perf_counter()
    stats = PolishStats()
    z0 = np.asarray(z0, dtype=float)
    n_free = z0.shape[0]
    model, lim = scenario.collision, scenario.limits
    need = np.asarray(margins, dtype=float)[np.asarray(model.public_index, dtype=int)]  # per kind
    basis = knot_map.basis
    n_via = basis.shape[0] - 2
    n_w = 0 if timing is None else len(timing.w0)
    n_p = 6 * n_free  # the free rows; then the timing values w, then T
    n_z = n_p + n_w + 1
    if timing is not None and lim.tcp_speed is not None:
        raise ValueError("the polish holds the timing values under a TCP speed limit: pass timing=None")
    rows_of_w = TimedRows(n_via, fractions if timing is None else timing, lines, POSITION_SAMPLES,
                          DENSE_SAMPLES, smooth_stops=lim.jerk is not None, stop_shares=stop_shares)
    tcp = None if lim.tcp_speed is None else TcpRows(rows_of_w.at(np.zeros(0)).spline, basis,
                                                     tcp_frame(scenario.tool), lim.tcp_speed)
    vmax, amax, qmax, jmax = lim.velocity, lim.acceleration, lim.position, lim.jerk
    low, high = np.ravel(box[0]), np.ravel(box[1])

    def at(z: np.ndarray) -> RowSet:  # the rows at z's timing values (one set without timing)
        return rows_of_w.at(z[n_p:n_p + n_w])

    def full(z: np.ndarray) -> np.ndarray:
        return knot_map.knots(z[:n_p].reshape(n_free, 6))

    def spread(r: np.ndarray, j: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Jacobian rows (n, 6P) of ``values`` (n,) x the knot rows ``r`` (n, N) of joint ``j``
        (n,), through the map."""
        jac = np.zeros((len(j), n_free, 6))
        jac[np.arange(len(j)), :, j] = values[:, None] * (r @ basis)
        return jac.reshape(len(j), -1)

    def timing_columns(fun, z: np.ndarray, base: np.ndarray) -> np.ndarray:
        """Forward differences (n, W) of ``fun`` in the timing values (cheap rows only)."""
        cols = np.empty((base.size, n_w))
        for k in range(n_w):
            moved = z.copy()
            moved[n_p + k] += _EPS
            cols[:, k] = (fun(moved) - base) / _EPS
        return cols

    def moved_rows(z: np.ndarray, rows_fn) -> list:
        """The rows ``rows_fn(TimedRows)`` at each timing value moved by _EPS."""
        out = []
        for k in range(n_w):
            moved = z.copy()
            moved[n_p + k] += _EPS
            out.append(rows_fn(at(moved)))
        return out

    def least_time(q_knots: np.ndarray, r: RowSet) -> float:  # exact: the peaks, knots, segment ends
        return float(max((np.abs(r.spline.velocity_peaks(q_knots)[1]) / vmax).max(),
                         (np.abs(r.knot @ q_knots) / vmax).max(),
                         np.sqrt((np.abs(r.acc @ q_knots) / amax).max()),
                         0.0 if jmax is None else np.cbrt((np.abs(r.jerk @ q_knots) / jmax).max()),
                         0.0 if tcp is None else tcp.least_time(q_knots)))  # the TCP: dense samples

    cull = reading_cull(float(need.max()))

    def clearances(q: np.ndarray, needed: np.ndarray | None = None) -> np.ndarray:  # q (6, M)
        stats.configurations += q.shape[1]
        return model.clearances(q, needed, cull)

    # What a solve may leave of a line's row unmet: SLSQP meets its constraints to about
    # 1e-9, and a zone's measures are of that order's own size (the episode judges anyway).
    lines_give = np.concatenate([np.full(len(line.local), line.give) for line in lines]) if lines else 0.0

    def lines_fun(z):
        q_knots, r = full(z), at(z)
        return np.concatenate([line.room - line.deviation(rows @ q_knots)
                               for line, rows in zip(lines, r.lines, strict=True)])

    def lines_jac(z):
        q_knots, r = full(z), at(z)
        shifted = moved_rows(z, lambda t: t.lines)
        blocks = []
        for i, (line, rows) in enumerate(zip(lines, r.lines, strict=True)):
            q = rows @ q_knots  # (L, 6)
            moved = line.deviation(q[None] + _EPS * np.eye(6)[:, None])  # (6, L)
            grad = (moved - line.deviation(q)[None]) / _EPS
            jac = np.zeros((len(q), n_z))
            jac[:, :n_p] = -((rows @ basis)[:, :, None] * grad.T[:, None, :]).reshape(len(q), -1)
            for k, other in enumerate(shifted):  # through the instants' joint angles
                jac[:, n_p + k] = -np.einsum("lj,lj->l", grad.T, (other[i] - rows) @ q_knots / _EPS)
            blocks.append(jac)
        return np.vstack(blocks)

    u_set = at(np.zeros(n_z) if timing is None else np.concatenate([np.zeros(n_p), timing.w0, [0.0]])
               ).spline.grid(CLEARANCE_SAMPLES)
    w0 = np.zeros(0) if timing is None else np.asarray(timing.w0, dtype=float)
    z = np.concatenate([np.clip(z0.ravel(), low, high), w0, [0.0]])
    z[-1] = least_time(knot_map.knots(z0), at(z))
    best, failures = None, 0
    # This solve's trial points (each evaluates every constraint once) and its last accepted
    # iterate: SLSQP asks for gradients only where a step was accepted (and at the start).
    trials, accepted = [0], [None]

    def late() -> bool:
        return deadline is not None and time.monotonic() >= deadline

    def stop_stalled(intermediate_result) -> None:  # scipy's documented way to end a solve
        if trials[0] > MAX_TRIALS or late():
            raise StopIteration

    for solve_index in range(int(outer)):
        if solve_index and late():
            break
        q_knots, r0 = full(z), at(z)
        # This solve's limit rows (velocity, acceleration, position: _joint_rows) and the
        # sampled instants whose clearance is near its margin.
        near = _near_limits(q_knots, r0.grid, lim)
        _, joint_of, limit_of, power_of = _joint_rows(q_knots, r0.knot, r0.grid, r0.acc, lim, near,
                                                      r0.jerk if jmax is not None else None)
        pos_rows, _ = r0.spline.position_velocity(u_set)
        sampled = clearances((pos_rows @ q_knots).T)
        kind, which = np.nonzero(sampled - (need + delta)[:, None] < NEAR)
        u_rows = u_set[which]
        index = np.arange(kind.size)
        # Each row's own kind only: a cell's kinds (tool against boxes, links against
        # cylinders...) are most of the cost, and a row needs one.
        own = np.zeros((model.num_kinds, kind.size), dtype=bool)
        own[kind, index] = True
        own7 = np.tile(own, (1, 7))

        solve = stats.solves  # this solve's rows, kept by each row set under its number

        def limit_rows(t, near=near, solve=solve):
            return t.kept(("limits", solve), lambda: _joint_rows(None, t.knot, t.grid, t.acc, lim, near,
                                                                 t.jerk if jmax is not None else None)[0])

        def c_rows_of(t, u_rows=u_rows, solve=solve):
            return t.kept(("clearance", solve), lambda: t.rows_at(u_rows))

        def limits_fun(z, j=joint_of, bound=limit_of, power=power_of):
            value = np.einsum("nk,nk->n", limit_rows(at(z)), full(z)[:, j].T)
            room = bound * z[-1] ** power
            return np.concatenate([room - value, room + value])

        def limits_jac(z, j=joint_of, bound=limit_of, power=power_of):
            r = limit_rows(at(z))
            jac = np.zeros((2, j.size, n_z))
            jac[0, :, :n_p] = spread(r, j, -np.ones(j.size))
            jac[1, :, :n_p] = -jac[0, :, :n_p]
            jac[:, :, -1] = bound * power * z[-1] ** np.maximum(power - 1, 0)
            jac = jac.reshape(-1, n_z)
            if n_w:
                jac[:, n_p:n_p + n_w] = timing_columns(limits_fun, z, limits_fun(z))
            return jac

        def peaks_fun(z):
            return (vmax * z[-1] - np.abs(at(z).spline.velocity_peaks(full(z))[1])).ravel()

        def peaks_jac(z):
            at_peak, speed = at(z).spline.velocity_peaks(full(z))  # (S, 6, N), (S, 6)
            jac = np.zeros((at_peak.shape[0] * 6, n_z))
            jac[:, :n_p] = spread(at_peak.reshape(-1, at_peak.shape[-1]),
                                  np.tile(np.arange(6), at_peak.shape[0]), -np.sign(speed).ravel())
            jac[:, -1] = np.tile(vmax, at_peak.shape[0])
            if n_w:
                jac[:, n_p:n_p + n_w] = timing_columns(peaks_fun, z, peaks_fun(z))
            return jac

        def clearance_fun(z, kind=kind, index=index, own=own, delta=delta):
            trials[0] += 1
            return clearances((c_rows_of(at(z)) @ full(z)).T, own)[kind, index] - need[kind] - delta

        def clearance_jac(z, kind=kind, index=index, own7=own7):
            accepted[0] = z.copy()
            c_rows = c_rows_of(at(z))
            q = (c_rows @ full(z)).T
            n = kind.size
            moved = np.concatenate([q] + [q + _EPS * np.eye(6)[:, [j]] for j in range(6)], axis=1)
            c = clearances(moved, own7)[kind]
            moves = [c[index, (j + 1) * n + index] - c[index, index] for j in range(6)]
            grad = np.stack(moves, axis=1) / _EPS
            jac = np.zeros((n, n_z))
            jac[:, :n_p] = ((c_rows @ basis)[:, :, None] * grad[:, None, :]).reshape(n, -1)
            for k, other in enumerate(moved_rows(z, c_rows_of)):  # through the instants' joint angles
                jac[:, n_p + k] = np.einsum("nj,nj->n", grad, ((other - c_rows) @ full(z)) / _EPS)
            return jac

        constraints = [{"type": "ineq", "fun": limits_fun, "jac": limits_jac},
                       {"type": "ineq", "fun": peaks_fun, "jac": peaks_jac},
                       {"type": "ineq", "fun": clearance_fun, "jac": clearance_jac}]
        if lines:
            constraints.append({"type": "ineq", "fun": lines_fun, "jac": lines_jac})
        # The TCP rows enter twice: SLSQP then weighs them twice in its steps.  Entered once,
        # measured (2026-12-24, benchmarks/jerk_tcp.py): the work cell at 1 m/s planned 2.1044 s
        # for 1.3793 s, the example cycle at 0.5 m/s 19.0014 s for 17.5984 s; the rest the same.
        speed_rows = None if tcp is None else tcp.constraint(q_knots, z[-1], full, n_z)
        if speed_rows is not None:
            constraints.append(_twice(speed_rows))

        trials[0], accepted[0] = 0, None
        centre = z[:-1]
        wide = np.concatenate([low, -np.inf * np.ones(n_w)]), np.concatenate([high, np.inf * np.ones(n_w)])
        if n_w:
            wide[0][n_p:], wide[1][n_p:] = timing.low, timing.high
        bounds = list(zip(np.maximum(wide[0], centre - trust), np.minimum(wide[1], centre + trust),
                          strict=True))
        result = scipy_minimize(lambda z: (z[-1], np.eye(n_z)[-1]), z, jac=True, method="SLSQP",
                                bounds=bounds + [(1e-3, None)], constraints=constraints,
                                options={"maxiter": MAX_ITER, "ftol": 1e-10}, callback=stop_stalled)
        stats.iterations += int(result.nit)
        stats.solves += 1
        stats.trials.append(trials[0])
        stalled = result.status == 99  # stopped by stop_stalled: its x is an untried step's
        stats.stalled += stalled
        new = (accepted[0] if stalled else result.x).copy()
        r_new = at(new)
        if tcp is not None:  # the dense check's TCP peaks above the solve's time join the next
            tcp.note_peaks(full(new), new[-1])
        new[-1] = least_time(full(new), r_new)
        path = r_new.dense @ full(new)
        dense = clearances(path.T) - need[:, None]
        worst = float(dense.min())
        ok = worst >= CLEAN * delta and bool(np.all(np.abs(path) <= qmax))
        ok = ok and (not lines or bool(np.all(lines_fun(new) >= -lines_give)))
        found = (new[:n_p].reshape(n_free, 6),) + ((new[n_p:n_p + n_w].copy(),) if n_w else ())
        if ok and certify is not None and not certify(*found):
            stats.refused += 1
            delta += CERTIFY_STEP
            z = new  # solved again from there: only the kept clearance changed
            continue
        if ok and (best is None or new[-1] < best[1]):
            best = (found, float(new[-1]))
        if not ok:  # the dense minima below the margin join the sampled instants
            lowest = (dense <= np.roll(dense, 1, axis=1)) & (dense <= np.roll(dense, -1, axis=1))
            dips = (dense < delta) & lowest
            u_set = np.unique(np.concatenate([u_set, r_new.u_dense[np.nonzero(dips)[1]]]))
        if not result.success or new[-1] > 1.2 * z[-1]:
            failures += 1
            if failures >= MAX_FAILURES:
                break
            trust *= 0.5
            if resume and ok and best is not None and best[1] == float(new[-1]) and new[-1] <= z[-1]:
                z = new
            continue
        failures = 0
        settled = ok and abs(new[-1] - z[-1]) < 1e-4 * z[-1]
        z = new
        if settled:
            break
    stats.seconds = time.perf_counter() - began
    if best is None:
        return None, stats
    return (best[0][0] if timing is None else best[0]), stats


def _twice(constraint: dict) -> dict:
    """``constraint``'s rows twice over, as if entered twice, each evaluated once."""
    fun, jac = constraint["fun"], constraint["jac"]
    return {"type": "ineq", "fun": lambda z: np.tile(fun(z), 2), "jac": lambda z: np.tile(jac(z), (2, 1))}


def polish_tries(candidate_of, start, delta: float, tried: int, tries: int, step: float, record: list,
                 tag: dict):
    """A pipeline's next polish candidate: ``candidate_of(start, delta)`` -> (candidate or None,
    `PolishStats`), tried again keeping ``step`` m more while it finds none, until
    ``tries`` tries in all (``tried`` of them made before).  Each try is appended to
    ``record`` as ``tag`` with its ``delta_m``, its work and ``cost`` None (the caller fills
    it in once the candidate is scored).  Returns the candidate, or None when no try found
    one."""
    while True:
        candidate, stats = candidate_of(start, delta)
        record.append({**tag, "delta_m": delta, **stats.to_dict(), "cost": None})
        tried += 1
        if candidate is not None or tried >= tries:
            return candidate
        delta += step
