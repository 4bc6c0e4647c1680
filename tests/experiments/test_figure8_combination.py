"""Figure 8: primitives to (1, 1, 0) and (1.5, 1.5, 0), combined with alpha = 0.5, reach (1.25, 1.25, 0)."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim._errors import ShapeError, ValidationError
from aeroprim.experiments._figure8_combination import STATE_NAMES, Figure8Result, figure8_combination
from aeroprim.primitives import rollout_feasibility


@pytest.fixture(scope="module")
def fig8() -> Figure8Result:
    return figure8_combination(track=True)


def test_the_combined_goal_is_the_weighted_goal(fig8: Figure8Result) -> None:
    np.testing.assert_array_equal(fig8.goals, [[1.0, 1.0, 0.0], [1.5, 1.5, 0.0]])
    np.testing.assert_array_equal(fig8.combined_goal, [1.25, 1.25, 0.0])
    # the combined primitive gets there: it starts at the shared start and ends at its goal
    np.testing.assert_allclose(fig8.combined_rollout.y[0], [0.0, 0.0, 0.0], atol=1e-12)
    assert fig8.final_error < 3e-3  # within the limits the fits arrive to 2 mm (1.7 mrad in beta)


def test_demonstrations_are_mpc_flights_that_reach_their_goals(fig8: Figure8Result) -> None:
    for states, goal, prov in zip(fig8.demo_states, fig8.goals, fig8.provenance, strict=True):
        assert np.linalg.norm(states[-1] - goal) <= 1e-2 and prov["kind"] == "mpc_point_stabilization"
        assert prov["reached"] and prov["mpc"]["dt"] == 0.2
    # 10 basis functions kept within the uav2d limits imitate the flights to centimetres (2.3 / 4.8 cm, 0.064 rad
    # for the flight to (1.5, 1.5, 0); 4 / 1.5 mm without the limits, but then 0.65 m/s and 0.97 rad/s)
    assert np.all(fig8.imitation_rmse[:, :2] < 0.05) and np.all(fig8.imitation_rmse[:, 2] < 0.07)
    assert all(f.feasible for f in fig8.feasibility[:2])


def test_the_combined_trajectory_is_the_weighted_sum_of_the_retimed_ones(fig8: Figure8Result) -> None:
    d1, d2 = (p.duration for p in fig8.primitives)
    assert d1 != d2 and fig8.combined.duration == pytest.approx(0.5 * (d1 + d2))
    assert fig8.weighted_sum_error < 1e-12
    # so it lies between the two at every instant, in every coordinate
    a, b = (r.y for r in fig8.retimed_rollouts)
    y = fig8.combined_rollout.y
    assert np.all(y >= np.minimum(a, b) - 1e-12) and np.all(y <= np.maximum(a, b) + 1e-12)


def test_combination_is_no_faster_and_turns_no_harder_than_its_parts(fig8: Figure8Result) -> None:
    """|sum alpha_i v_i| <= max_i |v_i| (triangle inequality): limits met by both parts hold for the blend."""
    parts = [rollout_feasibility(r, "uav2d", state_names=STATE_NAMES) for r in fig8.retimed_rollouts]
    comb = fig8.feasibility[-1]
    for kind in ("speed", "turn_rate"):
        assert comb.check(kind).maximum <= max(p.check(kind).maximum for p in parts) + 1e-12
    # the nonholonomic residual stays of the order of the parts' (imitation error, not the combination)
    lateral = [f.check("lateral_velocity").maximum for f in fig8.feasibility]
    assert lateral[-1] <= 1.5 * max(lateral[:2])
    assert len(fig8.summary()["feasibility"]) == 3


def test_mpc_tracks_the_combined_trajectory(fig8: Figure8Result) -> None:
    assert fig8.tracking is not None
    assert np.all(fig8.tracking.rmse[:2] < 0.05)


def test_other_weights_and_the_synthetic_demonstrations() -> None:
    res = figure8_combination(alpha=(0.25, 0.75), source="synthetic")
    np.testing.assert_allclose(res.combined_goal, [1.375, 1.375, 0.0], atol=1e-15)
    assert res.primitives[0].duration == res.primitives[1].duration == res.combined.duration
    assert res.weighted_sum_error < 1e-12 and res.final_error < 1e-3
    # the un-retimed rollouts are the retimed ones when the durations agree
    for r, q in zip(res.rollouts, res.retimed_rollouts, strict=True):
        np.testing.assert_array_equal(r.y, q.y)
    summary = res.summary()
    assert summary["combined_goal"] == pytest.approx([1.375, 1.375, 0.0]) and len(summary["max_speed"]) == 3


def test_goal_from_the_demonstration_keeps_the_flown_end() -> None:
    res = figure8_combination(goal_from="demonstration", source="synthetic")
    np.testing.assert_allclose(res.goals, [s[-1] for s in res.demo_states])


def test_refusals() -> None:
    with pytest.raises(ValidationError, match="sum to 1"):
        figure8_combination(alpha=(0.5, 0.6), source="synthetic")
    with pytest.raises(ShapeError, match="2 weights"):
        figure8_combination(alpha=(0.2, 0.3, 0.5), source="synthetic")
    with pytest.raises(ValidationError, match="source"):
        figure8_combination(source="px4")  # type: ignore[arg-type]
