"""The chain in 3-D: minimum-snap demonstrations -> primitives -> library -> synthesis to a goal in between
(x, y, z and yaw) -> flown in RotorPy; and parallel combination of 4-D primitives."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aeroprim.library import open_library, synthesize
from aeroprim.primitives import combine_parallel
from aeroprim.sim import HULL_DIMS, PrimitiveTrajectory, fly, minsnap_primitives, store_quadrotor_primitives

START = np.array([0.0, 0.0, 1.0, 0.0])
CORNERS = np.array([[x, y, z, yaw] for x in (1.0, 2.0) for y in (-1.0, 1.0) for z in (0.5, 2.0)
                    for yaw in (0.4,)])


@pytest.fixture(scope="module")
def fits():
    return minsnap_primitives(START, CORNERS, v_avg=1.0, n_basis=30, duration=3.0)


def test_minsnap_primitives_reach_their_goals(fits):
    for g, fit in zip(CORNERS, fits, strict=True):
        ro = fit.dmp.rollout(0.01, t_end=2 * fit.dmp.duration)
        np.testing.assert_allclose(ro.y[-1], g, atol=1e-3)
        assert np.max(fit.rmse[:3]) < 0.02


def test_parallel_combination_of_4d_primitives_is_the_weighted_sum(fits):
    a = np.array([0.2, 0.5, 0.3])
    dmps = [f.dmp for f in fits[:3]]
    combined = combine_parallel(dmps, a)
    ro = combined.rollout(0.01)
    parts = [d.rollout(0.01).y for d in dmps]
    np.testing.assert_allclose(ro.y, sum(ai * p for ai, p in zip(a, parts, strict=True)), atol=1e-10)
    np.testing.assert_allclose(combined.goal, a @ CORNERS[:3], atol=1e-12)


def test_synthesis_reaches_a_new_3d_goal_and_yaw_and_flies_there(fits, tmp_path: Path):
    with open_library(tmp_path / "q.sqlite") as lib:
        store_quadrotor_primitives(lib, fits, [f"corner-{i}" for i in range(len(fits))])
        goal = np.array([1.4, 0.3, 1.2, -0.2])
        res = synthesize(lib, goal, system="quadrotor", dims=HULL_DIMS, dt=0.01)
    assert res.residual < 1e-9 and not res.extrapolated
    np.testing.assert_allclose(res.dmp.goal, goal, atol=1e-12)
    traj = PrimitiveTrajectory(res.dmp, 0.01, t_end=2 * res.dmp.duration)
    np.testing.assert_allclose(traj.update(traj.t_end)["x"], goal[:3], atol=2e-3)
    assert traj.update(traj.t_end)["yaw"] == pytest.approx(-0.2, abs=2e-3)
    flight = fly(traj, "crazyflie")
    assert flight.exit_status == "complete", flight.metrics()
    assert flight.final_error < 0.02 and flight.rmse < 0.05, flight.metrics()
