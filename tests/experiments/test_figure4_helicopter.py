"""The paper's Figure 4: combined helicopter primitives reach 16.7 deg and are tracked."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroprim import ValidationError
from aeroprim.experiments._figure4_helicopter import figure4_helicopter


@pytest.fixture(scope="module")
def fig4():
    return figure4_helicopter()


def test_demonstrations_reach_the_papers_pitch_goals(fig4):
    np.testing.assert_allclose(np.degrees(fig4.demos[:, 0, 0]), [-5.7, -5.7], atol=1e-9)
    np.testing.assert_allclose(np.degrees(fig4.demos[:, -1, 0]), [13.7, 20.3], atol=0.01)
    assert np.all(fig4.demo_fit_rmse < math.radians(0.05))


def test_combined_reference_reaches_16_7_deg_with_the_alpha_the_goals_imply(fig4):
    assert fig4.reference_peak_deg == pytest.approx(16.7, abs=1e-6)
    # the demonstrations settle at their goals without overshoot, so the peak is the combined goal
    assert fig4.alpha[0] == pytest.approx((20.3 - 16.7) / (20.3 - 13.7), abs=1e-3)
    assert fig4.alpha.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(math.degrees(fig4.combined.goal[0]), 16.7, atol=0.01)


def test_helicopter_tracks_the_combined_primitive(fig4):
    assert fig4.achieved_peak_deg == pytest.approx(16.7, abs=0.1)
    assert fig4.pitch_rmse_deg < 0.05 and fig4.pitch_max_error_deg < 0.2
    assert fig4.travel_rmse_deg < 2.0 and fig4.travel_max_error_deg < 5.0
    assert abs(fig4.summary()["final_travel_deg"] - math.degrees(fig4.combined.goal[1])) < 1.0
    assert fig4.n_saturated == 0
    assert fig4.summary()["peak_roll_deg"] <= 30.0 * 1.05


def test_target_outside_the_primitives_is_refused():
    with pytest.raises(ValidationError, match="target_peak_deg"):
        figure4_helicopter(target_peak_deg=25.0, duration=4.0, dt=0.02)


def test_maneuver_shorter_than_its_basis_functions_is_refused_in_the_callers_terms():
    with pytest.raises(ValidationError, match=r"duration: expected at least \(n_basis - 1\) \* dt = 0.29 s"):
        figure4_helicopter(duration=0.05, dt=0.01, n_basis=30)
    with pytest.raises(ValidationError, match=r"duration: expected at least \(n_basis - 1\) \* dt = 0.9 s"):
        figure4_helicopter(duration=0.5, dt=0.1, n_basis=10)
