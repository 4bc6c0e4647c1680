"""``aeroprim library ...``, ``combine``, ``synthesize`` and ``sequence`` through the CLI runner."""

from __future__ import annotations

import json
import re
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.library import open_library
from aeroprim.primitives import DMP, DMPParams, combine_parallel, serial_combine

runner = CliRunner()
P = DMPParams(n_basis=10)


def _dmp(goal: tuple[float, ...], seed: int) -> DMP:
    rng = np.random.default_rng(seed)
    g = np.asarray(goal)
    return DMP(weights=rng.normal(scale=30.0, size=(g.size, 10)), start=np.zeros(g.size), goal=g, duration=3.0,
               params=P, state_names=("x", "y", "beta"), units=("m", "m", "rad"))


@pytest.fixture
def lib_path(tmp_path: Path) -> Path:
    path = tmp_path / "lib.sqlite"
    with open_library(path) as lib:
        lib.add("to_1_1", _dmp((1.0, 1.0, 0.0), 1), system="uav2d", provenance={"source": "mpc"})
        lib.add("to_15_15", _dmp((1.5, 1.5, 0.0), 2), system="uav2d")
        lib.add("to_15_1", _dmp((1.5, 1.0, 0.0), 3), system="uav2d")
    return path


def _run(*args: str) -> dict:  # type: ignore[type-arg]
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)  # type: ignore[no-any-return]


def _rows(path: Path) -> tuple[int, int, int]:
    with sqlite3.connect(path) as c:
        out = tuple(c.execute(f"SELECT count(*) FROM {t}").fetchone()[0] for t in ("entries", "revisions", "arrays"))
    c.close()
    return out  # type: ignore[return-value]


def test_list_show_remove(lib_path: Path) -> None:
    out = _run("library", "list", "--library", str(lib_path))
    assert [p["name"] for p in out["primitives"]] == ["to_15_1", "to_15_15", "to_1_1"]
    assert out["primitives"][0]["goal"] == [1.5, 1.0, 0.0] and out["primitives"][0]["units"] == ["m", "m", "rad"]
    show = _run("library", "show", "to_1_1", "--history", "--library", str(lib_path))
    assert show["provenance"] == {"source": "mpc"} and show["history"][0]["revision"] == 1
    assert _run("library", "remove", "to_15_1", "--library", str(lib_path))["primitives_left"] == 2
    res = runner.invoke(app, ["library", "show", "to_15_1", "--library", str(lib_path)])
    assert res.exit_code == 2 and "NotFoundError" in res.output


def test_library_from_the_environment(lib_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AEROPRIM_LIBRARY", str(lib_path))
    assert len(_run("library", "list")["primitives"]) == 3
    res = runner.invoke(app, ["library", "list"])
    assert res.exit_code == 0 and "to_15_15" in res.output


def test_export_then_import_into_another_library(lib_path: Path, tmp_path: Path) -> None:
    out = _run("library", "export", "to_1_1", str(tmp_path / "p.npz"), "--library", str(lib_path))
    assert Path(out["path"]).is_file()
    other = tmp_path / "other.sqlite"
    imp = _run("library", "import", str(tmp_path / "p.npz"), "--name", "copy", "--library", str(other))
    assert imp["name"] == "copy" and imp["system"] == "uav2d"
    with open_library(lib_path) as a, open_library(other) as b:
        x, y = a.get("to_1_1"), b.get("copy")
        assert x.dmp.weights.tobytes() == y.dmp.weights.tobytes() and y.provenance == {"source": "mpc"}
        assert y.metadata["imported_from"]["name"] == "to_1_1"


def test_combine_stores_eq25(lib_path: Path) -> None:
    out = _run("combine", "to_1_1", "to_15_15", "--alpha", "0.5,0.5", "--name", "mid", "--library", str(lib_path))
    np.testing.assert_allclose(out["goal"], [1.25, 1.25, 0.0])
    with open_library(lib_path) as lib:
        rec = lib.get("mid")
        ref = combine_parallel([lib.get("to_1_1").dmp, lib.get("to_15_15").dmp], [0.5, 0.5])
        np.testing.assert_array_equal(rec.dmp.weights, ref.weights)
        assert rec.provenance is not None and rec.provenance["alpha"] == [0.5, 0.5]


@pytest.mark.parametrize(("args", "error"), [
    (["to_1_1", "to_15_15", "--alpha", "0.5,0.6"], "sum to 1"),
    (["to_1_1", "to_15_15", "--alpha", "1.2,-0.2"], "> 0"),
    (["to_1_1", "to_15_15", "--alpha", "0.5"], "2 comma-separated"),
    (["to_1_1", "nope", "--alpha", "0.5,0.5"], "NotFoundError"),
])
def test_bad_combinations_change_nothing(lib_path: Path, args: list[str], error: str) -> None:
    before, raw = _rows(lib_path), lib_path.read_bytes()
    res = runner.invoke(app, ["combine", *args, "--name", "bad", "--library", str(lib_path)])
    assert res.exit_code == 2 and error in res.output
    assert _rows(lib_path) == before and lib_path.read_bytes() == raw


def test_combine_under_an_existing_name_changes_nothing(lib_path: Path) -> None:
    before = _rows(lib_path)
    res = runner.invoke(app, ["combine", "to_1_1", "to_15_15", "--alpha", "0.5,0.5", "--name", "to_1_1",
                              "--library", str(lib_path)])
    assert res.exit_code == 2 and "DuplicateNameError" in res.output
    assert _rows(lib_path) == before


def test_synthesize_the_paper_goal_and_refuse_outside_the_hull(lib_path: Path) -> None:
    out = _run("synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0", "--name", "C",
               "--library", str(lib_path))
    np.testing.assert_allclose(out["combined_goal"], [1.25, 1.25, 0.0], atol=1e-12)
    assert out["residual"] < 1e-12 and not out["extrapolated"] and abs(sum(out["alpha"]) - 1) < 1e-12
    before = _rows(lib_path)
    res = runner.invoke(app, ["synthesize", "--system", "uav2d", "--goal", "2,2,0", "--name", "D",
                              "--library", str(lib_path)])
    assert res.exit_code == 2 and "OutsideHullError" in res.output and "spanned by" in res.output
    assert _rows(lib_path) == before
    out = _run("synthesize", "--system", "uav2d", "--goal", "2,2,0", "--name", "D", "--extrapolate",
               "--library", str(lib_path))
    assert out["extrapolated"] and out["residual"] > 0.5
    np.testing.assert_allclose(out["final"], [2.0, 2.0, 0.0], atol=0.05)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(a=st.tuples(st.floats(-2, 2), st.floats(-2, 2)), b=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
       off=st.floats(0.05, 1.0), along=st.floats(0.05, 0.95))
def test_the_nearest_goal_a_refusal_suggests_is_accepted(tmp_path_factory: pytest.TempPathFactory,
                                                         a: tuple[float, float], b: tuple[float, float],
                                                         off: float, along: float) -> None:
    """Two primitives span a segment (a degenerate hull): the goal the refusal suggests, passed back as printed,
    is synthesized (printed to 4 digits it fell off the segment and was refused in turn)."""
    pa, pb = np.array(a), np.array(b)
    assume(np.linalg.norm(pb - pa) > 0.2)
    path = tmp_path_factory.mktemp("seg") / "lib.sqlite"
    with open_library(path) as lib:
        lib.add("a", _dmp((*a, 0.0), 1), system="uav2d")
        lib.add("b", _dmp((*b, 0.0), 2), system="uav2d")
    d = (pb - pa) / np.linalg.norm(pb - pa)
    goal = pa + along * (pb - pa) + off * np.array([-d[1], d[0]])
    request = f"{float(goal[0])!r},{float(goal[1])!r},0"
    res = runner.invoke(app, ["synthesize", "--goal", request, "--library", str(path)])
    assert res.exit_code == 2 and "OutsideHullError" in res.output, res.output
    suggested = re.search(r"nearest goal inside is --goal (\S+);", " ".join(res.output.split())).group(1)
    out = _run("synthesize", "--goal", suggested, "--library", str(path))
    assert out["residual"] < 1e-9 and not out["extrapolated"]
    np.testing.assert_allclose(out["combined_goal"][:2], pa + along * (pb - pa), atol=1e-9)  # the projection


def test_synthesize_takes_the_library_system_when_there_is_one(lib_path: Path) -> None:
    """Without --system, a library of one system's primitives synthesizes for it; with two, the error names both."""
    from aeroprim.library import open_library
    from aeroprim.primitives import DMP, DMPParams

    given = _run("synthesize", "--system", "uav2d", "--goal", "1.25,1.25,0", "--library", str(lib_path))
    default = _run("synthesize", "--goal", "1.25,1.25,0", "--library", str(lib_path))
    assert default == given and default["system"] == "uav2d"
    with open_library(lib_path) as lib:
        lib.add("other", DMP(weights=np.zeros((1, 5)), start=np.zeros(1), goal=np.ones(1), duration=1.0,
                             params=DMPParams(n_basis=5)), system="test")
        assert lib.systems() == ["test", "uav2d"]
    res = runner.invoke(app, ["synthesize", "--goal", "1.25,1.25,0", "--library", str(lib_path)])
    assert res.exit_code == 2 and "--system" in res.output and "test, uav2d" in res.output


def test_sequence_stores_the_parts_and_reports_continuity(lib_path: Path) -> None:
    out = _run("sequence", "to_1_1", "to_15_15", "--name", "S", "--blend", "0.3", "--library", str(lib_path))
    assert out["parts"] == ["to_1_1", "to_15_15"] and out["blend"] == pytest.approx(0.3)
    assert out["duration"] == pytest.approx(5.7)
    with open_library(lib_path) as lib:
        seq = lib.get_sequence("S")
        replay = serial_combine([lib.get(p.name, p.revision).dmp for p in seq.parts], blend=seq.blend)
    np.testing.assert_allclose(out["final"], replay.y[-1])
    show = _run("library", "show", "S", "--library", str(lib_path))
    assert show["kind"] == "sequence" and [p["name"] for p in show["parts"]] == ["to_1_1", "to_15_15"]
    listing = _run("library", "list", "--library", str(lib_path))
    assert [s["name"] for s in listing["sequences"]] == ["S"]


def test_foreign_file_is_a_one_line_error(tmp_path: Path) -> None:
    bad = tmp_path / "notes.txt"
    bad.write_text("not a database\n" * 50)
    res = runner.invoke(app, ["library", "list", "--library", str(bad)])
    assert res.exit_code == 2 and "SchemaError" in res.output and bad.read_text() == "not a database\n" * 50
