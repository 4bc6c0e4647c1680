"""``library show NAME --history --plot FILE``: the learning curves of every learned revision, as stored."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.library import open_library
from aeroprim.plotting import history_figure
from aeroprim.primitives import DMPParams, fit_dmp

runner = CliRunner()


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("hist") / "lib.sqlite"
    t = np.linspace(0.0, 1.0, 101)
    y = 10 * t**3 - 15 * t**4 + 6 * t**5
    with open_library(path) as lib:
        lib.add("reach", fit_dmp(t, y, params=DMPParams(n_basis=10)).dmp, system="test")
        lib.add("plain", fit_dmp(t, y, params=DMPParams(n_basis=10)).dmp, system="test")
    for seed in ("1", "2"):
        res = runner.invoke(app, ["learn", "reach", "--library", str(path), "--updates", "6", "--seed", seed,
                                  "--cost", "via", "--via", "0.5", "--via-time", "0.3", "--force", "--json"])
        assert res.exit_code == 0, res.output
    return path


def test_plot_draws_each_learned_revision_as_stored(library: Path, tmp_path: Path) -> None:
    png = tmp_path / "hist.png"
    res = runner.invoke(app, ["library", "show", "reach", "--history", "--plot", str(png),
                              "--library", str(library), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["plot"] == str(png)
    assert png.read_bytes().startswith(b"\x89PNG")
    with open_library(library, readonly=True) as lib:
        revs = [(r.revision, r.learning) for r in lib.history("reach")]
    fig = history_figure("reach", revs)
    lines = fig.axes[0].get_lines()
    assert len(lines) == 2  # revisions 2 and 3; revision 1 was imitated, not learned
    for line, (_, learning) in zip(lines, [r for r in revs if r[1] is not None], strict=True):
        np.testing.assert_array_equal(line.get_ydata(), [learning["initial_cost"], *learning["costs"]])
    # revision 3 continues where revision 2 ended, on one update axis
    assert lines[1].get_xdata()[0] == lines[0].get_xdata()[-1]
    assert len(fig.axes[1].get_lines()) == 1  # one noise curve per state of the 1-D primitive
    # the plot is ours now: a rerun may replace it; an unrelated PNG needs --force
    again = runner.invoke(app, ["library", "show", "reach", "--history", "--plot", str(png), "--library",
                                str(library)])
    assert again.exit_code == 0, again.output
    assert "learning (PI^2)" in again.stdout and "6 updates from rev 2" in again.stdout
    other = tmp_path / "other.png"
    other.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 100)
    refused = runner.invoke(app, ["library", "show", "reach", "--history", "--plot", str(other), "--library",
                                  str(library)])
    assert refused.exit_code == 2 and "--force" in refused.stderr
    assert other.read_bytes() == b"\x89PNG\r\n\x1a\n" + b"\0" * 100


def test_plot_refuses_what_it_cannot_draw_before_writing(library: Path, tmp_path: Path) -> None:
    png = tmp_path / "none.png"
    for argv, fragment in (
        (["library", "show", "plain", "--history", "--plot", str(png)], "aeroprim learn plain"),
        (["library", "show", "reach", "--plot", str(png)], "--history"),
        (["library", "show", "reach", "--history", "--plot", str(tmp_path / "x.svg")], ".png"),
    ):
        res = runner.invoke(app, [*argv, "--library", str(library)])
        assert res.exit_code == 2 and fragment in res.stderr, (argv, res.output)
    assert not png.exists() and list(tmp_path.iterdir()) == []
