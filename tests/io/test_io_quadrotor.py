"""3-D quadrotor demonstrations: PX4 NED -> RotorPy ENU (a climb stays a climb), and RotorPy's MinSnap."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from ulog_writer import Topic, build_ulog

from aeroprim import ValidationError
from aeroprim.io import load_px4_quadrotor, minsnap_demonstration, minsnap_demonstrations, ned_to_enu


def _yaw_quaternion(yaw: np.ndarray) -> np.ndarray:
    """PX4's q = [w, x, y, z] of a pure heading ``yaw`` about NED's down axis."""
    return np.stack([np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)], axis=1)


def test_synthetic_log_converts_ned_to_enu(tmp_path: Path) -> None:
    n = 201
    t = np.arange(n) / 50.0
    ts = (1_000_000 + np.round(t * 1e6)).astype(np.uint64)
    north, east, down = 0.5 * t, -0.25 * t, -1.5 * np.sin(np.pi * t / 4.0) ** 2  # climbs 1.5 m (up is -z NED)
    yaw_ned = 0.3 + 0.1 * t  # heading from north, clockwise
    topics = [Topic("vehicle_local_position", [("float", "x"), ("float", "y"), ("float", "z")], ts,
                    {"x": north, "y": east, "z": down}),
              Topic("vehicle_attitude", [("float[4]", "q")], ts[::2], {"q": _yaw_quaternion(yaw_ned[::2])})]
    path = tmp_path / "climb.ulg"
    path.write_bytes(build_ulog(topics))
    demo = load_px4_quadrotor(path)
    assert demo.state_names == ("x", "y", "z", "yaw") and demo.system == "quadrotor"
    assert "ENU" in demo.metadata["frame"]
    np.testing.assert_allclose(demo.y[:, 0], east, atol=1e-6)  # x east
    np.testing.assert_allclose(demo.y[:, 1], north, atol=1e-6)  # y north
    np.testing.assert_allclose(demo.y[:, 2], -down, atol=1e-6)  # z up: the climb is a climb
    assert demo.y[:, 2].max() == pytest.approx(1.5, abs=1e-3) and demo.y[:, 2].min() >= -1e-6
    # heading: yaw_ENU = pi/2 - yaw_NED (interpolated from the attitude's own 25 Hz samples)
    np.testing.assert_allclose(demo.y[:, 3], math.pi / 2 - yaw_ned, atol=1e-6)


def test_ned_to_enu_is_a_proper_change_of_frame() -> None:
    p, yaw = ned_to_enu(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -2.0]]), np.array([0.0, math.pi / 2]))
    np.testing.assert_array_equal(p, [[0.0, 1.0, 0.0], [1.0, 0.0, 2.0]])
    # facing north (NED yaw 0) is facing +y in ENU (yaw pi/2); facing east is facing +x (yaw 0)
    np.testing.assert_allclose(yaw, [math.pi / 2, 0.0])


def test_the_real_hop_climbs_in_enu(px4_dir: Path) -> None:
    demo = load_px4_quadrotor(px4_dir / "sample_px4_events.ulg", window="18.5:27.5")
    z = demo.y[:, 2]
    # the log's README: z_NED from about -0.04 m at t~19 s to about -2.12 m at t~22.7 s
    k = int(np.argmax(z))
    assert z[k] == pytest.approx(2.12, abs=0.1) and 21.5 < demo.t[k] + 18.5 < 23.5
    assert z[0] == pytest.approx(0.04, abs=0.1)
    assert demo.sha256 == "4b43a23a7b7f649004facba5c7835d800bbc8cc13e71cbc96678d971451e3d7e"
    assert np.all(np.abs(np.diff(demo.y[:, 3])) < 0.5)  # unwrapped heading


def test_minsnap_demonstrations_reach_their_goals_with_exact_derivatives() -> None:
    goals = np.array([[1.0, 0.0, 1.5, 0.0], [0.0, 1.5, 1.0, 0.5], [-1.0, -1.0, 2.0, -0.5]])
    demos = list(minsnap_demonstrations([0.0, 0.0, 1.0, 0.0], goals, v_avg=1.0, dt=0.005))
    assert len(demos) == 3
    for g, d in zip(goals, demos, strict=True):
        np.testing.assert_allclose(d.y[-1], g, atol=1e-6)
        np.testing.assert_allclose(d.y[0], [0.0, 0.0, 1.0, 0.0], atol=1e-6)
        np.testing.assert_allclose(d.yd[[0, -1]], 0.0, atol=1e-6)  # starts and ends at rest
        fd = np.gradient(d.y, d.t, axis=0)
        assert np.abs(fd[1:-1] - d.yd[1:-1]).max() < 1e-3 * np.abs(d.yd).max()
        assert d.duration == pytest.approx(np.linalg.norm(g[:3] - [0.0, 0.0, 1.0]) / 1.0)
    with pytest.raises(ValidationError, match="waypoints"):
        minsnap_demonstration(np.array([[0.0, 0, 0], [0.05, 0, 0]]))
