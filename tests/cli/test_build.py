"""``aeroprim library build`` and ``aeroprim library coverage`` through the CLI runner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.cli._schemas import check_json
from aeroprim.library import open_library, read_tasks

runner = CliRunner()
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning")


def test_build_then_rerun_then_coverage(tmp_path: Path) -> None:
    lib = tmp_path / "lib.sqlite"
    args = ["library", "build", "--goals", "x=0.5:1.5:2,y=0,beta=0", "--starts", "x=0,y=0:0.25:2,beta=0",
            "--n-basis", "8", "--certify", "--workers", "1", "--library", str(lib), "--json"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert check_json("library build", out) == []  # the documented schema (cli/_schemas.py)
    assert out["n_goals"] == 4 and out["n_new"] == 4 and out["complete"] and out["workers"] == 1
    assert out["n_stored"] + out["n_failed"] == 4 and sum(out["failures"].values()) == out["n_failed"]
    assert set(out["stage_seconds"]) == {"mpc", "fit", "feasibility", "certificate", "write"}
    with open_library(lib) as opened:
        tasks = read_tasks(opened.conn)
        assert sorted(t.start[1] for t in tasks) == [0.0, 0.0, 0.25, 0.25]
        assert all(r.dmp.n_basis == 8 and r.certificate is not None for r in opened.list())
    again = json.loads(runner.invoke(app, args).stdout)
    assert again["n_skipped"] == 4 and again["n_new"] == 0
    cov = runner.invoke(app, ["library", "coverage", "--library", str(lib), "--plot", str(tmp_path / "c.png"),
                              "--json"])
    assert cov.exit_code == 0, cov.output
    c = json.loads(cov.stdout)
    assert c["n_stored"] == out["n_stored"] and c["n_failed"] == out["n_failed"]
    assert 0.0 <= c["reachable_fraction"] <= 1.0 and (tmp_path / "c.png").stat().st_size > 1000


@pytest.mark.parametrize(("extra", "match"), [
    (["--goals", "x=0:1:2,y=0"], "--goals: missing state"),
    (["--goals", "x=1,y=0,beta=0", "--workers", "0"], "--workers"),
    (["--goals", "x=1,y=0,beta=0", "--workers", "1", "--scheduler", "tcp://127.0.0.1:1"], "either workers"),
    (["--goals", "x=1,y=0,beta=0", "--system", "helicopter"], "--system"),
])
def test_bad_options_are_one_line_errors(tmp_path: Path, extra: list[str], match: str) -> None:
    res = runner.invoke(app, ["library", "build", *extra, "--library", str(tmp_path / "lib.sqlite")])
    assert res.exit_code == 2 and match in res.output
    assert not (tmp_path / "lib.sqlite").exists()
