"""Clearance between the arm, obstacles, the floor and itself.

Obstacles (:mod:`aubo_env.obstacles`): spheres, boxes, cylinders and half-spaces (walls),
each with an exact signed distance to a segment.  Spheres take the fast path below (in
the turret frame); the other kinds are measured on the world frame origins, and in the
continuous check a box or cylinder more than :data:`CULL_SLACK` beyond ``margin + band``
reports the distance to its bounding ball or, nearer, its bounding capsule instead: a
lower bound.

Arm models (``model=``):

* ``"capsules"`` (default): six capsules of radius ``link_radius`` along the polyline of
  frame origins 0..6 (segment k joins frame k to frame k+1 and is rigid in frame k).
* ``"joint_points"``: the seed's model, spheres of radius ``link_radius`` at the joint
  points (frame origins 1..6) only.  Kept to show what it misses: a 41 cm upper arm can
  pass straight through a 10 cm obstacle between two joints.

Clearance is distance minus radii (m); negative means penetration.  Three kinds:

* obstacles: every segment against every obstacle;
* floor (the plane z = 0): the moving links 2..5 (segments 0 and 1, base and shoulder,
  never change height; segment 2 starts at the fixed shoulder joint, d1 = 9.85 cm up);
* self: the non-adjacent pairs in :data:`SELF_PAIRS`, found by measurement over the
  joint range (``tests/test_collision.py`` repeats it): every pair that comes within
  two link radii somewhere.  Left out only (0,2), (0,3), (0,4), the base column against
  the upper arm, the forearm and the first wrist link: those lie in a plane 12.15 cm
  from the base axis at every pose, so they can never meet while ``link_radius`` is
  below half of that (:data:`MAX_LINK_RADIUS`; scenarios refuse a larger one).  The pair
  (3,5), forearm against the last wrist link, is the wrist fold: frame 5 sits 10.25 cm
  from the forearm's end, so with 5 cm capsules the pair is 2.5 mm clear at ordinary
  poses and interpenetrates when joints 4-5 fold the last link back along the forearm.

Everything is computed in the turret frame (:func:`~aubo_env.robot.turret_origins_columns`),
where frames 0..2 are fixed and links 2..4 move in one plane: the obstacles are turned
by joint 1 instead of the arm, the self pairs within that plane are 2-D distances, and
the base column's distance to each obstacle is computed once.

Continuous-time guarantee.  A point at distance at most rho_j from joint j's axis moves
at speed at most ``s(t) = sum_j rho_j |qd_j(t)|``; ``|qd_j|`` changes no faster than the
segment's peak ``|qdd_j|``, so over an interval of length h the path of any point is at
most ``D = (s(t0) + s(t1)) h / 2 + A h^2 / 4`` with ``A = sum_j rho_j max |qdd_j|`` (and
at most the segment's peak speed times h), and a clearance that changes no faster than
the point speeds is at least ``(c(t0) + c(t1) - D) / 2`` on the interval.  Every
obstacle kind's clearance is such a one: a signed distance to a convex solid is
1-Lipschitz in the point, so its minimum over a link changes no faster than the link's
points move (and the bounding-capsule stand-in is a lower bound of it, which keeps the
bound a bound).  Each kind of
clearance has the speed bound of the motion that can change it (:data:`_KIND_BOUND`):

* obstacle, forearm (frames 0..4, which joints 4..6 do not move): the forearm's lever
  arms (:data:`~aubo_env.robot.FOREARM_LEVER_ARMS`); obstacle, wrist: the whole arm's
  (:data:`~aubo_env.robot.LEVER_ARMS`);
* floor and self: the whole arm's without joint 1.  Both are unchanged by a turn about
  the base axis, so they are distances in the turret frame, where joint 1 moves nothing;
  a self distance is a distance between two links, and seen from the first link the
  second moves only by the joints between them, each with a lever arm within the
  whole arm's;
* the wrist fold (3,5): joints 4 and 5 only, lever arms 19.65 cm and 9.4 cm.

Joint 6 moves no frame origin (rho_6 = 0).  The check samples each spline segment
uniformly so that no point moves more than about ``spacing`` between samples, then
halves every interval whose bound is below the margin, until its D is below
``tolerance``.  The result is a *certified lower bound* of the continuous minimum
clearance, within ``tolerance / 2`` of it wherever it is below ``margin + band``: no
contact falls between samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .obstacles import Sphere
from .robot import (
    ARM_PLANE_Y,
    DH_D,
    FOREARM_LEVER_ARMS,
    JOINT_OFFSETS,
    LEVER_ARMS,
    SEGMENT_LENGTHS,
    turret_origins_columns,
)
from .trajectory import peak_rates

#: The non-adjacent segment pairs that can meet; (3, 5) is the wrist fold, checked as a
#: kind of its own (see the module docstring).
SELF_PAIRS = ((0, 5), (1, 3), (1, 4), (1, 5), (2, 4), (2, 5), (3, 5))
#: The largest link radius (m) for which the pairs left out of :data:`SELF_PAIRS` (the
#: base column against links 2..4, always 12.15 cm apart) can never meet.
MAX_LINK_RADIUS = 0.5 * ARM_PLANE_Y
CLEARANCE_KINDS = ("obstacle", "floor", "self")
_FAR = 1.0e6  # clearance reported where a kind has nothing to check
MODELS = ("capsules", "joint_points")
#: Fixed parts of the arm in the turret frame: the base column (segment 0) and the
#: shoulder offset (segment 1), as (3, 1) columns.
_BASE_TOP = np.array([[0.0], [0.0], [DH_D[0]]])
_SHOULDER = np.array([[0.0], [ARM_PLANE_Y], [DH_D[0]]])
_ORIGIN = np.zeros((3, 1))


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("i...,i...->...", u, v)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, length: float) -> np.ndarray:
    """Distance from points ``p`` to segments ``a``-``b`` of known ``length``; arrays (d, ...)."""
    ab = b - a
    ap = p - a
    t = np.clip(_dot(ap, ab) * (1.0 / (length * length)), 0.0, 1.0)
    gap = ap - t * ab
    return np.sqrt(_dot(gap, gap))


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray,
                             len1: float, len2: float) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2, arrays (d, M); Ericson, RTCD 5.1.9."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = len1 * len1, len2 * len2
    b, c, f = _dot(d1, d2), _dot(d1, r), _dot(d2, r)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
    t = (b * s + f) / e
    low, high = t < 0.0, t > 1.0
    s = np.where(low, np.clip(-c / a, 0.0, 1.0), np.where(high, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    gap = r + d1 * s - d2 * t
    return np.sqrt(_dot(gap, gap))


class _Spheres(NamedTuple):
    """Obstacles as columns: world centre coordinates and radii of the spheres, each (O, 1),
    and each sphere's clearance to the base column (segment 0), which no joint moves; the
    other shapes as they are, with their least distance to the base column (m)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    radius: np.ndarray
    base: np.ndarray
    shapes: tuple = ()
    shapes_base: float = _FAR
    #: Per shape, a ball and a capsule holding it (:func:`_bounding_capsule`); None for a plane.
    shapes_hulls: tuple = ()
    #: The bounding balls of the boxes and cylinders, as spheres (None: there are none).
    balls: object = None


def _spheres(obstacles) -> _Spheres:
    obstacles = tuple(obstacles)
    spheres = [o for o in obstacles if isinstance(o, Sphere)]
    shapes = tuple(o for o in obstacles if not isinstance(o, Sphere))
    centers = np.array([o.center for o in spheres], dtype=float).reshape(-1, 3)
    radii = np.array([o.radius for o in spheres], dtype=float).reshape(-1, 1)
    base = point_segment_distance(centers.T, _ORIGIN, _BASE_TOP, DH_D[0])[:, None] - radii
    shapes_base = min((float(s.segment_distance(_ORIGIN[:, 0], _BASE_TOP[:, 0])) for s in shapes),
                      default=_FAR)
    hulls = tuple(None if s.kind == "plane" else _bounding_capsule(s) for s in shapes)
    balls = None
    if any(h is not None for h in hulls):
        ball_centers = np.array([h[0].ravel() for h in hulls if h is not None])
        ball_radii = np.array([h[1] for h in hulls if h is not None]).reshape(-1, 1)
        ball_base = point_segment_distance(ball_centers.T, _ORIGIN, _BASE_TOP, DH_D[0])[:, None] - ball_radii
        balls = _Spheres(ball_centers[:, :1], ball_centers[:, 1:2], ball_centers[:, 2:], ball_radii,
                         ball_base)
    return _Spheres(centers[:, :1], centers[:, 1:2], centers[:, 2:], radii, base, shapes, shapes_base, hulls,
                    balls)


def _bounding_capsule(shape) -> tuple:
    """A ball and a capsule holding a box or a cylinder: the ball's centre (3, 1, 1) and
    radius, the capsule's axis ends (3, 1), length and radius (m).  A cylinder's own axis
    and radius; a box's longest centre line, with the half diagonal of its cross-section
    as the radius."""
    if shape.kind == "cylinder":
        axis, half, radius = shape.rotation[:, 2], 0.5 * shape.length, shape.radius
    else:
        half_sizes = 0.5 * np.asarray(shape.size)
        k = int(np.argmax(half_sizes))
        axis, half = shape.rotation[:, k], half_sizes[k]
        radius = float(np.linalg.norm(np.delete(half_sizes, k)))
    center = np.asarray(shape.center)
    ends = [np.reshape(center + sign * half * axis, (3, 1)) for sign in (-1.0, 1.0)]
    return (center.reshape(3, 1, 1), shape.bounding_radius, ends[0], ends[1], max(2.0 * half, 1e-9),
            float(radius))


def _shape_clearance(o: np.ndarray, cos: np.ndarray, sin: np.ndarray, spheres: _Spheres, model: str,
                     part: str, cull: float | None = None, planes: bool | None = None) -> np.ndarray:
    """Smallest clearance (M,) of one part of the arm (as in :func:`_obstacle_clearance`) to
    the obstacles that are not spheres, before the link radius: their exact segment
    distances, on the world frame origins, which are turret origins o turned by joint 1
    (cos, sin of its angle).

    ``cull`` (m): where a box's or cylinder's bounding ball, or nearer its bounding capsule,
    is farther than this, report the distance to it instead, a lower bound above ``cull``: every value below
    ``cull`` stays exact, and the exact distance is computed only for the links near it.
    ``planes``: True for the half-spaces only, False for the others only, None for all.
    The base column's distance (fixed) is the caller's to add."""
    frames = range(1, 5) if part == "forearm" else range(4, 7)
    if model == "joint_points":
        frames = range(1, 5) if part == "forearm" else (5, 6)
    rows = np.array(frames)
    local = o[rows]  # (F, 3, M)
    world = np.empty((3,) + (len(rows),) + local.shape[2:])
    world[0] = cos * local[:, 0] - sin * local[:, 1]
    world[1] = sin * local[:, 0] + cos * local[:, 1]
    world[2] = local[:, 2]
    nearest = np.full(o.shape[2:], _FAR)
    a, b = (world, None) if model == "joint_points" else (world[:, :-1], world[:, 1:])
    for shape, hull in zip(spheres.shapes, spheres.shapes_hulls, strict=True):
        if planes is not None and planes != (hull is None):
            continue
        if cull is None or hull is None:
            distance = _shape_distance(shape, a, b)
        else:  # a ball first (cheap), then the capsule (tight), then the shape itself
            center, ball, p, q, length, radius = hull
            distance = _ball_distance(a, b, center, ball)
            near = distance < cull
            if near.any():
                an, bn = a[:, near], None if b is None else b[:, near]
                tighter = _capsule_distance(an, bn, p, q, length, radius)
                exact = tighter < cull
                if exact.any():
                    ends = None if bn is None else bn[:, exact]
                    tighter[exact] = _shape_distance(shape, an[:, exact], ends)
                distance[near] = tighter
        nearest = np.minimum(nearest, distance.min(axis=0))
    return nearest


def _shapes_part(o: np.ndarray, cos: np.ndarray, sin: np.ndarray, spheres: _Spheres, model: str, part: str,
                 cull: float | None, link_radius: float) -> np.ndarray:
    """The clearance (M,) of one part of the arm to every obstacle but the spheres, before
    the link radius.  With ``cull`` (m of clearance), the boxes' and cylinders' bounding
    balls go first, on the spheres' fast path: only the poses near one of them pay for
    the exact shapes, the others report the balls' distance, a lower bound above ``cull``."""
    if cull is None or spheres.balls is None:
        value = _shape_clearance(o, cos, sin, spheres, model, part)
    else:
        balls, far = spheres.balls, cull + link_radius
        px, py = cos * balls.x + sin * balls.y, cos * balls.y - sin * balls.x
        value = _obstacle_clearance(o, px, py, balls, model, part)
        near = value < far
        if near.any():
            value[near] = _shape_clearance(o[:, :, near], cos[near], sin[near], spheres, model, part, far,
                                           planes=False)
        if len(spheres.shapes) > len(balls.radius):  # the half-spaces, exact and cheap
            value = np.minimum(value, _shape_clearance(o, cos, sin, spheres, model, part, planes=True))
    if part == "forearm" and model == "capsules":
        value = np.minimum(value, spheres.shapes_base)
    return value


def _shape_distance(shape, a: np.ndarray, b: np.ndarray | None) -> np.ndarray:
    """Exact signed distance of points ``a`` (b None) or of segments a-b, (3, ...) each."""
    return shape.point_distance(a) if b is None else shape.segment_distance(a, b)


def _ball_distance(a: np.ndarray, b: np.ndarray | None, center: np.ndarray, radius: float) -> np.ndarray:
    """Distance of points ``a`` (b None) or of segments a-b ((3, F, M) each) to the ball of
    ``radius`` (m) about ``center``: a lower bound of the distance to anything inside it."""
    if b is None:
        return np.sqrt(_dot(a - center, a - center)) - radius
    return point_segment_distance(center, a, b, np.sqrt(_dot(b - a, b - a))) - radius


def _capsule_distance(a: np.ndarray, b: np.ndarray | None, p: np.ndarray, q: np.ndarray, length: float,
                      radius: float) -> np.ndarray:
    """Distance of points ``a`` (b None) or of segments a-b ((3, F, M) each) to the capsule
    of ``radius`` round p-q (``length`` long): a lower bound of the distance to anything
    inside it."""
    if b is None:
        return point_segment_distance(a, p, q, length) - radius
    link = np.sqrt(_dot(b - a, b - a))
    return segment_segment_distance(a, b, p, q, link, length) - radius


def _obstacle_clearance(o: np.ndarray, px: np.ndarray, py: np.ndarray, spheres: _Spheres, model: str,
                        part: str) -> np.ndarray:
    """Smallest sphere clearance (M,) of one part of the arm, before the link radius:
    ``"forearm"`` (segments 0..3, or joint points 1..4) or ``"wrist"`` (segments 4, 5, or
    joint points 5, 6); turret origins o, sphere centres (px, py, z) in the turret frame."""
    pz = spheres.z
    if model == "joint_points":
        nearest = np.full(px.shape, _FAR)
        for k in range(1, 5) if part == "forearm" else (5, 6):
            nearest = np.minimum(nearest, (px - o[k, 0]) ** 2 + (py - o[k, 1]) ** 2 + (pz - o[k, 2]) ** 2)
        return (np.sqrt(nearest) - spheres.radius).min(axis=0, initial=_FAR)
    # Segments 2..4 lie in the plane y = d2: their direction has no y part.
    off_plane = (py - ARM_PLANE_Y) ** 2
    if part == "forearm":
        # Segment 1, the shoulder offset, is fixed in this frame: from (0, 0, d1) along y.
        along = np.clip(py * (1.0 / ARM_PLANE_Y), 0.0, 1.0)
        nearest = px**2 + (py - along * ARM_PLANE_Y) ** 2 + (pz - DH_D[0]) ** 2  # squared distances
        in_plane = (2, 3)
    else:
        u = o[6] - o[5]
        wx, wy, wz = px - o[5, 0], py - o[5, 1], pz - o[5, 2]
        along = np.clip((wx * u[0] + wy * u[1] + wz * u[2]) * (1.0 / SEGMENT_LENGTHS[5] ** 2), 0.0, 1.0)
        nearest = (wx - along * u[0]) ** 2 + (wy - along * u[1]) ** 2 + (wz - along * u[2]) ** 2
        in_plane = (4,)
    for k in in_plane:
        ux, uz = o[k + 1, 0] - o[k, 0], o[k + 1, 2] - o[k, 2]
        wx, wz = px - o[k, 0], pz - o[k, 2]
        along = np.clip((wx * ux + wz * uz) * (1.0 / SEGMENT_LENGTHS[k] ** 2), 0.0, 1.0)
        nearest = np.minimum(nearest, (wx - along * ux) ** 2 + off_plane + (wz - along * uz) ** 2)
    clearance = np.sqrt(nearest) - spheres.radius
    if part == "forearm":
        clearance = np.minimum(clearance, spheres.base)
    return clearance.min(axis=0, initial=_FAR)


def _self_clearance(o: np.ndarray) -> np.ndarray:
    """Smallest distance (M,) between the segments of :data:`SELF_PAIRS` but the wrist fold
    (3, 5); turret origins o.

    Segments 2..4 lie in the plane y = d2 and segment 1 meets that plane at right angles
    in the shoulder point, so pairs (1,3), (1,4), (2,4) are exact 2-D distances in (x, z).
    """
    plane = o[:, [0, 2]]  # (7, 2, M)
    shoulder = _SHOULDER[[0, 2]]
    length = SEGMENT_LENGTHS
    wrist = (o[5], o[6], length[5])
    pairs = (
        segment_segment_distance(_ORIGIN, _BASE_TOP, *wrist[:2], length[0], wrist[2]),
        point_segment_distance(shoulder, plane[3], plane[4], length[3]),
        point_segment_distance(shoulder, plane[4], plane[5], length[4]),
        segment_segment_distance(_BASE_TOP, _SHOULDER, *wrist[:2], length[1], wrist[2]),
        segment_segment_distance(plane[2], plane[3], plane[4], plane[5], length[2], length[4]),
        segment_segment_distance(o[2], o[3], *wrist[:2], length[2], wrist[2]),
    )
    return np.minimum.reduce(pairs)


def _fold_distance(o: np.ndarray) -> np.ndarray:
    """Distance (M,) between the forearm (segment 3) and the last wrist link (segment 5)."""
    return segment_segment_distance(o[3], o[4], o[5], o[6], SEGMENT_LENGTHS[3], SEGMENT_LENGTHS[5])


#: The floor clearance of the fixed shoulder joint, where the moving links begin (m).
_SHOULDER_HEIGHT = float(DH_D[0])

#: The check's own kinds: the obstacle clearance is split at the forearm's far end,
#: because the forearm moves slower than the wrist (joints 4..6 do not move it) and
#: certifies with fewer samples when it is the part near an obstacle; the wrist fold is
#: split from the other self pairs, because only joints 4 and 5 change it and it rides
#: 2.5 mm from contact at ordinary poses.  Each kind follows its own speed bound.
_KINDS = ("obstacle: forearm", "obstacle: wrist", "floor", "self", "self: wrist fold")
NUM_KINDS = len(_KINDS)


def _turret_clearances(q: np.ndarray, spheres: _Spheres, link_radius: float, model: str,
                       needed: np.ndarray | None = None, cull: float | None = None) -> np.ndarray:
    """Clearances (5, M) of the kinds in :data:`_KINDS` (floor: moving points only) of q (6, M).

    ``needed`` (5, M) bool limits the work to some kinds at some poses; the others read as
    far away (1e6 m).  ``cull`` (m of clearance): boxes and cylinders farther than this may
    report a lower bound above it (:func:`_shape_clearance`); None: exact everywhere.
    """
    m = q.shape[1]
    # Only the forearm's kind asked for: its frames 0..4 are all it needs.
    forearm_only = needed is not None and not needed[1:].any()
    o = turret_origins_columns(q, 4 if forearm_only else 6)
    out = np.full((NUM_KINDS, m), _FAR)
    if needed is None or needed[:2].any():
        # The sphere centres in the turret frame, RotZ(-theta1) of the world ones: (O, M).
        theta = q[0] + JOINT_OFFSETS[0]
        cos, sin = np.cos(theta), np.sin(theta)
        px, py = cos * spheres.x + sin * spheres.y, cos * spheres.y - sin * spheres.x
    for kind in range(NUM_KINDS):
        count = m if needed is None else np.count_nonzero(needed[kind])
        if count == 0 or (model == "joint_points" and kind >= 3):
            continue
        # Gathering a few poses is cheaper than computing them all; for most, it is not.
        full = 2 * count > m
        cols = slice(None) if full else np.flatnonzero(needed[kind])
        oo = o if full else o[:, :, cols]
        if kind < 2:
            part = "forearm" if kind == 0 else "wrist"
            xs, ys = (px, py) if full else (px[:, cols], py[:, cols])
            value = _obstacle_clearance(oo, xs, ys, spheres, model, part)
            if spheres.shapes:
                turn = (cos, sin) if full else (cos[cols], sin[cols])
                value = np.minimum(value, _shapes_part(oo, *turn, spheres, model, part, cull, link_radius))
            out[kind, cols] = value - link_radius
        elif kind == 2:
            out[2, cols] = oo[3:, 2].min(axis=0) - link_radius
        elif kind == 3:
            out[3, cols] = _self_clearance(oo) - 2.0 * link_radius
        else:
            out[4, cols] = _fold_distance(oo) - 2.0 * link_radius
        if full and count < m:
            out[kind, ~needed[kind]] = _FAR
    return out


def _public(clearances: np.ndarray, link_radius: float) -> np.ndarray:
    """The check's kinds (5, ...) as obstacle, floor, self (3, ...), with the floor
    clearance of the fixed shoulder joint folded in."""
    obstacle = np.minimum(clearances[0], clearances[1])
    floor = np.minimum(clearances[2], _SHOULDER_HEIGHT - link_radius)
    return np.stack([obstacle, floor, np.minimum(clearances[3], clearances[4])])


def configuration_clearances(q: np.ndarray, obstacles, link_radius: float,
                             model: str = "capsules") -> np.ndarray:
    """Clearances (..., 3) -- obstacle, floor, self -- of joint configurations q (..., 6)."""
    if model not in MODELS:
        raise ValueError(f"collision model must be one of {MODELS}, got {model!r}")
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 6).T
    out = _public(_turret_clearances(flat, _spheres(obstacles), link_radius, model), link_radius)
    return out.T.reshape(q.shape[:-1] + (3,))


@dataclass(frozen=True)
class ClearanceCheck:
    """Settings of the continuous check (metres, except the count).

    ``spacing``: target motion of any arm point between first-pass samples, with at most
    ``max_pieces`` samples a spline segment; ``tolerance``: intervals are halved until no
    point moves more than this on them; ``band``: intervals whose bound is below
    ``margin + band`` are refined, so reported clearances near the margin are exact to
    ``tolerance``; ``margin``: the clearance a trajectory needs to count as free.
    """

    spacing: float = 0.1
    max_pieces: int = 8
    tolerance: float = 0.002
    band: float = 0.0
    margin: float = 0.0

    def __post_init__(self) -> None:
        for name in ("spacing", "tolerance"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a positive number of metres, got {value}")
        for name in ("margin", "band"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a non-negative number of metres, got {value}")
        if int(self.max_pieces) < 1:
            raise ValueError(f"max_pieces must be at least 1, got {self.max_pieces}")


def trajectory_clearances(coefficients: np.ndarray, durations: np.ndarray, peak_velocity: np.ndarray,
                          obstacles, link_radius: float, model: str = "capsules",
                          check: ClearanceCheck = ClearanceCheck(),
                          peak_acceleration: np.ndarray | None = None) -> np.ndarray:
    """Minimum clearances (N, 3) -- obstacle, floor, self -- over whole trajectories (m).

    ``coefficients`` (N, K+1, 4, 6) and ``durations`` (N, K+1) from
    :func:`~aubo_env.trajectory.spline_coefficients`; ``peak_velocity`` (N, K+1, 6) the
    exact per-segment max |qd| from :func:`~aubo_env.trajectory.peak_rates`, and
    ``peak_acceleration`` its max |qdd| (computed here when not given).

    A trajectory with a sample below the margin is in contact for certain: it reports its
    smallest sampled clearances (real penetrations) and is not refined further.  Any other
    reports certified lower bounds of the continuous minima.
    """
    if model not in MODELS:
        raise ValueError(f"collision model must be one of {MODELS}, got {model!r}")
    n, num_seg = durations.shape
    spheres = _spheres(obstacles)
    h = durations.ravel()
    # Boxes and cylinders far beyond the threshold need no exact distance: a bound will do.
    polynomials = _Polynomials(coefficients, check.margin + check.band + CULL_SLACK)
    # Per segment, the speed bounds (4, S): their peaks (m/s) and how fast they change (m/s^2).
    peak_speed = _SPEED_WEIGHTS @ peak_velocity.reshape(-1, 6).T
    if peak_acceleration is None:
        peak_acceleration = peak_rates(coefficients, durations)[1]
    speed_slope = _SPEED_WEIGHTS @ peak_acceleration.reshape(-1, 6).T

    seg_id, tau, pieces = first_pass(h, peak_speed[0], check)
    values = polynomials.clearances(seg_id, tau, spheres, link_radius, model)  # (9, M)
    sampled = np.full((NUM_KINDS, n), _FAR)
    _group_min(sampled, seg_id // num_seg, values[:NUM_KINDS])
    left = np.ones(seg_id.size, dtype=bool)
    left[np.cumsum(pieces + 1) - 1] = False
    left = np.flatnonzero(left)
    seg, t0, t1 = seg_id[left], tau[left], tau[left + 1]
    c0, c1 = values[:, left], values[:, left + 1]
    lower = np.full((NUM_KINDS, n), _FAR)
    threshold = check.margin + check.band
    while seg.size:
        traj = seg // num_seg
        ends = c0 + c1
        motion = interval_motion(ends[NUM_KINDS:], 0.5 * (t1 - t0), np.take(peak_speed, seg, axis=1),
                                 np.take(speed_slope, seg, axis=1))
        bound = 0.5 * (ends[:NUM_KINDS] - motion)
        # Kinds whose bound is below the threshold on an interval still above the
        # tolerance are computed again on its halves; the others settle here.
        deferred = (bound < threshold) & (motion > check.tolerance)
        deferred &= sampled.min(axis=0)[traj] >= check.margin  # a trajectory in contact is done
        _group_min(lower, traj, np.where(deferred, _FAR, bound))
        refine = deferred.any(axis=0)
        if not refine.any():
            break
        seg, t0, t1, c0, c1 = seg[refine], t0[refine], t1[refine], c0[:, refine], c1[:, refine]
        middle = 0.5 * (t0 + t1)
        values = polynomials.clearances(seg, middle, spheres, link_radius, model, deferred[:, refine])
        _group_min(sampled, traj[refine], values[:NUM_KINDS])
        # The two halves of each interval, side by side, keep the intervals in time order.
        rows = values.shape[0]
        seg = np.repeat(seg, 2)
        t0, t1 = np.stack([t0, middle], axis=1).ravel(), np.stack([middle, t1], axis=1).ravel()
        c0 = np.stack([c0, values], axis=2).reshape(rows, -1)
        c1 = np.stack([values, c1], axis=2).reshape(rows, -1)
    hit = sampled.min(axis=0) < check.margin
    return _public(np.where(hit, sampled, np.minimum(lower, sampled)), link_radius).T


def _group_min(target: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
    """``target[:, i] = min(target[:, i], values[:, index == i])`` for a sorted ``index``."""
    if index.size == 0:
        return
    starts = np.flatnonzero(np.concatenate([[True], index[1:] != index[:-1]]))
    rows = index[starts]
    target[:, rows] = np.minimum(target[:, rows], np.minimum.reduceat(values, starts, axis=1))


def first_pass(durations: np.ndarray, peak_speed: np.ndarray, check: ClearanceCheck
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The first-pass samples of flat segments with ``durations`` (S,) s and whole-arm peak
    point speeds ``peak_speed`` (S,) m/s: segment index and local time (s) of every sample
    (both ends of each segment included), and the pieces (S,) each segment is cut into, so
    that no point moves more than about ``check.spacing`` between two samples."""
    pieces = np.clip(np.ceil(peak_speed * durations / check.spacing), 1, int(check.max_pieces))
    pieces = pieces.astype(np.int64)
    seg_id = np.repeat(np.arange(durations.size), pieces + 1)
    first = np.cumsum(pieces + 1) - (pieces + 1)
    step = np.arange(seg_id.size) - np.repeat(first, pieces + 1)
    tau = durations[seg_id] * step / np.repeat(pieces, pieces + 1)
    return seg_id, tau, pieces


def interval_motion(end_speeds: np.ndarray, half: np.ndarray, peak_speed: np.ndarray,
                    speed_slope: np.ndarray) -> np.ndarray:
    """D (m) of each kind of :data:`_KINDS` over intervals of length ``2 half`` (s), (5, I):
    no point that can change that kind's clearance travels farther on the interval.

    Per speed bound of :data:`_SPEED_WEIGHTS` (4, I): ``end_speeds`` the sum of the point
    speed bound at the interval's two ends (m/s), ``peak_speed`` its peak over the
    segment (m/s), ``speed_slope`` how fast it can change (m/s^2).
    """
    motion = np.minimum(peak_speed * (2.0 * half), half * end_speeds + (half * half) * speed_slope)
    return motion[_KIND_BOUND]


#: Boxes and cylinders this much beyond ``margin + band`` (m) report the distance to their
#: bounding ball or capsule in the continuous check, a lower bound; nearer ones are exact.
CULL_SLACK = 0.1
_CHUNK = 4096  # samples per numpy pass: large enough to amortise, small enough for the cache


#: Lever arms (m) of the four point-speed bounds (joint 6 moves no frame origin): the
#: whole arm; the forearm (frames 0..4); the whole arm in the turret frame, where joint 1
#: moves nothing; the last wrist link seen from the forearm, moved by joints 4 and 5.
_SPEED_WEIGHTS = np.stack([
    LEVER_ARMS,
    FOREARM_LEVER_ARMS,
    LEVER_ARMS * (np.arange(6) > 0),
    np.array([0.0, 0.0, 0.0, SEGMENT_LENGTHS[4] + SEGMENT_LENGTHS[5], SEGMENT_LENGTHS[5], 0.0]),
])
#: The speed bound (row of :data:`_SPEED_WEIGHTS`) each kind of :data:`_KINDS` follows.
_KIND_BOUND = np.array([1, 0, 2, 2, 3])
_NUM_SPEEDS = len(_SPEED_WEIGHTS)


class _Polynomials:
    """Spline segments laid out for sampling: (4, 6, S) position and (3, 5, S) velocity
    coefficients, so that a gather along the last axis gives sample-major rows."""

    def __init__(self, coefficients: np.ndarray, cull: float | None = None) -> None:
        self.cull = cull
        flat = coefficients.reshape(-1, 4, 6)
        self.position = np.ascontiguousarray(flat.transpose(1, 2, 0))
        # Joint 6 moves no frame origin (lever arm 0): the speed bound uses joints 1..5.
        self.velocity = self.position[1:, :5] * np.array([1.0, 2.0, 3.0])[:, None, None]

    def clearances(self, seg_id: np.ndarray, tau: np.ndarray, spheres: _Spheres, link_radius: float,
                   model: str, needed: np.ndarray | None = None) -> np.ndarray:
        """Clearances of :data:`_KINDS` (rows 0-4) and the point-speed bounds s of
        :data:`_SPEED_WEIGHTS` in m/s (rows 5-8), (9, M), at local times ``tau`` (s) of flat
        segment indices ``seg_id``."""
        out = np.empty((NUM_KINDS + _NUM_SPEEDS, seg_id.size))
        for i in range(0, seg_id.size, _CHUNK):
            part = slice(i, i + _CHUNK)
            seg, t = seg_id[part], tau[part]
            c = self.position[:, :, seg]
            q = c[0] + t * (c[1] + t * (c[2] + t * c[3]))
            v = self.velocity[:, :, seg]
            out[NUM_KINDS:, part] = _SPEED_WEIGHTS[:, :5] @ np.abs(v[0] + t * (v[1] + t * v[2]))
            out[:NUM_KINDS, part] = _turret_clearances(q, spheres, link_radius, model,
                                                       None if needed is None else needed[:, part], self.cull)
        return out
