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
                  speed_limit: float, accel_limit: float, lead: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[float], bool]:
    """The maneuver by the plain rule: every piece rolled out whole (OperatorCache.rollout) from the handed-over
    velocity, slowed until its samples up to its hand-over keep the limits, in the plane (``lead``: the first
    target the farthest cut of the first segment within the library's reach)."""
    _, longest = src.reach()
    pts = targets(waypoints, longest * (1.0 - handover), longest if lead else 0.0)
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
       handover=st.sampled_from([0.3, 0.5, 0.8]), slower=st.sampled_from([1.0, 0.6, 0.35]), lead=st.booleans())
def test_the_maneuver_is_its_pieces_rolled_out_whole(held: _Held, seed: int, n: int, speed: float,
                                                     handover: float, slower: float, lead: bool) -> None:
    source = held.source
    wp = random_route(np.random.default_rng(seed), n)
    sl, al = 0.45 * slower, 0.3 * slower**2
    v0 = np.array([speed * sl, 0.0])  # a start within the speed limit
    try:
        m = build_maneuver(source, wp, v0, dt=0.1, handover=handover, speed_limit=sl, accel_limit=al, lead=lead)
    except ValidationError:  # a target behind the direction of flight (a turn the pieces cannot make)
        assume(False)
    assert m.lead is lead
    y, yd, ydd, taus, kept = _whole_pieces(source, wp, v0, 0.1, handover, sl, al, lead)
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


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 4), spacing=st.floats(0.1, 1.0), first=st.floats(0.0, 4.0))
def test_a_lead_drops_the_cuts_before_the_farthest_one_within_reach(seed: int, n: int, spacing: float,
                                                                    first: float) -> None:
    """``targets(..., first)``: the plain cut list less the cuts before the last one of those, from the start on,
    within ``first`` of the start (the first cut itself when none is)."""
    wp = random_route(np.random.default_rng(seed), n)
    plain, led = targets(wp, spacing), targets(wp, spacing, first)
    dist = np.hypot(*(plain[1:] - wp[0]).T)
    beyond = np.flatnonzero(dist > first * (1 + 1e-9))
    j = max(1, int(beyond[0]) if beyond.size else dist.size)  # the first target's index in the plain list
    np.testing.assert_array_equal(led, np.concatenate([plain[:1], plain[j:]]))
    assert float(np.hypot(*(led[1] - wp[0]))) <= max(first, float(dist[0])) * (1 + 1e-9)
    if led.shape[0] > 2:  # the next cut is beyond it (else it would have been the target)
        assert float(np.hypot(*(led[2] - wp[0]))) > first * (1 - 1e-9) or first == 0.0


def test_a_lead_keeps_the_start_and_its_reach(held: _Held) -> None:
    """From a slow start along a straight route, the led first piece aims at the library's reach (not extrapolated)
    and the maneuver flies fewer pieces to the same goal; both start on the route, continuous."""
    source = held.source
    _, longest = source.reach()
    wp = np.array([[0.0, 0.0], [6.0, 0.0]])
    v0 = np.array([0.15, 0.0])
    plain = build_maneuver(source, wp, v0, dt=0.1, handover=0.8)
    led = build_maneuver(source, wp, v0, dt=0.1, handover=0.8, lead=True)
    assert plain.parts[0].length == pytest.approx(6.0 / math.ceil(6.0 / (0.2 * longest) - 1e-9))
    assert led.parts[0].length <= longest + 1e-9 and led.parts[0].length > longest - 0.2 * longest
    assert not led.parts[0].extrapolated
    assert len(led.parts) < len(plain.parts)
    for m in (plain, led):
        np.testing.assert_allclose(m.y[0], wp[0], atol=1e-12)
        np.testing.assert_allclose(m.yd[0], v0, atol=1e-12)
        assert float(np.hypot(*(m.y[-1] - wp[-1]))) < 0.05
