"""``reproduce`` killed with SIGKILL leaves its temporary folder; the next run removes it, and only such folders."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

import aeroprim.experiments as experiments
from aeroprim.cli import app
from aeroprim.cli._reproduce import _stage_prefix, remove_stale_stages

runner = CliRunner()
REPO = Path(__file__).resolve().parents[2]

#: A reproduce whose experiments write a file into the stage and then wait to be killed.
_HANGING = """
import sys, time
import aeroprim.experiments as experiments
def hang(**kwargs):
    (kwargs["library_path"].parent / "fig4.png").write_bytes(b"half")
    print("staged", flush=True)
    time.sleep(600)
experiments.reproduce = hang
from aeroprim.cli import main
sys.argv = ["aeroprim", "reproduce", "--reduced", "--out", sys.argv[1]]
main()
"""


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_a_killed_run_is_cleaned_up_by_the_next(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    proc = subprocess.Popen([sys.executable, "-c", _HANGING, str(out)], stdout=subprocess.PIPE, env=env)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == b"staged"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    left = [p for p in tmp_path.iterdir() if p.name.startswith(".out.partial-")]
    assert len(left) == 1 and (left[0] / "fig4.png").is_file() and not out.exists()

    def interrupted(**kwargs: Any) -> Any:
        raise KeyboardInterrupt

    monkeypatch.setattr(experiments, "reproduce", interrupted)
    result = runner.invoke(app, ["reproduce", "--reduced", "--out", str(out)])
    assert result.exit_code == 130
    assert "removed 1 unfinished output folder" in result.stderr and left[0].name in result.stderr
    assert list(tmp_path.iterdir()) == []  # the killed run's folder and this run's are both gone


def test_only_dead_runs_of_this_host_are_removed(tmp_path: Path) -> None:
    out = tmp_path / "out"
    prefix = _stage_prefix(out)
    dead = tmp_path / f"{prefix}{_dead_pid()}-abc"
    live = tmp_path / f"{prefix}{os.getpid()}-def"
    other_host = tmp_path / f".out.partial-elsewhere-{_dead_pid()}-ghi"
    unnamed = tmp_path / ".out.partial-xyz"
    other_out = tmp_path / f".results{prefix[len('.out'):]}{_dead_pid()}-jkl"
    file_named = tmp_path / f"{prefix}{_dead_pid()}-file"
    for d in (dead, live, other_host, unnamed, other_out):
        d.mkdir()
        (d / "fig4.png").write_bytes(b"x")
    file_named.write_text("not a folder")
    assert remove_stale_stages(out) == [dead]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        p.name for p in (live, other_host, unnamed, other_out, file_named))
