"""distances.dot: the written-out dot product along the first axis, its sums in that order."""

from __future__ import annotations

import numpy as np

from aubo_env.geometry.distances import dot


def test_dot_is_the_written_out_sum_in_its_order():
    """(u0 v0 + u1 v1) + u2 v2, bit for bit, on shapes that broadcast as the model's do."""
    rng = np.random.default_rng(3)
    for shape_u, shape_v in (((3, 7), (3, 7)), ((3, 4, 1, 1), (3, 1, 5, 9)), ((3, 2, 6), (3, 1, 6))):
        u, v = rng.normal(size=shape_u) * 1e3, rng.normal(size=shape_v)
        assert np.array_equal(dot(u, v), (u[0] * v[0] + u[1] * v[1]) + u[2] * v[2])


def test_dot_adds_the_first_two_products_first():
    """Products 1, 1e16, -1e16: (1 + 1e16) - 1e16 is 0 in floating point, 1 + (1e16 - 1e16) is 1."""
    u = np.array([[1.0], [1e8], [1e8]])
    v = np.array([[1.0], [1e8], [-1e8]])
    assert dot(u, v)[0] == 0.0
    assert dot(u, u)[0] == 1.0 + 2e16
