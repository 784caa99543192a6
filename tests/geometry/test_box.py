"""box_segment's two forms: the three axes a numpy call together (small batches) and an
axis a call (large ones) give the same distances bit for bit, and both the true distance."""

from __future__ import annotations

import numpy as np
import pytest

from aubo_env.geometry import box
from aubo_env.geometry.box import AXES_TOGETHER, _box_segment_by_axis, box_segment


def _segments(rng, n: int):
    """Segments (p0, d) in a box's frame, with the awkward cases mixed in: axes parallel to
    a face (d_i = 0), zero-length segments, and segments through or inside the box."""
    p0 = rng.normal(size=(3, n)) * rng.choice([0.05, 0.3, 1.0], size=n)
    d = rng.normal(size=(3, n)) * rng.choice([0.01, 0.3, 1.0], size=n)
    d[rng.random((3, n)) < 0.15] = 0.0
    d[:, rng.random(n) < 0.05] = 0.0
    inside = rng.random(n) < 0.1
    p0[:, inside] *= 0.01
    return p0, d


@pytest.mark.parametrize("per_segment", [False, True])
def test_the_two_forms_agree_bit_for_bit(per_segment):
    rng = np.random.default_rng(5)
    for _ in range(40):
        n = int(rng.integers(1, AXES_TOGETHER + 1))
        p0, d = _segments(rng, n)
        h = np.abs(rng.normal(size=(3, n) if per_segment else 3)) * 0.2 + 0.01
        together = box_segment(p0, d, h)
        hh = h if per_segment else h[:, None]
        by_axis = _box_segment_by_axis(p0, d, hh)
        assert np.array_equal(together, by_axis)
        assert np.array_equal(np.signbit(together), np.signbit(by_axis))  # zeros' signs too


def test_a_batch_past_the_threshold_gives_each_segment_its_own_value():
    """Split at AXES_TOGETHER or not, a segment's distance does not depend on its batch."""
    rng = np.random.default_rng(6)
    p0, d = _segments(rng, 3 * AXES_TOGETHER + 5)
    h = np.array([0.1, 0.2, 0.05])
    whole = box_segment(p0, d, h)
    parts = np.concatenate([box_segment(p0[:, k:k + 100], d[:, k:k + 100], h)
                            for k in range(0, p0.shape[1], 100)])
    assert np.array_equal(whole, parts)


def test_distances_match_dense_sampling_and_enter_as_minus_the_depth():
    """Against the point-to-box distance at 20,001 points of each segment (an independent
    measure): outside, within the sampling's resolution; a segment through the box is
    negative, at most the deepest sample's depth."""
    rng = np.random.default_rng(7)
    h = np.array([0.1, 0.2, 0.05])
    p0, d = _segments(rng, 60)
    t = np.linspace(0.0, 1.0, 20_001)
    points = p0[:, :, None] + d[:, :, None] * t  # (3, N, T)
    q = np.abs(points) - h[:, None, None]
    outside = np.sqrt((np.maximum(q, 0.0) ** 2).sum(axis=0))
    depth = np.minimum(q.max(axis=0), 0.0)
    sampled = (outside + depth).min(axis=1)
    got = box_segment(p0, d, h)
    step = np.linalg.norm(d, axis=0) / 20_000
    clear = sampled > 0
    assert np.all(got[clear] <= sampled[clear] + 1e-12)
    assert np.all(got[clear] >= sampled[clear] - step[clear] - 1e-12)
    assert np.all(got[~clear] <= sampled[~clear] + 1e-12)


def test_axis_sum_adds_in_order():
    """0 + x0 + x1 + x2, not another pairing: values chosen so that the orders differ."""
    x = np.array([[1e16], [1.0], [-1e16]])
    assert box._axis_sum(x)[0] == (1e16 + 1.0) - 1e16  # 0.0 or 2.0 by rounding, not 1.0
    assert box._axis_sum(x)[0] != 1.0
