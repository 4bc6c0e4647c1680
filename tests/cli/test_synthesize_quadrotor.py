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


@pytest.fixture(scope="module")
def corners(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from aeroprim.library import open_library
    from aeroprim.sim import minsnap_primitives, store_quadrotor_primitives

    path = Path(tmp_path_factory.mktemp("qcli")) / "lib.sqlite"
    with open_library(path) as lib:
        fits = minsnap_primitives(START, CORNERS, v_avg=1.0, n_basis=20, duration=3.0)
        store_quadrotor_primitives(lib, fits, [f"corner-{i}" for i in range(len(fits))])
    return path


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
