"""Every option an error or warning names exists on the command line (checked against the parser)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import typer.main
from typer.testing import CliRunner

from aeroprim.cli import app

runner = CliRunner()


def _options() -> set[str]:
    found: set[str] = set()

    def walk(cmd: Any) -> None:
        for p in cmd.params:
            found.update(o for o in [*getattr(p, "opts", []), *getattr(p, "secondary_opts", [])] if o.startswith("--"))
        for sub in getattr(cmd, "commands", {}).values():
            walk(sub)

    walk(typer.main.get_command(app))
    return found


def _own_options(words: list[str]) -> set[str] | None:
    """The options of the (sub)command that ``aeroprim WORDS...`` names, or None when WORDS name no command."""
    root: Any = typer.main.get_command(app)
    cmd = root
    for word in words:
        sub = getattr(cmd, "commands", {}).get(word)
        if sub is None:
            break
        cmd = sub
    if cmd is root:
        return None
    return {o for p in cmd.params for o in [*getattr(p, "opts", []), *getattr(p, "secondary_opts", [])]}


def _quoted_commands_use_their_own_options(text: str) -> None:
    """A hint that quotes a whole command ('aeroprim library build --goals ...') names that command's options."""
    for quoted in re.findall(r"'(aeroprim [^']+)'", text):
        words = quoted.split()[1:]
        own = _own_options([w for w in words if not w.startswith("-")][:2])
        assert own is not None, quoted
        used = {w.split("=")[0] for w in words if w.startswith("--")}
        assert used <= own, (quoted, used - own)


def test_hints_name_existing_options(tmp_path: Path) -> None:
    lib = str(tmp_path / "lib.sqlite")
    demos = []
    for name, goal in (("a", "1,1,0"), ("b", "1.5,1.5,0")):
        out = str(tmp_path / f"{name}.npz")
        assert runner.invoke(app, ["mpc", "stabilize", "--goal", goal, "--out", out]).exit_code == 0
        assert runner.invoke(app, ["imitate", out, "--name", name, "--library", lib]).exit_code == 0
        demos.append(out)
    exported = str(tmp_path / "a-export.npz")
    assert runner.invoke(app, ["library", "export", "a", exported, "--library", lib]).exit_code == 0
    miss = str(tmp_path / "miss.npz")
    nan_csv = tmp_path / "nan.csv"
    world = tmp_path / "world.json"
    world.write_text('{"format": "aeroprim-world", "version": 1, "low": [0, 0], "high": [5, 5], "boxes": []}')
    nan_csv.write_text("t,x\n" + "\n".join(f"{i / 10},{'nan' if i == 5 else i}" for i in range(40)))
    cases = [
        ["mpc", "stabilize", "--preset", "paper", "--goal", "1,1,0", "--out", miss],  # warning: not reached
        ["imitate", miss],  # warning: the demonstration missed its goal
        ["mpc", "stabilize", "--horizon", "0"],
        ["mpc", "stabilize", "--goal", "3,0,0"],
        ["mpc", "stabilize", "--preset", "fast"],
        ["synthesize", "--system", "uav2d", "--goal", "1.25,1.5,0", "--library", lib],
        ["synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0", "--hull", "x,z", "--library", lib],
        ["combine", "a", "b", "--alpha", "0.5,0.5", "--name", "c", "--library", lib],
        ["library", "import", exported, "--library", lib],
        ["simulate", "helicopter", "--target-peak", "0.5"],
        ["imitate", str(nan_csv)],  # the NaN policy's hint
        ["plan", "--world", str(world), "--start", "1,1", "--goal", "4,4",
         "--library", str(tmp_path / "none.sqlite")],  # names how to build a library
    ]
    known = _options()
    seen = 0
    for argv in cases:
        res = runner.invoke(app, argv)
        named = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", res.stderr))
        assert named <= known, (argv, named - known, res.stderr)
        _quoted_commands_use_their_own_options(res.stderr)
        seen += len(named)
        assert "=True" not in res.stderr and "duration=" not in res.stderr, (argv, res.stderr)
    assert seen >= 10  # the hints do name options
    assert "--nan-policy" in runner.invoke(app, ["imitate", str(nan_csv)]).stderr
