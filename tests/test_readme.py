"""The README's command-line walk-through runs exactly as written (after the Quick start), in a scratch copy.

The block under "## Using it" is run by bash, line for line, in a temporary folder laid out like the
repository (``../shared/data/px4`` beside it, ``.venv/bin/activate`` putting this interpreter's ``aeroprim``
on PATH); it must finish with status 0 and write only under ``out/``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"


def using_it_block() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Using it", 1)[1]
    match = re.search(r"```\n(.*?)```", section, flags=re.S)
    assert match is not None, "README: no command block under '## Using it'"
    return match.group(1)


def test_readme_commands_name_only_out_for_outputs() -> None:
    block = using_it_block()
    assert block.startswith(". .venv/bin/activate")
    for target in re.findall(r"--(?:out|library) (\S+)", block):
        assert target.startswith("out/"), target


@pytest.mark.slow
@pytest.mark.skipif(not (SHARED / "data" / "px4" / "sample_px4_events.ulg").is_file(),
                    reason="the PX4 sample log ../shared/data/px4/sample_px4_events.ulg is absent")
def test_readme_commands_run_as_written(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    (repo / ".venv" / "bin").mkdir(parents=True)
    (tmp_path / "shared").symlink_to(SHARED)
    bindir = Path(sys.executable).parent
    (repo / ".venv" / "bin" / "activate").write_text(f'export PATH="{bindir}:$PATH"\n')
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "AEROPRIM_LIBRARY": str(tmp_path / "unused.sqlite")}
    script = "set -euo pipefail\n" + using_it_block()
    run = subprocess.run(["bash", "-c", script], cwd=repo, env=env, capture_output=True, text=True, timeout=900,
                         check=False)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    written = {p.relative_to(repo).parts[0] for p in repo.rglob("*") if p.is_file()}
    assert written == {".venv", "out"}, written
    assert (repo / "out" / "mid.csv").is_file() and (repo / "out" / "lib.sqlite").is_file()
    assert "not reached" not in run.stderr


def planning_block() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("### Planning through clutter", 1)[1]
    match = re.search(r"```\n(.*?)```", section, flags=re.S)
    assert match is not None, "README: no command block under '### Planning through clutter'"
    return match.group(1)


@pytest.mark.slow
def test_readme_planning_commands_plan_as_written(tmp_path: Path) -> None:
    """The planning example's commands (library build, the 2-D plan, the 3-D plan) run as written and issue
    certified plans (the 2-D example was refused at the default margin while the README said it planned)."""
    repo = tmp_path / "repo"
    (repo / "out").mkdir(parents=True)
    (repo / "examples").symlink_to(ROOT / "examples")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "AEROPRIM_CACHE": str(tmp_path / "cache"),
           "PATH": f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"}
    script = "set -euo pipefail\n" + planning_block()
    run = subprocess.run(["bash", "-c", script], cwd=repo, env=env, capture_output=True, text=True, timeout=1500,
                         check=False)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert run.stdout.count("certified plan through") == 2, run.stdout[-2000:]  # the 2-D and the 3-D plan
    assert (repo / "out" / "plan.png").is_file() and (repo / "out" / "plan3d.png").is_file()
