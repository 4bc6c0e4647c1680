"""The default workflow, all defaults, through the real CLI: fly -> imitate -> learn gives a better, flyable primitive.

``aeroprim mpc stabilize`` -> ``aeroprim imitate`` -> ``aeroprim learn`` for the 2D UAV (both formulations) and a
helicopter maneuver from a CSV demonstration: the imitation is feasible, ``learn`` lowers its cost, stores the
result as a new revision, and the stored revision, rolled out again by ``aeroprim rollout``, is feasible.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()


def _run(*args: str) -> dict[str, Any]:
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    out: dict[str, Any] = json.loads(res.stdout)
    return out


def _learn_and_check(name: str, lib: Path) -> None:
    out = _run("learn", name, "--library", str(lib))
    assert out["stored"] is True and out["revision"] == 2, out["reason"]
    assert out["reason"].startswith("stored: the cost went down")
    assert out["initial_feasibility"]["feasible"] is True and out["feasibility"]["feasible"] is True
    assert out["chosen_cost"] < 0.95 * out["initial_cost"]  # at least 5 % better
    assert max(out["costs"]) < 1.5 * out["initial_cost"]  # no update ruins the maneuver on the way
    # The stored revision, rolled out independently, is what was reported.
    again = _run("rollout", name, "--library", str(lib))
    assert again["feasibility"]["feasible"] is True
    assert again["feasibility"]["checks"] == out["feasibility"]["checks"]


@pytest.mark.parametrize("formulation", ["ijspeert2013", "perk2022"])
def test_the_default_uav_workflow_learns_a_feasible_improvement(tmp_path: Path, formulation: str) -> None:
    demo, lib = tmp_path / "to-1.npz", tmp_path / "lib.sqlite"
    _run("mpc", "stabilize", "--goal", "1,1,0", "--out", str(demo))
    imitated = _run("imitate", str(demo), "--name", "to-1", "--formulation", formulation, "--library", str(lib))
    assert imitated["feasibility"]["feasible"] is True, imitated["feasibility"]["summary"]
    assert max(imitated["rmse"][:2]) < 5e-3  # from rest, within the limits, to millimetres
    _learn_and_check("to-1", lib)


def test_the_default_helicopter_workflow_learns_a_feasible_improvement(tmp_path: Path) -> None:
    # A pilot's pitch-up with travel: pitch -0.1 -> 0.24 rad and travel 0 -> 0.6 rad in 8 s (minimum jerk).
    t = np.linspace(0.0, 8.0, 401)
    s = t / 8.0
    m = 10 * s**3 - 15 * s**4 + 6 * s**5
    demo, lib = tmp_path / "pitch.csv", tmp_path / "lib.sqlite"
    np.savetxt(demo, np.c_[t, -0.1 + 0.34 * m, 0.6 * m], delimiter=",", header="t,alpha,gamma", comments="")
    imitated = _run("imitate", str(demo), "--system", "helicopter", "--name", "pitch", "--library", str(lib))
    assert imitated["feasibility"]["feasible"] is True, imitated["feasibility"]["summary"]
    _learn_and_check("pitch", lib)


PX4_HOP = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "px4" / "sample_px4_events.ulg"


@pytest.mark.skipif(not PX4_HOP.is_file(), reason="the PX4 sample log is in ../shared/data/px4/ (not in the repo)")
def test_the_default_quadrotor_workflow_learns_a_feasible_improvement(tmp_path: Path) -> None:
    # The pilot's hop from the PX4 log, in 4-D: learn uses the quadrotor cost (jerk effort, thrust and tilt).
    lib = tmp_path / "lib.sqlite"
    imitated = _run("imitate", str(PX4_HOP), "--system", "quadrotor", "--window", "18.5:27.5", "--n-basis", "30",
                    "--name", "hop", "--library", str(lib))
    assert imitated["feasibility"]["feasible"] is True, imitated["feasibility"]["summary"]
    out = _run("learn", "hop", "--library", str(lib))
    assert out["cost"] == "QuadrotorCost"
    _learn_and_check_stored(out)


def _learn_and_check_stored(out: dict[str, Any]) -> None:
    assert out["stored"] is True and out["revision"] == 2, out["reason"]
    assert out["feasibility"]["feasible"] is True and out["chosen_cost"] < 0.95 * out["initial_cost"]


def test_the_quadrotor_cost_refuses_another_vehicle(tmp_path: Path) -> None:
    demo, lib = tmp_path / "to-1.npz", tmp_path / "lib.sqlite"
    _run("mpc", "stabilize", "--goal", "1,1,0", "--out", str(demo))
    _run("imitate", str(demo), "--name", "to-1", "--library", str(lib))
    res = runner.invoke(app, ["learn", "to-1", "--cost", "quadrotor", "--library", str(lib)])
    assert res.exit_code == 2 and "quadrotor primitive" in res.output
