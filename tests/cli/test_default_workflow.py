"""The whole workflow from the command line with default options, per system, checked by its outcomes.

A new user's session as ``aeroprim --help`` and the README lead it: record or generate demonstrations, imitate,
combine, synthesize, learn, certify, fly and plan, every option at its default (only names, goals and files
given), the library at its default place (the user data directory, here a fresh ``$XDG_DATA_HOME``). Each step
is checked for what it is meant to deliver (goals reached within tolerance, costs lowered, certificates issued
or refused with their reason, plans certified and their flights inside the tube) and every human table fits in
80 columns. A default that only works inside ``reproduce`` fails here.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def user_env(tmp_path: Path) -> dict[str, str | None]:
    """A fresh user: the default library under a new data directory, a new cache, 80 columns."""
    return {"XDG_DATA_HOME": str(tmp_path / "data"), "AEROPRIM_LIBRARY": None, "AEROPRIM_CACHE": str(tmp_path / "c"),
            "COLUMNS": "80"}


def _json(env: dict[str, str | None], *args: str) -> dict:
    res = runner.invoke(app, [*args, "--json"], env=env)
    assert res.exit_code == 0, f"aeroprim {' '.join(args)}: {res.output}"
    out: dict = json.loads(res.stdout)
    return out


def _human(env: dict[str, str | None], *args: str) -> str:
    res = runner.invoke(app, list(args), env=env)
    assert res.exit_code == 0, f"aeroprim {' '.join(args)}: {res.output}"
    widest = max(len(line) for line in res.stdout.splitlines())
    assert widest <= 80, f"aeroprim {' '.join(args)}: a line of {widest} columns\n{res.stdout}"
    return res.stdout


@pytest.mark.slow
def test_uav2d_from_mpc_flights_to_a_certified_plan(tmp_path: Path, user_env: dict[str, str | None]) -> None:
    env = user_env
    for goal, name in (("1,1,0", "to-1-1"), ("1.5,1.5,0", "to-15-15")):
        demo = tmp_path / f"{name}.npz"
        run = _json(env, "mpc", "stabilize", "--goal", goal, "--out", str(demo))
        assert run["reached"] is True
        fit = _json(env, "imitate", str(demo), "--name", name)
        assert fit["system"] == "uav2d" and fit["feasibility"]["feasible"] is True
        assert max(fit["rmse"][:2]) < 0.01 and fit["goal"] == [float(v) for v in goal.split(",")]
    lib = Path(env["XDG_DATA_HOME"] or "") / "aeroprim" / "library.sqlite"
    assert lib.is_file()  # the default library, nothing given
    half = _json(env, "combine", "to-1-1", "to-15-15", "--name", "half")
    np.testing.assert_allclose(half["goal"], [1.25, 1.25, 0.0], atol=1e-12)
    mid = _json(env, "synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0", "--name", "mid")
    assert not mid["extrapolated"] and np.hypot(*(np.array(mid["final"][:2]) - 1.25)) < 0.01
    flown = _json(env, "simulate", "uav2d", "mid")
    assert flown["final_distance_to_goal"] < 0.01  # measured 0.7 mm
    dmp_cert = _json(env, "certify", "mid")
    assert dmp_cert["contracting"] and dmp_cert["subject"] == "transformation_system"
    learned = _json(env, "learn", "to-1-1")
    assert learned["stored"] and learned["chosen_cost"] < learned["initial_cost"]
    assert learned["feasibility"]["feasible"] is True
    after = _json(env, "simulate", "uav2d", "to-1-1")
    assert after["final_distance_to_goal"] < 0.01  # measured 4.9 mm after learning
    # What flies is certified only where it is true: this primitive's path turns faster than the UAV can (the
    # DMP from rest catches up with the MPC's first step); the refusal says so and how to get out of it.
    flown_cert = _json(env, "certify", "to-1-1", "--system", "uav2d")
    assert flown_cert["contracting"] is False and flown_cert["subject"] == "closed_loop"
    assert "the primitive's own path turns at" in flown_cert["why_not"]
    assert "a longer duration slows the path" in flown_cert["why_not"]
    # ... and at which duration the same path is flown within the limits and certified; retimed so, it is
    slower = flown_cert["retimed"]
    assert slower["contracting"] and slower["command"].startswith("aeroprim library retime to-1-1 --duration ")
    assert "if retimed" in _human(env, "certify", "to-1-1", "--system", "uav2d")
    _json(env, *slower["command"].split()[1:])
    certified = _json(env, "certify", "to-1-1", "--system", "uav2d")
    assert certified["contracting"] and 0.9 < certified["rate"] <= 1.0 and certified["why_not"] == ""
    slow_flight = _json(env, "simulate", "uav2d", "to-1-1")
    # measured 1.9 cm: after the certified span, at rest, the regularized law of eq. 44 still turns the UAV
    assert slow_flight["final_distance_to_goal"] < 0.03
    for args in (["certify", "to-1-1", "--system", "uav2d"], ["simulate", "uav2d", "mid"],
                 ["library", "show", "to-1-1", "--history"], ["library", "list"]):
        _human(env, *args)
    # A library over a goal grid (the default MPC preset, retimed to the limits) plans through a gap.
    plan_lib = tmp_path / "plan.sqlite"
    build = _json(env, "library", "build", "--system", "uav2d", "--goals", "x=0.5:1.5:3,y=-0.5:0.5:3,beta=0",
                  "--library", str(plan_lib))
    assert build["n_stored"] == 9 and build["complete"]
    world = str(REPO / "examples" / "worlds" / "gap.json")
    plan = _json(env, "plan", "--world", world, "--start", "1,4", "--goal", "9,6", "--library", str(plan_lib))
    assert plan["certified"] and plan["clearance_m"] >= plan["margin_m"]
    assert plan["flights"] == 20 and plan["flights_outside_tube"] == 0 and plan["flights_touching_obstacles"] == 0
    text = _human(env, "plan", "--world", world, "--start", "1,4", "--goal", "9,6", "--library", str(plan_lib))
    stages = re.findall(r"│\s+(route|maneuver|tube|total)\s+│\s+(\S+) (us|ms|s)\s", text)
    assert {s[0] for s in stages} == {"route", "maneuver", "tube", "total"}, text
    assert all(1.0 <= float(v) < 1000.0 or u == "s" for _, v, u in stages), stages  # 3 digits in its unit
    assert "e-0" not in text
    # a library primitive that starts gently is certified as flown (the one straight ahead)
    with_names = _json(env, "library", "list", "--library", str(plan_lib))
    straight = next(p["name"] for p in with_names["primitives"] if "->(0.5,0,0)" in p["name"])
    cert = _json(env, "certify", straight, "--library", str(plan_lib), "--system", "uav2d")
    assert cert["contracting"] and 0.9 < cert["rate"] <= 1.0 and cert["t_span"][0] > 0.0  # measured 0.968 1/s


@pytest.mark.slow
def test_quadrotor_from_a_px4_log_to_a_synthesized_flight(px4_dir: Path, tmp_path: Path,
                                                         user_env: dict[str, str | None]) -> None:
    env = user_env
    log = str(px4_dir / "sample_px4_events.ulg")
    fit = _json(env, "imitate", log, "--system", "quadrotor", "--window", "18.5:27.5", "--n-basis", "30",
                "--name", "hop3d")
    assert fit["feasibility"]["feasible"] is True and max(fit["rmse"][:3]) < 0.002
    before = _json(env, "simulate", "quadrotor", "hop3d")
    assert before["exit_status"] == "complete" and before["rmse"] < 0.01  # measured 5.5 mm
    learned = _json(env, "learn", "hop3d")
    assert learned["stored"] and learned["chosen_cost"] < learned["initial_cost"]
    after = _json(env, "simulate", "quadrotor", "hop3d")
    assert after["exit_status"] == "complete" and after["rmse"] <= 1.05 * before["rmse"]  # 5.49 -> 5.32 mm
    assert after["final_error"] < 0.01
    _human(env, "simulate", "quadrotor", "hop3d")
    # plan through RotorPy's kind of forest with the minimum-snap pieces, then synthesize from them and fly
    lib = str(tmp_path / "quad.sqlite")
    world = str(REPO / "examples" / "worlds" / "forest3d.json")
    plan = _json(env, "plan", "--system", "quadrotor", "--world", world, "--start", "1,1,1", "--goal", "9,9,1.5",
                 "--library", lib, "--add-pieces")
    assert plan["certified"] and plan["flights_outside_tube"] == 0 and plan["flights_touching_obstacles"] == 0
    assert plan["flights_reached_goal"] == plan["flights"] == 2
    mid = _json(env, "synthesize", "--system", "quadrotor", "--goal", "0.5,0.3,1.2,0.1", "--name", "q-mid",
                "--library", lib)
    assert not mid["extrapolated"] and np.linalg.norm(np.array(mid["final"][:3]) - [0.5, 0.3, 1.2]) < 0.01
    flown = _json(env, "simulate", "quadrotor", "q-mid", "--library", lib)
    assert flown["exit_status"] == "complete" and flown["rmse"] < 0.03 and flown["final_error"] < 0.01
    # what it printed is what flies: the library's synthesis to the same goal, flown in RotorPy here, reads the same
    from aeroprim.library import open_library, synthesize
    from aeroprim.sim import PrimitiveTrajectory, fly

    with open_library(lib) as library:
        again = fly(synthesize(library, np.array([0.5, 0.3, 1.2, 0.1]), system="quadrotor", rollout=False)
                    .maneuver(0.01), "crazyflie", rng=0).metrics()
    assert flown["trajectory"] == "lazy"
    assert flown["exit_status"] == again["exit_status"]
    for key in ("rmse", "max_error", "final_error", "max_tilt", "peak_thrust", "saturation_time"):
        assert flown[key] == pytest.approx(again[key], rel=1e-9, abs=1e-12), key
    # learn it, certify what flies (the SE(3) loop along the learned revision), fly it again
    learned = _json(env, "learn", "q-mid", "--library", lib)
    assert learned["stored"] and learned["chosen_cost"] < learned["initial_cost"]  # 6979.6 -> 5515.7
    assert learned["feasibility"]["feasible"] is True
    cert = _json(env, "certify", "q-mid", "--library", lib, "--system", "quadrotor")
    assert cert["subject"] == "closed_loop" and cert["contracting"] and cert["rate"] > 0  # 1/s
    assert cert["covered_region"]["maneuver_end_s"] == pytest.approx(3.75)
    after = _json(env, "simulate", "quadrotor", "q-mid", "--library", lib)
    assert after["trajectory"] == "primitive"  # learned: no longer the parts' sum, the stored revision flies
    with open_library(lib) as library:
        stored = library.get("q-mid")
        assert stored.revision == 2
        direct = fly(PrimitiveTrajectory(stored.dmp, 0.01), "crazyflie", rng=0).metrics()
    assert after["exit_status"] == direct["exit_status"]
    for key in ("rmse", "max_error", "final_error", "max_tilt", "peak_thrust", "saturation_time"):
        assert after[key] == pytest.approx(direct[key], rel=1e-9, abs=1e-12), key
    assert after["exit_status"] == "complete" and after["rmse"] <= flown["rmse"]  # 1.196 -> 0.981 cm
    _human(env, "certify", "q-mid", "--library", lib, "--system", "quadrotor")


@pytest.mark.slow
def test_helicopter_figure4_flies_its_combined_pitch(user_env: dict[str, str | None]) -> None:
    out = _json(user_env, "simulate", "helicopter")
    assert out["n_saturated"] == 0
    assert abs(out["achieved_peak_pitch_deg"] - out["target_peak_pitch_deg"]) < 0.1  # 16.7 deg
    assert out["pitch_rmse_deg"] < 0.1  # measured 0.009 deg
    _human(user_env, "simulate", "helicopter")
