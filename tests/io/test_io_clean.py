"""The cleaning steps: time order, windows, NaN policies, gaps, resampling, each with its report entry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim import DataError, UnknownNameError, ValidationError
from aeroprim.io._clean import clean_series, nonfinite_runs
from aeroprim.io._window import parse_window

ALL = (-math.inf, math.inf)


def _kinds(cleaned: object) -> list[str]:
    return [d.kind for d in cleaned.report]  # type: ignore[attr-defined]


def test_parse_window() -> None:
    assert parse_window("18.5:27.5") == (18.5, 27.5)
    assert parse_window(":3") == (-math.inf, 3.0)
    assert parse_window("2:") == (2.0, math.inf)
    assert parse_window((1, None)) == (1.0, math.inf)
    assert parse_window(None) == ALL
    for bad in ("5:2", "a:b", "1:2:3", "3:3"):
        with pytest.raises(ValidationError, match="window"):
            parse_window(bad)


def test_nonfinite_runs() -> None:
    assert nonfinite_runs(np.array([np.nan, 1, np.inf, np.nan, 2, np.nan])) == [(0, 1), (2, 4), (5, 6)]
    assert nonfinite_runs(np.ones(3)) == []


def test_sorting_and_duplicates_are_repaired_and_reported() -> None:
    t = np.array([0.0, 0.1, 0.3, 0.2, 0.4, 0.4, 0.5, np.nan])
    v = np.arange(8.0)[:, None]
    out = clean_series(t, v, ["a"], window=ALL)
    np.testing.assert_array_equal(out.t, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_array_equal(out.values[:, 0], [0, 1, 3, 2, 4, 6])  # first of the duplicates kept
    assert _kinds(out) == ["nonfinite_time", "non_monotonic", "duplicate_timestamps"]
    assert out.report[1].action == "sorted" and out.report[2].count == 1


def test_empty_window_is_refused_with_the_data_span() -> None:
    t = np.linspace(0, 1, 11)
    with pytest.raises(DataError, match=r"window \[5, 6\] s .* holds 0 sample.*covers \[0.000, 1.000\]"):
        clean_series(t, t[:, None], ["a"], window=(5.0, 6.0), what="topic")


def test_nan_policies() -> None:
    t = np.linspace(0.0, 1.0, 11)
    v = np.stack([2 * t + 1, -t], axis=1)
    v[0, 0] = np.nan  # leading run in column a
    v[4:6, 1] = np.nan  # interior run in column b
    with pytest.raises(
        DataError, match=r"^a: 1 NaN/inf sample\(s\) in 1 run\(s\) in the window, the first from t = 0.000 s"
    ):
        clean_series(t, v, ["a", "b"], window=ALL, nan_policy="refuse")
    drop = clean_series(t, v, ["a", "b"], window=ALL, nan_policy="drop")
    np.testing.assert_allclose(drop.t, [0.1, 0.2, 0.3, 0.6, 0.7, 0.8, 0.9, 1.0])
    assert [d.action for d in drop.report if d.kind == "nan_run"] == ["dropped", "dropped"]
    interp = clean_series(t, v, ["a", "b"], window=ALL, nan_policy="interpolate")
    np.testing.assert_allclose(interp.t, t[1:])  # the leading run cannot be interpolated: trimmed
    np.testing.assert_allclose(interp.values[:, 1], -t[1:], atol=1e-15)  # linear data: exact
    assert {(d.field, d.action) for d in interp.report if d.kind == "nan_run"} == {
        ("a", "trimmed"),
        ("b", "interpolated"),
    }
    with pytest.raises(UnknownNameError, match="nan_policy"):
        clean_series(t, v, ["a", "b"], window=ALL, nan_policy="ignore")


def test_nan_outside_the_window_is_no_defect() -> None:
    t = np.linspace(0.0, 1.0, 11)
    v = t.copy()[:, None]
    v[:3] = np.nan
    out = clean_series(t, v, ["a"], window=(0.3, 1.0))
    assert out.report == () and out.t[0] == pytest.approx(0.3)


def test_gaps_reported_with_auto_and_given_threshold() -> None:
    t = np.concatenate([np.arange(0, 1, 0.01), np.arange(1.2, 2, 0.01)])
    out = clean_series(t, t[:, None], ["a"], window=ALL)
    (gap,) = [d for d in out.report if d.kind == "gap"]
    assert gap.t_start == pytest.approx(0.99) and gap.t_end == pytest.approx(1.2)
    assert [d.kind for d in clean_series(t, t[:, None], ["a"], window=ALL, max_gap=0.5).report] == []


@given(st.floats(1.0, 200.0), st.floats(-5, 5), st.floats(-3, 3))
def test_resampling_a_line_is_exact_on_a_uniform_grid(rate: float, a: float, b: float) -> None:
    t = np.sort(np.random.default_rng(1).uniform(0, 3, 40))
    t = np.unique(t)
    out = clean_series(t, (a + b * t)[:, None], ["a"], window=ALL, resample_hz=rate)
    if out.t.size > 2:
        np.testing.assert_allclose(np.diff(out.t), 1 / rate, rtol=1e-9)
    assert out.t[0] == t[0] and out.t[-1] <= t[-1] + 1e-12
    np.testing.assert_allclose(out.values[:, 0], a + b * out.t, atol=1e-9)
    assert _kinds(out)[-1] == "resampled"


def test_angles_are_unwrapped_before_interpolation() -> None:
    t = np.linspace(0, 1, 11)
    yaw = np.angle(np.exp(1j * (3.0 + 0.5 * t)))  # wraps from +pi to -pi near t = 0.28
    yaw[5] = np.nan
    out = clean_series(t, yaw[:, None], ["yaw"], window=ALL, nan_policy="interpolate", angle_columns=[0])
    np.testing.assert_allclose(out.values[:, 0], 3.0 + 0.5 * t, atol=1e-12)
