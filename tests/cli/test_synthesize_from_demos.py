"""Synthesis from demonstrations made on the command line: goals between demonstrations are reached."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()


def _demo(tmp_path: Path, lib: Path, name: str, goal: str) -> dict[str, object]:
    out = tmp_path / f"{name}.npz"
    res = runner.invoke(app, ["mpc", "stabilize", "--goal", goal, "--out", str(out), "--json"])
    assert res.exit_code == 0 and json.loads(res.stdout)["reached"] is True, res.output
    res = runner.invoke(app, ["imitate", str(out), "--name", name, "--system", "uav2d", "--library", str(lib),
                              "--json"])
    assert res.exit_code == 0, res.output
    data: dict[str, object] = json.loads(res.stdout)
    return data


@pytest.mark.parametrize(("goals", "request_"), [
    (("1,1,0", "1.5,1.5,0"), (1.25, 1.25, 0.0)),
    (("1,0.6,0", "1.4,1,0"), (1.2, 0.8, 0.0)),
])
def test_goal_between_two_cli_demonstrations_is_synthesized(
    tmp_path: Path, goals: tuple[str, str], request_: tuple[float, float, float]
) -> None:
    lib = tmp_path / "lib.sqlite"
    for i, g in enumerate(goals):
        data = _demo(tmp_path, lib, f"d{i}", g)
        # the demonstration ended within its 1 cm tolerance; the primitive is aimed at the intended goal
        intended = [float(v) for v in g.split(",")]
        assert data["goal"] == intended and data["intended_goal"] == intended
        assert 0 < float(data["end_point_miss"]) <= 1e-2  # type: ignore[arg-type]
    res = runner.invoke(app, ["synthesize", "--system", "uav2d", "--goal", ",".join(map(str, request_)),
                              "--library", str(lib), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert not data["extrapolated"] and data["residual"] < 1e-9 and data["hull"] == ["x", "y"]
    np.testing.assert_allclose(data["alpha"], [0.5, 0.5], atol=1e-9)
    np.testing.assert_allclose(data["final"][:2], request_[:2], atol=2e-2)


def test_outside_the_hull_names_the_nearest_goal_and_the_options(tmp_path: Path) -> None:
    lib = tmp_path / "lib.sqlite"
    _demo(tmp_path, lib, "a", "1,1,0")
    _demo(tmp_path, lib, "b", "1.5,1.5,0")
    res = runner.invoke(app, ["synthesize", "--system", "uav2d", "--goal", "1.25,1.5,0", "--library", str(lib)])
    assert res.exit_code == 2 and "OutsideHullError" in res.stderr
    assert "nearest goal inside is --goal 1.375,1.375,0" in res.stderr
    assert "--extrapolate" in res.stderr and "--hull" in res.stderr and "extrapolate=True" not in res.stderr
    # the heading joins the hull on request: a heading nobody flew is then outside
    res = runner.invoke(app, ["synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0.5", "--hull", "x,y,beta",
                              "--library", str(lib)])
    assert res.exit_code == 2 and "over x,y,beta" in res.stderr
    res = runner.invoke(app, ["synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0", "--hull", "x,z",
                              "--library", str(lib)])
    assert res.exit_code == 2 and "--hull" in res.stderr and "'z'" in res.stderr


def test_a_demonstration_that_missed_its_goal_is_not_aimed_at_it(tmp_path: Path) -> None:
    out = tmp_path / "miss.npz"
    res = runner.invoke(app, ["mpc", "stabilize", "--preset", "paper", "--goal", "1,1,0", "--out", str(out)])
    assert res.exit_code == 0
    res = runner.invoke(app, ["imitate", str(out), "--json"])
    assert res.exit_code == 0 and "did not reach its intended goal" in res.stderr
    data = json.loads(res.stdout)
    with np.load(out, allow_pickle=False) as d:
        end = d["y"][-1]
    np.testing.assert_allclose(data["goal"], end, atol=1e-12)
    assert data["intended_goal"] == [1.0, 1.0, 0.0] and float(data["end_point_miss"]) > 1e-2
