"""QuadrotorSynthesizer: a new maneuver is the combined primitive, exactly, answered lazily."""

from __future__ import annotations

import numpy as np
import pytest
from _flat_compare import max_difference
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._errors import ValidationError
from aeroprim.primitives import combine_parallel
from aeroprim.sim import PrimitiveTrajectory, QuadrotorSynthesizer, fly, minsnap_primitives

START = np.array([0.0, 0.0, 1.0, 0.0])
CORNERS = np.array([[x, y, z, 0.4] for x in (1.0, 2.0) for y in (-1.0, 1.0) for z in (0.5, 2.0)])


@pytest.fixture(scope="module")
def synth() -> QuadrotorSynthesizer:
    fits = minsnap_primitives(START, CORNERS, v_avg=1.0, n_basis=20, duration=3.0)
    return QuadrotorSynthesizer([f.dmp for f in fits])




@pytest.fixture(scope="module")
def same_library(synth: QuadrotorSynthesizer, tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """The synthesizer's primitives in a library, in the same order (names sort as the list)."""
    from aeroprim.library import open_library

    with open_library(tmp_path_factory.mktemp("same") / "q.sqlite") as lib:
        for i, d in enumerate(synth.dmps):
            lib.add(f"p{i}", d, system="quadrotor")
        yield lib


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(-1.0, 1.0))
def test_the_weights_are_the_librarys_barycentric_ones(synth: QuadrotorSynthesizer, same_library, u: float,
                                                       v: float, w: float, yaw: float) -> None:
    """The one weighting: the library's synthesis to the same goal combines the same primitives with the same
    weights, bit for bit; and they are the simplex's coordinates from Qhull's own affine map, to rounding."""
    from scipy.spatial import Delaunay

    from aeroprim.library import synthesize

    goal = np.array([1.0 + u, -1.0 + 2.0 * v, 0.5 + 1.5 * w, yaw])
    m = synth.maneuver(goal)
    res = synthesize(same_library, goal, system="quadrotor", rollout=False)
    mine = {f"p{i}": a for i, a in zip(m.indices.tolist(), m.alpha.tolist(), strict=True) if a > 1e-10}
    theirs = dict(zip(res.names, res.alpha.tolist(), strict=True))
    if m.alpha.min() > 1e-10:
        assert mine == theirs
    else:  # the library drops weights <= 1e-10 and renormalises the rest
        assert mine.keys() == theirs.keys() and all(abs(mine[k] - theirs[k]) < 1e-9 for k in mine)
    tri = Delaunay(synth.goals[:, :3])  # what the synthesizer computed before it used aeroprim.library.Barycentric
    s = int(tri.find_simplex(goal[:3], tol=1e-12))
    c = tri.transform[s, :3] @ (goal[:3] - tri.transform[s, 3])
    old = np.maximum(np.append(c, 1.0 - c.sum()), 0.0)
    ref = dict(zip(tri.simplices[s].tolist(), (old / old.sum()).tolist(), strict=True))
    for i, a in zip(m.indices.tolist(), m.alpha.tolist(), strict=True):
        assert abs(a - ref.get(i, 0.0)) < 1e-12


@settings(max_examples=15)
@given(st.floats(0.05, 0.95), st.floats(0.05, 0.95), st.floats(0.05, 0.95), st.floats(-1.0, 1.0))
def test_the_maneuver_is_the_combined_primitive_sent_to_the_goal(synth: QuadrotorSynthesizer, u: float, v: float,
                                                                  w: float, yaw: float) -> None:
    goal = np.array([1.0 + u, -1.0 + 2.0 * v, 0.5 + 1.5 * w, yaw])
    m = synth.maneuver(goal)
    assert np.all(m.alpha >= 0) and m.alpha.sum() == pytest.approx(1.0)
    combined = combine_parallel([synth.dmps[i] for i in m.indices], m.alpha).with_(goal=goal)
    exact = PrimitiveTrajectory(combined, synth.dt)
    times = np.arange(0, round(m.t_end / synth.dt) + 1, 7) * synth.dt
    assert max_difference(m, exact, times) < 1e-9
    np.testing.assert_allclose(m.update(m.t_end)["x"], goal[:3], atol=0.01)  # reaches its goal
    rest = m.update(np.inf)
    np.testing.assert_array_equal(rest["x"], goal[:3])
    assert rest["yaw"] == goal[3] and not np.any(rest["x_dot"])
    off_grid = 0.5 * synth.dt + 1.0  # between grid times: evaluated exactly
    assert max_difference(m, exact, np.array([off_grid])) < 1e-9


def test_a_yaw_the_library_cannot_scale_to_falls_back_to_the_exact_primitive() -> None:
    corners = CORNERS.copy()
    corners[:, 3] = 0.0  # every primitive ends at the start's yaw: no amplitude to scale
    fits = minsnap_primitives(START, corners, v_avg=1.0, n_basis=20, duration=3.0)
    s = QuadrotorSynthesizer([f.dmp for f in fits])
    goal = np.array([1.5, 0.0, 1.2, 0.3])
    m = s.maneuver(goal)
    exact = PrimitiveTrajectory(combine_parallel([s.dmps[i] for i in m.indices], m.alpha).with_(goal=goal), s.dt)
    assert max_difference(m, exact, np.arange(0, 370, 37) * s.dt) == 0.0


def test_goals_outside_the_hull_and_bad_goals_are_refused(synth: QuadrotorSynthesizer) -> None:
    with pytest.raises(ValidationError, match="outside the hull"):
        synth.maneuver([3.0, 0.0, 1.0, 0.0])
    with pytest.raises(ValidationError, match="goal"):
        synth.maneuver([1.5, 0.0, 1.0])
    with pytest.raises(ValidationError, match="goal"):
        synth.maneuver([1.5, np.nan, 1.0, 0.0])


def test_the_lazy_maneuver_flies_in_rotorpy(synth: QuadrotorSynthesizer) -> None:
    goal = np.array([1.4, 0.3, 1.6, 0.2])
    flight = fly(synth.maneuver(goal), "crazyflie", dt=synth.dt)
    assert flight.ok and flight.rmse < 0.05 and np.linalg.norm(flight.position[-1] - goal[:3]) < 0.05


def test_the_end_of_the_lazy_maneuver_allows_for_the_clocks_rounding(synth: QuadrotorSynthesizer) -> None:
    """A clock that sums its steps can read t_end plus rounding at its last sample of the maneuver: that is the
    table's last row; a step later, the goal at rest."""
    goal = np.array([1.4, 0.3, 1.6, 0.2])
    m = synth.maneuver(goal)
    last = m.update(m.t_end)
    np.testing.assert_array_equal(m.update(m.t_end + 8e-13)["x"], last["x"])
    assert np.linalg.norm(last["x_dot"]) > 0.0  # still moving a little: the DMP settles only asymptotically
    after = m.update(m.t_end + synth.dt)
    np.testing.assert_array_equal(after["x"], goal[:3])
    assert after["x_dot"].tolist() == [0.0, 0.0, 0.0]
