"""The least clearance evaluated only where it can be least: with a per-point offset (a tube's radius) and without
the envelope, the same minimum, index and obstacle as evaluating every point (the 2-D tube check and the route's
final check are built on it); a corner cut kept as the exact least over the segment decides (2-D) or as the
evaluation of every sample does (3-D)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, Cylinder, World
from aeroprim.planning._clearance import _nearest, least_clearance, point_keeps, segment_clearance
from aeroprim.planning._route import densify
from aeroprim.planning._smooth import _clear as cut_keeps


def _world(rng: np.random.Generator) -> World:
    boxes = tuple(Box(lo, lo + rng.uniform(0.2, 1.0, 2)) for lo in rng.uniform(0, 5, (6, 2)))
    cyls = tuple(Cylinder(c, float(rng.uniform(0.1, 0.5))) for c in rng.uniform(0, 6, (3, 2)))
    return World([0, 0], [6, 6], boxes, cyls)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 600), step=st.sampled_from([0.005, 0.045, 0.3]),
       stride=st.integers(1, 20), envelope=st.booleans(), offsets=st.sampled_from(["none", "smooth", "rough"]))
def test_least_clearance_with_an_offset_equals_every_sample(seed: int, n: int, step: float, stride: int,
                                                            envelope: bool, offsets: str) -> None:
    rng = np.random.default_rng(seed)
    world = _world(rng)
    pts = np.clip(rng.uniform(0, 6, 2) + np.cumsum(rng.normal(0, step, (n, 2)), axis=0), 0.01, 5.99)
    off = {"none": None, "smooth": 0.1 + 0.05 * np.cos(np.arange(n) / 30.0),
           "rough": rng.uniform(0.0, 0.5, n)}[offsets]
    clear, k, obstacle = least_clearance(world, pts, stride=stride, offset=off, envelope=envelope)
    sd, idx = world.nearest_obstacle(pts)
    env = world.bounds_distance(pts) if envelope else np.full(n, np.inf)
    full = np.minimum(sd, env)
    value = full if off is None else full - off
    assert k == int(np.argmin(value)) and clear[k] == full[k]
    assert obstacle == (-1 if env[k] < sd[k] else idx[k])
    done = np.isfinite(clear)
    np.testing.assert_array_equal(clear[done], full[done])


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 10_000), a=st.tuples(st.floats(-0.5, 6.5), st.floats(-0.5, 6.5)),
       b=st.tuples(st.floats(-0.5, 6.5), st.floats(-0.5, 6.5)), inflate=st.floats(0.0, 0.6))
def test_a_corner_cut_is_kept_as_the_exact_least_decides(seed: int, a: tuple[float, float], b: tuple[float, float],
                                                          inflate: float) -> None:
    """2-D: kept when every point of the cut keeps the inflation (the exact least over the segment), so never
    when a sample of it does not; 3-D: as every sample decides."""
    world = _world(np.random.default_rng(seed))
    pa, pb = np.array(a), np.array(b)
    pts = densify(np.stack([pa, pb]), 0.02)
    sampled = float(np.min(np.minimum(world.signed_distance(pts), world.bounds_distance(pts))))
    kept = cut_keeps(world, pa, pb, inflate, 0.02)
    assert kept == (segment_clearance(world, pa[None], pb[None]) >= inflate)
    assert sampled >= inflate - 1e-12 or not kept  # (densify's samples are rounded points of the segment)
    world3 = World([0, 0, 0], [6, 6, 3], tuple(Box([*bx.low, 0.0], [*bx.high, 2.0]) for bx in world.boxes))
    pa3, pb3 = np.array([*a, 1.0]), np.array([*b, 1.5])
    pts3 = densify(np.stack([pa3, pb3]), 0.02)
    every3 = bool(np.min(np.minimum(world3.signed_distance(pts3), world3.bounds_distance(pts3))) >= inflate)
    assert cut_keeps(world3, pa3, pb3, inflate, 0.02) == every3


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 10_000), dims=st.sampled_from([2, 3]), cylinders=st.booleans(),
       inflate=st.sampled_from([0.0, 0.05, 0.3, 0.7]), near=st.booleans())
def test_point_keeps_decides_as_the_signed_distance(seed: int, dims: int, cylinders: bool, inflate: float,
                                                     near: bool) -> None:
    rng = np.random.default_rng(seed)
    boxes = tuple(Box(lo, lo + rng.uniform(0.2, 1.0, dims)) for lo in rng.uniform(0, 5, (6, dims)))
    z = {} if dims == 2 else {"z_low": 0.5, "z_high": 2.0}
    cyls = tuple(Cylinder(c, float(rng.uniform(0.1, 0.5)), **z) for c in rng.uniform(0, 6, (3, 2))) if cylinders \
        else ()
    world = World(np.zeros(dims), np.full(dims, 6.0), boxes, cyls)
    pts = rng.uniform(0, 6, (200, dims))
    if near and boxes:  # on and just off a box's faces and corners, where the distance is exactly inflate
        b = boxes[0]
        pts[:50] = b.high + inflate * rng.choice([0.0, 1.0], (50, dims))
        pts[50:60, 0] = b.high[0] + inflate
    sd = world.signed_distance(pts)
    for p, d in zip(pts, sd.tolist(), strict=True):
        assert point_keeps(world, p, inflate) == (d >= inflate)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), dims=st.sampled_from([2, 3]), n_boxes=st.integers(0, 7),
       n_cyls=st.integers(0, 3), n=st.integers(1, 300))
def test_nearest_is_the_worlds_nearest_obstacle_bit_for_bit(seed: int, dims: int, n_boxes: int, n_cyls: int,
                                                             n: int) -> None:
    rng = np.random.default_rng(seed)
    boxes = tuple(Box(lo, lo + rng.uniform(0.05, 2.0, dims)) for lo in rng.uniform(0, 5, (n_boxes, dims)))
    z = {} if dims == 2 else {"z_low": float(rng.uniform(0, 1)), "z_high": float(rng.uniform(1.5, 3))}
    cyls = tuple(Cylinder(c, float(rng.uniform(0.05, 1.0)), **z) for c in rng.uniform(0, 6, (n_cyls, 2)))
    if not boxes and not cyls:
        boxes = (Box(np.ones(dims), np.full(dims, 2.0)),)
    world = World(np.zeros(dims), np.full(dims, 6.0), boxes, cyls)
    pts = rng.uniform(-1, 7, (n, dims))
    pts[: min(n, 5)] = boxes[0].high if boxes else pts[: min(n, 5)]  # on a corner: ties between terms
    want, want_idx = world.nearest_obstacle(pts)
    got, got_idx = _nearest(world, pts)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(got_idx, want_idx)
