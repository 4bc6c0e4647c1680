"""``aeroprim reproduce`` through the CLI runner."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.cli._schemas import check_json

runner = CliRunner()


def test_reproduce_only_json_writes_figures_results_and_report(tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = runner.invoke(app, ["reproduce", "--out", str(out), "--only", "fig4,fig7", "--reduced", "--seed", "2",
                              "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert check_json("reproduce", data) == []  # the documented schema (cli/_schemas.py)
    assert list(data["figures"]) == ["fig4", "fig7"] and data["seed"] == 2 and data["reduced"] is True
    assert sorted(p.name for p in out.glob("*.png")) == ["fig4.png", "fig7.png"]
    assert data["outputs"]["figures"] == {k: str(out / f"{k}.png") for k in ("fig4", "fig7")}
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["agreement"] == data["agreement"]
    assert all(r["figure"] == "fig4" for r in data["agreement"]) and data["agreement"]
    page = (out / "report.html").read_text()
    assert "data-figure='fig4'" in page and "data-figure='fig7'" in page


def test_reproduce_prints_a_summary_table(tmp_path: Path) -> None:
    res = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--only", "fig6", "--reduced"])
    assert res.exit_code == 0, res.output
    assert "measured claims agree" in res.stdout and "fig6" in res.stdout
    assert (tmp_path / "fig6.png").is_file() and (tmp_path / "report.html").is_file()


def test_reproduce_refuses_an_unknown_figure(tmp_path: Path) -> None:
    res = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--only", "fig5"])
    assert res.exit_code == 2
    assert "only" in res.output


def test_reproduce_lists_failed_certificates_after_the_table(tmp_path: Path) -> None:
    # Figure 4's closed loop is not contracting (an eigenvalue with Re >= 0 on [0.45, 0.7] s): the terminal says so,
    # with units and 4 significant digits, as the top of report.html does.
    res = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--only", "fig4", "--reduced"])
    assert res.exit_code == 0, res.output
    assert "failed:" in res.stdout and "fig4/closed loop" in res.stdout and "not contracting" in res.stdout
    assert "deg" in res.stdout and "16.7" in res.stdout


def test_reproduce_prints_the_beyond_the_paper_table_apart(tmp_path: Path) -> None:
    res = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--only", "beyond_quadrotor_synthesis",
                              "--reduced"], env={"COLUMNS": "80"})
    assert res.exit_code == 0, res.output
    out = res.stdout
    assert "Beyond the paper" in out and "not in Perk & Inalhan 2022" in out.replace("\n", " ").replace("  ", " ")
    assert "measured claims agree" not in out  # no paper figure ran: no paper table
    assert "beyond_quadrotor_synthesis" in out and "tracking RMSE / max" in out and " m" in out
    assert max(len(line) for line in out.splitlines()) <= 80
    data = json.loads((tmp_path / "results.json").read_text())
    assert check_json("reproduce", data) == []
    assert list(data["beyond_paper"]["entries"]) == ["beyond_quadrotor_synthesis"] and data["figures"] == {}
    png = str(tmp_path / "beyond_quadrotor_synthesis.png")
    assert data["outputs"]["figures"] == {"beyond_quadrotor_synthesis": png}


def test_reproduce_refuses_a_missing_px4_log(tmp_path: Path) -> None:
    res = runner.invoke(app, ["reproduce", "--out", str(tmp_path / "o"), "--only", "beyond_quadrotor_hop",
                              "--px4-log", str(tmp_path / "absent.ulg")])
    assert res.exit_code != 0 and "px4_log" in res.output and not (tmp_path / "o" / "results.json").exists()
