"""Clearance between the arm, spherical obstacles, the floor and itself.

Arm models (``model=``):

* ``"capsules"`` (default): six capsules of radius ``link_radius`` along the polyline of
  frame origins 0..6 (segment k joins frame k to frame k+1 and is rigid in frame k).
* ``"joint_points"``: the seed's model, spheres of radius ``link_radius`` at the joint
  points (frame origins 1..6) only.  Kept to show what it misses: a 41 cm upper arm can
  pass straight through a 10 cm obstacle between two joints.

Clearance is distance minus radii (m); negative means penetration.  Three kinds:

* obstacles: every segment against every sphere;
* floor (the plane z = 0): the moving links 2..5 (segments 0 and 1, base and shoulder,
  never change height);
* self: the non-adjacent pairs in :data:`SELF_PAIRS`.  Left out, because they are in
  contact or never can be for ``link_radius`` <= 6 cm: (0,2), (0,3), (0,4) -- upper arm,
  forearm and the first wrist link lie in a plane 12.15 cm from the base axis at every
  pose; (3,5) -- frame 5 sits 10.25 cm from the forearm's end, one capsule diameter, at
  every pose, so the pair is always at contact distance and would flag every motion.

Continuous-time guarantee.  A point at distance at most rho_j from joint j's axis moves
at most ``sum_j rho_j |qd_j|`` metres per second (:data:`~aubo_env.robot.LEVER_ARMS`);
clearance to a fixed obstacle changes no faster than that (self clearance: twice, both
links move).  Between two samples whose motion bound is D, the clearance is at least
``(c_a + c_b - L D) / 2``.  The check samples each spline segment so that D <= ``spacing``
and then splits every interval whose bound falls below the margin into ``refine`` parts,
until D <= ``tolerance``.  The result is a *certified lower bound* of the continuous
minimum clearance, within ``tolerance`` of it wherever it is below the margin: no contact
falls between samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robot import (
    JOINT_OFFSETS,
    LEVER_ARMS,
    SEGMENT_LENGTHS,
    frame_origins_columns,
    turret_origins_columns,
)

SELF_PAIRS = ((0, 5), (1, 3), (1, 4), (1, 5), (2, 4), (2, 5))
CLEARANCE_KINDS = ("obstacle", "floor", "self")
_LIPSCHITZ = np.array([1.0, 1.0, 2.0])
_FAR = 1.0e6  # clearance reported where a kind has nothing to check
MODELS = ("capsules", "joint_points")


@dataclass(frozen=True)
class Sphere:
    """A spherical obstacle: ``center`` (3,) in metres, ``radius`` in metres (> 0)."""

    center: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        center = np.asarray(self.center, dtype=float)
        if center.shape != (3,):
            raise ValueError(f"obstacle center must have shape (3,), got {center.shape}")
        if not np.all(np.isfinite(center)):
            raise ValueError(f"obstacle center must be finite, got {center.tolist()}")
        radius = float(self.radius)
        if not np.isfinite(radius) or radius <= 0.0:
            raise ValueError(f"obstacle radius must be a positive number of metres, got {self.radius}")
        object.__setattr__(self, "center", tuple(float(c) for c in center))
        object.__setattr__(self, "radius", radius)

    def to_dict(self) -> dict:
        return {"center": list(self.center), "radius": self.radius}


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("i...,i...->...", u, v)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, length: float) -> np.ndarray:
    """Distance from points ``p`` to segments ``a``-``b`` of known ``length``; arrays (3, ...)."""
    ab = b - a
    t = np.clip(_dot(p - a, ab) / (length * length), 0.0, 1.0)
    return np.linalg.norm(p - a - t * ab, axis=0)


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray,
                             len1: float, len2: float) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2, arrays (3, M); Ericson, RTCD 5.1.9."""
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
    return np.linalg.norm(r + d1 * s - d2 * t, axis=0)


def _obstacle_clearance(origins, centers, radii, link_radius, model):
    if model == "joint_points":
        dist = np.linalg.norm(origins[1:, :, None, :] - centers[None], axis=1) - radii[None]
        return dist.min(axis=(0, 1), initial=_FAR) - link_radius
    obstacle = np.full(origins.shape[2], _FAR)
    for k in range(6):
        a, b = origins[k][:, None], origins[k + 1][:, None]
        dist = point_segment_distance(centers, a, b, SEGMENT_LENGTHS[k]) - radii
        obstacle = np.minimum(obstacle, dist.min(axis=0, initial=_FAR))
    return obstacle - link_radius


def _floor_clearance(origins, centers, radii, link_radius, model):
    return origins[2:, 2].min(axis=0) - link_radius


def _self_clearance(origins, centers, radii, link_radius, model):
    if model == "joint_points":
        return np.full(origins.shape[2], _FAR)
    own = np.full(origins.shape[2], _FAR)
    for i, j in SELF_PAIRS:
        dist = segment_segment_distance(origins[i], origins[i + 1], origins[j], origins[j + 1],
                                        SEGMENT_LENGTHS[i], SEGMENT_LENGTHS[j])
        own = np.minimum(own, dist)
    return own - 2.0 * link_radius


_KIND_FUNCTIONS = (_obstacle_clearance, _floor_clearance, _self_clearance)


def pose_clearances(origins: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                    link_radius: float, model: str = "capsules", needed: np.ndarray | None = None
                    ) -> np.ndarray:
    """Clearances (3, M) -- obstacle, floor, self -- for frame origins (7, 3, M).

    ``centers`` (3, O, 1) or (3, O, M) (a sphere per pose, in the frame of ``origins``)
    and ``radii`` (O, 1) are the spheres.  ``needed`` (3, M) bool
    limits the work to some kinds at some poses; the others read as far away (1e6 m).
    """
    if model not in MODELS:
        raise ValueError(f"collision model must be one of {MODELS}, got {model!r}")
    out = np.empty((3, origins.shape[2]))
    for kind, function in enumerate(_KIND_FUNCTIONS):
        if needed is None:
            out[kind] = function(origins, centers, radii, link_radius, model)
        else:
            out[kind] = _FAR
            mask = needed[kind]
            if mask.any():
                local = centers[:, :, mask] if centers.shape[2] > 1 else centers
                out[kind, mask] = function(origins[:, :, mask], local, radii, link_radius, model)
    return out


def obstacle_arrays(obstacles) -> tuple[np.ndarray, np.ndarray]:
    """Centres (3, O, 1) and radii (O, 1) from a sequence of :class:`Sphere`."""
    centers = np.array([o.center for o in obstacles], dtype=float).reshape(-1, 3)
    radii = np.array([o.radius for o in obstacles], dtype=float)
    return centers.T[:, :, None], radii[:, None]


def configuration_clearances(q: np.ndarray, obstacles, link_radius: float,
                             model: str = "capsules") -> np.ndarray:
    """Clearances (..., 3) -- obstacle, floor, self -- of joint configurations q (..., 6)."""
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 6).T
    centers, radii = obstacle_arrays(obstacles)
    out = pose_clearances(frame_origins_columns(flat), centers, radii, link_radius, model)
    return out.T.reshape(q.shape[:-1] + (3,))


@dataclass(frozen=True)
class ClearanceCheck:
    """Settings of the continuous check (metres, except the counts).

    ``spacing``: target motion of any arm point between first-pass samples, with at most
    ``max_pieces`` samples a spline segment; ``refine``: how many parts an uncertain
    interval is split into; ``tolerance``: the finest interval; ``band``: intervals whose
    bound is below ``margin + band`` are refined, so reported clearances near the margin are
    exact to ``tolerance``; ``margin``: the clearance a trajectory needs to count as free.
    """

    spacing: float = 0.05
    max_pieces: int = 16
    refine: int = 4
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
        if int(self.refine) < 2:
            raise ValueError(f"refine must be at least 2, got {self.refine}")
        if int(self.max_pieces) < 1:
            raise ValueError(f"max_pieces must be at least 1, got {self.max_pieces}")


def trajectory_clearances(coefficients: np.ndarray, durations: np.ndarray, peak_velocity: np.ndarray,
                          obstacles, link_radius: float, model: str = "capsules",
                          check: ClearanceCheck = ClearanceCheck()) -> np.ndarray:
    """Minimum clearances (N, 3) -- obstacle, floor, self -- over whole trajectories (m).

    ``coefficients`` (N, K+1, 4, 6) and ``durations`` (N, K+1) from
    :func:`~aubo_env.trajectory.spline_coefficients`; ``peak_velocity`` (N, K+1, 6) the
    exact per-segment max |qd| from :func:`~aubo_env.trajectory.peak_rates`.

    A trajectory with a sample below the margin is in contact for certain: it reports its
    smallest sampled clearances (real penetrations) and is not refined further.  Any other
    reports certified lower bounds of the continuous minima.
    """
    n, num_seg = durations.shape
    centers, radii = obstacle_arrays(obstacles)
    speed = ((peak_velocity * LEVER_ARMS).sum(axis=2)).ravel()  # m/s bound on any arm point
    pieces = np.ceil(speed * durations.ravel() / check.spacing)
    pieces = np.clip(pieces, 1, int(check.max_pieces)).astype(np.int64)
    seg_id = np.repeat(np.arange(n * num_seg), pieces + 1)
    first = np.cumsum(pieces + 1) - (pieces + 1)
    step = np.arange(seg_id.size) - np.repeat(first, pieces + 1)
    tau = durations.ravel()[seg_id] * step / np.repeat(pieces, pieces + 1)
    values = _clearance_at(coefficients, seg_id, tau, centers, radii, link_radius, model)
    sampled = np.full((3, n), _FAR)
    _group_min(sampled, seg_id // num_seg, values)
    left = np.ones(seg_id.size, dtype=bool)
    left[np.cumsum(pieces + 1) - 1] = False
    left = np.flatnonzero(left)
    iv_seg, iv_t0, iv_t1 = seg_id[left], tau[left], tau[left + 1]
    iv_c0, iv_c1 = values[:, left], values[:, left + 1]
    lower = np.full((3, n), _FAR)
    while iv_seg.size:
        hit = sampled.min(axis=0) < check.margin
        motion = speed[iv_seg] * (iv_t1 - iv_t0)
        slack = iv_c0 + iv_c1 - 2.0 * (check.margin + check.band)
        bound = 0.5 * (iv_c0 + iv_c1 - _LIPSCHITZ[:, None] * motion)
        uncertain = bound < check.margin + check.band  # (3, I)
        refine = uncertain.any(axis=0) & (motion > check.tolerance) & ~hit[iv_seg // num_seg]
        # A kind already certified on an interval keeps its bound and is not computed
        # again on the interval's children.
        settled = np.where(refine & uncertain, _FAR, bound)
        _group_min(lower, iv_seg // num_seg, settled)
        if not refine.any():
            break
        # Split each uncertain interval into as many parts as its endpoint clearances say
        # it needs (at least ``refine``, at most down to ``tolerance``).
        need = np.where(uncertain, _LIPSCHITZ[:, None] * motion / np.maximum(slack, 1e-12), 0.0)
        parts = np.ceil(1.25 * need.max(axis=0)[refine])
        parts = np.clip(parts, int(check.refine), np.ceil(motion[refine] / check.tolerance)).astype(np.int64)
        parts = np.maximum(parts, 2)
        iv_seg, iv_t0, iv_t1 = iv_seg[refine], iv_t0[refine], iv_t1[refine]
        iv_c0, iv_c1 = iv_c0[:, refine], iv_c1[:, refine]
        inner = parts - 1
        parent = np.repeat(np.arange(iv_seg.size), inner)
        first = np.cumsum(inner) - inner
        step = np.arange(parent.size) - np.repeat(first, inner) + 1
        new_tau = iv_t0[parent] + (iv_t1 - iv_t0)[parent] * step / parts[parent]
        new_seg = iv_seg[parent]
        new_val = _clearance_at(coefficients, new_seg, new_tau, centers, radii, link_radius, model,
                                uncertain[:, refine][:, parent])
        _group_min(sampled, new_seg // num_seg, new_val)
        # Children of each parent: its start, its new points, its end, in order.
        point_parent = np.repeat(np.arange(iv_seg.size), parts + 1)
        point_first = np.cumsum(parts + 1) - (parts + 1)
        pos = np.arange(point_parent.size) - np.repeat(point_first, parts + 1)
        point_tau = np.empty(point_parent.size)
        point_val = np.empty((3, point_parent.size))
        is_start, is_end = pos == 0, pos == np.repeat(parts, parts + 1)
        middle = ~(is_start | is_end)
        point_tau[is_start], point_tau[is_end], point_tau[middle] = iv_t0, iv_t1, new_tau
        point_val[:, is_start], point_val[:, is_end], point_val[:, middle] = iv_c0, iv_c1, new_val
        left = np.flatnonzero(~is_end)
        iv_seg = iv_seg[point_parent[left]]
        iv_t0, iv_t1 = point_tau[left], point_tau[left + 1]
        iv_c0, iv_c1 = point_val[:, left], point_val[:, left + 1]
    hit = sampled.min(axis=0) < check.margin
    return np.where(hit, sampled, np.minimum(lower, sampled)).T


def _group_min(target: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
    """``target[:, i] = min(target[:, i], values[:, index == i])`` for a sorted ``index``."""
    if index.size == 0:
        return
    starts = np.flatnonzero(np.concatenate([[True], index[1:] != index[:-1]]))
    rows = index[starts]
    target[:, rows] = np.minimum(target[:, rows], np.minimum.reduceat(values, starts, axis=1))


_CHUNK = 8192  # samples per numpy pass: large enough to amortise, small enough for the cache


def _clearance_at(coefficients, seg_id, tau, centers, radii, link_radius, model, needed=None):
    """Clearances (3, M) at local times ``tau`` of flat segment indices ``seg_id``."""
    if seg_id.size > _CHUNK:
        parts = [_clearance_at(coefficients, seg_id[i:i + _CHUNK], tau[i:i + _CHUNK], centers, radii,
                               link_radius, model, None if needed is None else needed[:, i:i + _CHUNK])
                 for i in range(0, seg_id.size, _CHUNK)]
        return np.concatenate(parts, axis=1)
    c = coefficients.reshape(-1, 4, 6)[seg_id]  # (M, 4, 6)
    t = tau[:, None]
    q = (c[:, 0] + t * (c[:, 1] + t * (c[:, 2] + t * c[:, 3]))).T
    # Turn the obstacles into the turret frame rather than the whole arm into the world.
    theta = q[0] + JOINT_OFFSETS[0]
    cos, sin = np.cos(theta), np.sin(theta)
    cx, cy = centers[0], centers[1]  # (O, 1)
    x, y = cos * cx + sin * cy, cos * cy - sin * cx  # (O, M)
    turned = np.stack([x, y, np.broadcast_to(centers[2], x.shape)])
    return pose_clearances(turret_origins_columns(q), turned, radii, link_radius, model, needed)
