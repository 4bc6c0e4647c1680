"""``aeroprim simulate``: the Figure 4 scenario and the default UAV maneuver through the CLI."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()


def _json(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_helicopter_defaults_run_figure_4():
    out = _json(["simulate", "helicopter", "--json"])
    assert out["scenario"] == "figure4"
    assert out["reference_peak_pitch_deg"] == pytest.approx(16.7, abs=1e-6)
    assert out["achieved_peak_pitch_deg"] == pytest.approx(16.7, abs=0.1)
    assert out["alpha"][0] == pytest.approx(0.5455, abs=1e-3)
    assert out["saturation_counts"] == {"T_col": 0, "T_cyc": 0}
    assert out["max_saturation_excess"] == {"T_col": 0.0, "T_cyc": 0.0}
    assert out["rmse_alpha_deg"] < 0.05


def test_helicopter_with_tight_motors_reports_saturation():
    out = _json(["simulate", "helicopter", "--json", "--v-max", "12", "--duration", "6", "--dt", "0.02"])
    assert out["n_saturated"] > 0 and out["saturation_counts"]["T_col"] > 0


@pytest.mark.parametrize("controller", ["iol", "feedforward"])
def test_uav_default_maneuver_reaches_the_goal(controller):
    out = _json(["simulate", "uav2d", "--json", "--controller", controller])
    assert out["goal"] == [1.5, 1.5]
    assert out["final_distance_to_goal"] < 1e-3
    assert out["peak_v"] <= 0.6 and out["n_saturated"] == 0


def test_bad_arguments_are_one_line_errors():
    res = runner.invoke(app, ["simulate", "uav2d", "--goal", "1,2,3"])
    assert res.exit_code == 2 and "--goal" in res.output
    res = runner.invoke(app, ["simulate", "uav2d", "--controller", "pid"])
    assert res.exit_code == 2 and "UnknownNameError" in res.output
    res = runner.invoke(app, ["simulate", "helicopter", "--target-peak", "30", "--deg"])
    assert res.exit_code == 2 and "--target-peak: expected a peak between" in res.output


def test_angles_are_radians_everywhere_and_degrees_with_deg() -> None:
    import json
    import math

    rad = json.loads(runner.invoke(app, ["simulate", "uav2d", "--w-max", str(math.pi / 6), "--heading", "0.1",
                                         "--json"]).stdout)
    deg = json.loads(runner.invoke(app, ["simulate", "uav2d", "--w-max", "30", "--heading", str(math.degrees(0.1)),
                                         "--deg", "--json"]).stdout)
    assert rad == deg
    res = runner.invoke(app, ["simulate", "helicopter", "--target-peak", "30", "--deg"])
    assert res.exit_code == 2 and "--target-peak" in res.output
    for argv in (["simulate", "uav2d", "--help"], ["mpc", "stabilize", "--help"]):
        text = " ".join(runner.invoke(app, argv).stdout.split())
        assert "rad/s" in text and "deg/s)" not in text.replace("(deg/s with --deg)", "")


def test_simulate_uav2d_flies_a_library_primitive(tmp_path) -> None:  # type: ignore[no-untyped-def]
    lib, demo = str(tmp_path / "lib.sqlite"), str(tmp_path / "a.npz")
    assert runner.invoke(app, ["mpc", "stabilize", "--goal", "1,1,0", "--out", demo]).exit_code == 0
    assert runner.invoke(app, ["imitate", demo, "--name", "a", "--library", lib]).exit_code == 0
    out = json.loads(runner.invoke(app, ["simulate", "uav2d", "a", "--library", lib, "--json"]).stdout)
    assert out["primitive"] == "a" and out["goal"] == [1.0, 1.0]
    assert out["final_distance_to_goal"] < 1e-2 and out["peak_v"] <= 0.6 + 1e-12
    moved = json.loads(runner.invoke(app, ["simulate", "uav2d", "a", "--goal", "1.2,0.8", "--library", lib,
                                           "--json"]).stdout)
    assert moved["goal"] == [1.2, 0.8] and moved["final_distance_to_goal"] < 1e-2
    text = runner.invoke(app, ["simulate", "uav2d", "a", "--library", lib]).stdout
    assert " m/s" in text and "None" not in text
