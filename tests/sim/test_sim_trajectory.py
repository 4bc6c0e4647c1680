"""The primitive as a RotorPy trajectory: RotorPy's flat-output conventions, exact values on and off the grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _quad_helpers import quad_dmp

from aeroprim import ValidationError
from aeroprim.primitives import fit_dmp, rollout_flat
from aeroprim.sim import PrimitiveTrajectory, maneuver_feasibility


def test_update_follows_rotorpys_flat_output_conventions():
    from rotorpy.trajectories.minsnap import MinSnap

    ms = MinSnap(np.array([[0.0, 0, 1], [1.0, 0.5, 1.5]]), yaw_angles=np.array([0.0, 0.5]), v_avg=0.5,
                 verbose=False)
    ref = ms.update(0.7)
    traj = PrimitiveTrajectory(quad_dmp(), 0.01)
    out = traj.update(0.7)
    assert set(out) == set(ref)
    for k, v in ref.items():
        assert np.shape(out[k]) == np.shape(v), k
    # and the values are the exact rollout's (x, y, z columns; yaw in its own keys)
    fr = rollout_flat(quad_dmp(), 0.01, t_end=traj.t_end)
    i = 70
    np.testing.assert_array_equal(out["x"], fr.y[i, :3])
    np.testing.assert_array_equal(out["x_ddddot"], fr.ydddd[i, :3])
    assert out["yaw"] == fr.y[i, 3] and out["yaw_dot"] == fr.yd[i, 3]


def test_off_grid_times_are_exact_and_the_end_is_the_goal_at_rest():
    dmp = quad_dmp()
    traj = PrimitiveTrajectory(dmp, 0.01)
    t = 1.2345
    exact = rollout_flat(dmp, t=np.array([0.0, t]))
    out = traj.update(t)
    np.testing.assert_allclose(out["x"], exact.y[1, :3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["x_dddot"], exact.yddd[1, :3], rtol=1e-10, atol=1e-10)
    rest = traj.update(math.inf)
    np.testing.assert_array_equal(rest["x"], dmp.goal[:3])
    assert rest["yaw"] == dmp.goal[3] and rest["yaw_dot"] == 0.0
    np.testing.assert_array_equal(rest["x_ddddot"], np.zeros(3))
    assert traj.end_jump == pytest.approx(np.linalg.norm(traj.update(traj.t_end)["x"] - dmp.goal[:3]))
    assert traj.end_jump < 5e-3


def test_retargeted_trajectory_ends_at_the_new_goal():
    dmp = quad_dmp()
    goal = np.array([2.0, -1.0, 2.5, -0.3])
    traj = PrimitiveTrajectory(dmp, 0.01, goal=goal, t_end=3 * dmp.duration)
    np.testing.assert_allclose(traj.update(traj.t_end)["x"], goal[:3], atol=1e-6)
    np.testing.assert_array_equal(traj.goal, goal[:3])


def test_a_primitive_without_the_quadrotors_dimensions_is_refused():
    t = np.linspace(0, 1, 50)
    dmp = fit_dmp(t, np.stack([t, t], axis=1), state_names=("x", "beta")).dmp
    with pytest.raises(ValidationError, match="state_names"):
        PrimitiveTrajectory(dmp)


def test_feasibility_flags_a_climb_beyond_the_crazyflies_thrust():
    slow = quad_dmp((0.0, 0.0, 1.0), 0.0, duration=4.0)
    assert maneuver_feasibility(slow, "crazyflie").feasible
    # 1 m up in 0.6 s: a minimum-jerk climb peaks at 5.77 m / T^2 = 16 m/s^2, beyond 0.575 N / 0.03 kg - g = 9.4
    fast = quad_dmp((0.0, 0.0, 1.0), 0.0, duration=0.6)
    verdict = maneuver_feasibility(fast, "crazyflie")
    assert not verdict.feasible
    thrust = verdict.check("collective_thrust")
    assert thrust.violated and thrust.side == "upper" and thrust.limit == pytest.approx(0.575)
    # the PX4 vehicle (thrust-to-weight 2.04) cannot do it either; 1.5 s is within its limits
    assert not maneuver_feasibility(fast, "px4-sih").feasible
    assert maneuver_feasibility(quad_dmp((0.0, 0.0, 1.0), 0.0, duration=1.5), "px4-sih").feasible


@pytest.mark.parametrize("duration", [4.0, 31.104, 7.77])
def test_the_flights_last_sample_of_the_maneuver_is_the_tables_last_row(duration: float):
    """RotorPy's clock sums its steps: at the last sample of a 31.104 s primitive's 38.88 s it reads 8e-13 past
    t_end; that sample is the maneuver's last row (it was the goal at rest: a primitive that drifts after its
    duration then showed its end jump as a tracking error), and the next one is the goal at rest."""
    dmp = quad_dmp(duration=duration)
    traj = PrimitiveTrajectory(dmp, 0.01)
    n = traj.rollout.t.size
    clock = 0.0
    for _ in range(n - 1):
        clock += 0.01
    assert abs(clock - traj.rollout.t[-1]) < 1e-9  # t_end itself when it is on the grid (4 and 31.104 s)
    np.testing.assert_array_equal(traj.update(clock)["x"], traj.rollout.y[-1, :3])
    np.testing.assert_array_equal(traj.update(clock + 0.01)["x"], dmp.goal[:3])
    assert traj.update(clock + 0.01)["x_dot"].tolist() == [0.0, 0.0, 0.0]
