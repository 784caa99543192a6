"""Obstacle shapes and their exact, batched signed distances to points and segments.

Four solids, each a frozen dataclass validated on construction:

* :class:`Sphere` ``(center, radius)``;
* :class:`Box` ``(center, size, rpy)``: full edge lengths ``size``;
* :class:`Cylinder` ``(center, radius, length, rpy)``: axis along its local z, ``length``
  the full length;
* :class:`HalfSpace` ``(point, normal)``: the solid behind a plane, ``normal`` pointing to
  the free side (walls, table tops).

Orientations ``rpy`` are roll, pitch, yaw in radians about the fixed x, y, z axes, the
URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (world from body).

Conventions as in :mod:`aubo_env.collision`: coordinate arrays have the coordinate axis
first, shape (3, ...), and any leading shape after it is kept.  ``point_distance(p)``
is the signed distance of the points p to the solid (negative inside: minus the depth);
``segment_distance(a, b)`` is its exact minimum over each segment a-b, i.e. the distance
of the segment to the solid when they are apart and minus the depth of the segment's
deepest point when it enters.  Both are 1-Lipschitz in the points (the signed distance
to a convex solid is), which the planner's continuous-time certificate relies on, and
neither samples along the segment.  A capsule of radius r around the segment is clear of
the solid by ``segment_distance - r`` whenever the segment itself stays outside (its
penetration depth is then ``r - segment_distance``); when the segment enters, the value
is an upper bound of the capsule's signed distance (a lower bound of the depth).

:func:`obstacle_from_dict` reads the scenario-file forms.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.spatial.transform import Rotation

from .files import read_numbers, read_orientation, unknown_keys

#: Bound (m) on the error of :meth:`Cylinder.segment_distance` (bisection tolerance).
CYLINDER_TOLERANCE = 1e-13
#: A squared distance (m^2) below which a segment is taken as touching a box and its
#: depth is computed: far above rounding noise, far below any clearance that matters.
_TOUCH2 = 1e-18
#: Segments per block in the box and cylinder distances (temporaries stay in cache).
_BLOCK = 8192


# -- validation helpers ---------------------------------------------------------------------
def _finite_vector(value, what: str, n: int = 3) -> tuple[float, ...]:
    array = np.asarray(value, dtype=float)
    if array.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be finite, got {array.tolist()}")
    return tuple(float(x) for x in array)


def _positive(value, what: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a positive number of metres, got {value!r}") from None
    if not np.isfinite(x) or x <= 0.0:
        raise ValueError(f"{what} must be a positive number of metres, got {value!r}")
    return x


def _rotation_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    matrix = Rotation.from_euler("xyz", rpy).as_matrix()  # extrinsic x, y, z: Rz Ry Rx
    matrix.setflags(write=False)
    return matrix


def _columns(a, b) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Segment endpoints broadcast together and flattened to (3, N), with the leading shape."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        a, b = np.broadcast_arrays(a, b)
    if a.ndim == 0 or a.shape[0] != 3:
        raise ValueError(f"segment endpoints must have shape (3, ...), got {a.shape}")
    return a.reshape(3, -1), b.reshape(3, -1), a.shape[1:]


def _points(p) -> tuple[np.ndarray, tuple[int, ...]]:
    p = np.asarray(p, dtype=float)
    if p.ndim == 0 or p.shape[0] != 3:
        raise ValueError(f"points must have shape (3, ...), got {p.shape}")
    return p.reshape(3, -1), p.shape[1:]


# -- shapes -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Sphere:
    """A spherical obstacle: ``center`` (3,) in metres, ``radius`` in metres (> 0)."""

    kind: ClassVar[str] = "sphere"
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

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of the smallest ball about the centre that holds the obstacle."""
        return self.radius

    def point_distance(self, p) -> np.ndarray:
        """Signed distance (m) of the points ``p`` (3, ...) to the ball, shape (...)."""
        p, shape = _points(p)
        g = p - np.array(self.center)[:, None]
        return (np.sqrt(np.einsum("ij,ij->j", g, g)) - self.radius).reshape(shape)

    def segment_distance(self, a, b) -> np.ndarray:
        """Exact minimum over each segment a-b ((3, ...) each) of the signed distance, (...)."""
        a, b, shape = _columns(a, b)
        c = np.array(self.center)[:, None]
        ab = b - a
        ac = c - a
        length2 = np.einsum("ij,ij->j", ab, ab)
        # t = clip(ac.ab / |ab|^2, 0, 1); a point segment (|ab| = 0) takes t = 0.
        t = np.einsum("ij,ij->j", ac, ab) / np.maximum(length2, np.finfo(float).tiny)
        np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)
        ac -= t * ab
        return (np.sqrt(np.einsum("ij,ij->j", ac, ac)) - self.radius).reshape(shape)


@dataclass(frozen=True)
class Box:
    """A box: ``center`` (3,) m, full edge lengths ``size`` (3,) m (> 0), orientation
    ``rpy`` (rad, URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``).

    :meth:`segment_distance` is closed-form.  In the box frame a segment is
    ``p(t) = p0 + t d``, t in [0, 1], and with ``phi_i(x) = x - clip(x, -h_i, h_i)``
    (h the half sizes):

    * outside, the squared distance ``f(t) = sum_i phi_i(p_i(t))^2`` is convex and C1,
      its derivative ``f'(t) = 2 sum_i d_i phi_i(p_i(t))`` continuous, nondecreasing and
      linear between the breakpoints ``t = (+-h_i - p0_i) / d_i`` (at most 6 in (0, 1)).
      With ``t_lo`` the largest breakpoint in [0, 1] where ``f' <= 0`` (or 0) and
      ``t_hi`` the smallest where ``f' >= 0`` (or 1), no breakpoint lies between them, so
      f' is linear there and its zero (the minimiser), clipped to [t_lo, t_hi], is the
      linear interpolation of f' at both; no sorting is needed.
    * inside (the minimum of f is 0), the depth ``g(t) = min_i (h_i - |p_i(t)|)`` is
      concave and piecewise linear, the minimum of six lines ``h_i +- p_i(t)``: its
      maximum is where one of the three nondecreasing lines crosses one of the three
      nonincreasing ones, clipped to [0, 1] (:func:`_box_depth` has the argument): 9
      candidates, each evaluated; the result is minus the largest.  Only the touching segments pay
      for this branch.
    """

    kind: ClassVar[str] = "box"
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _finite_vector(self.center, "box center"))
        size = np.asarray(self.size, dtype=float)
        if size.shape != (3,):
            raise ValueError(f"box size must have shape (3,), got {size.shape}")
        if not np.all(np.isfinite(size)) or np.any(size <= 0.0):
            raise ValueError(f"box size must be three positive numbers of metres, got {size.tolist()}")
        object.__setattr__(self, "size", tuple(float(s) for s in size))
        object.__setattr__(self, "rpy", _finite_vector(self.rpy, "box rpy (rad)"))
        object.__setattr__(self, "_rotation", _rotation_matrix(self.rpy))

    @property
    def rotation(self) -> np.ndarray:
        """World-from-box rotation matrix (3, 3), read-only."""
        return self._rotation

    @property
    def half_size(self) -> np.ndarray:
        """Half edge lengths (3,) m along the box's own x, y, z."""
        return 0.5 * np.array(self.size)

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of the smallest ball about the centre that holds the box."""
        return 0.5 * float(np.linalg.norm(self.size))

    def to_dict(self) -> dict:
        return {"type": "box", "center": list(self.center), "size": list(self.size), "rpy": list(self.rpy)}

    def point_distance(self, p) -> np.ndarray:
        """Signed distance (m) of the points ``p`` (3, ...) to the box, shape (...)."""
        p, shape = _points(p)
        q = np.abs(self._rotation.T @ (p - np.array(self.center)[:, None]))
        q -= self.half_size[:, None]
        qp = np.maximum(q, 0.0)
        outside = np.sqrt(np.einsum("ij,ij->j", qp, qp))
        return (outside + np.minimum(q.max(axis=0), 0.0)).reshape(shape)

    def segment_distance(self, a, b) -> np.ndarray:
        """Exact minimum over each segment a-b ((3, ...) each) of the signed distance, (...)."""
        p0, d, shape = self.segments_in_frame(a, b)
        return _box_segment(p0, d, self.half_size).reshape(shape)

    def segments_in_frame(self, a, b) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
        """Segments a-b ((3, ...) each, world) in the box's frame as ``p0 + t d``: p0 and d
        (3, N), and the leading shape (...)."""
        a, b, shape = _columns(a, b)
        r = self._rotation
        rel, d = a - np.array(self.center)[:, None], b - a
        # R^T v by einsum, as distances._in_box_frames turns segments into many boxes' frames:
        # the same products and sums bit for bit (a matrix product may round otherwise), so
        # the arm's culled and exact checks agree bit for bit.
        return np.einsum("ki,kn->in", r, rel), np.einsum("ki,kn->in", r, d), shape


def clamp(x, low, high) -> np.ndarray:
    """``np.clip(x, low, high)`` for ``low <= high``, bit for bit: np.clip's Python dispatch
    costs a few microseconds a call, most of the work on the hot path's small arrays."""
    return np.minimum(np.maximum(x, low), high)


def _box_segment(p0: np.ndarray, d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Minimum signed distance of segments p0 + t d, t in [0, 1] ((3, N) each, box frame) to
    the box of half sizes h (3,) centred at the origin, or each to a box of its own (h
    (3, N)); see :class:`Box`.  Done in blocks of :data:`_BLOCK` segments, whose (6, block)
    temporaries stay in cache."""
    n = p0.shape[1]
    h = np.asarray(h, dtype=float)
    if h.ndim == 1:
        h = h[:, None]
    if n > _BLOCK:
        out = np.empty(n)
        for k in range(0, n, _BLOCK):
            block = slice(k, k + _BLOCK)
            out[block] = _box_segment(p0[:, block], d[:, block], h if h.shape[1] == 1 else h[:, block])
        return out
    t = np.empty((6, n))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = 1.0 / d  # +-inf on a face-parallel axis: its breakpoints go to the ends or NaN
        for i in range(3):
            np.multiply(h[i] - p0[i], inv[i], out=t[2 * i])
            np.multiply(-h[i] - p0[i], inv[i], out=t[2 * i + 1])
    np.fmax(t, 0.0, out=t)  # NaN (0/0) -> 0
    np.fmin(t, 1.0, out=t)
    # f'(t) / 2 at every breakpoint.
    slope = np.zeros((6, n))
    x = np.empty((6, n))
    clipped = np.empty((6, n))
    for i in range(3):
        np.multiply(t, d[i], out=x)
        x += p0[i]
        np.minimum(np.maximum(x, -h[i], out=clipped), h[i], out=clipped)
        x -= clipped
        x *= d[i]
        slope += x
    # t_lo: the largest breakpoint with f' <= 0, else the end 0; t_hi: the smallest with
    # f' >= 0, else the end 1 (by arithmetic on the masks: np.where is slow on irregular
    # ones).  f' is then recomputed at t_lo and t_hi, so the ends need no candidate rows:
    # with f'(0) > 0 the zero below is clipped to 0, with f'(1) < 0 to 1.
    np.subtract(t, slope > 0.0, out=x)
    t_lo = np.maximum(x.max(axis=0), 0.0)
    np.add(t, slope < 0.0, out=x)
    t_hi = np.minimum(x.min(axis=0), 1.0)
    s_lo = _box_slope(p0, d, h, t_lo)
    s_hi = _box_slope(p0, d, h, t_hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = -s_lo / (s_hi - s_lo)  # f' is linear on [t_lo, t_hi]: its zero; NaN if f' = 0
    np.fmax(w, 0.0, out=w)
    np.fmin(w, 1.0, out=w)
    ts = t_lo + (t_hi - t_lo) * w
    f = np.zeros(n)
    for i in range(3):
        xi = p0[i] + ts * d[i]
        xi -= clamp(xi, -h[i], h[i])
        xi *= xi
        f += xi
    out = np.sqrt(f)
    touching = np.flatnonzero(f <= _TOUCH2)
    if touching.size:
        depth = _box_depth(p0[:, touching], d[:, touching], h if h.shape[1] == 1 else h[:, touching])
        out[touching] = np.where(depth > 0.0, -depth, out[touching])
    return out


def _box_slope(p0: np.ndarray, d: np.ndarray, h: np.ndarray, t: np.ndarray) -> np.ndarray:
    """f'(t) / 2 = sum_i d_i phi_i(p0_i + t d_i), (N,); see :class:`Box`."""
    s = np.zeros_like(t)
    for i in range(3):
        x = p0[i] + t * d[i]
        x -= clamp(x, -h[i], h[i])
        x *= d[i]
        s += x
    return s


def _box_depth(p0: np.ndarray, d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """max over t in [0, 1] of g(t) = min_i (h_i - |p0_i + t d_i|), (N,); see :class:`Box`.

    With s_i = sign(d_i), g is the minimum of three nondecreasing lines
    ``h_i + s_i p_i(t)`` and three nonincreasing ones ``h_i - s_i p_i(t)``; an axis's two
    lines have the slopes +-|d_i|.  Let [s1, s2] be where g reaches its maximum M.  If
    s1 > 0, g rises into s1 along an increasing line k (|d_k| > 0) equal to M there.
    Either a decreasing line is also M at s1, and s1 is their crossing; or g can stay at
    M right of s1 (it cannot rise above M, nor fall while every decreasing line is above
    M) only along a flat nondecreasing line i = M, and then the crossing of line i with a
    decreasing line of positive slope is s2 or, clipped, 1 when s2 = 1 (the decreasing
    line of axis k stays at least M up to 1).  If s1 = 0, the mirror argument gives s2 or,
    clipped, 0; if g is constant, any point will do.  So the 9 crossings of an increasing
    line with a decreasing one, clipped to [0, 1], hold a maximiser: the ends need no
    candidates of their own."""
    m = p0.shape[1]
    e = np.abs(d)
    sp = p0 * np.copysign(1.0, d)  # s_i p0_i
    u = h + sp  # increasing lines u_i + e_i t (h: (3, 1) or (3, m))
    v = h - sp  # decreasing lines v_i - e_i t
    t = np.empty((9, m))
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(3):
            for j in range(3):
                np.divide(v[j] - u[i], e[i] + e[j], out=t[3 * i + j])
    np.fmax(t, 0.0, out=t)  # NaN (two flat lines) -> 0
    np.fmin(t, 1.0, out=t)
    g = np.full((9, m), np.inf)
    x = np.empty((9, m))
    for i in range(3):
        np.multiply(t, d[i], out=x)
        x += p0[i]
        np.abs(x, out=x)
        np.subtract(h[i], x, out=x)
        np.minimum(g, x, out=g)
    return g.max(axis=0)


@dataclass(frozen=True)
class Cylinder:
    """A solid cylinder: ``center`` (3,) m, ``radius`` R and full ``length`` L (m, > 0),
    axis along its local z, orientation ``rpy`` (rad, URDF convention).

    Point signed distance, with rho the distance to the axis and z along it:
    ``sqrt(max(rho - R, 0)^2 + max(|z| - L/2, 0)^2)`` outside, ``-min(R - rho, L/2 - |z|)``
    inside.

    :meth:`segment_distance`: the minimum of ``g(t) = sd(p(t))`` over t in [0, 1] by
    bisection on the sign of a subgradient.  g is convex (sd is, for a convex solid), so
    a subgradient s at the midpoint m tells which half holds a minimiser: ``g(t) >= g(m)
    + s (t - m)``, so none beyond m if s > 0, none before it if s < 0, and m is one if
    s = 0.  The subgradient used is the chain rule of sd's gradient outside (sd is
    differentiable there but where rho = 0 and the rho term vanishes) and, inside, of the
    active term of ``max(rho - R, |z| - L/2)``, which lies below sd everywhere and equals
    it inside, so its subgradients are sd's (rho's subgradient 0 on the axis, |z|'s 0 at
    z = 0).  After n halvings the bracket, of width 2^-n, holds a minimiser t*, and since
    sd is 1-Lipschitz, g at the bracket's midpoint exceeds g(t*) by at most
    ``|d| 2^-(n+1)`` (|d| the segment length); n is the smallest count making this at most
    :data:`CYLINDER_TOLERANCE` (1e-13 m) for the longest segment of the call (43
    iterations for 1 m).  Rounding of the sign near a smooth minimum costs only
    second-order amounts; at a kinked one the sign is not in doubt.
    """

    kind: ClassVar[str] = "cylinder"
    center: tuple[float, float, float]
    radius: float
    length: float
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _finite_vector(self.center, "cylinder center"))
        object.__setattr__(self, "radius", _positive(self.radius, "cylinder radius"))
        object.__setattr__(self, "length", _positive(self.length, "cylinder length"))
        object.__setattr__(self, "rpy", _finite_vector(self.rpy, "cylinder rpy (rad)"))
        object.__setattr__(self, "_rotation", _rotation_matrix(self.rpy))

    @property
    def rotation(self) -> np.ndarray:
        """World-from-cylinder rotation matrix (3, 3), read-only; the axis is its third column."""
        return self._rotation

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of the smallest ball about the centre that holds the cylinder."""
        return float(np.hypot(self.radius, 0.5 * self.length))

    def to_dict(self) -> dict:
        return {"type": "cylinder", "center": list(self.center), "radius": self.radius,
                "length": self.length, "rpy": list(self.rpy)}

    def point_distance(self, p) -> np.ndarray:
        """Signed distance (m) of the points ``p`` (3, ...) to the cylinder, shape (...)."""
        p, shape = _points(p)
        q = self._rotation.T @ (p - np.array(self.center)[:, None])
        u = np.hypot(q[0], q[1]) - self.radius
        v = np.abs(q[2]) - 0.5 * self.length
        outside = np.hypot(np.maximum(u, 0.0), np.maximum(v, 0.0))
        return (outside + np.minimum(np.maximum(u, v), 0.0)).reshape(shape)

    def segment_distance(self, a, b) -> np.ndarray:
        """Minimum over each segment a-b ((3, ...) each) of the signed distance, (...),
        within :data:`CYLINDER_TOLERANCE` above the exact one (see the class docstring)."""
        a, b, shape = _columns(a, b)
        rt = self._rotation.T
        p0 = rt @ (a - np.array(self.center)[:, None])
        d = rt @ (b - a)
        longest = float(np.sqrt(np.einsum("ij,ij->j", d, d).max(initial=0.0)))
        steps = max(0, math.ceil(math.log2(longest / CYLINDER_TOLERANCE)) - 1) if longest > 0.0 else 0
        out = np.empty(p0.shape[1])
        for k in range(0, p0.shape[1], _BLOCK):
            block = slice(k, k + _BLOCK)
            out[block] = _cylinder_segment(p0[:, block], d[:, block], self.radius, 0.5 * self.length, steps)
        return out.reshape(shape)


def _cylinder_segment(p0: np.ndarray, d: np.ndarray, radius: float, half: float, steps: int) -> np.ndarray:
    """Minimum signed distance of segments p0 + t d ((3, N), cylinder frame) to the cylinder
    of radius R and half length ``half`` about the z axis, by ``steps`` bisections on the
    sign of a subgradient (see :class:`Cylinder`).  The bracket after k steps is
    [t - 2^-(k+1), t + 2^-(k+1)] around the current t, which moves by 2^-(k+2) against the
    subgradient's sign (not at all where it is 0: t is then a minimiser)."""
    # rho(t)^2 = (A t + B) t + C, its derivative 2 A t + B; z(t) = z0 + t dz.
    a2 = d[0] * d[0] + d[1] * d[1]
    a4 = 2.0 * a2
    b1 = 2.0 * (p0[0] * d[0] + p0[1] * d[1])
    c0 = p0[0] * p0[0] + p0[1] * p0[1]
    z0, dz = p0[2], d[2]
    t = np.full(z0.shape, 0.5)
    for k in range(steps):
        rho = a2 * t
        rho += b1
        rho *= t
        rho += c0
        np.maximum(rho, 0.0, out=rho)
        np.sqrt(rho, out=rho)
        z = dz * t
        z += z0
        dzs = np.sign(z)
        dzs *= dz  # d|z|/dt (0 at z = 0: a subgradient of |z|)
        drho2 = a4 * t
        drho2 += b1  # 2 rho drho/dt
        u = rho - radius
        v = np.abs(z, out=z)
        v -= half
        # A subgradient, up to a positive factor 2 max(rho, R): outside (u+ drho/dt + v+
        # d|z|/dt) / sd, where u+ > 0 implies rho > R > 0; inside the active term of
        # max(u, v), written with the masks (np.where is slow on irregular ones).
        inside = (u <= 0.0) & (v <= 0.0)
        rho_active = inside & (u >= v)
        z_active = inside & (u < v)
        np.maximum(rho, radius, out=rho)
        rho *= 2.0
        np.maximum(v, 0.0, out=v)
        v *= rho
        v += z_active
        v *= dzs
        np.maximum(u, 0.0, out=u)
        u += rho_active
        u *= drho2
        slope = np.add(u, v, out=u)
        np.sign(slope, out=slope)
        slope *= 0.5 ** (k + 2)
        t -= slope
    u = np.sqrt(np.maximum((a2 * t + b1) * t + c0, 0.0)) - radius
    v = np.abs(z0 + t * dz) - half
    return np.hypot(np.maximum(u, 0.0), np.maximum(v, 0.0)) + np.minimum(np.maximum(u, v), 0.0)


@dataclass(frozen=True)
class HalfSpace:
    """The solid half-space behind the plane through ``point`` (3,) m with unit ``normal``
    (normalised on construction) pointing to the free side."""

    kind: ClassVar[str] = "plane"
    point: tuple[float, float, float]
    normal: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _finite_vector(self.point, "plane point"))
        normal = np.array(_finite_vector(self.normal, "plane normal"))
        norm = float(np.linalg.norm(normal))
        if norm == 0.0 or not np.isfinite(norm):
            raise ValueError(f"plane normal must be a nonzero vector, got {normal.tolist()}")
        object.__setattr__(self, "normal", tuple(float(x) for x in normal / norm))

    def to_dict(self) -> dict:
        return {"type": "plane", "point": list(self.point), "normal": list(self.normal)}

    @property
    def in_plane_axis(self) -> np.ndarray:
        """A unit vector (3,) in the plane, fixed by the normal alone: the plane's own x axis."""
        normal = np.asarray(self.normal)
        helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        axis = np.cross(helper, normal)
        return axis / np.linalg.norm(axis)

    def point_distance(self, p) -> np.ndarray:
        """Signed distance (m) of the points ``p`` (3, ...) to the half-space, shape (...)."""
        p, shape = _points(p)
        n = np.array(self.normal)
        return (n @ p - float(n @ np.array(self.point))).reshape(shape)

    def segment_distance(self, a, b) -> np.ndarray:
        """The smaller of the endpoints' signed distances (exact: it is linear along), (...)."""
        a, b, shape = _columns(a, b)
        n = np.array(self.normal)
        offset = float(n @ np.array(self.point))
        return (np.minimum(n @ a, n @ b) - offset).reshape(shape)


Obstacle = Sphere | Box | Cylinder | HalfSpace
OBSTACLE_CLASSES: dict[str, type] = {cls.kind: cls for cls in (Sphere, Box, Cylinder, HalfSpace)}


# -- scenario-file forms -----------------------------------------------------------------
#: The keys of each obstacle type in a scenario file ("type" may be left out: a sphere).
OBSTACLE_KEYS: dict[str, tuple[str, ...]] = {
    "sphere": ("type", "center", "radius"),
    "box": ("type", "center", "size", "rpy_deg", "rpy"),
    "cylinder": ("type", "center", "radius", "length", "rpy_deg", "rpy"),
    "plane": ("type", "point", "normal"),
}
_OPTIONAL = ("type", "rpy_deg", "rpy")


def obstacle_from_dict(data: dict, where: str = "obstacle") -> Obstacle:
    """An obstacle from its scenario-file mapping.  ``type`` is one of ``sphere`` (the
    default), ``box``, ``cylinder``, ``plane``; the keys are exactly those of
    :data:`OBSTACLE_KEYS`: sphere {center, radius}; box {center, size, rpy_deg | rpy};
    cylinder {center, radius, length, rpy_deg | rpy}; plane {point, normal}.  Lengths in
    metres, ``rpy`` in radians, ``rpy_deg`` in degrees (optional, default 0; not both;
    read and checked for the wrong unit by :func:`~aubo_env.files.read_orientation`).
    Every problem is a ValueError starting with ``where`` (e.g. ``"obstacles[2]"``).
    An obstacle object is returned as it is."""
    if isinstance(data, tuple(OBSTACLE_CLASSES.values())):
        return data
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a mapping such as {{center: [x, y, z], radius: r}}, got {data!r}")
    kind = data.get("type", "sphere")
    if not isinstance(kind, str) or kind not in OBSTACLE_KEYS:
        close = difflib.get_close_matches(str(kind), list(OBSTACLE_KEYS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"{where}.type must be one of {', '.join(OBSTACLE_KEYS)}, got {kind!r}{hint}")
    known = OBSTACLE_KEYS[kind]
    hints = unknown_keys(data, known)
    if hints:
        raise ValueError(f"{where}: unknown keys for a {kind}: {', '.join(hints)}; "
                         f"the known keys are {', '.join(known)}")
    missing = [k for k in known if k not in _OPTIONAL and k not in data]
    if missing:
        raise ValueError(f"{where}: a {kind} needs {' and '.join(missing)}, got {data!r}")

    def vector(key):
        return tuple(read_numbers(data[key], f"{where}.{key}", 3))

    def scalar(key):
        return float(read_numbers(data[key], f"{where}.{key}", None))

    def rpy():
        return read_orientation(data, where, ("rpy_deg", "rpy")).rpy

    try:
        if kind == "sphere":
            return Sphere(vector("center"), scalar("radius"))
        if kind == "box":
            return Box(vector("center"), vector("size"), rpy())
        if kind == "cylinder":
            return Cylinder(vector("center"), scalar("radius"), scalar("length"), rpy())
        return HalfSpace(vector("point"), vector("normal"))
    except ValueError as error:
        message = str(error)
        if message.startswith(where):
            raise
        raise ValueError(f"{where}: {message}") from None
