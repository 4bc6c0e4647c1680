"""Commands that only read a library open it read-only (SQLite ``mode=ro``): every Library they make says so."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import aeroprim.library._library as library_module
from aeroprim.cli import app
from aeroprim.library import open_library
from aeroprim.primitives import DMPParams, fit_dmp

runner = CliRunner()


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("ro") / "lib.sqlite"
    t = np.linspace(0.0, 4.0, 201)
    s = 10 * (t / 4) ** 3 - 15 * (t / 4) ** 4 + 6 * (t / 4) ** 5
    with open_library(path) as store:
        for name, goal in (("a", (1.0, 1.0)), ("b", (1.5, 1.5))):
            y = np.stack([goal[0] * s, goal[1] * s, np.full_like(s, np.pi / 4)], axis=1)
            store.add(name, fit_dmp(t, y, params=DMPParams(n_basis=10), state_names=("x", "y", "beta")).dmp,
                      system="uav2d")
    return path


READERS = [
    ["simulate", "uav2d", "a"],
    ["rollout", "a"],
    ["certify", "a"],
    ["library", "show", "a", "--history"],
    ["library", "list"],
    ["library", "coverage"],
    ["learn", "a", "--dry-run", "--updates", "2"],
]


@pytest.mark.parametrize("argv", READERS, ids=lambda a: " ".join(a[:2]))
def test_a_reading_command_opens_the_library_read_only(lib: Path, argv: list[str], tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    opened: list[bool] = []
    real = library_module.Library.__init__

    def spy(self: Any, path: Any, *args: Any, readonly: bool = False, **kwargs: Any) -> None:
        opened.append(readonly)
        real(self, path, *args, readonly=readonly, **kwargs)

    monkeypatch.setattr(library_module.Library, "__init__", spy)
    res = runner.invoke(app, [*argv, "--library", str(lib), "--json"])
    assert res.exit_code == 0, res.output
    assert opened and all(opened), (argv, opened)


def test_export_writes_a_file_and_only_reads_the_library(lib: Path, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    opened: list[bool] = []
    real = library_module.Library.__init__

    def spy(self: Any, path: Any, *args: Any, readonly: bool = False, **kwargs: Any) -> None:
        opened.append(readonly)
        real(self, path, *args, readonly=readonly, **kwargs)

    monkeypatch.setattr(library_module.Library, "__init__", spy)
    res = runner.invoke(app, ["library", "export", "a", str(tmp_path / "a.npz"), "--library", str(lib)])
    assert res.exit_code == 0, res.output
    assert opened and all(opened) and (tmp_path / "a.npz").is_file()
