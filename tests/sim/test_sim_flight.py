"""Flights in RotorPy: a slow primitive is tracked within a stated error; an infeasible one saturates."""

from __future__ import annotations

import numpy as np
import pytest
from _quad_helpers import quad_dmp

from aeroprim import ValidationError
from aeroprim.sim import DrydenWind, PrimitiveTrajectory, fly, parse_wind


def test_se3_control_tracks_a_slow_primitive():
    """1.2 m (and 0.5 rad of yaw) in 3 s on the Crazyflie: RMSE below 2 cm (measured 1.0 cm), no saturation."""
    traj = PrimitiveTrajectory(quad_dmp((1.0, 0.5, 0.5), 0.5, duration=3.0), 0.01)
    flight = fly(traj, "crazyflie")
    assert flight.exit_status == "complete", flight.metrics()
    assert flight.rmse < 0.02 and flight.max_error < 0.04, flight.metrics()
    assert flight.saturation_time == 0.0
    assert flight.final_error < 0.02
    np.testing.assert_allclose(flight.position[-1], traj.goal, atol=0.02)
    m = flight.metrics()
    assert m["max_tilt"] < 0.2 and m["peak_thrust"] < 0.575


def test_an_infeasible_climb_saturates_the_rotors_when_flown():
    traj = PrimitiveTrajectory(quad_dmp((0.0, 0.0, 1.0), 0.0, duration=0.6), 0.01)
    flight = fly(traj, "crazyflie", t_final=traj.t_end + 1.0)
    assert flight.saturation_time > 0.05, flight.metrics()
    assert flight.max_error > 0.05


def test_dryden_gusts_have_the_stated_intensity_and_are_seeded():
    spec = parse_wind("dryden:1,0,0,0.5,0.7,0.3")
    w = DrydenWind(spec, 0.01, 3000.0, rng=1)
    np.testing.assert_allclose(w.gusts.std(axis=0), [0.5, 0.7, 0.3], rtol=0.1)
    np.testing.assert_array_equal(DrydenWind(spec, 0.01, 10.0, rng=5).gusts,
                                  DrydenWind(spec, 0.01, 10.0, rng=5).gusts)
    np.testing.assert_allclose(w.update(2.0), [1.0, 0.0, 0.0] + w.gusts[200])
    assert parse_wind("constant:1,2,3").mean == (1.0, 2.0, 3.0)
    assert parse_wind(None).kind == "none"
    for bad in ("constant:1,2", "gale:1,2,3", "dryden:1,2,3,a,b,c"):
        with pytest.raises(ValidationError, match="wind"):
            parse_wind(bad)
