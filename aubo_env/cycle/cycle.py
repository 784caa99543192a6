"""Whole cycles: an ordered list of stop and pass points, with straight approach and
retreat moves, planned as one motion.

A cycle file is a scenario file (obstacles, tool, limits, ``link_radius``) whose ``start``
and ``goal`` are replaced by ``cycle:``, a list of points, and ``closed`` (bool)::

    cycle:
      - {joints_deg: [45, -90, -15, 50, 60, 15], kind: stop}                 # or joints (rad)
      - {joints_deg: [70, -70, -10, 55, 65, 18], kind: pass}
      - {pose: {xyz: [0.45, 0.35, 0.15], rpy_deg: [180, 0, 0]}, kind: stop,
         dwell_s: 0.3, approach: 0.08, retreat: 0.08}                        # metres, seconds
    closed: true

* ``stop``: the arm rests there, for ``dwell_s`` s (default 0); ``pass``: the path goes
  exactly through it without stopping, at a velocity the planner chooses.  ``kind`` left
  out is a stop; the run's summary names each such point
  ([`Cycle.defaults`][aubo_env.cycle.cycle.Cycle.defaults]).
* ``approach: d`` (a stop only): the last d metres into the point run along the tool's z
  axis (the flange's without a tool), within ``tolerance`` (m, default 2 mm) of that
  straight line at every instant; ``retreat: d`` the same, out of it.  The line's far end
  is passed without stopping.
* ``zone: r`` (a pass point given as a pose; m), with ``zone_deg`` (degrees, default 5):
  the TCP passes within r of the point's position, its orientation within ``zone_deg``
  of the point's, at one instant, instead of exactly through it (a fly-by zone, a blend
  radius); ``zone_joints_deg: z`` (a pass point given by joints; degrees): every joint
  within z of its value there.  The rules and the refusals (a zone on a stop, zones that
  overlap) are in `aubo_env.cycle.zones`.
* ``events: [close_gripper]`` (a stop only; any names, in order): what the cell does there.
  They happen on arrival, and the stop's dwell is the time they are given; the plan's
  files give each with its time (result.json ``events``, the CSV's ``event`` column, the
  exports).
* ``closed: true``: the cycle returns to its first point, which must then be a stop.
* A pose is the TCP's (the flange's without a tool), read as a scenario's pose ends are;
  ``ik_branch`` (0..7) names its branch, else the cycle chooses (below).

Legs.  The stops cut the cycle into legs, each a clamped cubic spline at rest at both
ends through fixed knots: the pass points, and the knots of the approach and retreat
lines (`LINE_KNOT_SPACING` of line a segment, the inverse kinematics of points on the
line, on the branch of the stop).  Between two fixed knots that are not a line lies a *free*
section, whose via points the planner places (`aubo_env.cycle.episode`).

Branches.  Each pose point's branch is chosen for the whole cycle: the assignment with the
least total rest-to-rest bang-bang bound over consecutive points (exact, by dynamic
programming over the ring or chain of points), among branches whose lines are reachable and
free; [`Cycle.choices`][aubo_env.cycle.cycle.Cycle.choices] ranks the next least too (`ranked_branches`), and
the
planner probes those within a few per cent of the least
(`optimizers.planning.branches.choose_cycle_branches`).

Bad cycles raise one-line ``ValueError`` naming the point (``cycle[2] (pick)``: its index
and name), the key and the value: a point in collision, an unreachable pose, an approach
or retreat line that collides, leaves the joint limits or the workspace, a dwell or
length that is not a non-negative number, a tolerance that is not positive, degrees under
``joints`` (beyond the joint limits: a hint at ``joints_deg``), and two consecutive points
or fixed knots at one place (within `COINCIDENT_RAD` on every
joint: the same stop twice, a closed cycle whose last point is its first, two equal pass
points, a pass point at the next stop or at a line's far end), which no budget can plan.
A ``UserWarning`` names the unit of a size only a unit slip explains: radians under
``joints_deg`` (the one rule of [`radians_like`][aubo_env.files.readers.radians_like]), a dwell over
a minute, an approach or retreat longer than the arm's reach (0.8865 m), a tolerance
larger than its line; and a warning says when a pass point lies inside the line that
follows it (the path goes back to the line's start,
`line_backtracks`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aubo_env.check.collision import CollisionModel
from aubo_env.cycle.bounds import relaxed_leg_bound
from aubo_env.cycle.legs import (
    CyclePoint,
    anchor_names,
    build_legs,
    coincident_knots,
    configuration_problem,
    line_backtracks,
    line_knots,
    near_knots,
    ranked_branches,
)
from aubo_env.cycle.point_keys import point_events, point_sizes
from aubo_env.cycle.zones import ZONE_KEYS, make_zone, overlapping_zones, read_zone
from aubo_env.files.readers import (
    is_number,
    read_frame,
    read_mapping,
    read_naming_file,
    unknown_keys,
    warn_if_radians,
)
from aubo_env.geometry.tool import tcp_frame, tcp_note
from aubo_env.kinematics.robot import JointLimits
from aubo_env.motion.trajectory import bang_bang_time
from aubo_env.scenario.frames import floor_height, frame_offset
from aubo_env.scenario.pose_goals import candidates
from aubo_env.scenario.scenario import Scenario, _numbers, read_cell

CYCLE_KEYS = ("name", "frame", "cycle", "closed", "obstacles", "link_radius", "tool", "limits")
POINT_KEYS = ("joints", "joints_deg", "pose", "kind", "dwell_s", "approach", "retreat", "tolerance",
              "ik_branch", "name", "events", *ZONE_KEYS)
KINDS = ("stop", "pass")


@dataclass(frozen=True)
class Cycle:
    """A resolved cycle: the cell (a [`Scenario`][aubo_env.scenario.scenario.Scenario] holding the obstacles,
    tool, limits and
    envelope; its start and goal are two of the cycle's points), the points and the legs."""

    cell: Scenario
    points: tuple
    closed: bool
    legs: tuple
    name: str = "cycle"
    source: dict = field(default_factory=dict, compare=False, repr=False)
    #: The ranked branch assignments ((total bound s, option index per point), ...), the
    #: least first (`ranked_branches`), and the one this cycle takes.
    choices: tuple = field(default=(), compare=False, repr=False)
    pick: tuple = field(default=(), compare=False, repr=False)
    parts: object = field(default=None, compare=False, repr=False)

    def with_branches(self, pick: tuple) -> Cycle:
        """The same cycle at another branch assignment (an option index per point, as in
        [`choices`][aubo_env.cycle.cycle.Cycle.choices])."""
        if self.parts is None:
            raise ValueError("this cycle was not resolved from a file or mapping: its branches are fixed")
        return self.parts.assemble(tuple(pick), self.choices)

    def defaults(self) -> list[str]:
        """The defaults this cycle's file left to the reader, in a user's words: each point
        without ``kind`` (a stop), a tool without ``tcp`` (the TCP is the flange).  The run's
        summary prints them."""
        out = [f"{p.label}: no kind given, so a stop (the arm rests there)"
               for p, raw in zip(self.points, self.source.get("cycle", []), strict=False)
               if isinstance(raw, dict) and "kind" not in raw]
        tool = self.cell.tool
        if tool is not None and not tool.tcp_given:
            out.append("tool: no tcp given, so the TCP is the flange (poses and lines are the flange's)")
        return out

    @property
    def dwell_s(self) -> float:
        """Total resting time (s) at the stops' dwells, once per cycle."""
        return float(sum(p.dwell_s for p in self.points if p.kind == "stop"))

    def bounds(self) -> list[float]:
        """Each leg's rest-to-rest bang-bang bound (s) from stop to stop: a lower bound of
        that leg alone (a pass point or line can only add to it)."""
        lim = self.cell.limits
        return [bang_bang_time(leg.start, leg.goal, lim.velocity, lim.acceleration) for leg in self.legs]

    def relaxed_bounds(self) -> list[float]:
        """Each leg's relaxed bound (s): each joint alone, rest to rest, through its values at
        every fixed knot of the leg in order, stopping where it turns back, and every joint
        at a knot at one instant (`relaxed_leg_bound`).  At least
        [`bounds`][aubo_env.cycle.cycle.Cycle.bounds]."""
        lim = self.cell.limits
        return [relaxed_leg_bound(leg.anchors, lim.velocity, lim.acceleration, leg.fixed)
                for leg in self.legs]

    def to_dict(self) -> dict:
        data = dict(self.source)
        data["name"] = self.name
        return data

    @classmethod
    def from_dict(cls, data: dict) -> Cycle:
        return resolve_cycle(data)

    @classmethod
    def load(cls, path: str | Path) -> Cycle:
        path = Path(path)
        data = read_mapping(path, "cycle")
        data.setdefault("name", path.stem)
        return read_naming_file(path, lambda: resolve_cycle(data))


def is_cycle(data) -> bool:
    """Whether a scenario mapping (or file) describes a cycle (has ``cycle:``)."""
    if isinstance(data, (str, Path)):
        try:
            data = read_mapping(Path(data), "scenario")
        except (ValueError, OSError):
            return False
    return isinstance(data, dict) and "cycle" in data


def _parse_point(i: int, raw, limits: JointLimits, model: CollisionModel, tool, offset: np.ndarray) -> dict:
    """Cycle point ``i`` of the file, read and checked; ``offset`` (3,) m takes a pose from
    the file's frame into the base frame."""
    where = f"cycle[{i}]"
    if not isinstance(raw, dict):
        raise ValueError(f"{where} must be a mapping such as {{joints_deg: [...], kind: stop}}, got {raw!r}")
    name = raw.get("name", "")
    if not isinstance(name, str):
        raise ValueError(f"{where}.name must be a string, got {name!r}")
    label = where + (f" ({name})" if name else "")  # every message names the point so
    hints = unknown_keys(raw, POINT_KEYS)
    if hints:
        raise ValueError(f"{label}: unknown keys {', '.join(hints)}; the known keys are "
                         f"{', '.join(POINT_KEYS)}")
    given = [k for k in ("joints", "joints_deg", "pose") if k in raw]
    if len(given) != 1:
        raise ValueError(f"{label} needs exactly one of joints (rad), joints_deg or pose, got "
                         f"{given or 'none'}")
    kind = raw.get("kind", "stop")  # the default, said in the run's summary (Cycle.defaults)
    if kind not in KINDS:
        raise ValueError(f"{label}.kind must be one of {KINDS}, got {kind!r}")
    out = {"index": i, "kind": kind, "name": name, "label": label, **point_sizes(raw, label, kind),
           "events": point_events(raw, label, kind), **read_zone(raw, label, kind, given[0] == "pose")}
    if given[0] == "pose":
        pose, form = read_frame(raw["pose"], f"{label}.pose", _numbers)
        pose[:3, 3] += offset
        try:
            options, rejected, twins = candidates(pose, f"{label}.pose", limits, model, tool)
        except ValueError as error:
            raise ValueError(f"{error}{tcp_note(tool)}") from None
        named = raw.get("ik_branch")
        if named is not None:
            if not (is_number(named) and float(named).is_integer() and 0 <= named <= 7):
                raise ValueError(f"{label}.ik_branch must be a branch number 0..7, got {named!r}")
            named = twins.get(int(named), int(named))
            kept = [o for o in options if o[0] == named]
            if not kept:
                why = dict(rejected).get(named, "not a solution")
                raise ValueError(f"{label}: ik_branch {named} cannot serve: {why}")
            options = tuple(kept)
        out.update(pose=pose, form=form, options=options)
        return out
    if "ik_branch" in raw:
        raise ValueError(f"{label}.ik_branch names an inverse kinematics branch of a pose; this point gives "
                         "joint angles")
    key = f"{label}.{given[0]}"
    values = _numbers(raw[given[0]], key)
    if values.shape != (6,):
        raise ValueError(f"{key} must be 6 angles, got shape {values.shape}")
    if given[0] == "joints_deg":
        warn_if_radians(values, key, "joints")
        q = np.deg2rad(values)
    else:
        q = values
    problem = configuration_problem(q, limits, model)
    if problem is not None:
        hint = " (degrees? give them as joints_deg)" if given[0] == "joints" and "limit" in problem else ""
        raise ValueError(f"{label} {np.round(q, 4).tolist()} rad {problem}{hint}")
    out.update(options=((None, q),))
    return out


def resolve_cycle(data: dict) -> Cycle:
    """A [`Cycle`][aubo_env.cycle.cycle.Cycle] from a cycle mapping (the file format of the module
    docstring)."""
    if not isinstance(data, dict):
        raise ValueError(f"a cycle must be a mapping, got {type(data).__name__}")
    hints = unknown_keys(data, CYCLE_KEYS)
    if hints:
        raise ValueError(f"unknown cycle keys: {', '.join(hints)}; the known keys are "
                         f"{', '.join(CYCLE_KEYS)}")
    raw_points = data.get("cycle")
    if not isinstance(raw_points, list) or len(raw_points) < 2:
        raise ValueError(f"cycle must be a list of at least 2 points, got {raw_points!r}")
    closed = data.get("closed", False)
    if not isinstance(closed, bool):
        raise ValueError(f"closed must be true or false, got {closed!r}")
    # The cell: everything but the points, read by the scenario's own rules.
    cell_parts = read_cell(data)
    limits, tool = cell_parts["limits"], cell_parts["tool"]
    model = CollisionModel(cell_parts["obstacles"], cell_parts["link_radius"], tool,
                           floor_z=floor_height(cell_parts["frame"]))
    offset = frame_offset(cell_parts["frame"])
    parsed = [_parse_point(i, raw, limits, model, tool, offset) for i, raw in enumerate(raw_points)]
    n = len(parsed)
    ends = [0] if closed else [0, n - 1]
    for i in ends:
        if parsed[i]["kind"] != "stop":
            raise ValueError(f"{parsed[i]['label']} must be a stop: the arm rests at the "
                             f"{'first point of a closed cycle' if closed else 'ends of an open cycle'}")
    if not closed:
        if parsed[0]["approach"] > 0:
            raise ValueError(f"{parsed[0]['label']}.approach: nothing moves into the first point of an open "
                             "cycle")
        if parsed[-1]["retreat"] > 0:
            raise ValueError(f"{parsed[-1]['label']}.retreat: nothing moves out of the last point of an open "
                             "cycle")
    # Each option's lines, once: an option whose line fails is not an option.
    options = []
    for p in parsed:
        kept, errors = [], []
        for branch, q in p["options"]:
            try:
                lines = {kind: line_knots(p, q, kind, limits, model, tool)
                         for kind in ("approach", "retreat") if p[kind] > 0}
            except ValueError as error:
                errors.append(str(error))
                continue
            kept.append((branch, q, lines))
        if not kept:
            raise ValueError(errors[0] if len(errors) == 1 else
                             f"{errors[0]} (each of the {len(errors)} feasible branches fails)")
        options.append(kept)
    choices = ranked_branches(options, closed, limits)
    parts = _CycleParts(parsed, options, closed, cell_parts, dict(data))
    # Coincident knots are refused here, at the least-bound assignment: the bang-bang bound
    # keeps the triangle inequality, so when any assignment puts two consecutive knots at
    # one place, the least one does too.
    cycle = parts.assemble(choices[0][1], tuple(choices))
    legs, points, tcp = list(cycle.legs), list(cycle.points), tcp_frame(tool)
    # At the least-bound branches: a pose zone's neighbours are the same TCP positions on
    # every branch; a joint zone beside a pose point is judged on this one.
    problem = overlapping_zones(legs, points, lambda leg: anchor_names(leg, points))
    if problem is not None:
        raise ValueError(problem)
    for sentence in near_knots(legs, points, tcp) + line_backtracks(legs, points, tcp):
        warnings.warn(sentence, UserWarning, stacklevel=2)
    return cycle


@dataclass(frozen=True)
class _CycleParts:
    """What a cycle is built from once its branches are chosen: the parsed points, each
    point's options (branch, q, lines), and the cell."""

    parsed: list
    options: list
    closed: bool
    cell_parts: dict
    data: dict

    def _legs(self, pick: tuple) -> tuple[list, list]:
        points, lines_of = [], []
        for p, opts, i in zip(self.parsed, self.options, pick, strict=True):
            branch, q, lines = opts[i]
            points.append(CyclePoint(p["index"], p["kind"], np.asarray(q, float), p["dwell_s"], p["approach"],
                                     p["retreat"], p["tolerance"], p.get("pose"), p.get("form", {}), branch,
                                     p["name"], p["events"], p["zone"], p["zone_deg"], p["zone_joints_deg"]))
            lines_of.append(lines)
        tcp = tcp_frame(self.cell_parts["tool"])
        limits = self.cell_parts["limits"]
        zones = {p.index: make_zone(p, tcp, limits) for p in points if p.zone > 0 or p.zone_joints_deg > 0}
        return points, build_legs(points, lines_of, self.closed, self.cell_parts["tool"], zones)

    def assemble(self, pick: tuple, choices: tuple) -> Cycle:
        """The cycle at option ``pick[i]`` of each point i; ValueError when it cannot be
        planned (every point the same, or two coincident knots)."""
        points, legs = self._legs(pick)
        qs = [p.q for p in points]
        other = next((q for q in qs[1:] if not np.array_equal(q, qs[0])), None)
        if other is None:
            raise ValueError("every point of the cycle is the same: nothing to plan")
        problem = coincident_knots(legs, points, self.closed)
        if problem is not None:
            raise ValueError(problem)
        name = str(self.data.get("name", "cycle"))
        cell = Scenario(qs[0], other, name=name, **self.cell_parts)
        return Cycle(cell, tuple(points), self.closed, tuple(legs), name, self.data, choices, tuple(pick),
                     self)


def paper_cycle() -> Cycle:
    """The paper task as a closed cycle: from the paper's start to its goal and back, both
    stops (the default of ``AuboCycle-v0``)."""
    from aubo_env.scenario.scenario import PAPER_GOAL_DEG, PAPER_START_DEG

    return resolve_cycle({"name": "paper cycle", "closed": True, "link_radius": 0.05,
                          "obstacles": [{"center": [0.30, 0.70, 0.20], "radius": 0.10}],
                          "cycle": [{"name": "start", "joints_deg": list(PAPER_START_DEG), "kind": "stop"},
                                    {"name": "goal", "joints_deg": list(PAPER_GOAL_DEG), "kind": "stop"}]})


def as_cycle(cycle: Cycle | str | Path | dict | None) -> Cycle:
    """A cycle from an object, a file path, a mapping, or ``None``
    ([`paper_cycle`][aubo_env.cycle.cycle.paper_cycle])."""
    if cycle is None:
        return paper_cycle()
    if isinstance(cycle, Cycle):
        return cycle
    if isinstance(cycle, dict):
        return resolve_cycle(cycle)
    if isinstance(cycle, (str, Path)):
        return Cycle.load(cycle)
    raise ValueError(f"a cycle must be a Cycle, a mapping or a file path, got {cycle!r}")
