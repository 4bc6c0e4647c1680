"""The sample-and-hold's sawtooth: how long the held command has been held, integrated over each step."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.analysis._hold_bound import sawtooth_integrals


@settings(max_examples=60, deadline=None)
@given(st.floats(1e-5, 0.05), st.integers(1, 400), st.floats(1e-4, 0.01))
def test_the_sawtooth_integrals_bound_the_held_time(period: float, n: int, h: float) -> None:
    """Against a fine midpoint sum of ``t - floor(t / P) P`` over each step: never below it (beyond the sum's
    own error) and within 1e-5 of ``h P``; their sum is ``F(n h)`` (whole periods ``P^2 / 2`` each)."""
    saw = sawtooth_integrals(n, h, period)
    t_end = n * h
    k = np.floor(t_end / period)
    whole = k * period * period / 2 + (t_end - k * period) ** 2 / 2
    assert saw.shape == (n,) and np.all(saw >= 0)
    late = (t_end / period + 1) * 2.3e-16 * t_end  # how late RotorPy's summed clock may sample
    assert np.sum(saw) >= whole * (1 - 1e-9) and np.sum(saw) <= whole * (1 + 1e-6) + n * h * (2e-6 * period + late)
    for j in np.unique(np.linspace(0, n - 1, 5).astype(int)):
        m = 4000
        ts = j * h + (np.arange(m) + 0.5) * (h / m)
        ref = float(np.sum(ts - np.floor(ts / period) * period) * (h / m))
        err = (h / m) * period * (h / period + 2)  # a midpoint sum is off by (h / m) P per jump of the sawtooth
        assert saw[j] >= ref - err and saw[j] <= ref + err + h * (2e-6 * period + late)


def test_a_period_dividing_the_step_holds_half_of_it_on_average() -> None:
    """When ``P`` divides ``h`` the held time averages ``P / 2``: each step's integral is ``h P / 2``."""
    saw = sawtooth_integrals(10, 0.0025, 0.0025 / 50)
    np.testing.assert_allclose(saw, 0.0025 * 0.0025 / 50 / 2, rtol=1e-5)
    longer = sawtooth_integrals(8, 0.0025, 0.01)  # a period of 4 steps: (2j + 1) h^2 / 2 in step j of it
    np.testing.assert_allclose(longer[:4], [(2 * j + 1) * 0.0025 ** 2 / 2 for j in range(4)], rtol=1e-5)
    np.testing.assert_allclose(longer[4:], longer[:4], rtol=1e-5)
