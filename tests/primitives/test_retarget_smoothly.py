"""A goal change without the acceleration step: the same start (position, velocity, acceleration), the new goal."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._errors import IncompatibleError
from aeroprim.primitives import DMP, DMPParams, fit_dmp, retarget_smoothly, rollout_flat


def _hop() -> DMP:
    """Out and back in z (amplitude 0.2 m of a 1.2 m range: not scaled), 1 m in x (scaled), nothing in y."""
    t = np.linspace(0.0, 4.0, 401)
    s = t / 4.0
    smooth = s**3 * (10 - 15 * s + 6 * s**2)  # rest to rest
    y = np.column_stack([smooth, 0.0 * t, np.sin(np.pi * smooth) + 0.2 * smooth])
    return fit_dmp(t, y, params=DMPParams(n_basis=30)).dmp


HOP = _hop()


@settings(max_examples=25, deadline=None)
@given(shift=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3))
def test_the_start_is_kept_and_the_goal_reached(shift: list[float]) -> None:
    goal = np.asarray(HOP.goal) + np.asarray(shift)
    smooth, plain = retarget_smoothly(HOP, goal), HOP.with_(goal=goal)
    np.testing.assert_array_equal(smooth.goal, goal)
    a, b, own = (rollout_flat(d, 0.01, t_end=1.25 * HOP.duration) for d in (smooth, plain, HOP))
    scale = 1.0 + float(np.max(np.abs(own.ydd)))
    # where the forcing does not scale (y and z here) the acceleration at the start is the primitive's own,
    # whatever the goal; the plain goal change jumps there by alpha_z beta_z dg / tau^2
    np.testing.assert_allclose(a.y[0], own.y[0], atol=1e-12)
    np.testing.assert_allclose(a.yd[0], own.yd[0], atol=1e-12)
    np.testing.assert_allclose(a.ydd[0, 1:], own.ydd[0, 1:], atol=1e-9 * scale)
    k = HOP.params.alpha_z * HOP.params.beta / HOP.duration**2
    np.testing.assert_allclose(b.ydd[0, 1:] - own.ydd[0, 1:], k * np.asarray(shift)[1:], rtol=1e-9, atol=1e-9)
    # the x dimension scales: there both goal changes are the same primitive
    np.testing.assert_array_equal(smooth.weights[0], plain.weights[0])
    np.testing.assert_allclose(a.y[:, 0], b.y[:, 0], atol=1e-12)
    # and it gets there: within the DMP's own end error, scaled by the move
    end_own = np.abs(own.y[-1] - np.asarray(HOP.goal))
    assert np.all(np.abs(a.y[-1] - goal) <= end_own + 1e-3 * (1.0 + np.abs(np.asarray(shift))))


def test_no_move_is_the_primitive_itself() -> None:
    same = retarget_smoothly(HOP, HOP.goal)
    np.testing.assert_array_equal(same.weights, HOP.weights)


def test_the_paper_formulation_is_refused() -> None:
    t = np.linspace(0.0, 1.0, 101)
    dmp = fit_dmp(t, np.column_stack([t, t**2]), params=DMPParams(n_basis=10, formulation="perk2022")).dmp
    with pytest.raises(IncompatibleError, match="ijspeert2013"):
        retarget_smoothly(dmp, [2.0, 2.0])
