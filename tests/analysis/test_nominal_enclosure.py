"""The quadrotor certificate's nominal: a known curve whose defect is bounded, so the true nominal is bounded."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.analysis._nominal_enclosure import defect_bounds, nominal_curve
from aeroprim.analysis._quadrotor_certificate import (
    _drift,
    _nominal,
    _reference_hulls,
    _reference_table,
    _rotorpy_gains,
    _SE3ClosedLoop,
)
from aeroprim.analysis._quadrotor_enclosure import SE3Gains
from aeroprim.sim import PrimitiveTrajectory, minsnap_primitives
from aeroprim.systems import quadrotor_params

_H = 0.0025  # the certificate's RK4 step
_STEPS = 80  # the first 0.2 s: the attitude's start-up transient, where the defect is largest


@pytest.fixture(scope="module")
def setup() -> dict[str, Any]:
    dmp = minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]), np.array([[1.2, 0.8, 1.8, 0.3]]), v_avg=1.0,
                             duration=3.0)[0].dmp
    p = quadrotor_params("crazyflie")
    gains = _rotorpy_gains(p)
    ref = PrimitiveTrajectory(dmp, _H / 2)
    loop = _SE3ClosedLoop(p, ref, gains)
    first = ref.update(0.0)
    x0 = np.concatenate([first["x"], first["x_dot"], [0.0, 0.0, np.tan(float(first["yaw"]) / 4.0)], np.zeros(3)])
    table = _reference_table(ref)
    xs = _nominal(loop, table, x0, _STEPS, _H)
    r = {k: v[: 2 * _STEPS + 1 : 2] for k, v in table.items()}
    _, enc = _reference_hulls(dmp, ref, _H, _STEPS, 2)
    return {"dmp": dmp, "loop": loop, "xs": xs, "r": r, "enc": enc, "ref": ref, "x0": x0,
            "gains": SE3Gains.of(p, gains), "yaw": float(first["yaw"])}


def _sampled_defect(s: dict[str, Any], curve: Any, sub: int = 16) -> np.ndarray:
    """``|p'(t) - F(p(t), t)|`` at ``sub + 1`` times of every step (the reference exact there), (N, 12)."""
    n = curve.coef.shape[0]
    tau = np.linspace(0.0, _H, sub + 1)
    powers = tau[:, None] ** np.arange(4)[None, :]  # (sub+1, 4)
    dpow = np.concatenate([np.zeros((sub + 1, 1)), powers[:, :3] * np.arange(1, 4)[None, :]], axis=1)
    p = np.einsum("sk,nkj->nsj", powers, curve.coef)
    dp = np.einsum("sk,nkj->nsj", dpow, curve.coef)
    times = (np.arange(n)[:, None] * _H + tau[None, :]).ravel()
    rows = [s["ref"].update(float(t)) for t in times]
    ref = {k: np.asarray([row[k] for row in rows]).reshape(n, sub + 1, *np.shape(rows[0][k]))
           for k in ("x", "x_dot", "x_ddot", "yaw", "yaw_dot")}
    return np.asarray(np.abs(dp - s["loop"].field(p, ref)).max(axis=1))


def test_the_defect_bound_holds_between_the_nodes(setup: dict[str, Any]) -> None:
    s = setup
    curve = nominal_curve(s["xs"], s["loop"].field(s["xs"], s["r"]), _H)
    centre, bound = defect_bounds(s["gains"], curve, s["enc"], s["ref"].pos_idx, s["ref"].yaw_idx, s["yaw"])
    sampled = _sampled_defect(s, curve)
    assert np.all(sampled <= bound + 1e-9 * (1.0 + np.abs(bound)))
    ratio = bound[:, 9:] / np.maximum(sampled[:, 9:], 1e-12)  # the bound is of a tiny defect, so it is loose:
    assert float(np.median(ratio)) <= 300.0  # measured 102x in the median for the body rates (3300x at worst)
    errors = np.concatenate([s["xs"][:, :3] - s["r"]["x"], s["xs"][:, 3:6] - s["r"]["x_dot"], s["xs"][:, 6:]], 1)
    assert np.all(centre.contains(errors[:-1]) & centre.contains(errors[1:]))  # the hull holds the nodes


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000), st.floats(1e-5, 1e-3))
def test_a_broken_nominal_is_caught(setup: dict[str, Any], seed: int, size: float) -> None:
    """Nodes moved off the solution (by up to 1 mm, 1 mm/s, ...): the bound still holds the (now large) defect,
    so the drift it gives grows past what the true nominal's curve gets."""
    s = setup
    xs = s["xs"] + size * np.random.default_rng(seed).normal(size=s["xs"].shape)
    curve = nominal_curve(xs, s["loop"].field(xs, s["r"]), _H)
    _, bound = defect_bounds(s["gains"], curve, s["enc"], s["ref"].pos_idx, s["ref"].yaw_idx, s["yaw"])
    sampled = _sampled_defect(s, curve, sub=8)
    assert np.all(sampled <= bound + 1e-9 * (1.0 + np.abs(bound)))
    good = nominal_curve(s["xs"], s["loop"].field(s["xs"], s["r"]), _H)
    _, clean = defect_bounds(s["gains"], good, s["enc"], s["ref"].pos_idx, s["ref"].yaw_idx, s["yaw"])
    assert float(np.max(sampled)) > float(np.max(clean))  # the broken curve's defect is seen


def test_the_true_nominal_stays_within_the_drift(setup: dict[str, Any]) -> None:
    """A 16x finer RK4 integration (a stand-in for the true nominal) stays within the drift of the curve, in
    the box-scaled identity metric at the rate 0.1 1/s."""
    s = setup
    curve = nominal_curve(s["xs"], s["loop"].field(s["xs"], s["r"]), _H)
    _, bound = defect_bounds(s["gains"], curve, s["enc"], s["ref"].pos_idx, s["ref"].yaw_idx, s["yaw"])
    half = np.repeat([0.005, 0.015, np.tan(0.006 / 4.0), 0.3], 3)
    theta = np.diag(1.0 / half)
    # the loop contracts in this metric at some rate; the argument needs one: take 0.1 1/s and check what it gives
    drift = _drift(np.linalg.norm(np.abs(theta) @ bound.T, axis=0), 0.1, _H)
    fine_ref = PrimitiveTrajectory(s["dmp"], _H / 32)
    fine_loop = _SE3ClosedLoop(quadrotor_params("crazyflie"), fine_ref, _rotorpy_gains(quadrotor_params("crazyflie")))
    fine = _nominal(fine_loop, _reference_table(fine_ref), s["x0"], _STEPS * 16, _H / 16)[::16]
    dist = np.linalg.norm((fine - s["xs"]) @ theta.T, axis=1)
    assert np.all(dist <= drift)
    assert float(dist.max()) > 0.0
