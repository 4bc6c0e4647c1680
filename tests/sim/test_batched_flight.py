"""Batched RotorPy flights (:func:`aeroprim.sim.fly_many`) against RotorPy's one-by-one flights (:func:`fly`).

Tolerances: the numpy and torch batches integrate by RK4 in one step and by torchdiffeq's ``dopri5``, RotorPy's
single flight by scipy's adaptive ``RK45``; on these draws they agree to about 2e-8 m (numpy) and 3e-9 m (torch)
in flown position. The tests ask for 1e-6 m, 10^4 times below the tubes' radii (0.1-0.2 m), and for the same
exit status and length.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._errors import ValidationError
from aeroprim.io import minsnap_trajectory
from aeroprim.sim import FlightJob, batched_backend_available, fly, fly_many, parse_wind

TOL_M = 1e-6
WIND = "dryden:0.5,0,0,0.3,0.3,0.1"


def _jobs(n: int) -> list[FlightJob]:
    traj = minsnap_trajectory(np.array([[0.0, 0.0, 1.0], [0.8, 0.4, 1.2], [1.2, 1.0, 1.0]]), v_avg=1.0)
    end = float(traj.t_keyframes[-1])
    offsets = np.random.default_rng(3).uniform(-0.05, 0.05, (n, 6))
    return [FlightJob(traj, end + 1.0, end, wind=parse_wind(WIND), seed=10 + i, start_offset=offsets[i])
            for i in range(n)]


@pytest.fixture(scope="module")
def alone() -> list:
    """Two flights flown by RotorPy one at a time (the reference)."""
    return [fly(j.trajectory, "crazyflie", wind=j.wind, dt=0.01, t_final=j.t_final, maneuver_end=j.maneuver_end,
                rng=j.seed, start_offset=j.start_offset) for j in _jobs(2)]


def _agree(batch: list, alone: list) -> None:
    assert len(batch) == len(alone)
    for b, a in zip(batch, alone, strict=True):
        assert b.exit_status == a.exit_status
        assert b.t.shape == a.t.shape
        np.testing.assert_array_equal(b.t, a.t)
        np.testing.assert_array_equal(b.reference, a.reference)
        np.testing.assert_allclose(b.wind_velocity, a.wind_velocity, rtol=0, atol=1e-12)
        assert np.max(np.abs(b.position - a.position)) < TOL_M
        assert np.max(np.abs(b.velocity - a.velocity)) < 10 * TOL_M
        assert abs(b.max_error - a.max_error) < TOL_M
        np.testing.assert_allclose(b.rotor_speeds, a.rotor_speeds, rtol=1e-6)


def test_the_numpy_batch_flies_as_rotorpy_alone(alone: list) -> None:
    _agree(fly_many(_jobs(2), backend="numpy"), alone)


def test_auto_is_the_numpy_batch_and_batches_are_cut_without_changing_a_flight(alone: list) -> None:
    _agree(fly_many(_jobs(2), backend="auto", batch_size=1), alone)


def test_the_pool_in_process_is_fly_itself(alone: list) -> None:
    flights = fly_many(_jobs(2), backend="pool", workers=1)
    for b, a in zip(flights, alone, strict=True):
        np.testing.assert_array_equal(b.position, a.position)


@pytest.mark.skipif(not batched_backend_available(),
                    reason="RotorPy's torch batch needs torch, torchdiffeq and roma (the benchmark environment "
                           ".venv-bench has them; run this file with .venv-bench/bin/python)")
def test_rotorpys_torch_batch_flies_as_rotorpy_alone(alone: list) -> None:
    _agree(fly_many(_jobs(2), backend="torch"), alone)


def test_a_flight_does_not_depend_on_its_batch() -> None:
    jobs = _jobs(3)
    together = fly_many(jobs, backend="numpy")
    alone = fly_many(jobs[1:2], backend="numpy")
    assert np.max(np.abs(together[1].position - alone[0].position)) < 1e-12


def test_bad_jobs_are_refused() -> None:
    with pytest.raises(ValidationError):
        fly_many([object()])  # type: ignore[list-item]
    with pytest.raises(ValidationError):
        fly_many(_jobs(1), backend="gpu")
    assert fly_many([]) == []


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_batched_equations_are_rotorpys(seed: int) -> None:
    """At random states, commands and references: RotorPy's Multirotor state derivative and SE3Control's
    commanded rotor speeds, row by row."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor

    from aeroprim.sim._batched_engine import BatchedQuadrotor
    from aeroprim.systems import quadrotor_params

    p = quadrotor_params("crazyflie").rotorpy
    rng = np.random.default_rng(seed)
    b = 4
    s = np.concatenate([rng.uniform(-2, 2, (b, 3)), rng.uniform(-2, 2, (b, 3)), rng.normal(size=(b, 4)),
                        rng.uniform(-3, 3, (b, 3)), rng.uniform(-2, 2, (b, 3)), rng.uniform(1000, 2500, (b, 4))],
                       axis=1)
    s[:, 6:10] /= np.linalg.norm(s[:, 6:10], axis=1, keepdims=True)
    cmd = rng.uniform(p["rotor_speed_min"], p["rotor_speed_max"], (b, 4))
    flat = {"x": rng.uniform(-2, 2, (b, 3)), "x_dot": rng.uniform(-1, 1, (b, 3)),
            "x_ddot": rng.uniform(-2, 2, (b, 3)), "yaw": rng.uniform(-3, 3, b), "yaw_dot": rng.uniform(-1, 1, b)}
    quad = BatchedQuadrotor(p)
    mine = quad.s_dot(s, cmd)
    speeds = quad.control(s, flat)
    vehicle = Multirotor(p, control_abstraction="cmd_motor_speeds")
    controller = SE3Control(p)
    for i in range(b):
        ref = vehicle._s_dot_fn(0.0, s[i], cmd[i])
        np.testing.assert_allclose(mine[i], ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref)))
        state = {"x": s[i, 0:3], "v": s[i, 3:6], "q": s[i, 6:10], "w": s[i, 10:13]}
        out = controller.update(0.0, state, {k: v[i] for k, v in flat.items()})
        np.testing.assert_allclose(speeds[i], out["cmd_motor_speeds"], rtol=1e-9, atol=1e-9)


def test_positions_only_are_the_flights_positions(alone: list) -> None:
    from aeroprim.sim import fly_positions

    jobs = _jobs(2)
    lean = fly_positions(jobs, backend="numpy")
    full = fly_many(jobs, backend="numpy")
    assert lean.exit_status == tuple(f.exit_status for f in full)
    for i, f in enumerate(full):
        m = f.t.size
        assert lean.steps[i] == m
        np.testing.assert_array_equal(lean.position[i, :m], f.position)
        np.testing.assert_array_equal(lean.reference[i, :m], f.reference)
        np.testing.assert_array_equal(lean.position[i, m:], np.repeat(f.position[-1:], lean.t.size - m, axis=0))
    packed = fly_positions(jobs, backend="pool", workers=1, batch_size=1)
    assert np.max(np.abs(packed.position - lean.position)) < TOL_M


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 5))
def test_minsnap_is_tabulated_as_its_update_gives_it(seed: int, n: int) -> None:
    """RotorPy's MinSnap at RotorPy's loop times (the float sums of dt), at its keyframes, before and after it:
    the batch's table has MinSnap.update's numbers bit for bit."""
    from aeroprim.sim._batched_flight import _loop_times, _tabulate

    rng = np.random.default_rng(seed)
    steps = rng.choice([-1.0, 1.0], (n - 1, 3)) * rng.uniform(0.3, 1.0, (n - 1, 3))
    traj = minsnap_trajectory(np.cumsum(np.concatenate([[[0.0, 0.0, 1.0]], steps]), axis=0), v_avg=1.0)
    tk = np.asarray(traj.t_keyframes)
    times = np.concatenate([_loop_times(0.01, float(tk[-1]) + 0.5), tk, [-1.0, tk[-1] + 3.0]])
    table = _tabulate(traj, times)
    for key in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot", "yaw", "yaw_dot", "yaw_ddot"):
        want = np.array([traj.update(float(t))[key] for t in times], dtype=np.float64)
        np.testing.assert_array_equal(table[key], want, err_msg=key)


def test_positions_flown_by_two_worker_processes_are_those_flown_here() -> None:
    from aeroprim.sim import fly_positions

    jobs = _jobs(3)
    here = fly_positions(jobs, backend="numpy")
    split = fly_positions(jobs, backend="numpy", workers=2, batch_size=2)
    assert split.exit_status == here.exit_status
    np.testing.assert_array_equal(split.steps, here.steps)
    np.testing.assert_array_equal(split.t, here.t)
    np.testing.assert_array_equal(split.reference, here.reference)
    np.testing.assert_array_equal(split.position, here.position)
