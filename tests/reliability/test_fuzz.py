"""Fuzzing: random command lines and damaged files never end in an unhandled exception.

* The CLI: argv drawn from the real commands and options plus junk. Exit code 0 or 2 (1 only under ``--debug``,
  which re-raises aeroprim's own errors on purpose), never a Python traceback in the output. The numerical engines
  behind ``simulate``, ``mpc`` and ``library build`` are replaced by a stub that stops right after the arguments
  were parsed and validated, so that a random ``--max-time 1e308`` cannot make the fuzz slow; the argument
  handling is all real.
* The readers (:func:`aeroprim.io.load_demonstration`, :func:`aeroprim.io.summarize_ulog`): random bytes,
  truncations of valid CSV / NPZ files, truncations of the real PX4 logs. Only aeroprim's typed errors come out.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import aeroprim.control as control
import aeroprim.control.mpc as control_mpc
import aeroprim.io as aio
import aeroprim.library._build as library_build
import aeroprim.primitives as prim
from aeroprim._errors import AeroprimError
from aeroprim.cli import app
from aeroprim.io._ulog_file import ULOG_MAGIC


class _Validated(Exception):
    """Raised by the engine stubs: the command got as far as calling the solver with checked arguments."""


def _stop(*args: Any, **kwargs: Any) -> Any:
    raise _Validated


# the CLI imports its engines when a command runs (fast start-up), so they are replaced where they live
_ENGINES = [(control_mpc, "stabilize"), (control_mpc, "track_reference"), (control, "track"),
            (library_build, "_client")]  # a library build stops where it would start its Dask cluster


@pytest.fixture(scope="module")
def fuzz_files() -> Iterator[dict[str, str]]:
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        t = np.linspace(0.0, 2.0, 81)
        y = np.stack([np.sin(t), np.cos(t), 0.1 * t], axis=1)
        np.savez(d / "demo.npz", t=t, y=y)
        rows = (f"{a},{b},{c}" for a, b, c in zip(t, y[:, 0], y[:, 1], strict=True))
        (d / "demo.csv").write_text("t,x[m],roll[deg]\n" + "\n".join(rows))
        prim.save_dmp(d / "prim.npz", prim.fit_dmp(t, y, params=prim.DMPParams(n_basis=8)).dmp)
        (d / "junk.ulg").write_bytes(b"ULog\x01\x12\x35" + bytes(range(256)))
        (d / "empty.csv").write_text("")
        yield {"npz": str(d / "demo.npz"), "csv": str(d / "demo.csv"), "prim": str(d / "prim.npz"),
               "ulg": str(d / "junk.ulg"), "empty": str(d / "empty.csv"), "missing": str(d / "missing.npz"),
               "dir": str(d), "out_npz": str(d / "out.npz"), "out_csv": str(d / "out.csv"), "out_txt": str(d / "o.txt")}


def _vocabulary() -> dict[tuple[str, ...], tuple[list[str], int]]:
    """Every (sub)command path of the real app with its options and number of positional arguments."""
    import typer.main

    found: dict[tuple[str, ...], tuple[list[str], int]] = {}

    def walk(cmd: Any, path: tuple[str, ...]) -> None:
        opts = [o for p in cmd.params for o in getattr(p, "opts", []) if o.startswith("-")]
        n_args = sum(1 for p in cmd.params if type(p).__name__.endswith("Argument"))
        found[path] = (opts, n_args)
        for name, sub in getattr(cmd, "commands", {}).items():
            walk(sub, (*path, name))

    walk(typer.main.get_command(app), ())
    return found


#: Every command but ``reproduce`` (a random ``reproduce`` would run the whole paper; its options are tested in
#: tests/cli/test_cli_reproduce.py). Library commands act on an empty temporary library ($AEROPRIM_LIBRARY).
_FUZZED = ("imitate", "rollout", "simulate", "mpc", "demos", "library", "combine", "synthesize", "sequence",
           "certify", "learn")
_VOCABULARY = {k: v for k, v in _vocabulary().items() if not k or k[0] in _FUZZED}
_COMMANDS = sorted(_VOCABULARY)
_OPTIONS = sorted({o for opts, _ in _VOCABULARY.values() for o in opts} | {"--bogus", "-v", "--help"})
_VALUES = ["0", "-1", "1", "3", "0.5", "2.5", "1e308", "-1e308", "nan", "inf", "-inf", "abc", "", " ", "1,2",
           "1,2,3", "1,,2", "a,b,c", "0:1", "1:0", ":", "5:", "x", "y", "z", "roll", "rk4", "euler", "iol",
           "feedforward", "plant", "mpc", "refuse", "drop", "interpolate", "ijspeert2013", "perk2022",
           "vehicle_local_position", "--", "-", "\x00", "é", "1" * 400]
_FILE_KEYS = ["npz", "csv", "prim", "ulg", "empty", "missing", "dir", "out_npz", "out_csv", "out_txt"]


@st.composite
def argv_strategy(draw: st.DrawFn) -> list[str | tuple[str]]:
    argv: list[str | tuple[str]] = []
    if draw(st.integers(0, 3)) == 0:
        argv.append(draw(st.sampled_from(["--verbose", "--version", "--help", "--debug", "--nope"])))
    command = draw(st.sampled_from(_COMMANDS))
    own, n_args = _VOCABULARY[command]
    argv += command
    for _ in range(n_args if draw(st.integers(0, 5)) else 0):
        argv.append((draw(st.sampled_from(_FILE_KEYS)),))  # a file placeholder
    for _ in range(draw(st.integers(0, 5))):
        use_own = bool(own) and draw(st.integers(0, 9)) > 0
        argv.append(draw(st.sampled_from(own if use_own else _OPTIONS)))
        if draw(st.integers(0, 5)):
            kind = draw(st.integers(0, 5))
            if kind == 0:
                argv.append((draw(st.sampled_from(_FILE_KEYS)),))
            elif kind == 1:
                argv.append(draw(st.text(max_size=12)))
            else:
                argv.append(draw(st.sampled_from(_VALUES)))
    return argv


runner = CliRunner()


@settings(max_examples=150, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(argv=argv_strategy())
def test_cli_never_crashes(fuzz_files: dict[str, str], monkeypatch_module: pytest.MonkeyPatch,
                           argv: list[str | tuple[str]]) -> None:
    args = [fuzz_files[a[0]] if isinstance(a, tuple) else a for a in argv]
    args = [a.replace("\x00", "") for a in args]  # argv of a real process cannot carry NUL
    result = runner.invoke(app, args)
    exc = result.exception
    assert result.exit_code in (0, 1, 2), (args, result.exit_code)
    if exc is not None and not isinstance(exc, (SystemExit, _Validated)):
        # only --debug may let an exception through, and only aeroprim's own (or a file error)
        assert "--debug" in args, (args, repr(exc))
        assert isinstance(exc, (AeroprimError, OSError)), (args, repr(exc))
    elif not isinstance(exc, _Validated):
        assert result.exit_code in (0, 2), (args, result.exit_code, repr(exc))
    assert "Traceback" not in result.stdout + result.stderr, args
    if result.exit_code == 2 and result.stderr.startswith("aeroprim: error:"):
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr


@pytest.fixture(scope="module")
def monkeypatch_module() -> Iterator[pytest.MonkeyPatch]:
    mp = pytest.MonkeyPatch()
    library_dir = tempfile.mkdtemp()
    mp.setenv("AEROPRIM_LIBRARY", str(Path(library_dir) / "fuzz-library.sqlite"))  # never the user's library
    mp.chdir(library_dir)  # a relative path drawn as an argument (--library 1) lands in the temporary folder
    for module, name in _ENGINES:
        mp.setattr(module, name, _stop)
    import aeroprim.experiments._figure4_helicopter as heli

    mp.setattr(heli, "track", _stop)
    yield mp
    mp.undo()
    shutil.rmtree(library_dir, ignore_errors=True)


def test_the_cli_harness_sees_each_outcome(fuzz_files: dict[str, str], monkeypatch_module: pytest.MonkeyPatch) -> None:
    assert runner.invoke(app, ["--version"]).exit_code == 0
    assert isinstance(runner.invoke(app, ["mpc", "stabilize"]).exception, _Validated)  # the stub, past validation
    assert isinstance(runner.invoke(app, ["simulate", "uav2d"]).exception, _Validated)
    refused = runner.invoke(app, ["rollout", fuzz_files["prim"], "--dt", "0"])
    assert refused.exit_code == 2 and refused.stderr.startswith("aeroprim: error: ValidationError")
    ok = runner.invoke(app, ["rollout", fuzz_files["prim"], "--json"])
    assert ok.exit_code == 0 and ok.stdout.startswith("{")


# ---------------------------------------------------------------------------------------------------- readers
def _load(path: Path, **kw: Any) -> None:
    with contextlib.suppress(AeroprimError):
        aio.load_demonstration(path, **kw)


@settings(max_examples=60)
@given(data=st.binary(max_size=2048), suffix=st.sampled_from([".csv", ".npz", ".ulg", ".txt", ""]))
def test_random_bytes_raise_only_typed_errors(data: bytes, suffix: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"random{suffix}"
        path.write_bytes(data)
        _load(path, topic="vehicle_local_position" if data.startswith(ULOG_MAGIC) else None)


@settings(max_examples=40)
@given(data=st.binary(min_size=1, max_size=512))
def test_random_bytes_after_the_ulog_magic(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "random.ulg"
        path.write_bytes(ULOG_MAGIC + data)
        _load(path, topic="vehicle_local_position")
        _load(path, topic="vehicle_local_position", allow_damaged=True)
        with contextlib.suppress(AeroprimError):
            aio.summarize_ulog(path)


def _valid_files(d: Path) -> dict[str, bytes]:
    t = np.linspace(0.0, 3.0, 121)
    y = np.stack([np.sin(t), t**2], axis=1)
    aio.save_npz(d / "a.npz", t, y, state_names=("x", "z"), units=("m", "m"))
    rows = "\n".join(f"{a:.6f},{b:.6f},{c:.6f}" for a, b, c in zip(t, y[:, 0], y[:, 1], strict=True))
    (d / "a.csv").write_text("# demo\nt[s],x[m],z[m]\n" + rows + "\n")
    return {"npz": (d / "a.npz").read_bytes(), "csv": (d / "a.csv").read_bytes()}


@settings(max_examples=60)
@given(kind=st.sampled_from(["npz", "csv"]), cut=st.floats(0.0, 1.0), flip=st.integers(-1, 4096))
def test_truncated_or_flipped_demonstrations(kind: str, cut: float, flip: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        original = _valid_files(d)[kind]
        data = bytearray(original[: int(cut * len(original))])
        if 0 <= flip < len(data):
            data[flip] ^= 0xFF
        path = d / f"damaged.{kind}"
        path.write_bytes(bytes(data))
        for policy in ("refuse", "interpolate"):
            _load(path, nan_policy=policy)


@settings(max_examples=15, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.sampled_from(["sample.ulg", "sample_px4_events.ulg"]), cut=st.floats(0.0, 1.0))
def test_truncated_real_ulogs(px4_dir: Path, which: str, cut: float) -> None:
    original = (px4_dir / which).read_bytes()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / which
        path.write_bytes(original[: int(cut * len(original))])
        for damaged in (False, True):
            _load(path, topic="vehicle_local_position", allow_damaged=damaged)
        with contextlib.suppress(AeroprimError):
            aio.summarize_ulog(path)


def test_truncated_real_ulog_is_refused_then_readable_on_request(px4_dir: Path, tmp_path: Path) -> None:
    original = (px4_dir / "sample.ulg").read_bytes()
    path = tmp_path / "half.ulg"
    path.write_bytes(original[: len(original) // 2])
    with pytest.raises(AeroprimError, match="truncated"):
        aio.load_demonstration(path, topic="vehicle_local_position")
    full = aio.load_demonstration(px4_dir / "sample.ulg", topic="vehicle_local_position")
    part = aio.load_demonstration(path, topic="vehicle_local_position", allow_damaged=True)
    assert 0 < part.t.size < full.t.size
    assert np.all(np.isfinite(part.y))
