"""Lower bounds of a cycle's time: what physics allows through its fixed knots.

Two bounds, each a sum over the legs plus the dwells:

* **rest to rest** ([`bounds`][aubo_env.cycle.cycle.Cycle.bounds]): each leg from stop to
  stop, each joint alone at its velocity and acceleration limits.  It ignores everything
  between the stops.
* **relaxed** (`relaxed_leg_bound`): each joint alone, rest to rest, but through
  its values at every fixed knot of the leg in order (the pass points, the knots of the
  approach and retreat lines).  Where the joint's motion turns back at a knot it must stop
  there (its velocity is zero at its turning point, which lies at or beyond the knot), so
  the bang-bang times of the two sides add; where it runs on monotonically through a knot,
  the knot costs nothing.  And every joint passes a knot at the same instant: the leg lasts
  at least, at each knot, the slowest joint's least time to it plus the slowest joint's
  least time from it (`knot_times`; two different joints, as a rule).

Why it is a bound: take any motion of the leg within the limits.  Cut one joint's motion
at the knots where its values turn back.  Between two cuts the joint travels at least the
distance between the two knots' values, from rest to rest (it stops at a turning point,
at or beyond each cut's knot), and no motion covers a distance D from rest to rest faster
than the bang-bang time ``2 sqrt(D / a)`` (``D / v + v / a`` once it reaches ``v``).  The
pieces follow one another in time, so the leg lasts at least their sum, for every joint.
The same holds up to the instant the leg passes knot i, the last piece from rest to the
knot's value at any speed (``sqrt(2 D / a)``, or ``D / v + v / (2 a)``), and from that
instant to the end.  That instant is one for all joints, so the two slowest add.

A knot with a fly-by zone (``zone``, ``zone_deg_joints``) is not fixed: the path may pass
beside it, so the relaxed bound leaves it out (a relaxation is still a bound).
"""

from __future__ import annotations

import numpy as np


def rest_to_rest_time(distance, velocity, acceleration) -> np.ndarray:
    """The least time (s) to cover ``distance`` (rad, >= 0) from rest to rest at
    ``velocity`` (rad/s) and ``acceleration`` (rad/s^2): triangular ``2 sqrt(D / a)``
    below ``v^2 / a``, else trapezoidal ``D / v + v / a``.  Broadcasts."""
    d = np.abs(np.asarray(distance, dtype=float))
    v, a = np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float)
    return np.where(d < v**2 / a, 2.0 * np.sqrt(d / a), d / v + v / a)


def turning_runs(values) -> np.ndarray:
    """The distances (rad) of the monotone runs of one joint through ``values`` (K,) in
    order: the joint must stop where its values turn back.  Knots that repeat the value
    before them are passed through in place (they split no run)."""
    values = np.asarray(values, dtype=float)
    steps = np.diff(values)
    steps = steps[steps != 0.0]
    if steps.size == 0:
        return np.zeros(0)
    runs, current = [], abs(steps[0])
    for before, step in zip(steps[:-1], steps[1:], strict=True):
        if (step > 0) == (before > 0):
            current += abs(step)
        else:  # it turns back: a stop at the turning point, a new run from it
            runs.append(current)
            current = abs(step)
    runs.append(current)
    return np.array(runs)


def through_knots_time(values, velocity: float, acceleration: float) -> float:
    """The relaxed least time (s) of one joint from rest at ``values[0]`` to rest at
    ``values[-1]`` through every value between, in order: the bang-bang times of its
    monotone runs (`turning_runs`), added."""
    return float(rest_to_rest_time(turning_runs(values), velocity, acceleration).sum())


def rest_to_speed_time(distance, velocity, acceleration) -> np.ndarray:
    """The least time (s) to cover ``distance`` (rad, >= 0) from rest, at any speed at its
    end: ``sqrt(2 D / a)`` below ``v^2 / (2 a)``, else ``D / v + v / (2 a)``.  Broadcasts."""
    d = np.abs(np.asarray(distance, dtype=float))
    v, a = np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float)
    return np.where(d < v**2 / (2.0 * a), np.sqrt(2.0 * d / a), d / v + v / (2.0 * a))


def _turning_knots(values: np.ndarray) -> np.ndarray:
    """Which knots (K,) bool cut one joint's runs (`turning_runs`): the ends, and each
    knot where the joint's values turn back (the last one before it where they moved)."""
    cut = np.zeros(len(values), dtype=bool)
    cut[[0, -1]] = True
    before, last = 0.0, 0
    for i, step in enumerate(np.diff(values), start=1):
        if step == 0.0:
            continue
        if before != 0.0 and (step > 0) != (before > 0):
            cut[last] = True
        before, last = step, i
    return cut


def knot_times(values, velocity: float, acceleration: float) -> tuple[np.ndarray, np.ndarray]:
    """One joint from rest at ``values[0]`` to rest at ``values[-1]`` through every value
    between, in order: the least time (s) from the start to passing each value, and from
    passing it to the end ((K,) each).  The runs between its turning knots at their
    bang-bang times, and the part run at the knot from or to any speed
    (`rest_to_speed_time`); at the ends at rest."""
    values = np.asarray(values, dtype=float)
    cut = np.flatnonzero(_turning_knots(values))
    runs = rest_to_rest_time(np.abs(np.diff(values[cut])), velocity, acceleration)
    done = np.concatenate([[0.0], np.cumsum(runs)])  # up to each cut
    to_go = done[-1] - done  # from each cut
    earliest, latest = np.empty(len(values)), np.empty(len(values))
    for i in range(len(values)):
        k = int(np.searchsorted(cut, i))  # the first cut at or after knot i
        if i == 0 or i == cut[-1]:  # at rest at the ends
            earliest[i] = 0.0 if i == 0 else done[-1]
        else:  # the runs to the cut before it, then on to its value
            run = values[i] - values[cut[k - 1]]
            earliest[i] = done[k - 1] + rest_to_speed_time(run, velocity, acceleration)
        if cut[k] == i:
            latest[i] = to_go[k]
        else:  # on to the next cut, then its runs
            latest[i] = rest_to_speed_time(values[cut[k]] - values[i], velocity, acceleration) + to_go[k]
    return earliest, latest


def relaxed_leg_bound(anchors: np.ndarray, velocity, acceleration, fixed=None) -> float:
    """The relaxed bound (s) of a leg through its fixed knots ``anchors`` (A, 6) rad, first
    and last at rest: the largest over its knots of the slowest joint's least time to the
    knot plus the slowest joint's from it (`knot_times`); at the first knot, the slowest
    joint's `through_knots_time`.  ``fixed`` (A,) bool: which knots the path must pass
    exactly (default all; the first and last always)."""
    anchors = np.asarray(anchors, dtype=float)
    keep = np.ones(len(anchors), dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool).copy()
    keep[[0, -1]] = True
    knots = anchors[keep]
    velocity = np.broadcast_to(np.asarray(velocity, dtype=float), (anchors.shape[1],))
    acceleration = np.broadcast_to(np.asarray(acceleration, dtype=float), (anchors.shape[1],))
    times = [knot_times(knots[:, j], velocity[j], acceleration[j]) for j in range(anchors.shape[1])]
    to_knot = np.max([t[0] for t in times], axis=0)
    from_knot = np.max([t[1] for t in times], axis=0)
    return float((to_knot + from_knot).max())
