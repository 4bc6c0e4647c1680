"""``aeroprim mpc stabilize`` and ``aeroprim mpc track`` through the CLI runner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()


def test_stabilize_json_reports_the_reference_run(tmp_path: Path) -> None:
    out = tmp_path / "demo.npz"
    res = runner.invoke(app, ["mpc", "stabilize", "--start", "0,0,0", "--goal", "1.5,1.5,0", "--out", str(out),
                              "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["reached"] is True
    assert np.linalg.norm(np.array(data["final_state"]) - [1.5, 1.5, 0.0]) <= 1e-2
    assert 0 < data["steps"] <= 100 and data["solve_ms_median"] > 0
    assert data["settings"]["dt"] == 0.2 and data["out"] == str(out)
    with np.load(out, allow_pickle=False) as d:
        assert str(d["system"]) == "uav2d"
        np.testing.assert_allclose(d["y"][-1], data["final_state"])


def test_stabilize_options_reach_the_settings() -> None:
    res = runner.invoke(app, ["mpc", "stabilize", "--dt", "0.1", "--horizon", "15", "--integrator", "euler",
                              "--max-time", "0.5", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["steps"] == 5 and data["reached"] is False
    assert data["settings"]["horizon"] == 15 and data["settings"]["integrator"] == "euler"


def test_goal_outside_bounds_is_one_line_and_exit_2() -> None:
    res = runner.invoke(app, ["mpc", "stabilize", "--goal", "3,0,0", "--json"])
    assert res.exit_code == 2
    assert "ValidationError" in res.stderr and "goal" in res.stderr
    assert res.stdout == ""


def test_infeasible_setup_reports_ipopt_status() -> None:
    res = runner.invoke(app, ["mpc", "stabilize", "--preset", "paper", "--terminal", "--json"])
    assert res.exit_code == 2
    assert "SolverError" in res.stderr and "Infeasible_Problem_Detected" in res.stderr


def test_track_follows_a_saved_demonstration(tmp_path: Path) -> None:
    demo = tmp_path / "demo.npz"
    assert runner.invoke(app, ["mpc", "stabilize", "--out", str(demo)]).exit_code == 0
    res = runner.invoke(app, ["mpc", "track", str(demo), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert len(data["rmse"]) == 3 and len(data["max_error"]) == 3
    assert data["position_rmse"] < 1e-2 and data["max_position_error"] < 3e-2
    assert data["solve_ms_median"] > 0


def test_track_refuses_files_that_are_not_trajectories(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.arange(3.0))
    res = runner.invoke(app, ["mpc", "track", str(bad)])
    assert res.exit_code == 2 and "DataError" in res.stderr
    other = tmp_path / "heli.npz"
    np.savez(other, t=np.arange(3.0), y=np.zeros((3, 3)), system=np.array("helicopter"))
    res = runner.invoke(app, ["mpc", "track", str(other)])
    assert res.exit_code == 2 and "uav2d" in res.stderr
    res = runner.invoke(app, ["mpc", "track", str(tmp_path / "missing.npz")])
    assert res.exit_code == 2


def test_paper_preset_reproduces_ref43_from_the_cli() -> None:
    res = runner.invoke(app, ["mpc", "stabilize", "--preset", "paper", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["steps"] == 35 and data["reached"] is True and data["preset"] == "paper"
    np.testing.assert_allclose(data["final_state"], (1.5003, 1.4917, 0.0052), atol=1e-3)
    assert data["settings"]["integrator"] == "euler" and data["settings"]["plant_integrator"] == "euler"


def test_default_reaches_a_goal_the_paper_misses_and_a_miss_is_said_on_stderr(tmp_path: Path) -> None:
    res = runner.invoke(app, ["mpc", "stabilize", "--goal", "1,1,0", "--json"])
    assert res.exit_code == 0 and json.loads(res.stdout)["reached"] is True and res.stderr == ""
    out = tmp_path / "miss.npz"
    res = runner.invoke(app, ["mpc", "stabilize", "--preset", "paper", "--goal", "1,1,0", "--out", str(out),
                              "--json"])
    assert res.exit_code == 0 and json.loads(res.stdout)["reached"] is False
    assert "not reached" in res.stderr and "--max-time" in res.stderr and "--preset default" in res.stderr
    with np.load(out, allow_pickle=False) as d:
        assert json.loads(str(d["metadata_json"]))["reached"] is False


def test_track_reports_final_state_error_and_reached(tmp_path: Path) -> None:
    demo = tmp_path / "demo.npz"
    assert runner.invoke(app, ["mpc", "stabilize", "--goal", "1,1,0", "--out", str(demo)]).exit_code == 0
    res = runner.invoke(app, ["mpc", "track", str(demo), "--extra-time", "2", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    with np.load(demo, allow_pickle=False) as d:
        end = d["y"][-1]
    np.testing.assert_allclose(data["reference_end"], end)
    assert data["final_error"] == pytest.approx(np.linalg.norm(np.array(data["final_state"]) - end))
    assert data["reached"] is (data["final_error"] <= 1e-2)
    res = runner.invoke(app, ["mpc", "track", str(demo), "--goal-tolerance", "1e-9", "--json"])
    assert json.loads(res.stdout)["reached"] is False
