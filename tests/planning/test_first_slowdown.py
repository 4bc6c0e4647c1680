"""A piece's first slowdown from its first samples (planning/_first_slowdown.py): when first_factor answers, the
piece rolled out whole at its library duration has its largest acceleration at the first sample, that sample
decides the factor, and the factor is the answer; and build_maneuver gives the same maneuver, bit for bit, as
rolling every piece out at its library duration first."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from _synthlib import grid_library, random_route
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import aeroprim.planning._maneuver as maneuver_module
from aeroprim._errors import ValidationError
from aeroprim.planning._maneuver import PieceSource, build_maneuver

DT = 0.1


class _Held:
    """The piece source, behind a short repr (hypothesis prints the arguments of a failing example)."""

    def __init__(self, source: PieceSource) -> None:
        self.source = source


@pytest.fixture(scope="module")
def held(tmp_path_factory: pytest.TempPathFactory) -> Iterator[_Held]:
    with grid_library(tmp_path_factory.mktemp("first") / "lib.sqlite") as library:
        source = PieceSource(library)
        source.warm(DT, longest=30.0)
        yield _Held(source)


def _check(source: PieceSource, ahead: float, side: float, v: tuple[float, float], sl: float, al: float) -> bool:
    """first_factor against the piece rolled out whole at its library duration; whether it answered."""
    f = source.first_factor(ahead, side, DT, v, sl, al)
    if f is None:
        return False
    spec = source.spec(ahead, side, dt=DT)
    _, yd, ydd = source.operators(spec.params, DT).rollout(spec, spec.duration, np.array(v))
    acc = np.hypot(ydd[:, 0], ydd[:, 1])
    speed = np.hypot(yd[:, 0], yd[:, 1])
    assert np.all(acc[1:] < acc[0])  # the first sample's acceleration is the largest
    assert float(np.max(speed)) / sl < f  # and decides the factor, whichever samples are flown
    assert f == pytest.approx(math.sqrt(acc[0] / al), rel=1e-12)
    assert f > 1.0
    return True


@settings(max_examples=200, deadline=None)
@given(ahead=st.floats(0.3, 1.6), side=st.floats(-0.8, 0.8), v0=st.floats(0.0, 0.6),
       v1=st.sampled_from([0.0, 1e-17, -3e-17, 0.01]), slower=st.sampled_from([1.0, 0.6, 0.35]))
def test_first_factor_is_the_first_rollouts_factor(held: _Held, ahead: float, side: float, v0: float, v1: float,
                                                   slower: float) -> None:
    _check(held.source, ahead, side, (v0, v1), 0.45 * slower, 0.3 * slower**2)


def test_first_factor_answers_for_typical_pieces(held: _Held) -> None:
    """Not vacuous: the benchmark's kind of piece (1 m ahead, flown at 0.1-0.3 m/s) is answered."""
    answered = [_check(held.source, a, b, (v, 0.0), 0.45, 0.3) for a in (0.8, 1.0, 1.2) for b in (-0.1, 0.0, 0.2)
                for v in (0.1, 0.2, 0.3)]
    assert sum(answered) >= 20
    assert held.source.first_factor(5.0, 0.0, DT, (0.2, 0.0), 0.45, 0.3) is None  # off the table


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 6), speed=st.floats(0.05, 1.0),
       handover=st.sampled_from([0.3, 0.5, 0.8]), slower=st.sampled_from([1.0, 0.6, 0.35]))
def test_the_same_maneuver_as_rolling_out_first(held: _Held, seed: int, n: int, speed: float, handover: float,
                                                slower: float) -> None:
    wp = random_route(np.random.default_rng(seed), n)
    sl, al = 0.45 * slower, 0.3 * slower**2
    v_start = np.array([speed * sl, 0.0])
    out = []
    for flag in (False, True):
        maneuver_module._FIRST_FROM_START[0] = flag
        try:
            out.append(build_maneuver(held.source, wp, v_start, dt=DT, handover=handover, speed_limit=sl,
                                      accel_limit=al))
        except ValidationError:  # a target behind the direction of flight (a turn the pieces cannot make)
            assume(False)
        finally:
            maneuver_module._FIRST_FROM_START[0] = True
    plain, fast = out
    assert [p.duration for p in fast.parts] == [p.duration for p in plain.parts]
    for a, b in ((fast.y, plain.y), (fast.yd, plain.yd), (fast.ydd, plain.ydd)):
        np.testing.assert_array_equal(a, b)
