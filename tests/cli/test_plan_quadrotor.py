"""``aeroprim plan --system quadrotor``: stores its pieces on request, certifies through a gap with a tube
measured in RotorPy (one calibration flight here), prints JSON that matches its schema and a plot; refuses a
library without pieces with a hint that names the option; a second call reads the tube from the calibration
cache and says so."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.cli._schemas import check_json
from aeroprim.planning import Box, World, save_world

runner = CliRunner()
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning")


def test_quadrotor_plan_json_matches_its_schema_and_plots(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AEROPRIM_CACHE", str(tmp_path / "cache"))
    world = World([0, 0, 0], [6, 5, 3], (Box([2.5, 0, 0], [3, 2.0, 3]), Box([2.5, 3.0, 0], [3, 5, 3])), name="gap")
    path = save_world(world, tmp_path / "gap.json")
    lib = tmp_path / "q.sqlite"
    argv = ["plan", "--system", "quadrotor", "--world", str(path), "--start", "1,2.5,1.5", "--goal", "5,2.5,1.5",
            "--library", str(lib), "--calibration-flights", "1", "--flights", "0"]
    refused = runner.invoke(app, argv)
    assert refused.exit_code != 0 and "--add-pieces" in refused.stderr
    res = runner.invoke(app, [*argv, "--add-pieces", "--json", "--plot", str(tmp_path / "p.png")])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert check_json("plan", data) == []
    assert data["system"] == "quadrotor" and data["certified"] and data["clearance_m"] >= 0.1
    assert data["tube_rigorous"] is False and "Monte-Carlo" in data["tube_method"]
    assert (tmp_path / "p.png").stat().st_size > 10_000
    assert data["tube_calibration"] == "measured"
    sec = data["planning_seconds"]  # the calibration flight is timed in the plan's calibration stage
    assert sec["calibration"] > 0.05 and sec["total"] >= sec["calibration"]
    assert "not warmed" in data["planning_timing"]  # the times are a cold planner's, and say so
    assert Path(data["tube_cache_file"]).parent.parent == tmp_path / "cache"
    again = runner.invoke(app, [*argv, "--json"])  # no flight: the tube from the cache
    assert again.exit_code == 0, again.output
    cached = json.loads(again.stdout)
    assert cached["tube_calibration"] == "cache" and cached["tube_radius_m"] == data["tube_radius_m"]
    assert cached["route_waypoints"] == data["route_waypoints"] and check_json("plan", cached) == []
    human = runner.invoke(app, argv, env={"COLUMNS": "80"})
    assert human.exit_code == 0 and "cache" in human.stdout
    assert max(len(line) for line in human.stdout.splitlines()) <= 80
