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
