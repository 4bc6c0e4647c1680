"""``aeroprim synthesize --system quadrotor``: the library's lazy path (simplex weights, the parts' flat outputs
summed), the stored primitive; ``aeroprim learn --flown-weight``: the flown tracking error in the cost."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()
START = np.array([0.0, 0.0, 1.0, 0.0])
CORNERS = np.array([[x, y, z, 0.4] for x in (1.0, 2.0) for y in (-1.0, 1.0) for z in (0.5, 2.0)])


def _corners(path: Path) -> Path:
    from aeroprim.library import open_library
    from aeroprim.sim import minsnap_primitives, store_quadrotor_primitives

    with open_library(path) as lib:
        fits = minsnap_primitives(START, CORNERS, v_avg=1.0, n_basis=20, duration=3.0)
        store_quadrotor_primitives(lib, fits, [f"corner-{i}" for i in range(len(fits))])
    return path


@pytest.fixture(scope="module")
def corners(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _corners(Path(tmp_path_factory.mktemp("qcli")) / "lib.sqlite")


def _run(*args: str) -> dict:  # type: ignore[type-arg]
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)  # type: ignore[no-any-return]


def test_synthesize_a_quadrotor_maneuver_and_store_it(corners: Path) -> None:
    from aeroprim.cli._schemas import check_json
    from aeroprim.library import open_library
    from aeroprim.primitives import combine_parallel
    from aeroprim.sim import PrimitiveTrajectory, maneuver_feasibility

    out = _run("synthesize", "--system", "quadrotor", "--goal", "1.4,0.3,1.2,-0.2", "--name", "s",
               "--library", str(corners))
    assert check_json("synthesize", out) == []
    assert out["method"] == "simplex" and out["hull"] == ["x", "y", "z"] and len(out["parts"]) <= 4
    assert out["residual"] < 1e-9 and out["feasibility"]["feasible"] is True
    with open_library(corners) as lib:
        stored = lib.get("s")
        prov = stored.provenance
        parts = [lib.get(p["name"], p["revision"]).dmp for p in prov["synthesized_from"]]
    assert prov["method"] == "simplex" and [p["name"] for p in prov["synthesized_from"]] == out["parts"]
    eager = combine_parallel(parts, np.asarray(prov["alpha"])).with_(goal=np.array([1.4, 0.3, 1.2, -0.2]))
    np.testing.assert_allclose(stored.dmp.weights, eager.weights, rtol=1e-12, atol=0)  # the combination, stored
    flown = PrimitiveTrajectory(stored.dmp, 0.01)
    np.testing.assert_allclose(out["final"], flown.rollout.y[round(3.0 / 0.01)], atol=1e-9)
    assert out["feasibility"]["summary"] == maneuver_feasibility(stored.dmp).summary()
    near = _run("synthesize", "--system", "quadrotor", "--goal", "1.4,0.3,1.2,-0.2", "--method", "nearest",
                "--library", str(corners))
    assert near["method"] == "nearest" and near["residual"] < 1e-9
    bad = runner.invoke(app, ["synthesize", "--system", "quadrotor", "--goal", "1.4,0.3,1.2,0", "--method", "x",
                              "--library", str(corners)])
    assert bad.exit_code == 2 and "--method" in bad.output


def test_learn_with_the_flown_error(corners: Path) -> None:
    out = _run("learn", "corner-3", "--flown-weight", "5", "--updates", "1", "--rollouts", "2", "--reuse", "0",
               "--dry-run", "--library", str(corners))
    from aeroprim.cli._schemas import check_json

    assert check_json("learn", out) == [] and out["flown_weight"] == 5.0 and out["cost"] == "QuadrotorCost"
    assert np.isfinite(out["initial_cost"]) and np.isfinite(out["final_cost"])
    plain = _run("learn", "corner-3", "--updates", "1", "--rollouts", "2", "--reuse", "0", "--dry-run",
                 "--library", str(corners))
    assert out["initial_cost"] > plain["initial_cost"]  # the flown error adds to the same rollout's cost
    res = runner.invoke(app, ["learn", "corner-3", "--cost", "eq47", "--flown-weight", "1", "--library",
                              str(corners)])
    assert res.exit_code == 2 and "--flown-weight" in res.output


def test_simulate_flies_a_synthesized_maneuver_through_the_lazy_maneuver(tmp_path: Path) -> None:
    from aeroprim.cli._simulate_quadrotor import _synthesized
    from aeroprim.library import open_library
    from aeroprim.sim import PrimitiveTrajectory, fly

    corners = _corners(tmp_path / "lib.sqlite")  # only the 8 corners: no synthesized maneuver among the parts

    _run("synthesize", "--system", "quadrotor", "--goal", "1.3,-0.4,1.5,0.1", "--name", "s2", "--library",
         str(corners))
    with open_library(corners) as lib:
        rec, plain = lib.get("s2"), lib.get("corner-0")
    retarget = np.array([1.35, -0.35, 1.45, 0.2])
    for goal in (None, retarget):
        lazy = _synthesized(rec, corners, 0.01, goal)
        eager = PrimitiveTrajectory(rec.dmp, 0.01, goal=goal)
        assert lazy is not None and lazy.lazy == (goal is None)  # the parts' tables summed; a goal change of x
        # and y that is not a scaling (their amplitudes are too small against the parts' ranges): exactly rolled out
        for t in [*np.arange(0.0, 3.76, 0.01), 0.123, 5.0]:  # the grid, off it and after the end
            a, b = lazy.update(float(t)), eager.update(float(t))
            for key in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot", "yaw", "yaw_dot"):
                np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=f"{key} at {t}")
    out = _run("simulate", "quadrotor", "s2", "--library", str(corners))
    assert out["trajectory"] == "lazy"
    m = fly(PrimitiveTrajectory(rec.dmp, 0.01), "crazyflie", dt=0.01, rng=0).metrics()
    for key in ("rmse", "max_error", "final_error", "max_tilt", "peak_thrust", "saturation_time"):
        assert out[key] == pytest.approx(m[key], rel=0, abs=1e-9), key
    np.testing.assert_allclose(out["goal"], [1.3, -0.4, 1.5], atol=1e-9)
    assert _synthesized(plain, corners, 0.01, None) is None  # not synthesized: the stored primitive flies
