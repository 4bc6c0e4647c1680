"""The maneuver stitched from library pieces: the same as rolling out every piece whole and slowing it on its flown
samples (the build rolls out only a piece's first samples when it hands over there), its reference within the
speed and acceleration limits on every sample, continuous at every hand-over."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from _synthlib import grid_library, random_route
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from aeroprim._errors import ValidationError
from aeroprim.planning._maneuver import PieceSource, build_maneuver, slower_duration, targets


class _Held:
    """The piece source, behind a short repr (hypothesis prints the arguments of a failing example)."""

    def __init__(self, source: PieceSource) -> None:
        self.source = source


@pytest.fixture(scope="module")
def held(tmp_path_factory: pytest.TempPathFactory) -> Iterator[_Held]:
    with grid_library(tmp_path_factory.mktemp("maneuver") / "lib.sqlite") as library:
        yield _Held(PieceSource(library))


def _whole_pieces(src: PieceSource, waypoints: np.ndarray, v_start: np.ndarray, dt: float, handover: float,
                  speed_limit: float, accel_limit: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[float], bool]:
    """The maneuver by the plain rule: every piece rolled out whole (OperatorCache.rollout) from the handed-over
    velocity, slowed until its samples up to its hand-over keep the limits, in the plane."""
    _, longest = src.reach()
    pts = targets(waypoints, longest * (1.0 - handover))
    p, v = pts[0].copy(), v_start.astype(float).copy()
    ys: list[np.ndarray] = []
    yds: list[np.ndarray] = []
    ydds: list[np.ndarray] = []
    taus: list[float] = []
    kept = True
    n_pieces = pts.shape[0] - 1
    for k in range(n_pieces):
        d = pts[k + 1] - p
        length = float(np.hypot(*d))
        if length < 1e-6:
            continue
        angle = math.atan2(v[1], v[0]) if np.hypot(*v) > 1e-6 else math.atan2(d[1], d[0])
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        target = rot.T @ d
        spec = src.spec(float(target[0]), float(target[1]), dt=dt)
        ops = src.operators(spec.params, dt)
        tau = spec.duration
        for attempt in range(8):
            y, yd, ydd = ops.rollout(spec, tau, rot.T @ v)
            if k == n_pieces - 1:
                stop = y.shape[0] - 1
            else:
                near = np.sum((y - target) ** 2, axis=1) <= (handover * length) ** 2
                stop = max(int(np.argmax(near)) if near.any() else y.shape[0] - 1, 1)
            speed = float(np.max(np.hypot(yd[: stop + 1, 0], yd[: stop + 1, 1])))
            accel = float(np.max(np.hypot(ydd[: stop + 1, 0], ydd[: stop + 1, 1])))
            factor = max(speed / speed_limit, math.sqrt(accel / accel_limit))
            if factor <= 1.0 or attempt == 7:
                kept &= factor <= 1.0
                break
            tau = slower_duration(tau * min(factor, 4.0) * 1.02, dt)
        first = 0 if not ys else 1
        ys.append(p + y[first : stop + 1] @ rot.T)
        yds.append(yd[first : stop + 1] @ rot.T)
        ydds.append(ydd[first : stop + 1] @ rot.T)
        taus.append(tau)
        p, v = p + rot @ y[stop], rot @ yd[stop]
    return np.concatenate(ys), np.concatenate(yds), np.concatenate(ydds), taus, kept


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 5), speed=st.floats(0.05, 1.0),
       handover=st.sampled_from([0.3, 0.5, 0.8]), slower=st.sampled_from([1.0, 0.6, 0.35]))
def test_the_maneuver_is_its_pieces_rolled_out_whole(held: _Held, seed: int, n: int, speed: float,
                                                     handover: float, slower: float) -> None:
    source = held.source
    wp = random_route(np.random.default_rng(seed), n)
    sl, al = 0.45 * slower, 0.3 * slower**2
    v0 = np.array([speed * sl, 0.0])  # a start within the speed limit
    try:
        m = build_maneuver(source, wp, v0, dt=0.1, handover=handover, speed_limit=sl, accel_limit=al)
    except ValidationError:  # a target behind the direction of flight (a turn the pieces cannot make)
        assume(False)
    y, yd, ydd, taus, kept = _whole_pieces(source, wp, v0, 0.1, handover, sl, al)
    assert [p.duration for p in m.parts] == taus
    np.testing.assert_allclose(m.y, y, rtol=0, atol=1e-9)
    np.testing.assert_allclose(m.yd, yd, rtol=0, atol=1e-9)
    np.testing.assert_allclose(m.ydd, ydd, rtol=0, atol=1e-9)
    # the limits hold on every sample the maneuver flies (unless a piece ran out of its 8 slower tries)
    speeds, accels = np.hypot(m.yd[:, 0], m.yd[:, 1]), np.hypot(m.ydd[:, 0], m.ydd[:, 1])
    if kept:
        assert float(np.max(speeds)) <= sl * (1 + 1e-12)
        assert float(np.max(accels)) <= al * (1 + 1e-12)
    # serial combination: position and velocity continuous at every hand-over, the route's start and goal kept
    np.testing.assert_allclose(m.y[0], wp[0], atol=1e-12)
    np.testing.assert_allclose(m.yd[0], v0, atol=1e-12)
    assert float(np.hypot(*(m.y[-1] - wp[-1]))) < 0.05
