"""The one barycentric weighting (Delaunay simplex of the goals; nearest hull point outside): it reproduces a
point inside, gives the nearest hull point outside, agrees with each simplex's own linear solve, and is the one
the goal index uses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library import Barycentric


def _solve(points: np.ndarray, simplex: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Barycentric coordinates of ``p`` in one simplex by its own (d + 1) x (d + 1) solve."""
    v = points[simplex]
    m = np.vstack([v.T, np.ones(v.shape[0])])
    return np.linalg.solve(m, np.append(p, 1.0))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), d=st.sampled_from([2, 3]), n=st.sampled_from([8, 40]))
def test_inside_the_weights_reproduce_the_point_and_equal_the_simplex_solve(seed: int, d: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, size=(n, d))
    tri = Barycentric.build(pts)
    assert tri is not None and tri.dim == d
    p = pts[rng.choice(n, d + 1, replace=False)].mean(axis=0)  # inside the hull
    vertices, w, outside = tri.weights(p)
    assert not outside and vertices.size == d + 1
    assert np.all(w >= -1e-12) and abs(w.sum() - 1.0) < 1e-12
    np.testing.assert_allclose(w @ pts[vertices], p, atol=1e-12)
    np.testing.assert_allclose(w, _solve(pts, vertices, p), atol=1e-10)
    found = tri.inside(p)
    assert found is not None and np.array_equal(found[0], vertices)


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-3, 3), y=st.floats(-3, 3), z=st.floats(-3, 3), d=st.sampled_from([2, 3]))
def test_outside_the_weights_give_the_nearest_point_of_the_hull(x: float, y: float, z: float, d: int) -> None:
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * d, indexing="ij")).reshape(d, -1).T  # the hull: a cube
    pts = np.vstack([corners, 0.3 * corners[:2]])  # and two points inside it
    tri = Barycentric.build(pts)
    assert tri is not None
    p = np.array([x, y, z][:d])
    vertices, w, outside = tri.weights(p)
    inside = bool(np.all(np.abs(p) <= 1.0))
    assert outside != inside or bool(np.any(np.isclose(np.abs(p), 1.0, atol=1e-12)))
    assert np.all(w >= -1e-12) and abs(w.sum() - 1.0) < 1e-12
    np.testing.assert_allclose(w @ pts[vertices], np.clip(p, -1.0, 1.0), atol=1e-9)
    if outside:
        assert tri.inside(p, tol=1e-9) is None


def test_points_that_do_not_span_their_dimensions_have_no_triangulation() -> None:
    assert Barycentric.build(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])) is None  # on a line
    assert Barycentric.build(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])) is None
    assert Barycentric.build(np.array([[0.0], [1.0]])) is None  # one dimension
    assert Barycentric.build(np.zeros((2, 2))) is None  # too few


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), d=st.sampled_from([2, 3]), n=st.sampled_from([5, 9, 40, 400]))
def test_find_in_scalars_agrees_with_the_stacked_product(seed: int, d: int, n: int) -> None:
    """find (a grid and scalar coordinates, or locate beyond GRID_LIMIT simplices) holds a point exactly where
    locate does, in a simplex holding it, with that simplex's coordinates to rounding; outside, it says so."""
    from aeroprim._barycentric import GRID_LIMIT

    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, size=(n, d))
    if n == 9:  # a box's corners and its centre: degenerate (cospherical) corners, flat simplices in Qhull's output
        pts = np.vstack([np.array(np.meshgrid(*[[-1.0, 1.0]] * d, indexing="ij")).reshape(d, -1).T, np.zeros(d)])
    tri = Barycentric.build(pts)
    assert tri is not None
    if n == 400:
        assert tri.simplices.shape[0] > GRID_LIMIT  # the fallback is exercised too
    queries = np.vstack([rng.uniform(-1.3, 1.3, size=(60, d)), pts[:5],  # the vertices themselves
                         pts[tri.simplices[:5]].mean(axis=1)])  # centroids
    for q in queries:
        s, row, low = tri.find(q.tolist())
        s_ref, row_ref, low_ref = tri.locate(q)
        assert isinstance(row, list) and len(row) == d + 1 and low == (min(row) if s >= 0 else -np.inf)
        if low_ref > 1e-9 or low_ref < -1e-9:  # away from a face: the same decision
            assert (low >= 0.0) == (low_ref >= 0.0)
        if low >= -1e-9:
            np.testing.assert_allclose(np.array(row) @ pts[tri.simplices[s]], q, atol=1e-12)
            np.testing.assert_allclose(row, _solve(pts, tri.simplices[s], q), atol=1e-10)
            if low_ref > 1e-9:
                assert s == s_ref
                k = d + 1  # the two evaluations of lin @ q + off differ by rounding: a few ulps of its terms
                terms = np.abs(tri.lin[s * k:(s + 1) * k]) @ np.abs(q) + np.abs(tri.off[s * k:(s + 1) * k])
                assert np.all(np.abs(np.array(row) - row_ref) <= 4 * (d + 1) * np.finfo(float).eps * terms)
        assert tri.find(q.tolist()) == (s, row, low)  # a function of the point alone


def test_find_on_the_hull_and_off_it() -> None:
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3, indexing="ij")).reshape(3, -1).T
    tri = Barycentric.build(corners)
    assert tri is not None
    for c in corners:  # a corner, and a point on a face: inside (the upper edges of the grid included)
        _, row, low = tri.find(c.tolist())
        assert low >= -1e-12 and max(row) == pytest.approx(1.0)
    assert tri.find([1.0, 0.0, 0.3])[2] >= -1e-12
    assert tri.find([1.0 + 1e-6, 0.0, 0.3])[2] < -1e-9  # just outside the box: the fallback decides
    assert not tri.find([float("nan"), 0.0, 0.0])[2] >= -1e-9
