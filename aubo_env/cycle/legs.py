"""The legs of a cycle: its points, the knots of its approach and retreat lines, the
branch choice for the whole cycle, and the legs themselves (stop to stop, through fixed
knots).  [`aubo_env.cycle`][aubo_env.cycle] reads the file and builds a [`Cycle`][aubo_env.cycle.cycle.Cycle]
from these parts; the file format and the rules are in its docstring.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from aubo_env.check.collision import CollisionModel
from aubo_env.geometry.tool import tcp_frame
from aubo_env.kinematics.ik import inverse_kinematics
from aubo_env.kinematics.robot import JointLimits, frame_transforms
from aubo_env.motion.trajectory import bang_bang_time
from aubo_env.scenario.scenario import collision_reason

#: Default approach/retreat tolerance (m): the TCP's largest distance from the line.
DEFAULT_TOLERANCE = 0.002
#: Metres of approach or retreat line per segment of its fixed knots: a line of d metres
#: gets ceil(d / LINE_KNOT_SPACING) segments, at least 2, spaced as a uniform start or stop.
LINE_KNOT_SPACING = 0.02
#: Largest joint step (rad) between neighbouring line knots: more means the line crosses a
#: singularity or leaves the workspace on the stop's branch.
LINE_JOINT_STEP = 0.35


@dataclass(frozen=True)
class CyclePoint:
    """One point of a cycle: joint angles ``q`` (6,) rad (a pose's chosen branch), its kind,
    dwell (s), approach and retreat lengths (m), tolerance (m), and the pose (4, 4) of the
    TCP (or flange) when given as one."""

    index: int
    kind: str
    q: np.ndarray
    dwell_s: float = 0.0
    approach: float = 0.0
    retreat: float = 0.0
    tolerance: float = DEFAULT_TOLERANCE
    pose: np.ndarray | None = None
    form: dict = field(default_factory=dict)
    branch: int | None = None
    name: str = ""
    #: What the cell does on arrival at a stop (names, in order), given its dwell.
    events: tuple = ()
    #: A pass point's fly-by zone (`aubo_env.cycle.zones`): TCP radius (m) and orientation
    #: tolerance (degrees), or the largest joint deviation (degrees); 0: passed exactly.
    zone: float = 0.0
    zone_deg: float = 5.0
    zone_joints_deg: float = 0.0

    @property
    def label(self) -> str:
        return f"cycle[{self.index}]" + (f" ({self.name})" if self.name else "")


@dataclass(frozen=True)
class Line:
    """A straight approach or retreat: from ``begin`` to ``end`` (3,) m, the TCP within
    ``tolerance`` m of it; knots ``first_knot..first_knot + segments`` of its leg lie on it."""

    point: int  # the stop it approaches or leaves
    kind: str  # "approach" or "retreat"
    begin: np.ndarray
    end: np.ndarray
    tolerance: float
    first_knot: int
    segments: int


@dataclass(frozen=True)
class Leg:
    """Stop to stop.  ``anchors`` (A, 6) rad: the fixed knots, first and last at rest;
    ``sections``: ((kind, first anchor, last anchor), ...) in order, kind ``"free"`` (two
    anchors, the planner's via points between) or ``"line"`` (every anchor between is a
    knot on the line); ``moving`` (A,) bool: whether the arm moves through each anchor;
    ``points``: {anchor index: cycle point index} of the stops and pass points."""

    index: int
    anchors: np.ndarray
    sections: tuple
    moving: np.ndarray
    points: dict
    lines: tuple = ()
    #: {anchor index: Zone} of the pass points flown by within a zone (not through).
    zones: dict = field(default_factory=dict)

    @property
    def fixed(self) -> np.ndarray:
        """(A,) bool: the knots the path passes exactly (all but the zoned pass points)."""
        out = np.ones(len(self.anchors), dtype=bool)
        out[list(self.zones)] = False
        return out

    @property
    def start(self) -> np.ndarray:
        return self.anchors[0]

    @property
    def goal(self) -> np.ndarray:
        return self.anchors[-1]


def tcp_positions(q: np.ndarray, tcp: np.ndarray) -> np.ndarray:
    """TCP positions (..., 3) m of joint angles (..., 6) rad; ``tcp`` (4, 4) in the flange frame."""
    frames = frame_transforms(q)[..., 6, :, :]
    return frames[..., :3, :3] @ tcp[:3, 3] + frames[..., :3, 3]


def configuration_problem(q: np.ndarray, limits: JointLimits, model: CollisionModel) -> str | None:
    """Why joint angles ``q`` (6,) rad cannot be a fixed knot, or None: a joint beyond its
    limit, or a collision (naming the obstacle)."""
    outside = np.abs(q) > limits.position
    if outside.any():
        j = int(np.argmax(outside))
        return (f"has joint {j + 1} at {np.rad2deg(q[j]):.2f} deg, outside its limit "
                f"+-{np.rad2deg(limits.position[j]):.2f} deg")
    why = collision_reason(q, model)
    return None if why is None else f"is in collision ({why})"


def line_knots(point: dict, q: np.ndarray, kind: str, limits, model, tool, progress=None
                ) -> tuple[np.ndarray, np.ndarray]:
    """The joint knots (L+1, 6) of a line into (``approach``) or out of (``retreat``) the stop
    at ``q``, from the far end to the stop for an approach, from the stop out for a retreat,
    and the line's far end (3,) m.  ``progress(s)``: the knots' distance from the stop, as a
    fraction of the line, at time fractions s (default ``s^2``: from rest into a pass).
    ``ValueError`` naming the point when the line cannot be followed on the stop's branch."""
    where = f"{point.get('label') or 'cycle[' + str(point['index']) + ']'}.{kind}"
    d = point[kind]
    pose = frame_transforms(q)[6] @ tcp_frame(tool)  # the TCP pose at the stop
    z = pose[:3, 2]
    far = pose[:3, 3] - d * z
    segments = max(2, int(np.ceil(d / LINE_KNOT_SPACING)))
    s = np.linspace(0.0, 1.0, segments + 1)
    # The knots sit where a motion from rest (the stop) would be at equal times.
    fractions = s**2 if progress is None else progress(s)
    knots = [q]
    for frac in fractions[1:]:
        target = pose.copy()
        target[:3, 3] = pose[:3, 3] - frac * d * z
        flange = tool.flange_for(target) if tool is not None else target
        q_all, valid = inverse_kinematics(flange)
        if not valid.any():
            raise ValueError(f"{where}: the line leaves the workspace {frac * d:.3f} m from the point")
        gaps = np.abs(np.angle(np.exp(1j * (q_all - knots[-1])))).max(axis=1)
        gaps[~valid] = np.inf
        b = int(np.argmin(gaps))
        if gaps[b] > LINE_JOINT_STEP:
            raise ValueError(f"{where}: the line leaves the workspace on this branch {frac * d:.3f} m "
                             f"from the point (the joints jump {gaps[b]:.2f} rad: a singularity)")
        nxt = knots[-1] + np.angle(np.exp(1j * (q_all[b] - knots[-1])))  # the unwrapped neighbour
        problem = configuration_problem(nxt, limits, model)
        if problem is not None:
            what = "leaves the joint limits" if problem.startswith("has joint") else "collides"
            raise ValueError(f"{where}: the line {what} {frac * d:.3f} m from the point: it {problem}")
        knots.append(nxt)
    knots = np.array(knots)
    return (knots[::-1] if kind == "approach" else knots), far


#: Branch assignments ranked for the planner's probes (`ranked_branches`), the least
#: total bound first.
RANKED_BRANCHES = 4
#: Past this many assignments, only the least (by dynamic programming) is ranked.
MOST_ENUMERATED = 4096


def _pair_bound(a, b, limits: JointLimits) -> float:
    """The rest-to-rest bang-bang bound (s) from option ``a`` to option ``b`` (their lines'
    far ends when they have them)."""
    qa = a[2]["retreat"][0][-1] if "retreat" in a[2] else a[1]
    qb = b[2]["approach"][0][0] if "approach" in b[2] else b[1]
    return bang_bang_time(qa, qb, limits.velocity, limits.acceleration)


def _total_bound(pick: list, closed: bool, limits: JointLimits) -> float:
    ring = list(pick) + ([pick[0]] if closed else [])
    return float(sum(_pair_bound(a, b, limits) for a, b in zip(ring[:-1], ring[1:], strict=True)))


def least_bound_branches(options: list, closed: bool, limits: JointLimits) -> list:
    """One option per point with the least total bang-bang bound between consecutive points
    (and from the last back to the first when closed): dynamic programming, exact."""
    best_total, best_pick = np.inf, None
    for first in range(len(options[0]) if closed else 1):
        heads = [options[0][first]] if closed else options[0]
        # totals[j]: least cost of a path ending at option j of the current point.
        totals = [0.0] * len(heads)
        paths = [[h] for h in heads]
        for opts in options[1:]:
            new_totals, new_paths = [], []
            for o in opts:
                costs = [t + _pair_bound(p[-1], o, limits) for t, p in zip(totals, paths, strict=True)]
                k = int(np.argmin(costs))
                new_totals.append(costs[k])
                new_paths.append(paths[k] + [o])
            totals, paths = new_totals, new_paths
        if closed:
            totals = [t + _pair_bound(p[-1], p[0], limits) for t, p in zip(totals, paths, strict=True)]
        k = int(np.argmin(totals))
        if totals[k] < best_total:
            best_total, best_pick = totals[k], paths[k]
    return best_pick


def ranked_branches(options: list, closed: bool, limits: JointLimits, most: int = RANKED_BRANCHES
                    ) -> list[tuple[float, tuple[int, ...]]]:
    """Up to ``most`` assignments (an option index per point) with their total bound (s), the
    least first (that of `least_bound_branches`), then the next least by enumeration
    when there are at most `MOST_ENUMERATED` assignments."""
    best = least_bound_branches(options, closed, limits)
    first = tuple(next(i for i, o in enumerate(opts) if o is chosen)
                  for opts, chosen in zip(options, best, strict=True))
    ranked = [(_total_bound(best, closed, limits), first)]
    if int(np.prod([len(o) for o in options])) > MOST_ENUMERATED:
        return ranked
    others = [(_total_bound([opts[i] for opts, i in zip(options, pick, strict=True)], closed, limits), pick)
              for pick in itertools.product(*[range(len(o)) for o in options]) if pick != first]
    others.sort()
    return ranked + others[:max(int(most) - 1, 0)]


def build_legs(points: list, lines_of: list, closed: bool, tool, zones: dict | None = None) -> list[Leg]:
    """The legs of the points in order (back to the first when ``closed``): each from a stop
    to the next, through the pass points and the lines' knots (``lines_of``: per point,
    {kind: (knots, far end)} of its approach and retreat); ``zones``: {point index: Zone}
    of the pass points flown by within a zone."""
    zones = zones or {}
    tcp = tcp_frame(tool)
    order = list(range(len(points))) + ([0] if closed else [])
    legs = []
    current = _start_leg(order[0], points, lines_of, tcp)
    for step, i in enumerate(order[1:], start=1):
        p, lines = points[i], lines_of[i]
        if p.kind == "pass":
            _add_free(current, p.q, moving=True, point=i)
            if i in zones:
                current["zones"][len(current["anchors"]) - 1] = zones[i]
            continue
        if "approach" in lines:  # a free way to the line's far end, then the line into the stop
            knots, far = lines["approach"]
            _add_free(current, knots[0], moving=True)
            _add_line(current, knots, p, "approach", tcp, far)
            current["points"][len(current["anchors"]) - 1] = i
        else:
            _add_free(current, p.q, moving=False, point=i)
        legs.append(Leg(len(legs), np.array(current["anchors"]), tuple(current["sections"]),
                        np.array(current["moving"]), dict(current["points"]), tuple(current["lines"]),
                        dict(current["zones"])))
        if step < len(order) - 1:  # the next leg starts at this stop
            current = _start_leg(i, points, lines_of, tcp)
    return legs


def _start_leg(i: int, points: list, lines_of: list, tcp: np.ndarray) -> dict:
    """A leg under construction, at rest at stop ``i`` (and out along its retreat)."""
    current = {"anchors": [points[i].q], "sections": [], "moving": [False], "points": {0: i}, "lines": [],
               "zones": {}}
    if "retreat" in lines_of[i]:
        knots, far = lines_of[i]["retreat"]
        _add_line(current, knots, points[i], "retreat", tcp, far)
    return current


def _add_line(current: dict, knots: np.ndarray, p: CyclePoint, kind: str, tcp: np.ndarray,
              far: np.ndarray) -> None:
    """Append a line's knots to a leg under construction (its first knot is already the
    leg's last anchor): the arm moves through each, and rests at the stop an approach ends at."""
    first = len(current["anchors"]) - 1
    stop = tcp_positions(p.q, tcp)
    begin, end = (far, stop) if kind == "approach" else (stop, far)
    current["anchors"].extend(knots[1:])
    current["moving"].extend([True] * (len(knots) - 2) + [kind == "retreat"])
    current["sections"].append(("line", first, first + len(knots) - 1))
    current["lines"].append(Line(p.index, kind, begin, end, p.tolerance, first, len(knots) - 1))


def _add_free(current: dict, q: np.ndarray, moving: bool, point: int | None = None) -> None:
    """A free section from the leg's last anchor to ``q`` (a pass point or a line's far end:
    ``moving``; a stop: at rest), cycle point ``point`` when it is one."""
    first = len(current["anchors"]) - 1
    current["sections"].append(("free", first, first + 1))
    current["anchors"].append(q)
    current["moving"].append(bool(moving))
    if point is not None:
        current["points"][first + 1] = point


def anchor_knots(leg: Leg, num_via_points: int) -> np.ndarray:
    """The knot index (A,) of each anchor in the leg's spline, with ``num_via_points`` via
    points in every free section."""
    index = np.zeros(len(leg.anchors), dtype=int)
    for kind, first, last in leg.sections:
        step = num_via_points + 1 if kind == "free" else 1
        index[first + 1:last + 1] = index[first] + step * np.arange(1, last - first + 1)
    return index


#: Two consecutive fixed knots of a leg closer than this (rad, on every joint) are one
#: place: the spline would have to pass it twice at once, and no budget finds a motion
#: (measured: notes/files.md).  They are refused up front (`coincident_knots`).
COINCIDENT_RAD = 1e-3


#: Two consecutive fixed knots the arm moves through (a pass point, a line's far end) and
#: closer than this (rad, on every joint) warn: the spline must cross both at speed within
#: so short a way, and planning often fails (measured: notes/files.md).
NEAR_RAD = 0.01


def anchor_names(leg: Leg, points: list) -> list[str | None]:
    """What each fixed knot of ``leg`` is, in a user's words: a point's label, the start of
    an approach or the end of a retreat; None for the knots inside a line."""
    names: list[str | None] = [None] * len(leg.anchors)
    for anchor, i in leg.points.items():
        names[anchor] = points[i].label
    for line in leg.lines:
        owner = points[line.point].label
        if line.kind == "approach":
            names[line.first_knot] = f"the start of {owner}'s approach"
        else:
            names[line.first_knot + line.segments] = f"the end of {owner}'s retreat"
    return names


def _one_place(first: str, second: str, gap: float, advice: str) -> str:
    return (f"{first} and {second} are one place (their joints differ by {gap:.2g} rad at most; fixed knots "
            f"must differ by more than {COINCIDENT_RAD:g} rad): {advice}")


def coincident_knots(legs: list[Leg], points: list, closed: bool) -> str | None:
    """Why the legs cannot be planned, naming the two points, when two consecutive points
    or fixed knots coincide (within `COINCIDENT_RAD` on every joint): the same stop
    twice, a closed cycle whose last point is its first, two equal pass points, a pass
    point at a stop next to it or at a line's far end.  None when none do."""
    n = len(points)
    for i, j in [(i, i + 1) for i in range(n - 1)] + ([(n - 1, 0)] if closed else []):
        a, b = points[i], points[j]
        gap = float(np.abs(a.q - b.q).max())
        if gap > COINCIDENT_RAD:
            continue
        if closed and j == 0:
            advice = "closed: true returns to the first point already; drop the last one"
        elif a.kind == b.kind == "stop":
            advice = "a leg between them has no length; give the stop once, with both dwells"
        elif a.kind == b.kind:
            advice = "the path cannot pass one place twice at once; drop one of them"
        else:
            advice = "a pass point at a stop is that stop; drop the pass point"
        return _one_place(a.label, b.label, gap, advice)
    for leg in legs:
        names = anchor_names(leg, points)
        for kind, a, b in leg.sections:
            gap = float(np.abs(leg.anchors[b] - leg.anchors[a]).max())
            if kind == "free" and gap <= COINCIDENT_RAD:
                end = "start" if "start of" in names[b] else "end"
                return _one_place(names[a], names[b], gap, f"the line's {end} is passed without stopping "
                                  "already; drop the pass point, or move it off the line")
    return None


def near_knots(legs: list[Leg], points: list, tcp: np.ndarray) -> list[str]:
    """A sentence for each free section whose two ends are apart by more than
    `COINCIDENT_RAD` but at most `NEAR_RAD` on every joint, one of them a knot
    the arm moves through (two stops so close are a tiny move, which plans)."""
    out = []
    for leg in legs:
        names = anchor_names(leg, points)
        for kind, a, b in leg.sections:
            gap = float(np.abs(leg.anchors[b] - leg.anchors[a]).max())
            if kind != "free" or not COINCIDENT_RAD < gap <= NEAR_RAD or not leg.moving[[a, b]].any():
                continue
            ends = tcp_positions(leg.anchors[[a, b]], tcp)
            apart = float(np.linalg.norm(ends[1] - ends[0]))
            out.append(f"{names[a]} and {names[b]} are {apart * 1e3:.1f} mm apart (their joints differ by "
                       f"{gap:.2g} rad at most): the path must pass through both at speed, and so short a "
                       f"way between them often fails to plan; move them more than {NEAR_RAD:g} rad apart, "
                       "or drop the pass point")
    return out


def line_backtracks(legs: list[Leg], points: list, tcp: np.ndarray) -> list[str]:
    """A sentence for each approach (retreat) line whose start (end) lies beyond the fixed
    knot before (after) it, as seen along the line: the path goes back against the line's
    direction to reach it and then runs past that knot again (a pass point above a stop,
    with the approach longer than its height).  Beyond means: that knot's TCP lies more
    than 1 mm ahead of the line's far end along the line, and no farther from its axis
    than ahead of it (within 45 degrees of it)."""
    out = []
    for leg in legs:
        names = anchor_names(leg, points)
        for line in leg.lines:
            along = (line.end - line.begin) / np.linalg.norm(line.end - line.begin)
            if line.kind == "approach":
                far, other = line.begin, line.first_knot - 1
                offset = tcp_positions(leg.anchors[other], tcp) - far
            else:
                far, other = line.end, line.first_knot + line.segments + 1
                offset = far - tcp_positions(leg.anchors[other], tcp)
            ahead = float(offset @ along)
            aside = float(np.linalg.norm(offset - ahead * along))
            if ahead > 1e-3 and aside <= ahead:
                length = float(np.linalg.norm(line.end - line.begin))
                owner = points[line.point].label
                out.append(f"{owner}.{line.kind}: {names[other]} lies {ahead:.3f} m inside the {length:g} m "
                           f"line, along it: the path goes {ahead:.3f} m back to the line's "
                           f"{'start' if line.kind == 'approach' else 'end'} and then past that point "
                           f"again; {'an approach' if line.kind == 'approach' else 'a retreat'} shorter than "
                           f"{max(length - ahead, 0):.3f} m avoids it")
    return out
