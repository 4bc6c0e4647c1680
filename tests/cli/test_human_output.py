"""Human output of each command at 80 columns: no ``None``, no line over 80, units shown, arrays summarized."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.cli._render import format_value

runner = CliRunner()


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    d = tmp_path_factory.mktemp("human")
    lib = str(d / "lib.sqlite")
    for name, goal in (("a", "1,1,0"), ("b", "1.5,1.5,0")):
        assert runner.invoke(app, ["mpc", "stabilize", "--goal", goal, "--out", str(d / f"{name}.npz"),
                                   "--json"]).exit_code == 0
        assert runner.invoke(app, ["imitate", str(d / f"{name}.npz"), "--name", name, "--system", "uav2d",
                                   "--library", lib, "--json"]).exit_code == 0
    yield {"dir": str(d), "lib": lib, "a": str(d / "a.npz")}


def _commands(m: dict[str, str]) -> list[tuple[list[str], tuple[str, ...]]]:
    lib = ["--library", m["lib"]]
    return [
        (["mpc", "stabilize", "--goal", "1,1,0"], ("time", " s", " m", " rad", " ms", "reached")),
        (["mpc", "track", m["a"]], ("final state", "reached", " m", " rad")),
        (["imitate", m["a"]], ("rmse", " m", " rad", "duration", " s")),
        (["rollout", "a", *lib], ("final", " m", " rad")),
        (["synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0", *lib], ("alpha", "hull", " m")),
        (["combine", "a", "b", "--alpha", "0.5,0.5", "--name", "c", "--duration", "max", *lib],
         ("goal", " m", "duration", " s")),
        (["library", "show", "a", "--history", *lib], ("provenance", " m", "revisions of a")),
        (["library", "list", *lib], ("duration",)),
    ]


def test_each_command_reads_at_80_columns(made: dict[str, str]) -> None:
    for argv, expected in _commands(made):
        res = runner.invoke(app, argv)
        assert res.exit_code == 0, (argv, res.output)
        text = res.stdout
        assert "None" not in text, (argv, text)
        assert max(len(line) for line in text.splitlines()) <= 80, (argv, text)
        for fragment in expected:
            assert fragment in text, (argv, fragment, text)


def test_numbers_have_4_significant_digits_and_arrays_are_summarized() -> None:
    assert format_value("time", 5.600000000000001) == "5.6 s"
    assert format_value("final_error", 0.9999999996465245).startswith("1 ")
    assert format_value("goal", [1.0, 1.0, 0.0], ("m", "m", "rad")) == "(1 m, 1 m, 0 rad)"
    assert format_value("costs", list(range(100))) == "shape (100,), range [0, 99], first 0, last 99"
    assert format_value("state_upper", [2.0, None]) == "(2, -)"


def test_hints_name_cli_options_and_one_file_format_is_read_everywhere(made: dict[str, str]) -> None:
    lib = ["--library", made["lib"]]
    res = runner.invoke(app, ["combine", "a", "b", "--alpha", "0.5,0.5", "--name", "d", *lib])
    assert res.exit_code == 2 and "--duration max" in res.stderr and "duration=" not in res.stderr
    exported = str(Path(made["dir"]) / "a-export.npz")
    bare = str(Path(made["dir"]) / "a-bare.npz")
    assert runner.invoke(app, ["library", "export", "a", exported, *lib]).exit_code == 0
    assert runner.invoke(app, ["imitate", made["a"], "--out", bare, "--json"]).exit_code == 0
    for path in (exported, bare):  # both kinds roll out and certify
        assert runner.invoke(app, ["rollout", path, "--json"]).exit_code == 0, path
        assert runner.invoke(app, ["certify", path, "--json"]).exit_code == 0, path
    res = runner.invoke(app, ["library", "import", exported, *lib])
    assert res.exit_code == 2 and "--name NEW" in res.stderr
    assert runner.invoke(app, ["library", "import", exported, "--name", "a2", *lib]).exit_code == 0
    res = runner.invoke(app, ["library", "import", bare, "--name", "a3", *lib, "--json"])
    assert res.exit_code == 0, res.output


def test_imitate_says_what_it_repaired(tmp_path: Path) -> None:
    import json

    import numpy as np

    t = np.linspace(0.0, 2.0, 201)
    t = np.insert(t, 50, t[50])  # one duplicate timestamp at 0.5 s
    path = tmp_path / "dup.npz"
    np.savez(path, t=t, y=np.stack([np.sin(t), np.cos(t)], axis=1))
    data = json.loads(runner.invoke(app, ["imitate", str(path), "--json"]).stdout)
    assert data["defects"] == 1 and len(data["repairs"]) == 1
    rep = data["repairs"][0]
    assert rep["kind"] == "duplicate_timestamps" and rep["count"] == 1 and rep["t_start"] == pytest.approx(0.5)
    text = runner.invoke(app, ["imitate", str(path)]).stdout
    assert "duplicate timestamps" in text and "kept first" in text and "0.5" in text
    assert max(len(line) for line in text.splitlines()) <= 80


def test_velocities_carry_the_state_units_per_second() -> None:
    units = ("m", "m", "rad")
    assert format_value("final", [1.0, 2.0, 0.5], units) == "(1 m, 2 m, 0.5 rad)"
    assert format_value("final_velocity", [0.6, 0.0, 0.7854], units) == "(0.6 m/s, 0 m/s, 0.7854 rad/s)"
    assert format_value("demo_start_velocity", [0.6, 0.0, 0.7854], units) == "(0.6 m/s, 0 m/s, 0.7854 rad/s)"
    assert format_value("max_step_ydd", [1.0, 1.0, 1.0], units) == "(1 m/s^2, 1 m/s^2, 1 rad/s^2)"
