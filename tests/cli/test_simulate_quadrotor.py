"""``aeroprim imitate LOG --system quadrotor`` and ``aeroprim simulate quadrotor``: a real PX4 hop, stored with
its frame, flown in RotorPy, retargeted and in wind; the time series and the plot it writes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()


def _run(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return res


@pytest.fixture
def hop_library(px4_dir: Path, tmp_path: Path) -> Path:
    lib = tmp_path / "lib.sqlite"
    out = json.loads(_run(["imitate", str(px4_dir / "sample_px4_events.ulg"), "--system", "quadrotor",
                           "--window", "18.5:27.5", "--n-basis", "30", "--name", "hop", "--library", str(lib),
                           "--json"]).stdout)
    assert out["state_names"] == ["x", "y", "z", "yaw"] and out["system"] == "quadrotor"
    assert out["feasibility"]["feasible"] is True  # the pilot's hop is within the Crazyflie's limits
    assert max(out["rmse"][:3]) < 0.01
    show = json.loads(_run(["library", "show", "hop", "--library", str(lib), "--json"]).stdout)
    assert "ENU" in json.dumps(show)  # the frame is stored with the primitive
    return lib


def test_the_px4_hop_flies_on_the_crazyflie_and_writes_its_series(hop_library: Path, tmp_path: Path):
    csv, png = tmp_path / "hop.csv", tmp_path / "hop.png"
    out = json.loads(_run(["simulate", "quadrotor", "hop", "--library", str(hop_library), "--out", str(csv),
                           "--plot", str(png), "--json"]).stdout)
    from aeroprim.cli._schemas import check_json

    assert check_json("simulate quadrotor", out) == []
    assert out["exit_status"] == "complete" and out["ok"]
    assert out["rmse"] < 0.02 and out["saturation_time"] == 0.0  # measured 5.5 mm
    assert out["predicted"]["feasible"] is True
    data = np.genfromtxt(csv, delimiter=",", names=True)
    assert {"t", "x", "ref_z", "qw", "rotor4", "thrust", "wind_x"} <= set(data.dtype.names)
    err = np.sqrt((data["x"] - data["ref_x"]) ** 2 + (data["y"] - data["ref_y"]) ** 2
                  + (data["z"] - data["ref_z"]) ** 2)
    during = data["t"] <= out["maneuver_end"] + 1e-9
    assert np.sqrt(np.mean(err[during] ** 2)) == pytest.approx(out["rmse"], rel=1e-6)
    assert png.stat().st_size > 10_000


def test_retargeted_hop_in_wind_at_80_columns(hop_library: Path):
    res = runner.invoke(app, ["simulate", "quadrotor", "hop", "--library", str(hop_library), "--goal", "1,1,1",
                              "--wind", "constant:1,0,0", "--deg"], env={"COLUMNS": "80"})
    assert res.exit_code == 0, res.output
    assert "constant (1, 0, 0) m/s" in res.stdout
    assert re.search(r"max tilt\s.*[0-9.]+ deg", res.stdout)  # the label drops _deg, the value says deg
    assert max(len(line) for line in res.stdout.splitlines()) <= 80


def test_a_non_quadrotor_primitive_is_refused(tmp_path: Path):
    t = np.linspace(0, 2, 101)
    demo = tmp_path / "d.csv"
    np.savetxt(demo, np.column_stack([t, t, t]), delimiter=",", header="t,x,y", comments="")
    lib = tmp_path / "l.sqlite"
    _run(["imitate", str(demo), "--system", "uav2d", "--name", "u", "--library", str(lib)])
    res = runner.invoke(app, ["simulate", "quadrotor", "u", "--library", str(lib)])
    assert res.exit_code == 2 and "uav2d" in res.output


def test_a_retargeted_hop_starts_without_an_acceleration_step(hop_library: Path):
    """The hop's x and z do not scale (out and back): --goal moves them with the phase by default, and what is
    reported is the flight of that primitive; the DMP's own goal change (--goal-change dmp) starts with a jump."""
    from aeroprim.library import open_library
    from aeroprim.primitives import retarget_smoothly
    from aeroprim.sim import PrimitiveTrajectory, fly

    args = ["simulate", "quadrotor", "hop", "--library", str(hop_library), "--goal", "0,2.02,0.05", "--json"]
    smooth = json.loads(_run(args).stdout)
    step = json.loads(_run([*args, "--goal-change", "dmp"]).stdout)
    assert smooth["goal_change"] == "smooth" and step["goal_change"] == "dmp"
    np.testing.assert_allclose(smooth["goal"], [0.0, 2.02, 0.05], atol=1e-12)
    np.testing.assert_allclose(step["goal"], [0.0, 2.02, 0.05], atol=1e-12)
    # measured: max error 3.2 against 9.1 cm, max tilt 5.3 against 16.5 deg, RMSE 1.17 against 2.13 cm
    assert smooth["max_error"] < 0.5 * step["max_error"] and smooth["max_tilt"] < 0.5 * step["max_tilt"]
    assert smooth["rmse"] < step["rmse"] and smooth["exit_status"] == "complete"
    with open_library(hop_library) as lib:
        dmp = lib.get("hop").dmp
    goal = np.array(dmp.goal, dtype=float)
    goal[:3] = [0.0, 2.02, 0.05]
    direct = fly(PrimitiveTrajectory(retarget_smoothly(dmp, goal), 0.01), "crazyflie", rng=0).metrics()
    for key in ("rmse", "max_error", "final_error", "max_tilt", "peak_thrust", "saturation_time"):
        assert smooth[key] == pytest.approx(direct[key], rel=1e-9, abs=1e-12), key
    from aeroprim.cli._schemas import check_json

    assert check_json("simulate quadrotor", smooth) == []


def test_the_end_jump_is_reported_apart_from_the_tracking_error(px4_dir: Path, tmp_path: Path):
    """The whole 31 s log imitated: the primitive is at its goal at its duration (1 mm) but its forcing drifts
    after it, 26 cm by t_end = 1.25 x the duration; the jump to the goal at rest is the command's, reported as
    end_jump, and the tracking error is of the maneuver (RotorPy's clock passed t_end by 8e-13 at the last sample,
    which then read the goal: 26.4 cm of "max error")."""
    from aeroprim.library import open_library
    from aeroprim.sim import PrimitiveTrajectory

    lib = tmp_path / "lib.sqlite"
    _run(["imitate", str(px4_dir / "sample_px4_events.ulg"), "--system", "quadrotor", "--name", "whole",
          "--library", str(lib), "--json"])
    out = json.loads(_run(["simulate", "quadrotor", "whole", "--library", str(lib), "--json"]).stdout)
    with open_library(lib) as library:
        dmp = library.get("whole").dmp
    traj = PrimitiveTrajectory(dmp, 0.01)
    assert out["end_jump"] == pytest.approx(np.linalg.norm(traj.rollout.y[-1, :3] - dmp.goal[:3]), rel=1e-12)
    assert out["end_jump"] > 0.1  # measured 0.264 m
    assert out["max_error"] < 0.05 and out["rmse"] < 0.01  # measured 7.7 mm and 2.7 mm
    assert out["exit_status"] == "complete" and out["final_error"] < 0.02
