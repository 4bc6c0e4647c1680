"""The 3-D free grid's boxes marked slab by slab (planning/_grid3d.py) give the grid the box-by-box loop gives,
node for node: RotorPy forests, random boxes of every size (small and large, inside and across the envelope),
cylinders, several inflations; and a forest's grid by column (ColumnGrid) has free_bits' nodes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, Cylinder, World, rotorpy_forest
from aeroprim.planning._grid3d import ColumnGrid, _thresholds, free_cells_3d, mark_boxes_3d
from aeroprim.planning._route import _at_least, _clear, free_bits, grid_axes


def _loop(world: World, r: float, obstacles: tuple | None = None, free: np.ndarray | None = None) -> np.ndarray:
    """free_bits' marking, one obstacle at a time (the reference)."""
    h, axes = grid_axes(world)
    if free is None:
        free = np.ones(tuple(a.size for a in axes), dtype=bool)
    r2 = _at_least(r) if r > 0 else 0.0
    for ob in (obstacles if obstacles is not None else (*world.boxes, *world.cylinders)):
        if isinstance(ob, Box):
            lo, hi = ob.low, ob.high
        else:
            lo = np.concatenate([ob.center - ob.radius, [ob.z_low]])
            hi = np.concatenate([ob.center + ob.radius, [ob.z_high]])
        idx = []
        for i, ax in enumerate(axes):
            a = max(0, int(np.floor((lo[i] - r - ax[0]) / h)))
            b = min(ax.size, int(np.ceil((hi[i] + r - ax[0]) / h)) + 1)
            idx.append(slice(a, b))
        if any(sl.start >= sl.stop for sl in idx):
            continue
        free[tuple(idx)] &= _clear(ob, [ax[sl] for ax, sl in zip(axes, idx, strict=True)], r, r2)
    return free


def _slabs(world: World, r: float) -> tuple[np.ndarray, tuple]:
    h, axes = grid_axes(world)
    free = np.ones(tuple(a.size for a in axes), dtype=bool)
    rest = mark_boxes_3d(free, axes, world, r, _at_least(r) if r > 0 else 0.0, h)
    return _loop(world, r, rest, free), rest


@pytest.mark.parametrize("seed,trees", [(3000, 10), (3011, 25), (3042, 40)])
@pytest.mark.parametrize("r", [0.05, 0.376, 0.5])
def test_a_rotorpy_forest_is_marked_as_box_by_box(seed: int, trees: int, r: float) -> None:
    world = rotorpy_forest(seed, trees, keep_clear=[[1.0, 1.0, 1.0], [9.0, 9.0, 1.0]], clear_radius=1.0)
    got, rest = _slabs(world, r)
    assert rest == ()  # every tree marked slab by slab
    np.testing.assert_array_equal(got, _loop(world, r))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 12), r=st.sampled_from([0.0, 0.03, 0.2, 0.41]),
       cyl=st.booleans())
def test_random_boxes_are_marked_as_box_by_box(seed: int, n: int, r: float, cyl: bool) -> None:
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-1.0, 5.0, (n, 3))
    size = rng.choice([0.05, 0.4, 1.0, 4.0], (n, 3)) * rng.uniform(0.5, 1.5, (n, 3))
    boxes = tuple(Box(a, a + s) for a, s in zip(lo, size, strict=True))
    cyls = (Cylinder(rng.uniform(0, 5, 2), 0.3, z_low=0.0, z_high=2.0),) if cyl else ()
    world = World([0, 0, 0], [5, 4, 3], boxes, cyls)
    got, _ = _slabs(world, r)
    np.testing.assert_array_equal(got, _loop(world, r))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 30), groups=st.integers(1, 3),
       r=st.sampled_from([0.03, 0.2, 0.376]))
def test_overlapping_boxes_of_a_few_heights_are_marked_as_box_by_box(seed: int, n: int, groups: int,
                                                                       r: float) -> None:
    """Boxes sharing a z extent (one group: their columns' least xy taken over overlapping windows) and a few
    groups of other heights and bases, overlapping one another."""
    rng = np.random.default_rng(seed)
    z = [(0.0, 3.0), (0.4, 1.7), (1.1, 2.9)][:groups]
    boxes = []
    for _ in range(n):
        z0, z1 = z[int(rng.integers(len(z)))]
        a = np.append(rng.uniform(0.0, 3.0, 2), z0)
        boxes.append(Box(a, np.append(a[:2] + rng.uniform(0.2, 0.9, 2), z1)))
    world = World([0, 0, 0], [10, 4, 3.5], tuple(boxes))  # h = 0.05 m: every window small
    got, rest = _slabs(world, r)
    assert rest == ()
    np.testing.assert_array_equal(got, _loop(world, r))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=12, unique=True), st.floats(1e-6, 1.0),
       st.integers(0, 2**31))
def test_each_levels_threshold_counts_the_blocked_levels_exactly(levels: list, r2: float, seed: int) -> None:
    """``L - searchsorted(t, m)`` is the number of levels ``v`` with ``~(m + v >= r2)`` in rounded arithmetic, for
    values ``m >= 0``: random values, each threshold and its neighbouring doubles (where rounding decides), levels
    at, just below and above ``r2``."""
    near_r2 = [r2, float(np.nextafter(r2, 0.0)), r2 * (1.0 - 1e-12), r2 * (1.0 - 1e-6), 2.0 * r2]
    lv = np.unique(np.array([*levels, *near_r2]))  # levels just below r2: the threshold far below one step
    t = _thresholds(lv, r2)
    assert np.all(np.diff(t) >= 0)
    near = np.concatenate([t, np.nextafter(t, -np.inf), np.nextafter(t, np.inf)])
    m = np.concatenate([np.random.default_rng(seed).uniform(0.0, 2.0 * r2, 200), near[near >= 0.0]])
    count = lv.size - np.searchsorted(t, m, side="right")
    loop = np.zeros(m.size, dtype=np.intp)
    for v in lv.tolist():
        loop += ~(m + v >= r2)
    np.testing.assert_array_equal(count, loop)


@pytest.mark.parametrize("seed,trees", [(3000, 10), (3042, 40)])
@pytest.mark.parametrize("r", [0.05, 0.376])
def test_a_forests_grid_by_column_has_free_bits_nodes(seed: int, trees: int, r: float) -> None:
    world = rotorpy_forest(seed, trees, keep_clear=[[1.0, 1.0, 1.0], [9.0, 9.0, 1.0]], clear_radius=1.0)
    cells = free_cells_3d(world, r)
    assert isinstance(cells, ColumnGrid)
    bits = free_bits(world, r)
    assert (cells.h, cells.shape) == (bits.h, bits.shape)
    np.testing.assert_array_equal(cells.unpack(), bits.unpack())
    flat = np.random.default_rng(seed).integers(0, int(np.prod(cells.shape)), 20_000)
    np.testing.assert_array_equal(cells.free_at(flat), bits.free_at(flat))
    assert free_cells_3d(world, r) is cells  # cached


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 20), groups=st.integers(1, 2), big=st.booleans(),
       cyl=st.booleans(), r=st.sampled_from([0.0, 0.03, 0.2, 0.376]))
def test_any_worlds_grid_by_column_or_packed_has_free_bits_nodes(seed: int, n: int, groups: int, big: bool,
                                                                 cyl: bool, r: float) -> None:
    """By column only for small boxes of one z extent (one group, nothing left to the loop); any other world
    (two heights, a large box, a cylinder, no inflation) gets free_bits' own grid."""
    rng = np.random.default_rng(seed)
    z = [(0.0, 3.0), (0.4, 1.7)][:groups]
    boxes = []
    for _ in range(n):
        z0, z1 = z[int(rng.integers(len(z)))]
        a = np.append(rng.uniform(0.0, 3.0, 2), z0)
        boxes.append(Box(a, np.append(a[:2] + rng.uniform(0.2, 0.9, 2), z1)))
    if big:
        boxes.append(Box([0.5, 0.5, 0.0], [9.0, 1.5, 3.0]))
    cyls = (Cylinder(rng.uniform(0, 4, 2), 0.3, z_low=0.0, z_high=2.0),) if cyl else ()
    world = World([0, 0, 0], [10, 4, 3.5], tuple(boxes), cyls)
    cells = free_cells_3d(world, r)
    heights = {(b.low[2], b.high[2]) for b in world.boxes if not (big and b is boxes[-1])}
    assert isinstance(cells, ColumnGrid) == (r > 0 and len(heights) == 1 and not big and not cyl)
    np.testing.assert_array_equal(cells.unpack(), free_bits(world, r).unpack())
