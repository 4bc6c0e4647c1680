"""The quadrotor + SE3Control loop's enclosures hold the Jacobians, Hessians and thrusts at every point of a box."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._errors import ValidationError
from aeroprim.analysis._interval import Interval
from aeroprim.analysis._quadrotor_certificate import _rotorpy_gains, _SE3ClosedLoop
from aeroprim.analysis._quadrotor_enclosure import SE3Gains, enclose_hessian, enclose_loop
from aeroprim.systems import quadrotor_params


class _Ref:  # a constant reference for the loop's own (numpy) field
    def update(self, _t: float) -> dict[str, object]:
        return {}


def _loop() -> tuple[_SE3ClosedLoop, SE3Gains]:
    p = quadrotor_params("crazyflie")
    gains = _rotorpy_gains(p)
    return _SE3ClosedLoop(p, _Ref(), gains), SE3Gains.of(p, gains)


LOOP, GAINS = _loop()
HALF = np.repeat([0.03, 0.05, 0.006, 0.2], 3)


def _case(seed: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    yaw = float(rng.uniform(-3, 3))
    ref = {"x": rng.normal(size=3), "x_dot": rng.normal(size=3), "x_ddot": 2.0 * rng.normal(size=3),
           "yaw": np.asarray(yaw), "yaw_dot": np.asarray(float(rng.normal()))}
    s = np.array([0.0, 0.0, np.tan(yaw / 4)]) + 0.05 * rng.normal(size=3)
    x = np.concatenate([ref["x"] + 0.05 * rng.normal(size=3), ref["x_dot"] + 0.1 * rng.normal(size=3), s,
                        rng.normal(size=3)])
    return x, ref


def _point(v: np.ndarray) -> Interval:
    """A degenerate interval of batch size 1: (3,) -> (1, 3), a scalar -> (1,)."""
    return Interval.of(np.asarray(v, dtype=float).reshape(1, -1) if np.ndim(v) else np.array([float(v)]))


def _enclose(x: np.ndarray, ref: dict[str, np.ndarray], half: np.ndarray, hessian: bool = False) -> object:
    c = np.concatenate([x[:3] - ref["x"], x[3:6] - ref["x_dot"], x[6:]])
    box = Interval.of((c - half)[None], (c + half)[None])
    args = (box[:, 0:3], box[:, 3:6], box[:, 6:9], box[:, 9:12], _point(ref["x_ddot"]), _point(ref["x_dot"]),
            _point(ref["yaw"]), _point(ref["yaw_dot"]))
    return enclose_hessian(GAINS, *args) if hessian else enclose_loop(GAINS, *args)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_at_a_point_the_enclosure_is_the_jacobian(seed: int) -> None:
    x, ref = _case(seed)
    enc = _enclose(x, ref, np.zeros(12))
    jac = LOOP.jac(x, ref)  # central differences
    scale = np.abs(jac).max()
    np.testing.assert_allclose(enc.jacobian.mid[0], jac, atol=1e-6 * scale)  # type: ignore[attr-defined]
    assert float(np.max(enc.jacobian.rad)) < 1e-9 * scale  # type: ignore[attr-defined]
    np.testing.assert_allclose(enc.field.mid[0], LOOP.field(x, ref), atol=1e-12 * scale)  # type: ignore[attr-defined]
    hess = _enclose(x, ref, np.zeros(12), hessian=True).mid[0]  # type: ignore[attr-defined]
    eps = 1e-5
    for k in (2, 6, 11):
        d = np.zeros(12)
        d[k] = eps
        fd = (LOOP.jac(x + d, ref, step=1e-4) - LOOP.jac(x - d, ref, step=1e-4)) / (2 * eps)
        np.testing.assert_allclose(hess[:, :, k], fd, atol=1e-4 * max(1.0, np.abs(fd).max()))


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 10_000))
def test_the_enclosure_holds_every_jacobian_and_thrust_in_the_cell(seed: int, draw: int) -> None:
    x, ref = _case(seed)
    enc = _enclose(x, ref, HALF)
    hess = _enclose(x, ref, HALF, hessian=True)
    rng = np.random.default_rng(draw)
    for d in HALF * rng.uniform(-1, 1, size=(4, 12)):
        point = _enclose(x + d, ref, np.zeros(12))
        jac = point.jacobian.mid[0]  # type: ignore[attr-defined]
        assert np.all(enc.jacobian.lo[0] <= jac) and np.all(jac <= enc.jacobian.hi[0])  # type: ignore[attr-defined]
        thrust = point.rotor_thrusts.mid[0]  # type: ignore[attr-defined]
        assert np.all(enc.rotor_thrusts.contains(thrust))  # type: ignore[attr-defined]
        h = _enclose(x + d, ref, np.zeros(12), hessian=True).mid[0]  # type: ignore[attr-defined]
        assert np.all(hess.lo[0] <= h) and np.all(h <= hess.hi[0])  # type: ignore[attr-defined]


def test_the_rotor_thrusts_are_the_controllers() -> None:
    x, ref = _case(3)
    enc = _enclose(x, ref, np.zeros(12))
    np.testing.assert_allclose(enc.rotor_thrusts.mid[0], LOOP.rotor_thrusts(x, ref), rtol=1e-12,  # type: ignore[attr-defined]
                               atol=1e-15)


def test_the_position_rows_are_exact() -> None:
    x, ref = _case(4)
    j = _enclose(x, ref, HALF).jacobian  # type: ignore[attr-defined]
    assert np.all(j.lo[0, :3] == j.hi[0, :3])
    np.testing.assert_array_equal(j.lo[0, :3, 3:6], np.eye(3))


@pytest.mark.parametrize("hessian", [False, True])
def test_a_box_with_downward_thrust_demand_is_refused(hessian: bool) -> None:
    x, ref = _case(5)
    ref = {**ref, "x_ddot": np.array([0.0, 0.0, -3.0 * GAINS.gravity])}  # F_des_z < 0 over the whole box
    with pytest.raises(ValidationError, match="thrust demand"):
        _enclose(x, ref, HALF, hessian=hessian)
