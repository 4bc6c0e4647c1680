"""Every command's ``--json`` object has exactly the keys and JSON types its schema (cli/_schemas.py) documents."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.cli._schemas import SCHEMAS, check_json

runner = CliRunner()
PX4 = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "px4" / "sample_px4_events.ulg"


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("schemas")
    lib = str(d / "lib.sqlite")
    for name, goal in (("a", "1,1,0"), ("b", "1.5,1.5,0")):
        assert runner.invoke(app, ["mpc", "stabilize", "--goal", goal, "--out", str(d / f"{name}.npz")]).exit_code == 0
        res = runner.invoke(app, ["imitate", str(d / f"{name}.npz"), "--name", name, "--library", lib])
        assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["learn", "a", "--updates", "3", "--force", "--library", lib])
    assert res.exit_code == 0, res.output
    return {"dir": str(d), "lib": lib, "a": str(d / "a.npz")}


def _cases(m: dict[str, str]) -> list[tuple[str, list[str]]]:
    lib = ["--library", m["lib"]]
    d = Path(m["dir"])
    return [
        ("imitate", ["imitate", m["a"]]),
        ("imitate", ["imitate", m["a"], "--name", "a2", "--out", str(d / "a2.npz"), *lib]),
        ("rollout", ["rollout", "a", *lib]),
        ("learn", ["learn", "b", "--dry-run", "--updates", "2", *lib]),
        ("learn", ["learn", "b", "--dry-run", "--updates", "0", *lib]),
        ("certify", ["certify", "a", *lib]),
        ("certify", ["certify", "a", "--store", *lib]),
        ("certify", ["certify", "a", "--system", "uav2d", *lib]),
        ("certify", ["certify", "uav2d"]),
        ("combine", ["combine", "a", "b", "--alpha", "0.5,0.5", "--name", "c", "--duration", "max", *lib]),
        ("synthesize", ["synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0", *lib]),
        ("sequence", ["sequence", "a", "b", "--name", "s", *lib]),
        ("mpc stabilize", ["mpc", "stabilize", "--goal", "1,1,0"]),
        ("mpc track", ["mpc", "track", m["a"]]),
        ("simulate helicopter", ["simulate", "helicopter"]),
        ("simulate uav2d", ["simulate", "uav2d"]),
        ("simulate uav2d", ["simulate", "uav2d", "a", *lib]),
        ("library list", ["library", "list", *lib]),
        ("library show", ["library", "show", "a", *lib]),
        ("library show", ["library", "show", "a", "--history", "--plot", str(d / "h.png"), *lib]),
        ("library export", ["library", "export", "a", str(d / "e.npz"), *lib]),
        ("library import", ["library", "import", str(d / "e.npz"), "--name", "e", *lib]),
        ("library retime", ["library", "retime", "e", "--factor", "1.5", *lib]),
        ("library retime", ["library", "retime", "e", "--duration", "9", "--name", "e-slow", *lib]),
        ("library remove", ["library", "remove", "e", *lib]),
        ("library coverage", ["library", "coverage", *lib]),
    ]


def test_each_command_prints_what_its_schema_documents(made: dict[str, str]) -> None:
    seen = set()
    for command, argv in _cases(made):
        res = runner.invoke(app, [*argv, "--json"])
        assert res.exit_code == 0, (argv, res.output)
        assert check_json(command, json.loads(res.stdout)) == [], argv
        seen.add(command)
    # below, in their own tests (build, reproduce, simulate quadrotor: test_simulate_quadrotor.py flies it), or
    # documented from the code only (plan: needs a built library)
    assert seen == set(SCHEMAS) - {"demos list", "demos segment", "library build", "reproduce", "plan",
                                   "simulate quadrotor"}


@pytest.mark.skipif(not PX4.is_file(), reason="the PX4 sample log is in ../shared/data/px4/ (not in the repo)")
def test_demos_commands_print_what_their_schemas_document() -> None:
    for command, argv in (("demos list", ["demos", "list", str(PX4)]),
                          ("demos list", ["demos", "list", str(PX4), "--topic", "vehicle_local_position"]),
                          ("demos segment", ["demos", "segment", str(PX4), "--topic", "vehicle_local_position",
                                             "--field", "z"])):
        res = runner.invoke(app, [*argv, "--json"])
        assert res.exit_code == 0, res.output
        assert check_json(command, json.loads(res.stdout)) == [], argv


def test_the_checker_finds_missing_extra_and_mistyped_keys() -> None:
    good = {"removed": "a", "primitives_left": 3}
    assert check_json("library remove", good) == []
    assert check_json("library remove", {"removed": "a"}) == ["library remove: missing key 'primitives_left'"]
    assert check_json("library remove", {**good, "x": 1}) == ["library remove: undocumented key 'x'"]
    assert check_json("library remove", {**good, "primitives_left": 1.5})[0].endswith("expected integer")
    assert check_json("library remove", {**good, "primitives_left": True})  # a boolean is not a count
    assert check_json("rollout", {**{key: [1.0] for key in SCHEMAS["rollout"]}, "n_steps": 1, "t_end": 1.0,
                                  "out": None, "feasibility": {}}) == []


def test_every_command_with_json_has_a_schema() -> None:
    from typer.main import get_group

    def walk(group: object, prefix: str) -> list[tuple[str, object]]:
        out = []
        for name, cmd in getattr(group, "commands", {}).items():
            full = f"{prefix}{name}"
            out += walk(cmd, full + " ") if hasattr(cmd, "commands") else [(full, cmd)]
        return out

    with_json = {name for name, cmd in walk(get_group(app), "")
                 if any("--json" in getattr(p, "opts", []) for p in getattr(cmd, "params", []))}
    missing = with_json - set(SCHEMAS)
    assert not missing, f"add the --json schema of {sorted(missing)} to aeroprim/cli/_schemas.py"
    assert set(SCHEMAS) <= with_json
