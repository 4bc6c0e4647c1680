"""The quadrotor tube's calibration cache: the same key is read back (identical tube, no flight); any change of
what the flights depend on measures again; a corrupt or foreign file is measured again and replaced, never
trusted; the file holds no pickled object. RotorPy's flight is replaced by a fast stand-in that counts its
calls and draws a seeded error (the cache does not care how the numbers were flown)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library import Library, open_library
from aeroprim.planning import (
    QuadPieceSource,
    QuadPlanSettings,
    QuadrotorPlanner,
    QuadUncertainty,
    store_planning_pieces,
)
from aeroprim.planning._quad_cache import cached_calibration, calibration_key
from aeroprim.planning._quad_tube import calibration_maneuver

WIND = "dryden:0.3,0,0,0.2,0.2,0.1"


class _FakeFly:
    """Stands in for :func:`aeroprim.sim.fly_positions`: the commanded positions plus a seeded error of a few cm;
    ``calls`` counts the flights."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, jobs: list[Any], params: Any, *, dt: float, **kwargs: Any) -> Any:
        from aeroprim.sim import FlownPositions

        self.calls += len(jobs)
        pos, refs = [], []
        t = dt * np.arange(round(max(j.t_final for j in jobs) / dt))
        for j in jobs:
            ref = np.array([j.trajectory.update(float(tk))["x"] for tk in t[::10]])
            ref = np.repeat(ref, 10, axis=0)[: t.size]
            err = np.random.default_rng(j.seed).normal(0.0, 0.02, ref.shape)
            pos.append(ref + err + np.asarray(j.start_offset)[:3])
            refs.append(ref)
        return FlownPositions(t=t, position=np.stack(pos), reference=np.stack(refs),
                              steps=np.full(len(jobs), t.size), exit_status=("complete",) * len(jobs))


@pytest.fixture(scope="module")
def library(quad_pieces_library: Library) -> Library:
    return quad_pieces_library


@pytest.fixture
def fake_fly(monkeypatch: pytest.MonkeyPatch) -> _FakeFly:
    import aeroprim.sim

    fake = _FakeFly()
    monkeypatch.setattr(aeroprim.sim, "fly_positions", fake)
    return fake


def _cal(library: Library, folder: Path, **kw: Any) -> Any:
    args: dict[str, Any] = {"flights": 2, "safety": 1.25, "seed": 0}
    args.update(kw)
    unc = args.pop("uncertainty", QuadUncertainty(wind=WIND))
    return cached_calibration(QuadPieceSource(library), unc, folder=folder, **args)


def test_same_key_reads_the_same_tube_without_flying(library: Library, fake_fly: _FakeFly, tmp_path: Path) -> None:
    first = _cal(library, tmp_path)
    assert first.origin == "measured" and fake_fly.calls == 2 and Path(first.cache_file).is_file()
    again = _cal(library, tmp_path)
    assert again.origin == "cache" and fake_fly.calls == 2 and again.cache_file == first.cache_file
    assert again.radius == first.radius and again.max_error == first.max_error
    np.testing.assert_array_equal(again.flights.position, first.flights.position)
    np.testing.assert_array_equal(again.flights.offsets, first.flights.offsets)
    assert again.flights.exit_status == first.flights.exit_status
    with np.load(first.cache_file, allow_pickle=False) as z:  # loads without pickle; no object arrays
        assert all(z[k].dtype != object for k in z.files)


def test_safety_is_applied_on_reading_and_flies_nothing(library: Library, fake_fly: _FakeFly,
                                                        tmp_path: Path) -> None:
    first = _cal(library, tmp_path)
    wider = _cal(library, tmp_path, safety=2.0)
    assert wider.origin == "cache" and fake_fly.calls == 2
    assert wider.radius == pytest.approx(2.0 * first.max_error)


@pytest.mark.parametrize("change", [
    {"flights": 3}, {"seed": 1}, {"uncertainty": QuadUncertainty(wind="none")},
    {"uncertainty": QuadUncertainty(position=0.04, wind=WIND)},
    {"uncertainty": QuadUncertainty(velocity=0.1, wind=WIND)}, {"speed_limit": 0.8}, {"overlap": 1.0},
    {"params": "px4-sih"},
])
def test_a_changed_key_measures_again(library: Library, fake_fly: _FakeFly, tmp_path: Path,
                                      change: dict[str, Any]) -> None:
    first = _cal(library, tmp_path)
    calls = fake_fly.calls
    other = _cal(library, tmp_path, **change)
    assert other.origin == "measured" and fake_fly.calls > calls and other.cache_file != first.cache_file
    assert _cal(library, tmp_path).origin == "cache"  # the first key's file is still there


def test_another_library_measures_again(library: Library, fake_fly: _FakeFly, tmp_path: Path) -> None:
    first = _cal(library, tmp_path)
    with open_library(tmp_path / "other.sqlite") as lib:
        store_planning_pieces(lib, reach=(2.0, 2.0, 0.9))
        other = _cal(lib, tmp_path)
    assert other.origin == "measured" and other.cache_file != first.cache_file


def test_changed_code_measures_again(library: Library, fake_fly: _FakeFly, tmp_path: Path,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroprim.planning._quad_cache as qc

    first = _cal(library, tmp_path)
    monkeypatch.setattr(qc, "_code_sha", lambda: "edited")
    assert _cal(library, tmp_path).origin == "measured" and fake_fly.calls == 4
    assert Path(first.cache_file).is_file()


@pytest.mark.parametrize("damage", ["garbage", "truncated", "foreign"])
def test_a_corrupt_or_foreign_file_is_measured_again_and_replaced(library: Library, fake_fly: _FakeFly,
                                                                   tmp_path: Path, damage: str,
                                                                   caplog: pytest.LogCaptureFixture) -> None:
    first = _cal(library, tmp_path)
    path = Path(first.cache_file)
    if damage == "garbage":
        path.write_bytes(b"not an npz file at all")
    elif damage == "truncated":
        path.write_bytes(path.read_bytes()[:200])
    else:  # another key's file under this key's name
        other = _cal(library, tmp_path, seed=5)
        path.write_bytes(Path(other.cache_file).read_bytes())
    calls = fake_fly.calls
    with caplog.at_level("WARNING"):
        again = _cal(library, tmp_path)
    assert again.origin == "measured" and fake_fly.calls == calls + 2 and "measuring the tube again" in caplog.text
    np.testing.assert_array_equal(again.flights.position, first.flights.position)  # same seed, same flights
    assert _cal(library, tmp_path).origin == "cache"  # replaced by a good file


def test_recalibrate_flies_even_when_cached(library: Library, fake_fly: _FakeFly, tmp_path: Path) -> None:
    _cal(library, tmp_path)
    assert _cal(library, tmp_path, recalibrate=True).origin == "measured" and fake_fly.calls == 4


def test_an_unwritable_folder_still_gives_the_tube(library: Library, fake_fly: _FakeFly, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    cal = _cal(library, blocker)  # the cache folder would have to be inside a file
    assert cal.origin == "measured" and cal.cache_file is None and cal.radius > 0


def test_the_planner_reads_the_cache_and_says_so(library: Library, fake_fly: _FakeFly, tmp_path: Path) -> None:
    s = QuadPlanSettings(uncertainty=QuadUncertainty(wind=WIND), calibration_flights=1)
    a = QuadrotorPlanner(library, s, cache=tmp_path).calibration()
    b = QuadrotorPlanner(library, s, cache=tmp_path).calibration()
    assert (a.origin, b.origin, fake_fly.calls) == ("measured", "cache", 1) and a.radius == b.radius
    c = QuadrotorPlanner(library, s, cache=tmp_path, recalibrate=True).calibration()
    assert c.origin == "measured" and fake_fly.calls == 2
    assert QuadrotorPlanner(library, s).calibration().cache_file is None  # no disk cache unless asked


@settings(max_examples=20, deadline=None)
@given(flights=st.integers(1, 5), seed=st.integers(0, 3), pos=st.sampled_from([0.0, 0.05]),
       vel=st.sampled_from([0.0, 0.05]), wind=st.sampled_from(["none", WIND]), speed=st.sampled_from([0.8, 1.0]))
def test_the_key_changes_with_every_input(library: Library, flights: int, seed: int, pos: float, vel: float,
                                          wind: str, speed: float) -> None:
    src = QuadPieceSource(library)

    def key(f: int, sd: int, p: float, v: float, w: str, sp: float) -> str:
        m = calibration_maneuver(src, speed_limit=sp)
        return json.dumps(calibration_key(src, m, QuadUncertainty(position=p, velocity=v, wind=w), flights=f,
                                          overlap=0.6, speed_limit=sp, accel_limit=1.5, params="crazyflie",
                                          seed=sd), sort_keys=True)

    base = (1, 0, 0.05, 0.05, WIND, 1.0)
    drawn = (flights, seed, pos, vel, wind, speed)
    assert (key(*drawn) == key(*base)) == (drawn == base)
