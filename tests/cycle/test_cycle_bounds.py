"""The relaxed lower bound of a cycle (aubo_env.cycle.bounds) against brute force.

The brute force is a least-time search of one joint on a lattice: time steps of ``DT``,
each at acceleration -a, 0 or +a, the velocity within +-v at every step (so within it at
every instant), positions exactly on the lattice the steps make (units of a DT^2 / 2).  A
path passes a knot when the joint's position crosses the knot's value during a step (each
step's position is monotone).  Breadth-first over (position, velocity, knots passed), it
finds the least number of steps from rest at the first value to rest at the last through
every value in order.  That motion is within the limits, so its time is at least the true
least time, itself at least the bound; and the lattice is fine enough that the least time
is within a few steps of it.  So ``bound <= lattice <= bound + SLACK * DT`` holds exactly
when the bound is the least time, to the lattice's resolution: a bound that forgot a stop
where the joint turns back would sit 0.1-0.4 s below, one that stopped at a monotone knot
as far above.
"""

from __future__ import annotations

import numpy as np
import pytest

from aubo_env.cycle.bounds import relaxed_leg_bound, rest_to_rest_time, through_knots_time, turning_runs

DT = 0.01  # s
ACC = 8.0  # rad/s^2
V_STEPS = 20  # the velocity limit in lattice units: v = V_STEPS * ACC * DT = 1.6 rad/s
VEL = V_STEPS * ACC * DT
UNIT = ACC * DT**2 / 2  # rad: the lattice's position step
SLACK = 4  # steps


def lattice_time(values_rad) -> float:
    """The least time (s) on the lattice from rest at ``values[0]`` to rest at
    ``values[-1]`` through the values between, in order."""
    x = np.rint(np.asarray(values_rad) / UNIT).astype(int)
    assert np.allclose(x * UNIT, values_rad), "the test's values must sit on the lattice"
    stops = V_STEPS * V_STEPS + 2 * V_STEPS  # room to overshoot a knot and come back
    lo, hi = int(x.min()) - stops, int(x.max()) + stops
    p = np.arange(lo, hi + 1)
    count = len(x)
    # reach[k, p, v]: at position p with velocity v, the next knot to pass is k (count: all passed).
    reach = np.zeros((count + 1, len(p), 2 * V_STEPS + 1), dtype=bool)
    reach[1, x[0] - lo, V_STEPS] = True
    assert np.all(np.diff(x[[0, -1]]) % 2 == 0), "rest to rest keeps the lattice's parity"
    for step in range(1, int(10.0 / DT)):
        new = np.zeros_like(reach)
        for vi in range(2 * V_STEPS + 1):
            v = vi - V_STEPS
            for u in (-1, 0, 1):
                v2 = v + u
                if abs(v2) > V_STEPS:
                    continue
                s = v + v2  # the step's displacement, in units
                src = reach[:, :, vi]
                if not src.any():
                    continue
                moved = np.zeros_like(src)
                if s >= 0:
                    moved[:, s:] = src[:, :len(p) - s]
                else:
                    moved[:, :s] = src[:, -s:]
                # Which of the moved states passed their next knot on the way (repeatedly: a
                # step may pass two knots).
                start = p - s
                for k in range(1, count):
                    crossing = (np.minimum(start, p) <= x[k]) & (x[k] <= np.maximum(start, p))
                    passed = moved[k] & crossing
                    moved[k] &= ~passed
                    moved[k + 1] |= passed
                new[:, :, V_STEPS + v2] |= moved
        reach = new
        if reach[count, x[-1] - lo, V_STEPS]:
            return step * DT
    raise AssertionError("no lattice path")


def on_lattice(values) -> list[float]:
    """Values on even lattice units: at rest the lattice's position keeps its parity (p - v^2
    changes by an even number each step), so only those are reached at rest."""
    return [2 * round(v / (2 * UNIT)) * UNIT for v in values]


CASES = {
    "rest to rest, triangular": [0.0, 0.2],
    "rest to rest, reaching the top speed": [0.0, 0.6],
    "monotone through two knots": [0.0, 0.1, 0.35, 0.5],
    "turning back once": [0.0, 0.25, 0.05],
    "turning back twice, top speed on one side": [0.0, 0.45, 0.1, 0.3],
    "a repeated value": [0.0, 0.2, 0.2, 0.0],
    "down then up": [0.3, -0.1, 0.2],
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_bound_is_the_least_time_of_one_joint_through_its_knots(name):
    values = on_lattice(CASES[name])
    bound = through_knots_time(values, VEL, ACC)
    brute = lattice_time(values)
    assert bound <= brute + 1e-9, (bound, brute)
    assert brute <= bound + SLACK * DT, (bound, brute)


def test_the_runs_and_their_times_by_hand():
    # 0 -> 0.25 -> 0.05: up 0.25 then down 0.2, a stop between.
    assert np.allclose(turning_runs([0.0, 0.25, 0.05]), [0.25, 0.2])
    assert np.allclose(turning_runs([0.0, 0.1, 0.35, 0.5]), [0.5])  # monotone: one run
    assert np.allclose(turning_runs([0.0, 0.2, 0.2, 0.0]), [0.2, 0.2])  # a repeat splits nothing
    assert turning_runs([0.3, 0.3]).size == 0
    # 2 sqrt(0.2 / 8) = 0.31623 s below v^2 / a = 0.32 rad; 0.6 / 1.6 + 1.6 / 8 = 0.575 s above.
    assert float(rest_to_rest_time(0.2, VEL, ACC)) == pytest.approx(2 * np.sqrt(0.2 / 8))
    assert float(rest_to_rest_time(0.6, VEL, ACC)) == pytest.approx(0.575)


def test_a_leg_takes_its_slowest_joint_and_keeps_its_ends():
    # Joint 1 monotone (0.575 s); joint 2 out 0.25 and back (two triangles, 2 x 2 sqrt(0.25/8)).
    anchors = np.zeros((3, 6))
    anchors[:, 0] = [0.0, 0.3, 0.6]
    anchors[:, 1] = [0.0, 0.25, 0.0]
    two_triangles = 4 * np.sqrt(0.25 / 8)
    assert relaxed_leg_bound(anchors, VEL, ACC) == pytest.approx(max(0.575, two_triangles))
    # The middle knot free (a zone): joint 2 rests at 0 throughout, joint 1's 0.575 s binds.
    assert relaxed_leg_bound(anchors, VEL, ACC, fixed=[True, False, True]) == pytest.approx(0.575)
    # The ends are kept even when called free.
    assert relaxed_leg_bound(anchors, VEL, ACC, fixed=[False, False, False]) == pytest.approx(0.575)


def test_the_three_point_cycle_bound_by_hand():
    """tests/helpers.py's three-point cycle: its pass point turns joint 2 back (-90 -> -70 ->
    -90 deg), so that joint stops there: 2 x 2 sqrt(20 deg / 8.65) = 0.8035 s for leg 1, and
    joint 1's 45 deg trapezoid, 45 deg / 2.5964 + 2.5964 / 8.65 = 0.6027 s, for leg 2."""
    from helpers import three_point_cycle

    from aubo_env.cycle.cycle import as_cycle

    cycle = as_cycle(three_point_cycle())
    leg1 = 4 * np.sqrt(np.deg2rad(20) / 8.65)
    leg2 = np.deg2rad(45) / 2.5964 + 2.5964 / 8.65
    assert cycle.relaxed_bounds() == pytest.approx([leg1, leg2], rel=1e-4)
    assert cycle.bounds() == pytest.approx([leg2, leg2], rel=1e-4)  # rest to rest: joint 1 alone


def _moves():
    """The lattice's steps: (velocity before, after, displacement in units)."""
    return [(v, v + u, 2 * v + u) for v in range(-V_STEPS, V_STEPS + 1) for u in (-1, 0, 1)
            if abs(v + u) <= V_STEPS]


def _knot_steps(x0: int, knot: int, end: int, lo: int, size: int, steps: int) -> np.ndarray:
    """One joint on the lattice from rest at ``x0`` to rest at ``end``, at ``knot`` at some
    instant between: for each step n, the least steps in all of a motion that crosses
    ``knot``'s value during its step n (a large number where none does)."""
    far = 10**6
    width = 2 * V_STEPS + 1
    p = np.arange(size) + lo
    to_end = np.full((size, width), far)  # least steps from (position, velocity) to rest at the end
    frontier = np.zeros((size, width), dtype=bool)
    frontier[end - lo, V_STEPS] = True
    to_end[frontier] = 0
    for m in range(1, steps):
        back = np.zeros_like(frontier)
        for v, v2, s in _moves():  # (p, v) -> (p + s, v2)
            src = frontier[:, V_STEPS + v2]
            if s >= 0:
                back[:size - s, V_STEPS + v] |= src[s:]
            else:
                back[-s:, V_STEPS + v] |= src[:s]
        back &= to_end == far
        to_end[back] = m
        frontier |= back
    out = np.full(steps, far)
    here = np.zeros((size, width), dtype=bool)
    here[x0 - lo, V_STEPS] = True
    for n in range(1, steps):
        new = np.zeros_like(here)
        for v, v2, s in _moves():
            src = here[:, V_STEPS + v]
            moved = np.zeros(size, dtype=bool)
            if s >= 0:
                moved[s:] = src[:size - s]
            else:
                moved[:s] = src[-s:]
            new[:, V_STEPS + v2] |= moved
            crossing = moved & (np.minimum(p - s, p) <= knot) & (knot <= np.maximum(p - s, p))
            if crossing.any():
                out[n] = min(out[n], n + int(to_end[crossing, V_STEPS + v2].min()))
        here = new
    return out


def test_the_joints_pass_a_knot_at_one_instant_as_brute_force_says():
    """Two joints, one pass point: joint 1 moves 0.2 rad before it and rests after, joint 2
    rests before it and moves 0.2 rad after.  Each alone needs 2 sqrt(0.2 / 8) = 0.3162 s,
    rest to rest (the knot is no turn for either).  Together, joint 1 reaches the knot no
    sooner than 0.2 / 1.6 + 1.6 / 16 = 0.225 s from rest, and joint 2 needs as long from it
    to rest: 0.45 s.  The lattice's least time of the pair through the knot at one step is
    at least that (less a step: the two may cross it at two instants of that step)."""
    values = on_lattice([0.0, 0.2])
    anchors = np.zeros((3, 6))
    anchors[:, 0] = [values[0], values[1], values[1]]
    anchors[:, 1] = [values[0], values[0], values[1]]
    bound = relaxed_leg_bound(anchors, VEL, ACC)
    assert bound == pytest.approx(2 * (0.2 / VEL + VEL / (2 * ACC)), rel=1e-12)
    assert through_knots_time(anchors[:, 0], VEL, ACC) == pytest.approx(2 * np.sqrt(0.2 / ACC))
    x = np.rint(anchors[:, :2] / UNIT).astype(int)
    room = V_STEPS * V_STEPS + 2 * V_STEPS
    lo, hi = int(x.min()) - room, int(x.max()) + room
    steps = 120
    per_joint = [_knot_steps(x[0, j], x[1, j], x[2, j], lo, hi - lo + 1, steps) for j in range(2)]
    brute = int(np.maximum(*per_joint).min()) * DT
    assert bound <= brute + DT + 1e-9, (bound, brute)
    # The lattice's 0.50 s is well above each joint alone (0.32 s), well below one after the other.
    assert through_knots_time(anchors[:, 0], VEL, ACC) + 0.1 < brute < 2 * 2 * np.sqrt(0.2 / ACC)
