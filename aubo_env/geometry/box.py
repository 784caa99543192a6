"""A box obstacle and the exact distance of segments to it (closed form, no sampling)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from aubo_env.geometry.primitives import BLOCK, TOUCH2, columns, finite_vector, points_of, rotation_matrix


@dataclass(frozen=True)
class Box:
    """A box: ``center`` (3,) m, full edge lengths ``size`` (3,) m (> 0), orientation
    ``rpy`` (rad, URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``).

    [`segment_distance`][aubo_env.geometry.box.Box.segment_distance] is closed-form.  In the box frame a
    segment is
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
      nonincreasing ones, clipped to [0, 1] (`_box_depth` has the argument): 9
      candidates, each evaluated; the result is minus the largest.  Only the touching segments pay
      for this branch.
    """

    kind: ClassVar[str] = "box"
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", finite_vector(self.center, "box center"))
        size = np.asarray(self.size, dtype=float)
        if size.shape != (3,):
            raise ValueError(f"box size must have shape (3,), got {size.shape}")
        if not np.all(np.isfinite(size)) or np.any(size <= 0.0):
            raise ValueError(f"box size must be three positive numbers of metres, got {size.tolist()}")
        object.__setattr__(self, "size", tuple(float(s) for s in size))
        object.__setattr__(self, "rpy", finite_vector(self.rpy, "box rpy (rad)"))
        object.__setattr__(self, "_rotation", rotation_matrix(self.rpy))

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
        p, shape = points_of(p)
        q = np.abs(self._rotation.T @ (p - np.array(self.center)[:, None]))
        q -= self.half_size[:, None]
        qp = np.maximum(q, 0.0)
        outside = np.sqrt(np.einsum("ij,ij->j", qp, qp))
        return (outside + np.minimum(q.max(axis=0), 0.0)).reshape(shape)

    def segment_distance(self, a, b) -> np.ndarray:
        """Exact minimum over each segment a-b ((3, ...) each) of the signed distance, (...)."""
        p0, d, shape = self.segments_in_frame(a, b)
        return box_segment(p0, d, self.half_size).reshape(shape)

    def segments_in_frame(self, a, b) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
        """Segments a-b ((3, ...) each, world) in the box's frame as ``p0 + t d``: p0 and d
        (3, N), and the leading shape (...)."""
        a, b, shape = columns(a, b)
        r = self._rotation
        rel, d = a - np.array(self.center)[:, None], b - a
        # R^T v by einsum, as distances._in_box_frames turns segments into many boxes' frames:
        # the same products and sums bit for bit (a matrix product may round otherwise), so
        # the arm's culled and exact checks agree bit for bit.
        return np.einsum("ki,kn->in", r, rel), np.einsum("ki,kn->in", r, d), shape


#: Up to this many segments, `box_segment` takes the three axes a numpy call together; its
#: (3, 6, N) float arrays then stay under 128 KiB, below glibc's threshold for giving
#: memory back to the system (larger ones cost page faults at each call).
AXES_TOGETHER = 768


def clamp(x, low, high) -> np.ndarray:
    """``np.clip(x, low, high)`` for ``low <= high``, bit for bit: np.clip's Python dispatch
    costs a few microseconds a call, most of the work on the hot path's small arrays."""
    return np.minimum(np.maximum(x, low), high)


def box_segment(p0: np.ndarray, d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Minimum signed distance of segments p0 + t d, t in [0, 1] ((3, N) each, box frame) to
    the box of half sizes h (3,) centred at the origin, or each to a box of its own (h
    (3, N)); see [`Box`][aubo_env.geometry.box.Box].  Done in blocks of `BLOCK` segments, whose
    temporaries stay in cache.

    The three axes go through each numpy call together, (3, ...) arrays: the same products
    and sums, in the same order, as an axis a call (sums begin at 0 and add axis 0, 1, 2),
    so the values are bit for bit those of the loop an axis a call (`_box_segment_by_axis`)
    at half the calls.  Up to `AXES_TOGETHER` segments: a polish's and a cell's batched calls
    are a few hundred, where the calls' fixed cost is most of the work; above it, the
    (3, 6, N) arrays cost more in memory traffic than the calls they save."""
    n = p0.shape[1]
    h = np.asarray(h, dtype=float)
    if h.ndim == 1:
        h = h[:, None]
    if n > BLOCK:
        out = np.empty(n)
        for k in range(0, n, BLOCK):
            block = slice(k, k + BLOCK)
            out[block] = box_segment(p0[:, block], d[:, block], h if h.shape[1] == 1 else h[:, block])
        return out
    if n > AXES_TOGETHER:
        return _box_segment_by_axis(p0, d, h)
    t = np.empty((3, 2, n))  # row (i, 0): the face +h_i, (i, 1): -h_i; as (6, n), row 2i and 2i + 1
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = 1.0 / d  # +-inf on a face-parallel axis: its breakpoints go to the ends or NaN
        np.multiply(h - p0, inv, out=t[:, 0])
        np.multiply(-h - p0, inv, out=t[:, 1])
    t = t.reshape(6, n)
    np.fmax(t, 0.0, out=t)  # NaN (0/0) -> 0
    np.fmin(t, 1.0, out=t)
    # f'(t) / 2 at every breakpoint: (3, 6, n), an axis a row, summed over the axes in turn.
    hh = h[:, None]
    x = t[None] * d[:, None]
    x += p0[:, None]
    x -= np.minimum(np.maximum(x, -hh), hh)
    x *= d[:, None]
    slope = _axis_sum(x)
    ts = _slope_zero(t, slope, x[0], lambda at: _box_slope(p0, d, h, at))
    xi = p0 + ts * d
    xi -= clamp(xi, -h, h)
    xi *= xi
    return _signed(_axis_sum(xi), p0, d, h)


def _slope_zero(t: np.ndarray, slope: np.ndarray, scratch: np.ndarray, slope_at) -> np.ndarray:
    """The segment parameter (N,) of the least squared distance, from the breakpoints ``t``
    (6, N) and f'/2 there (``slope``; ``scratch`` a (6, N) array to overwrite): t_lo, the
    largest breakpoint with f' <= 0, else the end 0; t_hi, the smallest with f' >= 0, else
    the end 1 (by arithmetic on the masks: np.where is slow on irregular ones); then the
    zero of f', linear between them, from ``slope_at(t)`` (f'/2 at (N,) parameters).  So
    the ends need no candidate rows: with f'(0) > 0 the zero is clipped to 0, with
    f'(1) < 0 to 1."""
    np.subtract(t, slope > 0.0, out=scratch)
    t_lo = np.maximum(scratch.max(axis=0), 0.0)
    np.add(t, slope < 0.0, out=scratch)
    t_hi = np.minimum(scratch.min(axis=0), 1.0)
    s_lo, s_hi = slope_at(t_lo), slope_at(t_hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = -s_lo / (s_hi - s_lo)  # NaN if f' = 0 throughout
    np.fmax(w, 0.0, out=w)
    np.fmin(w, 1.0, out=w)
    return t_lo + (t_hi - t_lo) * w


def _signed(f: np.ndarray, p0: np.ndarray, d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The distances (N,) of squared distances ``f`` (N,), minus the depth of a segment that
    enters the box (f = 0 there)."""
    out = np.sqrt(f)
    touching = np.flatnonzero(f <= TOUCH2)
    if touching.size:
        depth = _box_depth(p0[:, touching], d[:, touching], h if h.shape[1] == 1 else h[:, touching])
        out[touching] = np.where(depth > 0.0, -depth, out[touching])
    return out


def _box_segment_by_axis(p0: np.ndarray, d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """`box_segment` an axis a numpy call, on (6, N) arrays: for large batches (h (3, N)
    or (3, 1)), whose (3, 6, N) arrays would leave the cache."""
    n = p0.shape[1]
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
    ts = _slope_zero(t, slope, x, lambda at: _box_slope_by_axis(p0, d, h, at))
    f = np.zeros(n)
    for i in range(3):
        xi = p0[i] + ts * d[i]
        xi -= clamp(xi, -h[i], h[i])
        xi *= xi
        f += xi
    return _signed(f, p0, d, h)


def _box_slope_by_axis(p0: np.ndarray, d: np.ndarray, h: np.ndarray, t: np.ndarray) -> np.ndarray:
    """`_box_slope` an axis a numpy call (the large batches' form)."""
    s = np.zeros_like(t)
    for i in range(3):
        x = p0[i] + t * d[i]
        x -= clamp(x, -h[i], h[i])
        x *= d[i]
        s += x
    return s


def _axis_sum(x: np.ndarray) -> np.ndarray:
    """``0 + x[0] + x[1] + x[2]``, in that order (a reduction may pair them otherwise)."""
    s = np.zeros(x.shape[1:])
    s += x[0]
    s += x[1]
    s += x[2]
    return s


def _box_slope(p0: np.ndarray, d: np.ndarray, h: np.ndarray, t: np.ndarray) -> np.ndarray:
    """f'(t) / 2 = sum_i d_i phi_i(p0_i + t d_i), (N,); see [`Box`][aubo_env.geometry.box.Box]."""
    x = p0 + t * d
    x -= clamp(x, -h, h)
    x *= d
    return _axis_sum(x)


def _box_depth(p0: np.ndarray, d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """max over t in [0, 1] of g(t) = min_i (h_i - |p0_i + t d_i|), (N,); see
    [`Box`][aubo_env.geometry.box.Box].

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
    with np.errstate(divide="ignore", invalid="ignore"):
        # Row 3i + j: increasing line i against decreasing line j.
        t = ((v[None] - u[:, None]) / (e[:, None] + e[None])).reshape(9, m)
    np.fmax(t, 0.0, out=t)  # NaN (two flat lines) -> 0
    np.fmin(t, 1.0, out=t)
    x = t[None] * d[:, None]  # (3, 9, m): an axis a row
    x += p0[:, None]
    np.abs(x, out=x)
    np.subtract(h[:, None], x, out=x)
    return np.minimum(np.minimum(x[0], x[1]), x[2]).max(axis=0)
