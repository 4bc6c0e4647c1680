"""``aeroprim imitate`` and ``aeroprim rollout`` through the CLI runner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()


def write_csv(path: Path) -> np.ndarray:
    t = np.linspace(0.0, 2.0, 401)
    s = t / 2.0
    bump = s**3 * (10 - 15 * s + 6 * s**2)
    y = np.stack([1.5 * bump, 1.5 * bump + 0.3 * np.sin(np.pi * s)], axis=1)
    np.savetxt(path, np.column_stack([t, y]), delimiter=",", header="t,x[m],y[m]", comments="")
    return y


def test_imitate_csv_then_rollout_to_a_new_goal(tmp_path: Path) -> None:
    y = write_csv(tmp_path / "demo.csv")
    prim = tmp_path / "p.npz"
    res = runner.invoke(app, ["imitate", str(tmp_path / "demo.csv"), "--n-basis", "30", "--out", str(prim), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["n_samples"] == 401 and out["duration"] == 2.0
    assert out["state_names"] == ["x", "y"] and out["units"] == ["m", "m"]
    assert max(out["rmse"]) < 1e-3 * np.ptp(y)
    np.testing.assert_allclose(out["goal"], y[-1])

    res = runner.invoke(app, ["rollout", str(prim), "--goal", "1.0,1.2", "--t-end", "6", "--json"])
    assert res.exit_code == 0, res.output
    roll = json.loads(res.stdout)
    np.testing.assert_allclose(roll["final"], [1.0, 1.2], atol=1e-4)


def test_errors_are_one_line_and_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1\n1,abc\n2,3\n")
    res = runner.invoke(app, ["imitate", str(bad), "--json"])
    assert res.exit_code == 2
    assert res.stdout == ""
    assert res.stderr.startswith("aeroprim: error: ") and len(res.stderr.strip().splitlines()) == 1
    res = runner.invoke(app, ["imitate", str(tmp_path / "missing.csv")])
    assert res.exit_code == 2
    write_csv(tmp_path / "demo.csv")
    res = runner.invoke(app, ["imitate", str(tmp_path / "demo.csv"), "--formulation", "nope"])
    assert res.exit_code == 2 and "formulation: expected one of" in res.stderr
    res = runner.invoke(app, ["imitate", str(tmp_path / "demo.csv"), "--n-basis", "1000"])
    assert res.exit_code == 2 and "at least n_basis = 1000 samples" in res.stderr


def test_rollout_of_a_library_primitive_by_name(tmp_path: Path) -> None:
    write_csv(tmp_path / "demo.csv")
    lib = str(tmp_path / "lib.sqlite")
    res = runner.invoke(app, ["imitate", str(tmp_path / "demo.csv"), "--name", "demo", "--library", lib, "--json"])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["rollout", "demo", "--library", lib, "--goal", "2,1", "--t-end", "6", "--json"])
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(json.loads(res.stdout)["final"], [2.0, 1.0], atol=1e-4)
    res = runner.invoke(app, ["rollout", "nobody", "--library", lib])
    assert res.exit_code == 2 and "NotFoundError" in res.stderr
    res = runner.invoke(app, ["rollout", str(tmp_path / "typo.npz"), "--library", lib])
    assert res.exit_code == 2 and "FileNotFoundError" in res.stderr


def test_an_imitation_kept_nowhere_says_how_to_keep_it(tmp_path: Path) -> None:
    write_csv(tmp_path / "demo.csv")
    env = {"AEROPRIM_LIBRARY": str(tmp_path / "lib.sqlite")}
    res = runner.invoke(app, ["imitate", str(tmp_path / "demo.csv")], env=env)
    assert res.exit_code == 0, res.output
    assert "not stored" in res.stderr and "--name NAME" in res.stderr and "not stored" not in res.stdout
    assert not (tmp_path / "lib.sqlite").exists()  # and indeed nothing was stored
    kept = runner.invoke(app, ["imitate", str(tmp_path / "demo.csv"), "--name", "d"], env=env)
    assert kept.exit_code == 0, kept.output
    assert "not stored" not in kept.stderr and (tmp_path / "lib.sqlite").exists()
    quiet = runner.invoke(app, ["imitate", str(tmp_path / "demo.csv"), "--json"], env=env)
    assert quiet.exit_code == 0 and "not stored" not in quiet.stderr  # --json: one object on stdout, no notes
