"""Fly-by zones: a pass point passed near, not through (an ABB ``zonedata``, a UR blend
radius, an AUBO ``blend_radius``).

Keys of a ``pass`` point:

* ``zone: r`` (m, a pose point): the TCP (the flange without a tool) passes within r of
  the point's position, and its orientation within ``zone_deg`` (degrees, default
  `DEFAULT_ZONE_DEG`) of the point's, at one instant: the instant the leg's spline
  passes the point's knot.
* ``zone_joints_deg: z`` (degrees, a joint-space point): every joint passes within z of
  its value there, at that instant.

The planner moves the knot inside the zone (`Zone.scale`: the knot's six action values,
``dq = scale * a`` rad); the episode holds it within `ZONE_SLACK` of the zone, and the
planner re-checks the passage every 1 ms (`sampled_zone_passages`).  The relaxed bound
leaves a zoned knot out (`aubo_env.cycle.bounds`).

Refused, in one line naming the point: a negative zone, a zone on a stop, ``zone`` on a
joint-space point or ``zone_joints_deg`` on a pose (each names the other key), both keys,
``zone_deg`` without ``zone``, a ``zone_deg`` outside (0, 180), and a zone that overlaps a
neighbouring fixed knot's (the next or the previous point, a line's far end; ABB and UR
refuse overlapping zones too): two pose zones closer than their radii's sum, a zone
holding its neighbour (`overlapping_zones`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from aubo_env.files.readers import is_number
from aubo_env.kinematics.robot import frame_transforms

#: The orientation tolerance (degrees) of a pose zone without ``zone_deg``.
DEFAULT_ZONE_DEG = 5.0
#: The share of a zone the episode may use: the 1 ms re-check's nearest sample lies up to
#: 0.5 ms from the knot's instant, about 1 mm at 2 m/s of TCP speed.
ZONE_SLACK = 0.9
ZONE_KEYS = ("zone", "zone_deg", "zone_joints_deg")


@dataclass(frozen=True)
class Zone:
    """The zone of cycle point ``point``: ``kind`` ``"pose"`` (``radius`` m, ``angle`` rad
    of orientation) or ``"joints"`` (``angle`` rad per joint); ``center`` (6,) rad the
    point's own knot; ``tcp`` (4, 4) the TCP in the flange frame; ``scale`` (6,) rad per
    unit of the knot's action values."""

    point: int
    kind: str
    radius: float
    angle: float
    center: np.ndarray
    tcp: np.ndarray
    scale: np.ndarray

    @cached_property
    def frame(self) -> np.ndarray:
        """The TCP pose (4, 4) at the zone's centre (computed once: the episode asks for it
        at every batch)."""
        return frame_transforms(self.center)[6] @ self.tcp

    def tcp_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP positions (..., 3) m and rotations (..., 3, 3) at joint angles (..., 6) rad."""
        frames = frame_transforms(q)[..., 6, :, :] @ self.tcp
        return frames[..., :3, 3], frames[..., :3, :3]

    def distance(self, q: np.ndarray) -> np.ndarray:
        """TCP distance (...) m from the zone's centre at joint angles (..., 6) rad."""
        return self._distance(self.tcp_pose(q)[0])

    def turn(self, q: np.ndarray) -> np.ndarray:
        """The TCP's rotation angle (...) rad from the centre's orientation."""
        return self._turn(self.tcp_pose(q)[1])

    def _distance(self, position: np.ndarray) -> np.ndarray:
        return np.linalg.norm(position - self.frame[:3, 3], axis=-1)

    def _turn(self, rotation: np.ndarray) -> np.ndarray:
        cos = (np.einsum("...ij,ij->...", rotation, self.frame[:3, :3]) - 1.0) / 2.0
        return np.arccos(np.clip(cos, -1.0, 1.0))

    def ratio(self, q: np.ndarray) -> np.ndarray:
        """How much of the zone (...) joint angles (..., 6) rad use: the largest of distance
        over radius and turn over angle (pose), or of joint deviation over angle (joints).
        Within the zone at most 1.  One forward kinematics of ``q`` for both."""
        q = np.asarray(q, dtype=float)
        if self.kind == "joints":
            return np.abs(q - self.center).max(axis=-1) / self.angle
        position, rotation = self.tcp_pose(q)
        return np.maximum(self._distance(position) / self.radius, self._turn(rotation) / self.angle)

    def measures(self, share: float) -> list[tuple]:
        """Smooth constraints of the zone for a polish, each (room, measure of joint angles
        (..., 6) rad) held as ``measure(q) <= room``: the squared distance within ``share``
        of the radius, ``1 - cos`` of the turn within ``share`` of the angle (a pose zone;
        a joint zone is its box, none)."""
        if self.kind == "joints":
            return []
        center, rotation = self.frame[:3, 3], self.frame[:3, :3]

        def squared(q):
            return ((self.tcp_pose(q)[0] - center) ** 2).sum(axis=-1)

        def one_less_cos(q):
            return (3.0 - np.einsum("...ij,ij->...", self.tcp_pose(q)[1], rotation)) / 2.0

        return [((share * self.radius) ** 2, squared), (1.0 - np.cos(share * self.angle), one_less_cos)]


def make_zone(point, tcp: np.ndarray, limits) -> Zone:
    """The `Zone` of a pass point (a `CyclePoint` with ``zone`` or ``zone_joints_deg``)
    within the joint ``limits`` (`JointLimits`).

    Its scale: a joint zone's box is `ZONE_SLACK` of it on every joint; a pose zone lets
    each joint alone move the TCP (to first order) `ZONE_SLACK` of the radius, and turn it
    that share of the angle (the joint axes are unit axes).  Either stops short of a joint
    limit: the box is symmetric, so a point near a limit moves less that way (and back)."""
    q = np.asarray(point.q, dtype=float)
    room = np.maximum(np.asarray(limits.position, dtype=float) - np.abs(q), 0.0)
    if point.zone_joints_deg > 0:
        angle = float(np.deg2rad(point.zone_joints_deg))
        return Zone(point.index, "joints", 0.0, angle, q, tcp, np.minimum(ZONE_SLACK * angle, room))
    radius, angle = float(point.zone), float(np.deg2rad(point.zone_deg))
    step = 1e-6
    moved = q[None] + step * np.eye(6)
    frames = frame_transforms(np.vstack([q[None], moved]))[:, 6] @ tcp
    speeds = np.linalg.norm(frames[1:, :3, 3] - frames[0, :3, 3], axis=1) / step  # m/rad, per joint
    with np.errstate(divide="ignore"):
        scale = ZONE_SLACK * np.minimum(radius / speeds, angle)
    return Zone(point.index, "pose", radius, angle, q, tcp, np.minimum(scale, room))


def read_zone(raw: dict, label: str, kind: str, is_pose: bool) -> dict:
    """A point's zone keys, checked: {zone (m), zone_deg, zone_joints_deg (degrees)};
    ``ValueError`` naming the point, the key and the value for each rule of the module
    docstring but the overlap."""
    given = [key for key in ZONE_KEYS if key in raw]
    out = {"zone": 0.0, "zone_deg": DEFAULT_ZONE_DEG, "zone_joints_deg": 0.0}
    if not given:
        return out
    if kind != "pass":
        raise ValueError(f"{label}: {given[0]} = {raw[given[0]]!r} belongs to a pass point; a stop is "
                         "reached exactly (the arm rests there)")
    for key in given:
        value = raw[key]
        if not (is_number(value) and np.isfinite(float(value)) and float(value) >= 0):
            unit = "m" if key == "zone" else "degrees"
            raise ValueError(f"{label}.{key} must be a non-negative number ({unit}), got {value!r}")
        out[key] = float(value)
    if "zone" in raw and "zone_joints_deg" in raw:
        raise ValueError(f"{label}: give zone (m, of the TCP) or zone_joints_deg (degrees, of every joint), "
                         "not both")
    if "zone" in raw and not is_pose:
        raise ValueError(f"{label}.zone = {raw['zone']!r} m is a TCP distance, for a pose point; this point "
                         "gives joint angles: give zone_joints_deg (the largest joint deviation, degrees)")
    if "zone_joints_deg" in raw and is_pose:
        raise ValueError(f"{label}.zone_joints_deg is for a point given by joint angles; this point is a "
                         "pose: give zone (m) and zone_deg")
    if "zone_deg" in raw:
        if "zone" not in raw:
            raise ValueError(f"{label}.zone_deg = {raw['zone_deg']!r} is the orientation tolerance of a "
                             "zone: give zone (m) too")
        if not 0 < out["zone_deg"] < 180:
            raise ValueError(f"{label}.zone_deg must be above 0 and below 180 degrees, got "
                             f"{raw['zone_deg']!r}")
    return out


def overlapping_zones(legs: list, points: list, names_of) -> str | None:
    """Why a zone cannot be flown, naming the point, or None: a zone that reaches a
    neighbouring fixed knot of its leg or that knot's own zone (pose zones: TCP distance
    below the radii's sum; joint zones: the largest joint gap below the zones' sum).
    ``names_of(leg)``: each anchor's name (`anchor_names`)."""
    for leg in legs:
        names = names_of(leg)
        for anchor, zone in sorted(leg.zones.items()):
            label = points[zone.point].label
            for other in (anchor - 1, anchor + 1):
                near = leg.zones.get(other)
                if zone.kind == "joints":
                    gap = float(np.abs(leg.anchors[other] - zone.center).max())
                    room = zone.angle + (near.angle if near is not None and near.kind == "joints" else 0.0)
                    size, unit, scale = f"{np.rad2deg(zone.angle):g} deg", "deg", np.rad2deg
                else:
                    here = zone.frame[:3, 3]
                    there = zone.tcp_pose(leg.anchors[other])[0]
                    gap = float(np.linalg.norm(there - here))
                    room = zone.radius + (near.radius if near is not None and near.kind == "pose" else 0.0)
                    size, unit, scale = f"{zone.radius:g} m", "m", float
                if gap < room:
                    theirs = f"{names[other]}'s zone" if room > own(zone) else names[other]
                    return (f"{label}: its zone ({size}) overlaps {theirs}, {scale(gap):.4g} {unit} away; "
                            "a zone may not reach the point before or after it, nor its zone (as ABB and UR "
                            f"refuse overlapping zones): make it smaller than "
                            f"{scale(gap - room + own(zone)):.4g} {unit}")
    return None


def own(zone: Zone) -> float:
    """A zone's size in its own space: its radius (m), or its joint angle (rad)."""
    return zone.angle if zone.kind == "joints" else zone.radius
