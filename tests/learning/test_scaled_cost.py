"""Eq. 47 scaled by the primitive: the same magnitude whatever the formulation or units; limits as a penalty."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim import ValidationError
from aeroprim.learning import LinearRoller, ScaledEq47Cost, Trajectories, ViaPointCost, WithLimits
from aeroprim.primitives import DMPParams, fit_dmp


def _reach(form: str, amplitude: float, duration: float):  # type: ignore[no-untyped-def]
    t = np.linspace(0.0, duration, 201)
    s = t / duration
    return fit_dmp(t, amplitude * (10 * s**3 - 15 * s**4 + 6 * s**5),
                   params=DMPParams(n_basis=10, formulation=form)).dmp  # type: ignore[arg-type]


def _cost(dmp, cost):  # type: ignore[no-untyped-def]
    roller = LinearRoller.build(dmp, 0.01)
    traj, _ = roller.roll_projected(np.asarray(dmp.weights)[None])
    control = 0.5 * cost.control_weight * float(roller.step_weights.sum()) * float(np.sum(dmp.weights**2))
    terms = cost(traj)
    return float(terms.total()[0]), control


@settings(max_examples=15, deadline=None)
@given(form=st.sampled_from(["ijspeert2013", "perk2022"]), amplitude=st.floats(0.01, 100.0),
       duration=st.floats(0.5, 20.0))
def test_the_imitated_reach_costs_the_same_whatever_its_units_and_formulation(form: str, amplitude: float,
                                                                                duration: float) -> None:
    dmp = _reach(form, amplitude, duration)
    running, control = _cost(dmp, ScaledEq47Cost.for_primitive(dmp))
    # minimum jerk: mean (yd / V)^2 = 900 / 630, so the velocity term is 0.5 * 1000 * 1.43 = 714 (rollout from
    # rest imitates it closely) and the control term 0.5 R ||w||^2 / W^2 = 0.5 for one dimension.
    assert running == pytest.approx(0.5 * 1000 * 900 / 630, rel=0.03)
    assert control == pytest.approx(0.5, rel=1e-2)


def test_the_penalty_is_zero_inside_the_limits_and_grows_outside() -> None:
    t = np.linspace(0.0, 1.0, 101)
    dt = np.full(101, 0.01)
    y = np.zeros((2, 101, 3))
    yd = np.zeros((2, 101, 3))
    yd[0, :, 0] = 0.5  # 0.5 m/s along the heading: within 0.6 m/s
    yd[1, :, 0] = 0.9  # 50 % over
    traj = Trajectories(t=t, y=y, yd=yd, ydd=np.zeros_like(y), goal=np.zeros(3), step_weights=dt)
    cost = ScaledEq47Cost(position_scale=(1.0, 1.0, 1.0), duration=1.0, weight_scale=1.0, q=0.0, terminal=0.0,
                          system="uav2d", state_names=("x", "y", "beta"), limit_weight=100.0)
    total = cost(traj).total()
    assert total[0] == 0.0
    assert total[1] == pytest.approx(100.0 * 0.5**2 * 1.01)  # (0.3 / 0.6)^2 over 101 steps of 0.01
    via = WithLimits(ViaPointCost(point=(0.0, 0.0, 0.0), time=0.5), system="uav2d", duration=1.0,
                     state_names=("x", "y", "beta"), limit_weight=100.0)
    assert via(traj).total()[1] == pytest.approx(total[1])


def test_bad_scales_are_refused() -> None:
    with pytest.raises(ValidationError, match="position_scale"):
        ScaledEq47Cost(position_scale=(0.0,), duration=1.0, weight_scale=1.0)
    with pytest.raises(ValidationError, match="system"):
        ScaledEq47Cost(position_scale=(1.0,), duration=1.0, weight_scale=1.0, system="boat")


def _lateral_batch() -> tuple[Trajectories, Trajectories]:
    """A reference sliding sideways at 0.3 m/s (infeasible) and what a unicycle flies instead (no lateral speed)."""
    t = np.linspace(0.0, 1.0, 101)
    dt = np.full(101, 0.01)
    y = np.zeros((1, 101, 3))
    ref_yd = np.zeros((1, 101, 3))
    ref_yd[0, :, 1] = 0.3  # along y with heading 0: all of it lateral
    flown_yd = np.zeros((1, 101, 3))
    flown_yd[0, :, 0] = 0.3  # along its heading
    ref = Trajectories(t=t, y=y, yd=ref_yd, ydd=np.zeros_like(y), goal=np.zeros(3), step_weights=dt)
    flown = Trajectories(t=t, y=y, yd=flown_yd, ydd=np.zeros_like(y), goal=np.zeros(3), step_weights=dt)
    return ref, flown


def test_closed_loop_trajectories_are_penalized_on_the_reference_they_were_asked_to_fly() -> None:
    from aeroprim.learning import ClosedLoopTrajectories

    ref, flown = _lateral_batch()
    cost = ScaledEq47Cost(position_scale=(1.0, 1.0, 1.0), duration=1.0, weight_scale=1.0, q=0.0, terminal=0.0,
                          system="uav2d", state_names=("x", "y", "beta"), limit_weight=100.0, limit_norm="exact")
    assert cost(flown).total()[0] == 0.0  # what the vehicle flies has no lateral velocity
    closed = ClosedLoopTrajectories(t=flown.t, y=flown.y, yd=flown.yd, ydd=flown.ydd, goal=flown.goal,
                                    step_weights=flown.step_weights, reference=ref)
    e = (0.3 - 0.06) / 0.06  # relative excess over the 0.06 m/s lateral tolerance
    assert cost(closed).total()[0] == pytest.approx(100.0 * (e + e**2) * 1.01)
    assert cost(closed).total()[0] == pytest.approx(cost(ref).total()[0])


@settings(max_examples=25, deadline=None)
@given(speed=st.floats(0.3, 0.7), margin=st.floats(0.0, 0.4))
def test_the_margin_starts_the_penalty_inside_the_limit(speed: float, margin: float) -> None:
    t = np.linspace(0.0, 1.0, 11)
    yd = np.zeros((1, 11, 3))
    yd[0, :, 0] = speed  # along the heading: speed only
    traj = Trajectories(t=t, y=np.zeros_like(yd), yd=yd, ydd=np.zeros_like(yd), goal=np.zeros(3),
                        step_weights=np.full(11, 0.1))
    cost = ScaledEq47Cost(position_scale=(1.0, 1.0, 1.0), duration=1.0, weight_scale=1.0, q=0.0, terminal=0.0,
                          system="uav2d", state_names=("x", "y", "beta"), limit_weight=1.0, limit_margin=margin)
    over = max(0.0, speed - (1.0 - margin) * 0.6) / 0.6
    assert cost(traj).total()[0] == pytest.approx(over**2 * 1.1, abs=1e-12)
    with pytest.raises(ValidationError, match="limit_margin"):
        ScaledEq47Cost(position_scale=(1.0,), duration=1.0, weight_scale=1.0, limit_margin=0.5)
