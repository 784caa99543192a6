"""The exact re-check's lowest clearances without measuring every pose: branch and bound.

PyBullet's re-check ([`exact_clearances`][aubo_env.envs.trajectory_env.AuboTrajectoryEnv.exact_clearances])
reports the smallest obstacle, floor and self clearance (m) over a trajectory's poses every
millisecond.  A clearance is 1-Lipschitz in the motion of the parts' points, and no point
of a part moves faster than ``sum_j rho_j |qd_j|`` (its lever arms ``rho``, m, seen from
what it is measured against).  So between two measured poses a part's clearance cannot dip
below the V that the two values and that speed allow.  `lowest_clearances` measures
the ends and every `STRIDE`-th pose, then splits only the stretches where some
part's V reaches below its kind's lowest value measured so far, until none does.  Every
pose it leaves out is above the minima, so they are the ones measuring every pose gives,
bit for bit (tested on the example scenes and random tasks), in a fraction of PyBullet's
calls.  The planner asks for less: each minimum to within a tolerance, each margin exactly
(`lowest_clearances`' ``tolerance``), for a fraction of those.

The parts are PyBullet's own (`channel_layout`): each
link and the tool against the obstacles and the floor, each pair of links and the tool
against each link.  Bounding each by its own speed is what makes the search cheap: the
base never moves, the shoulder never changes height, and a capsule on its joint's axis
keeps its distance to the link below (`channel_arms`), so the flat minima those give
are measured once, not at every pose.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from aubo_env.geometry.envelope import Envelope, capsule_points, lever_arms, on_joint_axis
from aubo_env.kinematics.robot import NUM_JOINTS

__all__ = ["SLACK", "STRIDE", "channel_arms", "lowest_clearances", "step_bounds"]

#: Poses between the first measured ones: the stretches the search starts from.  The
#: minima do not depend on it (every pose left out is above them); the cost does.  Chosen
#: on six random tasks' plans (seeds 400000-400005, in no reported table), 4 to 256 and
#: the ends only: 16 asked 26,597 queries in 0.87 s, 128 asked 18,705 in 0.68 s, the least
#: CPU; more poses between marks cut queries a little further but cost more splitting.
STRIDE = 128
#: Kept in hand by a bound before it leaves a stretch out (m): PyBullet's distances are a
#: convex solver's, exact to about 1e-6 m.
SLACK = 1e-4


def _link_points(envelope: Envelope, link: int) -> np.ndarray:
    return capsule_points([c for c in envelope.capsules if c.link == link])


def channel_arms(channels, envelope: Envelope, tool=None) -> np.ndarray:
    """Lever arms (C, 6) m of ``channels``' parts ((kind, part, ...) as
    `probes` gives them): a part's clearance changes
    at most at ``sum_j arms_j |qd_j|`` m/s.  Against the obstacles, world lever arms;
    against the floor, joint 1 left out (it moves no height); a pair, the second part's
    arms seen from the first link (from the joint after it; the one after that where the
    first link lies on that joint's axis, whose turn keeps every distance to it)."""
    tool_points = tool.points() if tool is not None and len(tool.points()) else np.zeros((0, 3))
    out = []
    for kind, part, *_ in channels:
        if part == ("tool",):
            points, link, first = tool_points, NUM_JOINTS, 2 if kind == 1 else 1
        elif part[0] == "link":
            points, link, first = _link_points(envelope, part[1]), part[1], 2 if kind == 1 else 1
        else:
            below = part[1]
            if part[0] == "pair":
                points, link = _link_points(envelope, part[2]), part[2]
            else:
                points, link = tool_points, NUM_JOINTS
            first = below + 1
            base = _link_points(envelope, below)
            if len(base) and on_joint_axis(base, below):
                first += 1
        out.append(lever_arms(points, link, first) if len(points) else np.zeros(NUM_JOINTS))
    return np.array(out, dtype=float).reshape(-1, NUM_JOINTS)


def step_bounds(times: np.ndarray, qd: np.ndarray, qdd: np.ndarray, arms: np.ndarray,
                acceleration: np.ndarray) -> np.ndarray:
    """The most (m) each part's clearance can change between consecutive poses at
    ``times`` (M,) s: (C, M-1) for ``arms`` (C, 6).  ``qd``, ``qdd`` (M, 6): the poses'
    rates; between two poses a joint's speed exceeds the larger end's by at most
    ``A dt / 2``, A the larger of the sampled peak and ``acceleration`` (rad/s^2, the limits)."""
    dt = np.diff(np.asarray(times, dtype=float))
    peak = np.maximum(np.abs(qdd).max(axis=0, initial=0.0), np.asarray(acceleration, dtype=float))
    speed = np.maximum(np.abs(qd[:-1]), np.abs(qd[1:])) + 0.5 * dt[:, None] * peak[None]  # (M-1, 6)
    return np.asarray(arms, dtype=float) @ (dt[:, None] * speed).T


def lowest_clearances(pose: Callable[[int, bool], None], probes: list[Callable[[], np.ndarray]], bounds: list,
                      kinds: list, reach: float, stride: int = STRIDE, wanted=(True, True, True),
                      tool: list | None = None, tolerance: float = 0.0, margins=None
                      ) -> tuple[np.ndarray, int]:
    """The smallest clearance of each kind (3,) m over poses i = 0..M-1, and how many
    queries were made.  ``pose(i)`` puts the arm at pose i; each of ``probes`` measures its
    channels there (C_g,) m, ``bounds[g]`` (C_g, M-1) the most each can change from pose i
    to i+1 (`step_bounds`), ``kinds[g]`` (C_g,) their kinds (0, 1, 2); a value at or
    above ``reach`` (m) stands for "at least reach" (the query looks no farther).

    Each query measures the ends and every ``stride``-th pose; a stretch between two of its
    poses is left out when every channel's V (both values, falling at the bound towards the
    middle) stays above its kind's lowest value measured so far (or ``reach``, when that is
    lower) by `SLACK`; the others are split at their middle, until none is left.
    ``wanted`` (3,) bool: the kinds whose minimum is searched for (the others' channels
    never keep a stretch, and a query with none of them is never made; the others' values
    are then not minima).

    ``tolerance`` (m) with ``margins`` (3,) m: a stretch is also left out when its V stays
    above its kind's lowest less ``tolerance`` and above its kind's margin (each by
    `SLACK`).  Each minimum is then a measured value at most ``tolerance`` above the true
    one, and the verdict "at least its margin" is exact: a pose left out is above the
    margin.  Most of the search's work is spent on a minimum's last millimetre."""
    m = np.asarray(bounds[0]).shape[1] + 1 if bounds else 1
    tool = [True] * len(probes) if tool is None else list(tool)
    kinds = [np.asarray(k, dtype=int) for k in kinds]
    keep = [np.asarray(wanted, dtype=bool)[k] for k in kinds]
    cumulative = [np.concatenate([np.zeros((len(b), 1)), np.cumsum(b, axis=1)], axis=1) for b in bounds]
    # Each query's channels at each pose (M, C_g), NaN where not measured.
    values = [np.full((m, len(k)), np.nan) for k in kinds]
    lowest = np.full(3, 1.0e6)  # a kind with no channel: nothing to measure
    queries = 0

    def measure(needs: dict[int, list[int]]) -> None:
        nonlocal queries
        for i in sorted(needs):
            pose(i, any(tool[g] for g in needs[i]))
            for g in needs[i]:
                values[g][i] = v = np.asarray(probes[g](), dtype=float)
                np.minimum.at(lowest, kinds[g], v)
                queries += 1

    if not (np.isfinite(tolerance) and tolerance >= 0.0):
        raise ValueError(f"tolerance must be a number of metres >= 0, got {tolerance}")
    if tolerance and margins is None:
        raise ValueError("a tolerance needs the kinds' margins (obstacle, floor, self): the verdict must "
                         "stay exact")
    margin_floor = None if margins is None else np.asarray(margins, dtype=float) + SLACK
    marks = sorted(set(range(0, m, max(int(stride), 1))) | {m - 1})
    live = [g for g in range(len(probes)) if keep[g].any()]  # a query of unwanted kinds only: never asked
    measure({i: live for i in marks})
    first = np.array([(a, b) for a, b in zip(marks[:-1], marks[1:], strict=True) if b > a + 1],
                     dtype=int).reshape(-1, 2)
    # Each query's stretches (S, 2) still to judge, all of a query's at once.
    todo = [first if g in live else first[:0] for g in range(len(probes))]
    while any(len(stretches) for stretches in todo):
        needs: dict[int, list[int]] = {}
        # A pose farther than reach reads as far, whatever the lowest: reach is enough.
        floor_of = np.minimum(lowest, reach) + SLACK
        if tolerance:
            floor_of = np.maximum(floor_of - tolerance, margin_floor)
        for g, stretches in enumerate(todo):
            if not len(stretches):
                continue
            a, b = stretches[:, 0], stretches[:, 1]
            span = cumulative[g][:, b] - cumulative[g][:, a]  # (C_g, S)
            low = 0.5 * (np.minimum(values[g][a], reach).T + np.minimum(values[g][b], reach).T - span)
            split = ~np.all((low > floor_of[kinds[g]][:, None]) | ~keep[g][:, None], axis=0)
            a, b = a[split], b[split]
            mid = (a + b) // 2
            for i in mid.tolist():
                needs.setdefault(i, []).append(g)
            halves = np.stack([np.stack([a, mid], axis=1), np.stack([mid, b], axis=1)], axis=1).reshape(-1, 2)
            todo[g] = halves[halves[:, 1] > halves[:, 0] + 1]  # (a, mid), (mid, b) in turn, as before
        measure(needs)
    return lowest.copy(), queries
