"""Human output of each command at 80 columns: no ``None``, no line over 80, units shown, arrays summarized."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.cli._render import format_value

runner = CliRunner()
PX4 = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "px4" / "sample_px4_events.ulg"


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
        (["library", "list", *lib], ("duration", " s", "created (UTC)")),
        (["simulate", "uav2d"], ("final x", " m", " deg", "m/s", "deg/s")),
        (["simulate", "uav2d", "a", *lib], ("primitive", " m", "final distance to goal")),
        (["simulate", "helicopter"], (" deg", "rad/s", "n saturated")),
        (["learn", "a", "--dry-run", "--updates", "3", *lib], ("initial cost", "dry run", "feasibility")),
        (["certify", "a", *lib], ("rate", " 1/s", "contracting")),
        (["certify", "dmp"], ("rate", " 1/s", "global")),
        (["certify", "a", "--system", "uav2d", *lib], ("rate", " 1/s", "system")),
        (["sequence", "a", "b", "--name", "s", *lib], ("junction times", " s", " m", " rad", "m/s^2")),
        (["library", "coverage", *lib], ("reachable fraction",)),
        (["library", "export", "a", str(Path(m["dir"]) / "x.npz"), *lib], ("sha256",)),
        (["library", "import", str(Path(m["dir"]) / "x.npz"), "--name", "x", *lib], ("revision",)),
        (["library", "remove", "x", *lib], ("removed x",)),
    ]


@pytest.mark.skipif(not PX4.is_file(), reason="the PX4 sample log is in ../shared/data/px4/ (not in the repo)")
def test_demos_commands_read_at_80_columns() -> None:
    for argv, expected in ((["demos", "list", str(PX4)], ("samples", "Hz", "from s", " B", " s")),
                           (["demos", "list", str(PX4), "--topic", "vehicle_local_position"], ("unit", " s")),
                           (["demos", "segment", str(PX4), "--topic", "vehicle_local_position", "--field", "z"],
                            ("peak at", " s", " m"))):
        res = runner.invoke(app, argv, env={"COLUMNS": "80"})
        assert res.exit_code == 0, (argv, res.output)
        _check_80(argv, res.stdout, expected)
    text = runner.invoke(app, ["demos", "list", str(PX4)], env={"COLUMNS": "80"}).stdout
    assert "\u2026" not in text.split("topics")[1]  # no column of the topics table is cut short


def _check_80(argv: list[str], text: str, expected: tuple[str, ...]) -> None:
    assert "None" not in text, (argv, text)
    assert max(len(line) for line in text.splitlines()) <= 80, (argv, text)
    for fragment in expected:
        assert fragment in text, (argv, fragment, text)


def test_certify_gives_its_diagnosis_once(made: dict[str, str]) -> None:
    res = runner.invoke(app, ["certify", "a", "--system", "uav2d", "--library", made["lib"]], env={"COLUMNS": "80"})
    assert res.exit_code == 0, res.output
    flat = " ".join(line.strip("│ ") for line in res.stdout.splitlines())
    if "why not" in res.stdout:
        assert flat.count("not contracting:") == 1, res.stdout
    from aeroprim.cli._certify import _notes_without

    why = "not contracting: mu >= 0 on t in [0, 1] s"
    assert _notes_without(f"SDP metric, kappa 1000; {why}", why) == "SDP metric, kappa 1000"
    assert _notes_without(why, why) is None and _notes_without("SDP", "") == "SDP"


def test_each_command_reads_at_80_columns(made: dict[str, str]) -> None:
    for argv, expected in _commands(made):
        res = runner.invoke(app, argv, env={"COLUMNS": "80"})
        assert res.exit_code == 0, (argv, res.output)
        _check_80(argv, res.stdout, expected)


def test_numbers_have_4_significant_digits_and_arrays_are_summarized() -> None:
    assert format_value("time", 5.600000000000001) == "5.6 s"
    assert format_value("final_error", 0.9999999996465245).startswith("1 ")
    assert format_value("goal", [1.0, 1.0, 0.0], ("m", "m", "rad")) == "(1 m, 1 m, 0 rad)"
    assert format_value("costs", list(range(100))) == "shape (100,), range [0, 99], first 0, last 99"
    assert format_value("state_upper", [2.0, None]) == "(2, -)"


def test_hints_name_cli_options_and_one_file_format_is_read_everywhere(made: dict[str, str]) -> None:
    lib = ["--library", made["lib"]]
    # combine's default --duration is synthesize's: the alpha-weighted mean of the parts' durations
    res = runner.invoke(app, ["combine", "a", "b", "--alpha", "0.25,0.75", "--name", "d", "--json", *lib])
    assert res.exit_code == 0, res.output
    durations = [json.loads(runner.invoke(app, ["library", "show", n, "--json", *lib]).stdout)["duration"]
                 for n in ("a", "b")]
    assert json.loads(res.stdout)["duration"] == pytest.approx(0.25 * durations[0] + 0.75 * durations[1])
    # and its default --alpha is equal weights: the combination's goal is the mean of the parts' goals
    res = runner.invoke(app, ["combine", "a", "b", "--name", "e", "--json", *lib])
    assert res.exit_code == 0, res.output
    goals = [json.loads(runner.invoke(app, ["library", "show", n, "--json", *lib]).stdout)["goal"] for n in "ab"]
    assert json.loads(res.stdout)["alpha"] == [0.5, 0.5]
    assert json.loads(res.stdout)["goal"] == pytest.approx(np.mean(goals, axis=0).tolist())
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


def test_a_unit_in_a_key_is_said_once_after_the_number() -> None:
    from aeroprim.cli._render import render_rows

    rows = dict(render_rows(
        {"peak_beta_deg": 61.29, "peak_w_deg": 45.0, "rmse_x": 0.1, "clearance_m": 0.154, "wind_m_s": 0.0,
         "tightest_at_m": [6.1, 5.4], "tube_horizon_s": 60.0, "n_flights": 20, "certified": True, "world_s": "w",
         "planning_seconds": {"route": 0.1, "total": 0.6}},
        units={"peak_beta_deg": "deg", "peak_w_deg": "deg/s", "rmse_x": "m"}))
    assert rows["peak beta"] == "61.29 deg" and rows["peak w"] == "45 deg/s" and rows["rmse x"] == "0.1 m"
    assert rows["clearance"] == "0.154 m" and rows["wind"] == "0 m/s" and rows["tightest at"] == "(6.1, 5.4) m"
    assert rows["tube horizon"] == "60 s" and rows["n flights"] == "20" and rows["certified"] == "yes"
    assert rows["world s"] == "w"  # not a number: the key is not a unit
    assert rows["planning"] == "" and rows["  route"] == "100 ms" and rows["  total"] == "600 ms"
    from aeroprim.cli._render import UNITS

    rows = dict(render_rows({"solve_ms_median": 28.71, "solve_ms_max": 51.9, "n_steps": 3}, units=UNITS))
    assert rows == {"solve median": "28.71 ms", "solve max": "51.9 ms", "n steps": "3"}  # the unit once


def test_names_and_labels_print_as_given_not_as_rich_markup(tmp_path: Path) -> None:
    """Square brackets are the user's: a primitive named "[red]m[s]" is listed so, and a label's unit "[s]" shows
    (rich read "[s]" as the strike style and dropped it: "time per stage [s]" printed as "time per stage")."""
    from aeroprim.cli._output import print_mapping
    from aeroprim.library import open_library
    from aeroprim.primitives import DMP, DMPParams

    path = tmp_path / "lib.sqlite"
    with open_library(path) as lib:
        lib.add("[red]m[s]", DMP(weights=np.zeros((3, 5)), start=np.zeros(3), goal=np.ones(3), duration=1.0,
                                 params=DMPParams(n_basis=5)), system="uav2d")
    res = runner.invoke(app, ["library", "list", "--library", str(path)], env={"COLUMNS": "120"})
    assert res.exit_code == 0, res.output
    assert "[red]m[s]" in res.output
    res = runner.invoke(app, ["library", "show", "[red]m[s]", "--library", str(path)], env={"COLUMNS": "120"})
    assert res.exit_code == 0 and "[red]m[s]" in res.output, res.output
    from aeroprim.cli._output import console

    with console.capture() as cap:
        print_mapping("t", {"time per stage [s]": "mpc 85.1, fit 0.848"})
    assert "time per stage [s]" in cap.get()


def test_a_long_value_wraps_at_80_columns_and_is_never_cut() -> None:
    """A path or name longer than the value column is folded onto the next lines, whole (it was cut with "..." at 80
    columns: ``aeroprim plan --system quadrotor`` showed "~/.cache/aeroprim/quad-tube/8643f5dbc922dbf9.n...")."""
    from rich.console import Console

    import aeroprim.cli._output as output

    path = "~/.cache/aeroprim/quad-tube/" + "0123456789abcdef" * 5 + ".npz"
    small = Console(width=80, markup=False, force_terminal=False)
    saved, output.console._console = output.console._console, small
    try:
        with small.capture() as cap:
            output.print_mapping("t", {"tube cache file": path, "tube method": "a b " * 40})
    finally:
        output.console._console = saved
    text = cap.get()
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "\u2026" not in text and "..." not in text
    cells = [line.split("\u2502")[2].strip() for line in text.splitlines() if line.count("\u2502") == 3]
    assert path in "".join(cells)


def test_times_a_stage_took_are_said_in_us_ms_or_s() -> None:
    """Stage times (keys ending _seconds) read as a person says them: 3 significant digits in us, ms or s, at the
    unit where the number lies in [1, 1000) (``aeroprim plan`` printed "1.093e-05 s")."""
    from aeroprim.cli._render import format_duration, render_rows

    cases = {1.093e-05: "10.9 us", 4.2e-7: "0.42 us", 0.0009996: "1 ms", 0.00123456: "1.23 ms", 0.5: "500 ms",
             0.9996: "1 s", 1.0: "1 s", 12.345: "12.3 s", 999.6: "1000 s", 1234.5: "1234 s", 0.0: "0 s",
             -0.0025: "-2.5 ms"}
    for value, text in cases.items():
        assert format_duration(value) == text, value
    assert format_duration(float("inf")) == "inf s"
    rows = dict(render_rows({"planning_seconds": {"route": 1.093e-05, "maneuver": 0.0587, "total": 2.5},
                             "wall_seconds": 83.25}))
    assert rows["  route"] == "10.9 us" and rows["  maneuver"] == "58.7 ms" and rows["  total"] == "2.5 s"
    assert rows["wall"] == "83.2 s"
