"""``aeroprim learn``: PI^2 on a stored primitive, new revision with its learning history, the original kept."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.library import open_library
from aeroprim.primitives import DMPParams, fit_dmp

runner = CliRunner()


@pytest.fixture
def library(tmp_path: Path) -> Path:
    path = tmp_path / "lib.sqlite"
    t = np.linspace(0.0, 1.0, 101)
    y = 10 * t**3 - 15 * t**4 + 6 * t**5
    with open_library(path) as lib:
        lib.add("reach", fit_dmp(t, y, params=DMPParams(n_basis=10)).dmp, system="test")
    return path


def _learn(library: Path, *args: str) -> dict:  # type: ignore[type-arg]
    res = runner.invoke(app, ["learn", "reach", "--library", str(library), "--json", *args])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_learn_stores_a_new_revision_with_its_history(library: Path) -> None:
    out = _learn(library, "--updates", "20", "--rollouts", "10", "--reuse", "5", "--seed", "0",
                 "--cost", "via", "--via", "0.5", "--via-time", "0.3", "--noise", "100", "--r", "0")
    assert out["from_revision"] == 1 and out["revision"] == 2
    assert len(out["costs"]) == 20 and out["final_cost"] == out["costs"][-1]
    assert out["final_cost"] < out["initial_cost"] / 10
    with open_library(library) as lib:
        new, old = lib.get("reach"), lib.get("reach", revision=1)
        assert old.learning is None
        assert new.learning is not None and new.learning["seed"] == 0
        assert new.learning["costs"] == out["costs"] and len(new.learning["noise"]) == 20
        assert new.learning["settings"]["n_reuse"] == 5
        assert not np.array_equal(new.dmp.weights, old.dmp.weights)


def test_same_seed_same_costs_and_history_chains(library: Path) -> None:
    a = _learn(library, "--updates", "5", "--seed", "3", "--dry-run")
    b = _learn(library, "--updates", "5", "--seed", "3")
    assert a["costs"] == b["costs"] and a["stored"] is False and b["revision"] == 2
    # Every revision is scored by the same cost (scaled by the first revision), so the next run starts where
    # this one ended; --force stores it whether or not it improves further.
    c = _learn(library, "--updates", "5", "--seed", "3", "--force")
    assert c["initial_cost"] == pytest.approx(b["final_cost"], rel=1e-12) and c["stored"] is True
    with open_library(library) as lib:
        hist = lib.get("reach").learning
    assert hist is not None and hist["from_revision"] == 2 and len(hist["previous_runs"]) == 1


def test_errors_are_one_line(library: Path) -> None:
    res = runner.invoke(app, ["learn", "missing", "--library", str(library), "--json"])
    assert res.exit_code == 2 and "NotFoundError" in res.output
    res = runner.invoke(app, ["learn", "reach", "--library", str(library), "--reuse", "10"])
    assert res.exit_code == 2 and "n_reuse" in res.output
    res = runner.invoke(app, ["learn", "reach", "--library", str(library), "--cost", "via"])
    assert res.exit_code == 2 and "--via" in res.output


def test_a_worse_result_is_not_stored_unless_forced(library: Path) -> None:
    # Constant, huge exploration noise over two updates ruins the movement: the cost goes up.
    args = ("--updates", "2", "--seed", "0", "--noise", "1e4", "--annealing", "constant")
    out = _learn(library, *args)
    assert out["final_cost"] > out["initial_cost"]
    assert out["stored"] is False and out["revision"] == 1 and "the cost did not go down" in out["reason"]
    with open_library(library) as lib:
        assert len(lib.history("reach")) == 1
    forced = _learn(library, *args, "--force")
    assert forced["stored"] is True and forced["revision"] == 2 and "--force" in forced["reason"]


def test_defaults_improve_an_imitation_and_store_it_with_its_reason(library: Path) -> None:
    out = _learn(library)
    assert out["final_cost"] < out["initial_cost"] and out["stored"] is True and out["revision"] == 2
    assert out["reason"].startswith("stored: the cost went down")
    assert out["feasibility"]["feasible"] is None  # system "test": no limits known
    # eq. 47 scaled by the primitive: for this one-dimensional minimum-jerk reach the velocity term of the
    # imitation is 0.5 Q x 1.43 (mean of (yd / V)^2 for minimum jerk) = 714 and the control term 0.5 R = 0.5.
    assert out["initial_cost"] == pytest.approx(0.5 * 1000 * 900 / 630 + 0.5, rel=0.02)


def _uav(path: Path, duration: float) -> None:
    t = np.linspace(0.0, duration, 201)
    s = t / duration
    ramp = 10 * s**3 - 15 * s**4 + 6 * s**5
    y = np.stack([ramp, ramp, np.full_like(t, np.pi / 4)], axis=1)
    with open_library(path) as lib:
        lib.add("fly", fit_dmp(t, y, params=DMPParams(n_basis=10), state_names=("x", "y", "beta")).dmp,
                system="uav2d")


def test_an_infeasible_result_is_not_stored(tmp_path: Path) -> None:
    # sqrt(2) m in 2 s along the heading: peak speed 1.875 * 1.41 / 2 = 1.33 m/s, over the uav2d's 0.6 m/s.
    path = tmp_path / "uav.sqlite"
    _uav(path, 2.0)
    res = runner.invoke(app, ["learn", "fly", "--library", str(path), "--json", "--updates", "10"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["initial_feasibility"]["feasible"] is False and out["feasibility"]["feasible"] is False
    assert out["stored"] is False and "infeasible for uav2d: speed" in out["reason"]
    assert out["feasibility"]["violations"][0]["kind"] == "speed"


def test_the_limits_penalty_pulls_a_too_fast_maneuver_towards_the_limits(tmp_path: Path) -> None:
    path = tmp_path / "uav.sqlite"
    _uav(path, 2.0)
    peak = {}
    for weight in ("0", "1e6"):
        res = runner.invoke(app, ["learn", "fly", "--library", str(path), "--json", "--updates", "30",
                                  "--limit-weight", weight, "--dry-run"])
        assert res.exit_code == 0, res.output
        peak[weight] = json.loads(res.stdout)["feasibility"]["checks"][0]["maximum"]
    assert peak["1e6"] < peak["0"]
