"""A maneuver flown by the UAV under IO linearization: the DMP-only cost is PI^2's, the flight says the rest."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim.experiments._flight_check import flight_check
from aeroprim.io import synthetic_unicycle_demo
from aeroprim.learning import Eq47Cost, PI2Settings, learn
from aeroprim.primitives import DMPParams, fit_dmp

NAMES = ("x", "y", "beta")


def test_the_dmp_cost_is_the_learning_curves_and_a_flyable_path_is_flown_closely() -> None:
    t, y = synthetic_unicycle_demo((1.0, 1.0, 0.0))
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=10, formulation="perk2022"), state_names=NAMES).dmp
    res = learn(dmp, Eq47Cost(), PI2Settings(n_updates=3, dt=0.02), rng=0)
    before, after = flight_check(dmp), flight_check(res.dmp)
    assert before.dmp_cost == pytest.approx(res.curve[0], rel=1e-9)
    assert after.dmp_cost == pytest.approx(res.curve[-1], rel=1e-9)
    # The imitation of a unicycle path is flown to within centimetres.
    assert before.tracking_rmse < 0.05 and before.heading_rmse < 0.1


def test_sideways_flight_is_not_flown_as_planned() -> None:
    # A straight diagonal with the heading held at 0: the unicycle cannot slide sideways.
    t = np.linspace(0.0, 6.0, 301)
    s = t / 6.0
    ramp = 10 * s**3 - 15 * s**4 + 6 * s**5
    y = np.stack([ramp, ramp, np.zeros_like(t)], axis=1)
    fc = flight_check(fit_dmp(t, y, params=DMPParams(n_basis=10), state_names=NAMES).dmp)
    assert not fc.feasibility.feasible and fc.feasibility.violations[0].kind == "lateral_velocity"
    # Flown by turning towards the path: the heading is not the primitive's (0) but close to the path's (pi/4).
    assert fc.heading_rmse > 0.3
