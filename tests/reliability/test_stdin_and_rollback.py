"""A demonstration piped into ``imitate -`` (within the size limit), and imitate's outputs: both or neither."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import aeroprim.cli._paths as paths
from aeroprim.cli import app
from aeroprim.cli._stdin import demonstration_file
from aeroprim.library import open_library

runner = CliRunner()
REPO = Path(__file__).resolve().parents[2]
T = np.linspace(0.0, 2.0, 201)
CSV = "t,x,y\n" + "\n".join(f"{t:.17g},{np.sin(t):.17g},{t / 2:.17g}" for t in T) + "\n"


def test_a_csv_piped_in_is_the_same_demonstration_as_the_file(tmp_path: Path) -> None:
    path = tmp_path / "demo.csv"
    path.write_text(CSV)
    from_file = json.loads(runner.invoke(app, ["imitate", str(path), "--json"]).stdout)
    for arg in ("-", "/dev/stdin"):
        res = runner.invoke(app, ["imitate", arg, "--json"], input=CSV)
        assert res.exit_code == 0, res.output
        piped = json.loads(res.stdout)
        assert piped["sha256"] == from_file["sha256"] and piped["source"] == arg
        assert piped["rmse"] == from_file["rmse"] and piped["goal"] == from_file["goal"]


def test_a_real_pipe_and_a_redirect_work_as_a_shell_gives_them(tmp_path: Path) -> None:
    path = tmp_path / "demo.csv"
    path.write_text(CSV)
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    code = "import sys; from aeroprim.cli import main; sys.argv = ['aeroprim', *sys.argv[1:]]; main()"
    piped = subprocess.run([sys.executable, "-c", code, "imitate", "/dev/stdin", "--json"], input=CSV.encode(),
                           capture_output=True, env=env, timeout=300)
    assert piped.returncode == 0, piped.stderr
    with path.open("rb") as fh:
        redirected = subprocess.run([sys.executable, "-c", code, "imitate", "-", "--json"], stdin=fh,
                                    capture_output=True, env=env, timeout=300)
    assert redirected.returncode == 0, redirected.stderr
    assert json.loads(piped.stdout)["sha256"] == json.loads(redirected.stdout)["sha256"]


def test_stdin_over_the_size_limit_or_empty_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AEROPRIM_MAX_FILE_BYTES", "1000")
    res = runner.invoke(app, ["imitate", "-"], input=CSV)
    assert res.exit_code == 2 and "more than the 1000 B" in res.stderr and "AEROPRIM_MAX_FILE_BYTES" in res.stderr
    monkeypatch.delenv("AEROPRIM_MAX_FILE_BYTES")
    res = runner.invoke(app, ["imitate", "-"], input="")
    assert res.exit_code == 2 and "standard input is empty" in res.stderr


def test_reading_stops_one_byte_past_the_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AEROPRIM_MAX_FILE_BYTES", "4096")
    stream = io.BytesIO(b"t,x\n" + b"0,0\n" * 100_000)
    with pytest.raises(Exception, match="more than"), demonstration_file(Path("-"), stream):
        pass
    assert stream.tell() == 4097  # never more than the limit and one byte are read


def test_a_fifo_named_as_the_demonstration_is_still_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "demo.csv"
    os.mkfifo(fifo)
    res = runner.invoke(app, ["imitate", str(fifo)])
    assert res.exit_code == 2 and "FIFO" in res.stderr


def test_imitate_rolls_the_library_back_when_the_file_cannot_be_renamed(tmp_path: Path,
                                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    demo, lib, out = tmp_path / "demo.csv", tmp_path / "lib.sqlite", tmp_path / "p.npz"
    demo.write_text(CSV)
    with open_library(lib) as store:
        store.add("kept", _any_dmp(), system="test")
    real = os.replace

    def failing(src: Any, dst: Any) -> None:
        if Path(dst) == out:
            raise OSError(28, "No space left on device")
        real(src, dst)

    monkeypatch.setattr(paths.os, "replace", failing)
    res = runner.invoke(app, ["imitate", str(demo), "--name", "new", "--library", str(lib), "--out", str(out)])
    assert res.exit_code == 2 and "No space left" in res.stderr, res.output
    with open_library(lib, readonly=True) as store:
        assert store.names() == ["kept"]  # the entry stored before the failed rename was taken out again
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.csv", "lib.sqlite"]  # no temp file, no p.npz
    monkeypatch.setattr(paths.os, "replace", real)
    res = runner.invoke(app, ["imitate", str(demo), "--name", "new", "--library", str(lib), "--out", str(out)])
    assert res.exit_code == 0, res.output  # the rerun is not a DuplicateNameError
    with open_library(lib, readonly=True) as store:
        assert sorted(store.names()) == ["kept", "new"] and out.is_file()


def _any_dmp() -> Any:
    from aeroprim.primitives import DMPParams, fit_dmp

    return fit_dmp(T, np.sin(T), params=DMPParams(n_basis=5)).dmp
