"""The primitive's flat outputs enclosed over time intervals from its closed form (no samples)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from aeroprim.analysis._flat_enclosure import enclose_flat, forcing_jets
from aeroprim.analysis._interval import Interval
from aeroprim.primitives import forcing_derivatives, rollout_flat
from aeroprim.sim import minsnap_primitives


@pytest.fixture(scope="module")
def primitives() -> list[Any]:
    fits = minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]),
                              np.array([[1.2, 0.8, 1.8, 0.3], [-0.7, 1.5, 0.6, -1.0], [2.0, -0.4, 1.2, 0.8]]),
                              v_avg=1.0)
    dmps = [f.dmp for f in fits]
    perk = dmps[0].with_(params=replace(dmps[0].params, formulation="perk2022"))  # same weights, other system
    return [*dmps, perk]


def _solution(dmp: Any, t0: float, h: float, state: list[np.ndarray], times: np.ndarray) -> list[np.ndarray]:
    """The transformation system through the tabulated state at ``t0``, integrated to 1e-13 (DOP853) with the
    forcing's closed-form derivatives: y, y', y'', y''' and y'''' at ``times``, each (len(times), n_dims)."""
    p, tau = dmp.params, dmp.duration
    az, bz = p.alpha_z, p.beta
    n = state[0].size

    def snap(t: float, y2: np.ndarray, y3: np.ndarray) -> np.ndarray:
        f = forcing_derivatives(dmp, np.array([t]))
        if p.formulation == "perk2022":
            return np.asarray((-az * bz * y2 - az * tau * y3 + az * f[2][0] + tau * f[3][0]) / tau**2)
        return np.asarray((-az * bz * y2 - az * tau * y3 + f[2][0]) / tau**2)

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        y = z.reshape(4, n)
        return np.concatenate([y[1], y[2], y[3], snap(t, y[2], y[3])])

    sol = solve_ivp(rhs, (t0, t0 + h), np.concatenate(state[:4]), method="DOP853", t_eval=times, rtol=1e-13,
                    atol=1e-14)
    y = sol.y.T.reshape(times.size, 4, n)
    return [y[:, k] for k in range(4)] + [np.asarray([snap(t, a, b) for t, a, b in zip(times, y[:, 2], y[:, 3],
                                                                                          strict=True)])]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 3), st.floats(0.0, 1.2), st.sampled_from([0.0025, 0.005, 0.02]))
def test_the_hulls_contain_the_solution_between_the_grid_points(primitives: list[Any], which: int,
                                                                 frac: float, h: float) -> None:
    dmp = primitives[which]
    table = rollout_flat(dmp, h, t_end=1.25 * dmp.duration)
    i = min(int(frac * dmp.duration / h), table.t.size - 2)
    start = [table.derivative(m)[i] for m in range(5)]
    enc = enclose_flat(dmp, table.t[i:i + 1], h, [v[None] for v in start])
    times = table.t[i] + np.linspace(0.0, h, 41)
    exact = _solution(dmp, float(table.t[i]), h, start, times)
    for m in range(5):
        hull = enc.hull(m)
        scale = 1e-10 * (1.0 + np.abs(exact[m]).max(axis=0))  # the integrator's own error
        assert np.all(hull.lo[0] <= exact[m].min(axis=0) + scale), m
        assert np.all(exact[m].max(axis=0) <= hull.hi[0] + scale), m
        assert np.all(enc.over[m].contains(hull.lo) & enc.over[m].contains(hull.hi)), m


def test_a_shifted_reference_is_caught(primitives: list[Any]) -> None:
    """The hull is not just wide: the solution through a state moved by a little more than the hull's width
    leaves it (so a broken table or a wrong derivative would be seen)."""
    dmp, h = primitives[0], 0.005
    table = rollout_flat(dmp, h, t_end=1.25 * dmp.duration)
    i = table.t.size // 3
    start = [table.derivative(m)[i] for m in range(5)]
    hull = enclose_flat(dmp, table.t[i:i + 1], h, [v[None] for v in start]).hull(2)
    width = hull.hi[0] - hull.lo[0]
    moved = [start[0], start[1], start[2] + 1.01 * width, start[3], start[4]]
    exact = _solution(dmp, float(table.t[i]), h, moved, table.t[i] + np.linspace(0.0, h, 11))
    assert np.all(~hull.contains(exact[2][0]))


def test_the_hulls_are_close_to_the_sampled_ranges(primitives: list[Any]) -> None:
    """Over the whole maneuver on 5 ms intervals (what the certificate uses): velocity and acceleration hulls
    are at most 1.1x and 1.6x the range of 21 samples per interval in the median (measured 1.004x and 1.02x on
    the first primitive, p95 1.09x and 1.54x, worst 7.7x and 16x, in the first 0.25 s)."""
    dmp, h, sub = primitives[0], 0.005, 20
    table = rollout_flat(dmp, h, t_end=1.25 * dmp.duration)
    k = table.t.size - 1
    enc = enclose_flat(dmp, table.t[:k], h, [table.derivative(m)[:k] for m in range(5)])
    dense = rollout_flat(dmp, t=np.linspace(0.0, k * h, k * sub + 1))
    idx = np.arange(k)[:, None] * sub + np.arange(sub + 1)[None, :]
    for m, limit in ((1, 1.1), (2, 1.6)):
        v = dense.derivative(m)[idx]
        sampled = v.max(axis=1) - v.min(axis=1)
        hull = enc.hull(m)
        ratio = (hull.hi - hull.lo) / np.maximum(sampled, 1e-12)
        assert float(np.median(ratio)) <= limit, m
        assert np.all(hull.lo <= v.min(axis=1) + 1e-8) and np.all(v.max(axis=1) <= hull.hi + 1e-8), m


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 3), st.floats(0.0, 1.2), st.floats(1e-4, 0.02))
def test_forcing_jets_contain_the_closed_form(primitives: list[Any], which: int, frac: float, h: float) -> None:
    dmp = primitives[which]
    t0 = frac * dmp.duration
    jets = forcing_jets(dmp, Interval(np.array([t0]), np.array([t0 + h])), 3)
    exact = forcing_derivatives(dmp, np.linspace(t0, t0 + h, 33))
    for n in range(4):
        assert np.all(jets[n].lo[0] <= exact[n].min(axis=0)) and np.all(exact[n].max(axis=0) <= jets[n].hi[0]), n
