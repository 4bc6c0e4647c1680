"""Signed distances against analytic cases and properties; world files (aeroprim, RotorPy) and random forests."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim._errors import DataError, ShapeError, ValidationError
from aeroprim.planning import Box, Cylinder, World, load_world, random_forest, save_world, world_from_dict

coord = st.floats(-20.0, 20.0, allow_nan=False)
point2 = st.tuples(coord, coord)
point3 = st.tuples(coord, coord, coord)


def _mixed2() -> World:
    return World([-20, -20], [20, 20], (Box([1, 2], [3, 5]), Box([-6, -1], [-4, 0])),
                 (Cylinder([5, -5], 1.5), Cylinder([-8, 8], 0.25)))


def _mixed3() -> World:
    return World([-20, -20, 0], [20, 20, 10], (Box([1, 2, 0], [3, 5, 4]),), (Cylinder([5, -5], 1.5, 1.0, 6.0),))


def test_exact_values_box_2d() -> None:
    w = World([0, 0], [10, 10], (Box([4, 0], [5, 4.5]),))
    pts = np.array([[4.5, 2.0], [4.5, 5.0], [2.0, 2.0], [6.0, 6.0], [4.2, 1.0], [4.5, 4.5]])
    want = [-0.5, 0.5, 2.0, math.hypot(1.0, 1.5), -0.2, 0.0]
    np.testing.assert_allclose(w.signed_distance(pts), want, atol=1e-12)


def test_exact_values_disc_and_cylinder() -> None:
    w2 = World([-5, -5], [5, 5], (), (Cylinder([1, 1], 2.0),))
    np.testing.assert_allclose(w2.signed_distance([[1, 1], [4, 5], [1, 2.5]]), [-2.0, 3.0, -0.5], atol=1e-12)
    w3 = World([-5, -5, 0], [5, 5, 10], (), (Cylinder([0, 0], 1.0, 2.0, 4.0),))
    pts = [[0, 0, 3], [3, 0, 3], [0, 0, 7], [4, 0, 8], [0.5, 0, 3.9], [0, 0, 2.5]]
    want = [-1.0, 2.0, 3.0, 5.0, -0.1, -0.5]
    np.testing.assert_allclose(w3.signed_distance(pts), want, atol=1e-12)


@given(point2, point2)
def test_lipschitz_one_2d(p: tuple[float, float], q: tuple[float, float]) -> None:
    w = _mixed2()
    d = w.signed_distance(np.array([p, q]))
    assert abs(d[0] - d[1]) <= math.dist(p, q) + 1e-9


@given(point3, point3)
def test_lipschitz_one_3d(p: tuple[float, float, float], q: tuple[float, float, float]) -> None:
    w = _mixed3()
    d = w.signed_distance(np.array([p, q]))
    assert abs(d[0] - d[1]) <= math.dist(p, q) + 1e-9


@given(point2)
def test_sign_matches_membership_2d(p: tuple[float, float]) -> None:
    w = _mixed2()
    x = np.array(p)
    inside = any(np.all((b.low < x) & (x < b.high)) for b in w.boxes) or any(
        np.linalg.norm(x - c.center) < c.radius for c in w.cylinders)
    outside = all(np.any((x < b.low) | (x > b.high)) for b in w.boxes) and all(
        np.linalg.norm(x - c.center) > c.radius for c in w.cylinders)
    d = float(w.signed_distance(x))
    if inside:
        assert d < 0
    if outside:
        assert d > 0


@given(point2)
def test_distance_equals_nearest_surface_sample(p: tuple[float, float]) -> None:
    """Outside, the distance is the distance to the nearest of many points sampled on the surfaces."""
    w = _mixed2()
    x = np.array(p)
    d = float(w.signed_distance(x))
    s = np.linspace(0.0, 1.0, 2001)
    surface = []
    for b in w.boxes:
        (x0, y0), (x1, y1) = b.low, b.high
        for a, c in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))):
            surface.append(np.array(a) + s[:, None] * (np.array(c) - np.array(a)))
    for c in w.cylinders:
        ang = 2 * np.pi * s
        surface.append(c.center + c.radius * np.stack([np.cos(ang), np.sin(ang)], axis=1))
    near = float(np.min(np.linalg.norm(np.concatenate(surface) - x, axis=1)))
    assert abs(abs(d) - near) <= 5e-3 + 1e-9 if d > 0 else abs(d) <= near + 5e-3


def test_batched_over_rollouts_and_steps_equals_pointwise() -> None:
    w = _mixed3()
    pts = np.random.default_rng(0).uniform(-10, 10, size=(7, 50, 3))
    d, idx = w.nearest_obstacle(pts)
    assert d.shape == idx.shape == (7, 50)
    for i in (0, 3, 6):
        for k in (0, 17, 49):
            assert d[i, k] == w.signed_distance(pts[i, k])
    by_obstacle = [World(w.low, w.high, (b,)) for b in w.boxes] + [World(w.low, w.high, (), (c,))
                                                                   for c in w.cylinders]
    each = np.stack([o.signed_distance(pts) for o in by_obstacle], axis=-1)
    np.testing.assert_array_equal(d, each.min(axis=-1))
    np.testing.assert_array_equal(idx, each.argmin(axis=-1))


def test_empty_world_and_bounds_distance() -> None:
    w = World([0, 0], [10, 4])
    assert np.isinf(w.signed_distance([1, 1]))
    np.testing.assert_allclose(w.bounds_distance([[1, 1], [5, 3.5], [-1, 2]]), [1.0, 0.5, -1.0])


def test_bad_input_is_refused_with_names() -> None:
    w = _mixed2()
    with pytest.raises(ShapeError, match=r"points: expected shape \(\.\.\., 2\)"):
        w.signed_distance(np.zeros((4, 3)))
    with pytest.raises(ValidationError, match="high: expected high > low"):
        Box([0, 0], [1, 0])
    with pytest.raises(ShapeError, match="2-D obstacle in a 2-D world, got a 3-D Box"):
        World([0, 0], [1, 1], (Box([0, 0, 0], [1, 1, 1]),))
    with pytest.raises(ValidationError, match="radius"):
        Cylinder([0, 0], -1.0)


def test_rotorpy_json_and_aeroprim_file_round_trip(tmp_path) -> None:
    rotorpy = {"bounds": {"extents": [0, 10, 0, 8, 0, 4]},
               "blocks": [{"extents": [2, 2.5, 3, 3.5, 0, 4], "color": [1, 0, 0]}]}
    path = tmp_path / "forest.json"
    path.write_text(json.dumps(rotorpy))
    w3 = load_world(path)
    assert w3.dims == 3 and w3.name == "forest"
    np.testing.assert_array_equal(w3.boxes[0].low, [2, 3, 0])
    assert float(w3.signed_distance([2.25, 3.25, 2.0])) == pytest.approx(-0.25)
    w2 = load_world(path, dims=2)
    np.testing.assert_array_equal(w2.high, [10, 8])
    assert float(w2.signed_distance([3.5, 3.25])) == pytest.approx(1.0)
    back = load_world(save_world(_mixed2(), tmp_path / "w.json"))
    pts = np.random.default_rng(1).uniform(-20, 20, (100, 2))
    np.testing.assert_array_equal(back.signed_distance(pts), _mixed2().signed_distance(pts))
    w3c = load_world(save_world(_mixed3(), tmp_path / "w3.json"))
    assert w3c.cylinders[0].z_high == 6.0


def test_malformed_world_files(tmp_path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(DataError, match="not a readable JSON"):
        load_world(bad)
    with pytest.raises(DataError, match="no such file"):
        load_world(tmp_path / "missing.json")
    with pytest.raises(DataError, match="format"):
        world_from_dict({"format": "other"})
    with pytest.raises(DataError, match="6 extents"):
        world_from_dict({"bounds": {"extents": [0, 1]}})


def test_random_forest_is_seeded_and_keeps_points_clear() -> None:
    a = random_forest([0, 0], [20, 20], 40, keep_clear=[[1, 1], [19, 19]], clear_radius=1.5, rng=7)
    b = random_forest([0, 0], [20, 20], 40, keep_clear=[[1, 1], [19, 19]], clear_radius=1.5, rng=7)
    assert 0 < len(a.boxes) <= 40 and len(a.boxes) == len(b.boxes)
    for x, y in zip(a.boxes, b.boxes, strict=True):
        np.testing.assert_array_equal(x.low, y.low)
    assert np.all(a.signed_distance(np.array([[1, 1], [19, 19]])) >= 1.5)
    c = random_forest([0, 0, 0], [20, 20, 5], 10, rng=3)
    assert all(bx.low[2] == 0 and bx.high[2] == 5 for bx in c.boxes)
