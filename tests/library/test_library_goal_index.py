"""The goal index behind synthesis: k-d tree neighbours equal a full scan, hull facets equal the Delaunay test."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library._coverage import inside_hull
from aeroprim.library._goal_index import goal_index
from aeroprim.library._queries import GoalTable
from aeroprim.library._synthesis import _convex_weights


def _table(goals: np.ndarray, signatures: tuple[str, ...] | None = None) -> GoalTable:
    n = goals.shape[0]
    return GoalTable(names=tuple(f"p{i:04d}" for i in range(n)), revisions=np.ones(n, dtype=np.int64), goals=goals,
                     signatures=signatures or ("a",) * n)


@given(st.integers(0, 10_000), st.integers(1, 40))
def test_nearest_members_are_those_of_a_full_scan(seed: int, k: int) -> None:
    rng = np.random.default_rng(seed)
    goals = rng.uniform(-2, 2, size=(300, 3))
    scale = np.array([1.0, 2.0, 0.5])
    group = goal_index(_table(goals), (0, 1, 2), scale).groups[0]
    q = rng.uniform(-2, 2, size=3)
    pos, dist = group.nearest(q, k)
    brute = np.argsort(np.linalg.norm((goals - q) / scale, axis=1), kind="stable")[:k]
    assert pos.tolist() == brute.tolist()
    assert np.all(np.diff(dist) >= 0)


@settings(max_examples=25)
@given(st.integers(0, 10_000))
def test_weights_exist_exactly_inside_the_hull_and_reproduce_the_goal(seed: int) -> None:
    rng = np.random.default_rng(seed)
    goals = rng.uniform(0, 1, size=(60, 2))
    group = goal_index(_table(goals), (0, 1), np.ones(2)).groups[0]
    for q in rng.uniform(-0.2, 1.2, size=(20, 2)):
        found = _convex_weights(group, q)
        assert (found is not None) == bool(inside_hull(goals, q[None, :])[0])
        if found is not None:
            rows, alpha = found
            assert np.all(alpha >= 0) and abs(alpha.sum() - 1) < 1e-9
            assert np.linalg.norm(alpha @ goals[rows] - q) < 1e-8


def test_groups_are_ordered_by_their_nearest_goal_and_a_flat_group_covers_its_plane() -> None:
    goals = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0, 5.0, 1.0], [6.0, 5.0, 1.0]])
    index = goal_index(_table(goals, ("a", "a", "a", "b", "b")), (0, 1, 2), np.ones(3))
    assert [g.signature for g in index.by_distance(np.array([5.5, 5.0, 1.0]))] == ["b", "a"]
    flat = index.groups[0]
    assert flat.contains(np.array([0.25, 0.25, 0.0]), 1e-9) and not flat.contains(np.array([0.25, 0.25, 0.1]), 1e-9)
    assert goal_index(index.table, (0, 1, 2), np.ones(3)) is index  # cached with its table


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([12, 600]))
def test_the_simplex_holding_a_goal_reproduces_it_and_none_holds_a_goal_outside(seed: int, n: int) -> None:
    # 12 goals: every simplex's coordinates in one product; 600 (> 1024 simplices): Qhull's walk
    rng = np.random.default_rng(seed)
    goals = rng.uniform(-2, 2, size=(n, 3))
    scale = np.array([1.0, 2.0, 0.5])
    group = goal_index(_table(goals), (0, 1, 2), scale).groups[0]
    found = group.triangulation()
    assert found is not None and (found.simplices.shape[0] > 1024) == (n == 600)
    inside = goals[rng.choice(n, 4, replace=False)].mean(axis=0)  # inside the hull
    pos, alpha = group.simplex(inside)  # type: ignore[misc]
    assert pos.size == 4 and np.all(alpha >= 0) and abs(alpha.sum() - 1.0) < 1e-12
    np.testing.assert_allclose(alpha @ goals[pos], inside, atol=1e-9)
    assert group.simplex(np.array([3.0, 0.0, 0.0])) is None  # beyond every goal
    flat = goal_index(_table(np.c_[goals[:, :2], np.zeros(n)]), (0, 1, 2), scale).groups[0]
    assert flat.simplex(inside) is None  # goals in a plane: no triangulation (synthesis falls back to NNLS)
