"""``fit_dmp(limits="uav2d")``: the trajectory fit as a convex program keeps the stored primitive flyable."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroprim._errors import UnknownNameError, ValidationError
from aeroprim.primitives import LIMIT_FIT_SYSTEMS, DMPParams, fit_dmp, primitive_feasibility
from aeroprim.primitives._fit_limits import LIMIT_MARGIN
from aeroprim.systems import Unicycle2D, simulate

NAMES = ("x", "y", "beta")


def _full_speed_turn() -> tuple[np.ndarray, np.ndarray]:
    """A unicycle that starts at its limits (0.6 m/s, pi/4 rad/s for 1 s), as an MPC flight does, then stops."""
    t = np.linspace(0.0, 5.0, 251)
    tk = t[:-1]
    v = np.where(tk < 3.0, 0.6, 0.6 * np.clip(4.0 - tk, 0.0, 1.0))
    w = np.where(tk < 1.0, math.pi / 4, 0.0)
    traj = simulate(Unicycle2D(), np.zeros(3), np.c_[v, w], t)
    return traj.t, traj.x


@pytest.mark.parametrize("formulation", ["ijspeert2013", "perk2022"])
def test_a_demonstration_at_full_speed_gives_a_feasible_primitive(formulation: str) -> None:
    t, y = _full_speed_turn()
    params = DMPParams(n_basis=30, formulation=formulation)  # type: ignore[arg-type]
    free = fit_dmp(t, y, params=params, state_names=NAMES)
    bound = fit_dmp(t, y, params=params, state_names=NAMES, limits="uav2d")
    # From rest, behind a vehicle already at full speed, the best fit overshoots the limits to catch up ...
    assert not primitive_feasibility(free.dmp, "uav2d").feasible
    assert free.limits is None
    # ... the constrained one does not, checked independently on the stored primitive, with headroom.
    f = primitive_feasibility(bound.dmp, "uav2d")
    assert f.feasible, f.summary()
    assert f.check("speed").maximum <= 0.6 * (1 - LIMIT_MARGIN / 2) + 1e-9
    assert f.check("turn_rate").maximum <= math.pi / 4 * (1 - LIMIT_MARGIN / 2) + 1e-9
    assert bound.limits is not None and bound.limits["feasible"] and bound.limits["rounds"] >= 1
    assert bound.limits["system"] == "uav2d"
    # It pays for it with accuracy, but stays close: a few centimetres where the lag is.
    assert free.rmse is not None and bound.rmse is not None
    assert np.all(bound.rmse >= free.rmse - 1e-12)
    assert bound.rmse[0] < 0.05 and bound.rmse[1] < 0.05


def test_a_demonstration_within_the_limits_is_fitted_as_without_them() -> None:
    t = np.linspace(0.0, 6.0, 301)
    s = t / 6.0
    m = 10 * s**3 - 15 * s**4 + 6 * s**5
    y = np.c_[m, np.zeros_like(m), np.zeros_like(m)]  # 1 m straight ahead, peak 0.31 m/s
    free = fit_dmp(t, y, params=DMPParams(n_basis=20), state_names=NAMES)
    bound = fit_dmp(t, y, params=DMPParams(n_basis=20), state_names=NAMES, limits="uav2d")
    assert bound.limits is not None and bound.limits["rounds"] == 0
    np.testing.assert_array_equal(bound.dmp.weights, free.dmp.weights)


def test_limits_need_the_trajectory_fit_and_a_known_vehicle() -> None:
    t, y = _full_speed_turn()
    assert LIMIT_FIT_SYSTEMS == ("uav2d",)
    with pytest.raises(ValidationError, match="limits"):
        fit_dmp(t, y, method="forcing", state_names=NAMES, limits="uav2d")
    with pytest.raises(UnknownNameError, match="limits"):
        fit_dmp(t, y, state_names=NAMES, limits="boat")
    with pytest.raises(ValidationError, match="state_names"):
        fit_dmp(t, y, state_names=("a", "b", "c"), limits="uav2d")
