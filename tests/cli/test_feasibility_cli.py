"""Every command that makes or hands out a primitive says whether its vehicle can fly it (``feasibility``)."""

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
NAMES, UNITS = ("x", "y", "beta"), ("m", "m", "rad")


def _path(goal: tuple[float, float], duration: float) -> tuple[np.ndarray, np.ndarray]:
    """A straight unicycle flight along its heading, minimum-jerk, at rest at both ends.

    Its peak speed is ``1.875 * distance / duration``.
    """
    t = np.linspace(0.0, duration, 401)
    s = t / duration
    ramp = s**3 * (10 - 15 * s + 6 * s**2)
    heading = float(np.arctan2(goal[1], goal[0]))
    return t, np.stack([goal[0] * ramp, goal[1] * ramp, np.full_like(t, heading)], axis=1)


@pytest.fixture
def library(tmp_path: Path) -> Path:
    path = tmp_path / "lib.sqlite"
    with open_library(path) as lib:
        for name, goal, dur in (("slow", (1.0, 1.0), 8.0), ("fast", (1.5, 1.5), 2.0)):
            t, y = _path(goal, dur)
            lib.add(name, fit_dmp(t, y, params=DMPParams(n_basis=20), state_names=NAMES, units=UNITS).dmp,
                    system="uav2d")
        t, y = _path((1.0, 1.0), 8.0)
        lib.add("other", fit_dmp(t, y, params=DMPParams(n_basis=20)).dmp, system="test")
    return path


def _run(*args: str) -> dict:  # type: ignore[type-arg]
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_library_show_and_rollout_report_the_vehicle_verdict(library: Path) -> None:
    slow = _run("library", "show", "slow", "--library", str(library))["feasibility"]
    assert slow["feasible"] is True and slow["system"] == "uav2d"
    # 1.5 sqrt(2) m in 2 s with a minimum-jerk profile peaks at 1.875 * 2.12 / 2 = 1.99 m/s > 0.6 m/s.
    fast = _run("library", "show", "fast", "--library", str(library))["feasibility"]
    assert fast["feasible"] is False
    (v,) = fast["violations"]
    assert v["kind"] == "speed" and v["limit"] == pytest.approx(0.6) and v["maximum"] == pytest.approx(1.99, rel=1e-2)
    assert v["time"] == pytest.approx(1.0, abs=0.02)
    # Retimed to 8 s by rollout, the same primitive flies within the limits.
    ro = _run("rollout", "fast", "--duration", "8", "--library", str(library))["feasibility"]
    assert ro["feasible"] is True
    unknown = _run("library", "show", "other", "--library", str(library))["feasibility"]
    assert unknown["feasible"] is None and "not checked" in unknown["summary"]


def test_combine_and_synthesize_report_feasibility(library: Path) -> None:
    out = _run("combine", "slow", "fast", "--alpha", "0.5,0.5", "--name", "mid", "--duration", "weighted",
               "--library", str(library))
    # 1.25 sqrt(2) m in the weighted 5 s: peak 1.875 * 1.77 / 5 = 0.66 m/s, just over the limit.
    (v,) = out["feasibility"]["violations"]
    assert v["kind"] == "speed" and v["maximum"] == pytest.approx(0.663, rel=1e-2)
    syn = _run("synthesize", "--system", "uav2d", "--goal", "1.2,1.2,0.7853981633974483", "--library",
               str(library))
    assert syn["feasibility"]["system"] == "uav2d" and isinstance(syn["feasibility"]["feasible"], bool)


def test_human_output_has_one_feasibility_line(library: Path) -> None:
    res = runner.invoke(app, ["library", "show", "fast", "--library", str(library)])
    assert res.exit_code == 0 and "infeasible for uav2d: speed" in " ".join(res.stdout.split())


def test_an_unknown_system_is_not_checked_and_the_known_ones_are_named() -> None:
    from aeroprim.cli._feasibility import feasibility_entry

    t, y = _path((1.0, 1.0), 6.0)
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=10), state_names=NAMES, units=UNITS).dmp
    entry = feasibility_entry(dmp, "glider")
    assert entry["feasible"] is None and entry["violations"] == []
    assert "'glider'" in entry["summary"] and all(s in entry["summary"] for s in ("uav2d", "helicopter", "quadrotor"))


def test_a_primitive_file_names_its_vehicle_and_rollout_checks_it(tmp_path: Path) -> None:
    from aeroprim.primitives import load_dmp, save_dmp

    t, y = _path((1.5, 1.5), 2.0)  # 1.99 m/s at its peak: over the uav2d's 0.6 m/s
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=20), state_names=NAMES, units=UNITS).dmp
    tagged, bare = tmp_path / "fast.npz", tmp_path / "bare.npz"
    save_dmp(tagged, dmp, system="uav2d")
    save_dmp(bare, dmp)
    np.testing.assert_array_equal(load_dmp(tagged).weights, dmp.weights)  # the tag changes nothing else
    verdict = _run("rollout", str(tagged))["feasibility"]
    assert verdict["system"] == "uav2d" and verdict["feasible"] is False
    assert [v["kind"] for v in verdict["violations"]] == ["speed"]
    assert _run("rollout", str(bare))["feasibility"]["feasible"] is None  # not checked: no vehicle named
    assert _run("rollout", str(bare), "--system", "uav2d")["feasibility"]["feasible"] is False
    # imitate --out records the demonstration's vehicle, so the file is checked like a library entry
    demo, out = str(tmp_path / "d.npz"), str(tmp_path / "p.npz")
    assert runner.invoke(app, ["mpc", "stabilize", "--goal", "1,1,0", "--out", demo]).exit_code == 0
    assert _run("imitate", demo, "--out", out)["system"] == "uav2d"
    rolled = _run("rollout", out)["feasibility"]
    assert rolled["system"] == "uav2d" and rolled["feasible"] is True
