"""Batched distances between moving primitives and fixed ones (m), numpy over a batch axis.

Points and segments (`point_segment_distance`, `segment_segment_distance`), balls
against capsules with a cheap midpoint bound first (`ball_clearances`), and boxes that
move with the arm (a tool's) against segments, balls, boxes and cylinders
(`box_segments`, `box_point`, `box_solid`, `separating_gap`), and many
pairs of boxes at once, a pair a column (`separating_gaps`, `box_box_distances`,
`box_cylinder_distances`).  Arrays
carry their 3 coordinates on the first axis.  `aubo_env.check.collision` decides what is
measured against what; this module only measures.
"""

from __future__ import annotations

import numpy as np

from aubo_env.geometry.box import Box, box_segment, clamp
from aubo_env.geometry.cylinder import Cylinder

__all__ = ["ball_clearances", "box_box_distances", "box_cylinder_distances", "box_point", "box_segments",
           "box_solid", "dot", "point_segment_distance", "segment_segment_distance", "separating_gap",
           "separating_gaps"]


def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Dot products along the first axis (3, ...): written out, three times faster than einsum.
    The three products in one call, then ``(p0 + p1) + p2``: the sums of the written-out form,
    in its order (bit for bit), in three calls instead of five."""
    p = u * v
    s = p[0] + p[1]
    s += p[2]
    return s


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, length=None) -> np.ndarray:
    """Distance from points ``p`` to segments ``a``-``b``; arrays (3, ...) that broadcast.
    ``length`` (the segments' lengths, m) is computed when not given; a segment of length
    0 is its point."""
    ab = b - a
    ap = p - a
    length2 = dot(ab, ab) if length is None else np.square(length)
    t = clamp(dot(ap, ab) / np.maximum(length2, 1e-300), 0.0, 1.0)
    gap = ap - t * ab
    return np.sqrt(dot(gap, gap))


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray,
                             len1=None, len2=None) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2, arrays (3, ...); Ericson, RTCD 5.1.9.
    Lengths are computed when not given; a segment of length 0 is its point."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = dot(d1, d1) if len1 is None else np.square(len1)
    e = dot(d2, d2) if len2 is None else np.square(len2)
    a, e = np.maximum(a, 1e-300), np.maximum(e, 1e-300)
    b, c, f = dot(d1, d2), dot(d1, r), dot(d2, r)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12 * a * e, clamp((b * f - c * e) / denom, 0.0, 1.0), 0.0)
    t = (b * s + f) / e
    low, high = t < 0.0, t > 1.0
    s = np.where(low, clamp(-c / a, 0.0, 1.0), np.where(high, clamp((b - c) / a, 0.0, 1.0), s))
    t = clamp(t, 0.0, 1.0)
    gap = r + d1 * s - d2 * t
    return np.sqrt(dot(gap, gap))


def ball_clearances(centers, ball_r, a, b, radii, lengths, cull, exact: bool = True) -> np.ndarray:
    """Clearance (O, m') of each ball (centres (3, O, 1, 1), radii (O, 1, 1)) to the nearest
    of the capsules a-b (3, C, m'), radii (C,), lengths (C,).  A segment lies within half
    its length of its midpoint, so ``|c - mid| - length / 2`` is a lower bound of the point's
    distance to it (a third of the work): with ``cull``, where that bound is at or above it,
    it is the value; below it, the exact distance (``exact``) or the bound again."""
    reach = ball_r + radii[None, :, None]  # (O, C, 1)
    if cull is None:
        d = point_segment_distance(centers, a[:, None], b[:, None], lengths[None, :, None])
        return (d - reach).min(axis=1)
    mid = 0.5 * (a + b)
    gap = centers - mid[:, None]
    bound = np.sqrt(dot(gap, gap)) - (0.5 * lengths)[None, :, None] - reach  # (O, C, m')
    if exact:
        near = bound < cull
        if near.any():
            o, c, m = np.nonzero(near)
            d = point_segment_distance(centers[:, o, 0, 0], a[:, c, m], b[:, c, m], lengths[c])
            bound[o, c, m] = d - reach[o, c, 0]
    return bound.min(axis=1)


# -- boxes that move ----------------------------------------------------------------------------
_CORNER_SIGNS = np.array(np.meshgrid([-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0], indexing="ij")).reshape(3, -1).T
#: The 12 edges of a box as pairs of corner indices (corners differing in one sign).
_EDGES = tuple((i, j) for i in range(8) for j in range(i + 1, 8)
               if np.count_nonzero(_CORNER_SIGNS[i] != _CORNER_SIGNS[j]) == 1)


def box_point(local: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance of points ``local`` (3, ...) in a box's frame to the box of ``half`` sizes."""
    q = np.abs(local) - half.reshape((3,) + (1,) * (local.ndim - 1))
    outside = np.sqrt(np.square(np.maximum(q, 0.0)).sum(axis=0))
    return outside + np.minimum(q.max(axis=0), 0.0)


#: (i + 1) % 3 and (i + 2) % 3 for i = 0, 1, 2: the other two axes, in turn.
_NEXT, _AFTER_NEXT = np.array([1, 2, 0]), np.array([2, 0, 1])


def separating_gap(center, rotation, half, box) -> np.ndarray:
    """A lower bound (m') of the distance between moving boxes (centre (3, m'), rotation
    (3, 3, m'), half sizes (3,)) and a fixed box ``box`` (centre, rotation, half sizes): the
    largest gap between their projections onto the 15 axes of the separating-axis test
    (each box's 3 face normals and the 9 cross products of their edges).  Projections onto
    a unit axis are never farther apart than the sets themselves; negative where every
    axis overlaps (the boxes then touch)."""
    b_center, b_rotation, b_half = box
    d = b_center[:, None] - center  # (3, m)
    # r[i, j] = A_i . B_j, the cosines between the axes of the moving box and the fixed one.
    r = np.einsum("kim,kj->ijm", rotation, b_rotation)
    ar = np.abs(r)
    ta = np.einsum("kim,km->im", rotation, d)  # d along A's axes
    tb = b_rotation.T @ d  # d along B's axes
    gap = (np.abs(ta) - half[:, None] - np.einsum("ijm,j->im", ar, b_half)).max(axis=0)
    gap = np.maximum(gap, (np.abs(tb) - b_half[:, None] - np.einsum("ijm,i->jm", ar, half)).max(axis=0))
    # Along A_i x B_j (of length sin of their angle; skipped where they are parallel), all
    # nine at once on (3, 3, m') arrays: row i, column j.
    one, two = _NEXT, _AFTER_NEXT
    along = np.abs(ta[two][:, None] * r[one] - ta[one][:, None] * r[two])
    reach = ((half[one, None, None] * ar[two] + half[two, None, None] * ar[one])
             + (b_half[one][None, :, None] * ar[:, two] + b_half[two][None, :, None] * ar[:, one]))
    length = np.sqrt(np.maximum(1.0 - r * r, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = np.where(length > 1e-6, (along - reach) / length, -np.inf)
    return np.maximum(gap, cross.max(axis=(0, 1)))


def box_segments(center, rotation, half, a, b) -> np.ndarray:
    """Signed distance (C, m') of segments a-b (3, C, m', world) to moving boxes (centre
    (3, m'), rotation (3, 3, m'), half sizes (3,), or an array that broadcasts to a's
    shape: a box of its own at each pose)."""
    p0, dl = _in_box_frames(center, rotation, a, b)
    half = np.asarray(half)
    if half.ndim > 1:
        half = np.broadcast_to(half, a.shape).reshape(3, -1)
    return box_segment(p0, dl, half).reshape(a.shape[1:])


def _in_box_frames(center, rotation, a, b) -> tuple[np.ndarray, np.ndarray]:
    """Segments a-b (3, C, m', world) in the frames of moving boxes (centre (3, m'),
    rotation (3, 3, m')) as ``p0 + t d``: p0 and d (3, C * m')."""
    rel, d = a - center[:, None], b - a
    p0 = np.einsum("kim,kcm->icm", rotation, rel)  # R^T v
    dl = np.einsum("kim,kcm->icm", rotation, d)
    return p0.reshape(3, -1), dl.reshape(3, -1)


def box_corners(center, rotation, half) -> np.ndarray:
    """World corners (3, 8, m') of moving boxes."""
    return center[:, None] + np.einsum("ijm,cj->icm", rotation, _CORNER_SIGNS * half)


#: Up to this many edges of each box, `box_solid` measures both boxes' edges in one
#: call (a call's fixed cost dominates there); above it, in two (each fits the cache).
MERGED_EDGES = 1024


def box_solid(center, rotation, half, shape) -> np.ndarray:
    """Clearance (m') of moving boxes to a fixed box or cylinder ``shape``: the smallest
    signed distance of either's edges to the other (exact for two boxes: their closest
    points lie on an edge of one); for a cylinder the larger of two lower bounds, the boxes
    against its axis capsule and against its square prism."""
    if isinstance(shape, Cylinder):
        axis = 0.5 * shape.length * shape.rotation[:, 2]
        ends = (np.asarray(shape.center) - axis, np.asarray(shape.center) + axis)
        a, b = (np.broadcast_to(e[:, None, None], (3, 1) + center.shape[1:]) for e in ends)
        to_axis = box_segments(center, rotation, half, a, b)[0] - shape.radius
        prism = Box(shape.center, (2 * shape.radius, 2 * shape.radius, shape.length), shape.rpy)
        return np.maximum(to_axis, box_solid(center, rotation, half, prism))
    corners = box_corners(center, rotation, half)
    i, j = (np.array(e) for e in zip(*_EDGES, strict=True))
    mine_p0, mine_d, _ = shape.segments_in_frame(corners[:, i], corners[:, j])  # in the fixed box's frame
    theirs_corners = np.asarray(shape.center)[:, None] + shape.rotation @ (_CORNER_SIGNS * shape.half_size).T
    ta = np.broadcast_to(theirs_corners[:, i][:, :, None], (3, len(i)) + center.shape[1:])
    tb = np.broadcast_to(theirs_corners[:, j][:, :, None], (3, len(j)) + center.shape[1:])
    theirs_p0, theirs_d = _in_box_frames(center, rotation, ta, tb)  # in the moving boxes' frames
    n = mine_p0.shape[1]
    if n > MERGED_EDGES:
        mine, theirs = box_segment(mine_p0, mine_d, shape.half_size), box_segment(theirs_p0, theirs_d, half)
    else:  # both sets of edges in one call, each against its own box: half the fixed cost
        sizes = np.concatenate([np.broadcast_to(shape.half_size[:, None], (3, n)),
                                np.broadcast_to(half[:, None], (3, n))], axis=1)
        both = box_segment(np.concatenate([mine_p0, theirs_p0], axis=1),
                            np.concatenate([mine_d, theirs_d], axis=1), sizes)
        mine, theirs = both[:n], both[n:]
    edges = (len(i),) + center.shape[1:]
    return np.minimum(mine.reshape(edges).min(axis=0), theirs.reshape(edges).min(axis=0))


# -- many pairs of boxes at once -------------------------------------------------------------
# The same measures for a batch of (moving box, fixed box) pairs, each column a pair of its
# own (centres (3, n), rotations (3, 3, n), half sizes (3, n)): the tool's boxes against
# every box and cylinder of a cell in one call each, where a call a pair cost more in numpy's
# fixed overhead (a few poses each) than in arithmetic.

def _rotate(rotation, v) -> np.ndarray:
    """R v for rotations (3, 3, n) and vectors (3, ..., n)."""
    extra = (slice(None),) + (None,) * (v.ndim - 2) + (slice(None),)
    return sum(rotation[:, j][extra] * v[j] for j in range(3))


def separating_gaps(center, rotation, half, b_center, b_rotation, b_half) -> np.ndarray:
    """`separating_gap` of n pairs of boxes, each column a moving box (centre, rotation,
    half sizes) and a fixed one of its own: a lower bound (n,) of their distance."""
    d = b_center - center
    r = np.einsum("kim,kjm->ijm", rotation, b_rotation)  # r[i, j] = A_i . B_j
    ar = np.abs(r)
    ta = np.einsum("kim,km->im", rotation, d)  # d along A's axes (3, n)
    tb = np.einsum("kjm,km->jm", b_rotation, d)
    gap = (np.abs(ta) - half - np.einsum("ijm,jm->im", ar, b_half)).max(axis=0)
    gap = np.maximum(gap, (np.abs(tb) - b_half - np.einsum("ijm,im->jm", ar, half)).max(axis=0))
    one, two = _NEXT, _AFTER_NEXT
    along = np.abs(ta[two][:, None] * r[one] - ta[one][:, None] * r[two])
    reach = ((half[one][:, None] * ar[two] + half[two][:, None] * ar[one])
             + (b_half[one][None] * ar[:, two] + b_half[two][None] * ar[:, one]))
    length = np.sqrt(np.maximum(1.0 - r * r, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = np.where(length > 1e-6, (along - reach) / length, -np.inf)
    return np.maximum(gap, cross.max(axis=(0, 1)))


def box_box_distances(center, rotation, half, b_center, b_rotation, b_half) -> np.ndarray:
    """Signed distance (n,) of n pairs of boxes, each column a pair (as
    `separating_gaps`): the smallest signed distance of either's edges to the other
    (their closest points lie on an edge of one), all 24 edges of every pair in one call."""
    n = center.shape[1]
    i, j = (np.array(e) for e in zip(*_EDGES, strict=True))

    def corners(c, rot, h):  # (3, 8, n)
        return c[:, None] + _rotate(rot, _CORNER_SIGNS.T[:, :, None] * h[:, None])

    mine, theirs = corners(center, rotation, half), corners(b_center, b_rotation, b_half)
    mine_p0, mine_d = _in_box_frames(b_center, b_rotation, mine[:, i], mine[:, j])  # in the fixed frames
    theirs_p0, theirs_d = _in_box_frames(center, rotation, theirs[:, i], theirs[:, j])
    edges = len(i)
    sizes = np.concatenate([np.broadcast_to(b_half[:, None], (3, edges, n)).reshape(3, -1),
                            np.broadcast_to(half[:, None], (3, edges, n)).reshape(3, -1)], axis=1)
    both = box_segment(np.concatenate([mine_p0, theirs_p0], axis=1),
                        np.concatenate([mine_d, theirs_d], axis=1), sizes)
    return both.reshape(2 * edges, n).min(axis=0)


def box_cylinder_distances(center, rotation, half, prism, axis_a, axis_b, radius) -> np.ndarray:
    """Clearance (n,) of n moving boxes to cylinders of their own: the larger of two lower
    bounds, as `box_solid`: the box against the axis capsule (axis ends (3, n), radii
    (n,)) and against the square prism (``prism``: centres, rotations, half sizes)."""
    to_axis = box_segments(center, rotation, half[:, None], axis_a[:, None], axis_b[:, None])[0] - radius
    return np.maximum(to_axis, box_box_distances(center, rotation, half, *prism))
