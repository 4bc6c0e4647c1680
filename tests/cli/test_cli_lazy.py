"""The command line loads its commands on first use: help lists them all without importing numpy & co."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import aeroprim.cli._app as cli_app
from aeroprim.cli import app
from aeroprim.cli._imitate import FORMULATION_NAMES
from aeroprim.primitives import FORMULATIONS

runner = CliRunner()
_SRC = str(Path(cli_app.__file__).resolve().parents[2])
_HEAVY = ("numpy", "scipy", "casadi", "matplotlib", "cvxpy")


def test_the_lazy_table_names_every_command_its_module_registers() -> None:
    listed = {module for module, _ in cli_app._LAZY.values()}
    assert listed <= set(cli_app._COMMAND_MODULES)  # the others are imported at start-up (and must be light)
    for name, (module, short) in cli_app._LAZY.items():
        assert name in cli_app._load_module(module), (name, module)
        assert short.endswith(".") and len(short) <= 66  # one line beside the name in an 80-column help
    registered = {n for m in listed for n in cli_app._load_module(m)}
    assert registered == set(cli_app._LAZY)


def test_help_lists_every_command_and_flags_are_plain() -> None:
    res = runner.invoke(app, ["--help"])
    assert res.exit_code == 0
    for name in cli_app._LAZY:
        assert f" {name} " in res.stdout
    res = runner.invoke(app, ["mpc", "stabilize", "--help"])
    assert res.exit_code == 0 and "--json" in res.stdout and "<bool>" not in res.stdout


@pytest.mark.parametrize("args", [["--help"], ["mpc", "stabilize", "--help"], ["imitate", "--help"],
                                  ["library", "show", "--help"], ["mpc", "stabilize", "--dt", "abc"]])
def test_help_and_argument_errors_import_no_heavy_library(args: list[str]) -> None:
    probe = ("import sys, runpy\nsys.argv = ['aeroprim', *sys.argv[1:]]\ntry:\n"
             "    runpy.run_module('aeroprim', run_name='__main__')\nexcept SystemExit:\n    pass\n"
             f"print(sorted(m for m in {_HEAVY!r} if m in sys.modules), file=sys.stderr)")
    out = subprocess.run([sys.executable, "-c", probe, *args], capture_output=True, text=True, check=False,
                         env={"PYTHONPATH": _SRC, "PATH": ""}, timeout=120)
    assert out.stderr.strip().splitlines()[-1] == "[]", out.stderr


def test_an_unknown_command_suggests_the_nearest() -> None:
    res = runner.invoke(app, ["mpcc"])
    assert res.exit_code == 2 and "mpc" in res.output


def test_formulation_names_in_help_are_the_library_s() -> None:
    assert FORMULATION_NAMES == FORMULATIONS


def test_planning_and_analysis_import_no_sdp_solver() -> None:
    """``aeroprim plan`` (and any command that flies or rolls out without a metric search) never waits for cvxpy:
    it is imported by the search that solves the SDP, not by the packages."""
    probe = ("import sys\nimport aeroprim.analysis, aeroprim.planning, aeroprim.library\n"
             "print(sorted(m for m in sys.modules if m.split('.')[0] in ('cvxpy', 'clarabel')), file=sys.stderr)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=False,
                         env={"PYTHONPATH": _SRC, "PATH": ""}, timeout=120)
    assert out.stderr.strip().splitlines()[-1] == "[]", out.stderr
