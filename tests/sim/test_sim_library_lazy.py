"""Library synthesis of quadrotor maneuvers: the warm, lazy path is the combined primitive, exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from _flat_compare import max_difference
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aeroprim.library import open_library, synthesize
from aeroprim.primitives import combine_parallel
from aeroprim.sim import LazyManeuver, PrimitiveTrajectory, minsnap_primitives, store_quadrotor_primitives

START = np.array([0.0, 0.0, 1.0, 0.0])
CORNERS = np.array([[x, y, z, 0.4] for x in (1.0, 2.0) for y in (-1.0, 1.0) for z in (0.5, 2.0)])
CENTRE = np.array([[1.5, 0.0, 1.25, 0.2]])  # a ninth goal inside: the triangulation is not just the box's


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    fits = minsnap_primitives(START, np.vstack([CORNERS, CENTRE]), v_avg=1.0, n_basis=20, duration=3.0)
    path = Path(tmp_path_factory.mktemp("lazy")) / "q.sqlite"
    with open_library(path) as lib:
        store_quadrotor_primitives(lib, fits, [f"p{i}" for i in range(len(fits))])
        yield lib




@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(0.02, 0.98), st.floats(0.02, 0.98), st.floats(0.02, 0.98), st.floats(-1.0, 1.0))
def test_the_lazy_maneuver_and_the_stored_primitive_are_the_eager_combination(library, u: float, v: float,
                                                                             w: float, yaw: float) -> None:
    goal = np.array([1.0 + u, -1.0 + 2.0 * v, 0.5 + 1.5 * w, yaw])
    res = synthesize(library, goal, system="quadrotor", rollout=False)
    assert res.method == "simplex" and res.dims == (0, 1, 2) and res.residual < 1e-9
    assert len(res.names) <= 4 and np.all(res.alpha > 0) and res.alpha.sum() == pytest.approx(1.0)
    # the eager result, from the library's records, as it was computed before the lazy path
    parts = [library.get(n, r).dmp for n, r in zip(res.names, res.revisions, strict=True)]
    eager = combine_parallel(parts, res.alpha).with_(goal=goal)
    np.testing.assert_allclose(res.dmp.weights, eager.weights, rtol=0, atol=1e-9 * np.abs(eager.weights).max())
    np.testing.assert_allclose(res.dmp.goal, eager.goal, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.dmp.start, eager.start, rtol=0, atol=1e-12)
    m = res.maneuver(0.01)
    assert isinstance(m, LazyManeuver) and m.lazy
    exact = PrimitiveTrajectory(eager, 0.01)
    times = np.arange(0, round(m.t_end / 0.01) + 1, 9) * 0.01
    assert max_difference(m, exact, times) < 1e-9
    assert max_difference(m, exact, np.array([1.0 + 0.005, 10.0, np.inf])) < 1e-9  # off the grid, after the end
    t, flat = m.table()
    np.testing.assert_allclose(t, exact.rollout.t, rtol=0, atol=1e-12)
    assert np.max(np.abs(flat[:, 0] - exact.rollout.y)) < 1e-9
    assert np.max(np.abs(flat[:, 4] - exact.rollout.ydddd)) < 1e-9


def test_a_warm_library_reads_nothing_and_a_changed_one_is_read_again(library, monkeypatch) -> None:
    goal = np.array([1.3, 0.2, 1.1, 0.1])
    first = synthesize(library, goal, system="quadrotor", rollout=False)
    first.maneuver().update(0.5)
    calls = []
    real_get = type(library).get
    monkeypatch.setattr(type(library), "get", lambda self, *a, **k: calls.append(a) or real_get(self, *a, **k))
    again = synthesize(library, goal + 0.01, system="quadrotor", rollout=False)
    again.maneuver().update(0.5)
    assert not calls  # the same primitives (the same simplex): decoded once
    library.add("extra", first.dmp, system="quadrotor")  # a new state of the library
    try:
        synthesize(library, goal, system="quadrotor", rollout=False)
        assert calls  # read again from the file
    finally:
        library.remove("extra")


def test_the_weights_move_continuously_with_the_goal(library) -> None:
    # nearest-first weights jump where the set of nearest primitives changes; the simplex's do not
    a = synthesize(library, [1.5, 0.4999, 1.25, 0.0], system="quadrotor", rollout=False)
    b = synthesize(library, [1.5, 0.5001, 1.25, 0.0], system="quadrotor", rollout=False)
    wa, wb = dict(zip(a.names, a.alpha, strict=True)), dict(zip(b.names, b.alpha, strict=True))
    assert max(abs(wa.get(k, 0.0) - wb.get(k, 0.0)) for k in {*wa, *wb}) < 1e-3
    near = synthesize(library, [1.5, 0.4999, 1.25, 0.0], system="quadrotor", rollout=False, method="nearest")
    assert near.method == "nearest" and near.residual < 1e-9


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(-0.2, 1.2), st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(-1.0, 1.0))
def test_the_warm_simplex_path_gives_the_general_paths_result_bit_for_bit(library, u: float, v: float, w: float,
                                                                         yaw: float) -> None:
    import dataclasses
    from unittest import mock

    import aeroprim.library._synthesis as synthesis
    from aeroprim.library import OutsideHullError

    def general(**kw: object):  # type: ignore[no-untyped-def]  # the simplex weights without the per-simplex cache
        with mock.patch.object(synthesis, "_from_simplex", lambda *a: None):
            return synthesize(library, goal, system="quadrotor", rollout=False, **kw)  # type: ignore[arg-type]

    goal = np.array([1.0 + u, -1.0 + 2.0 * v, 0.5 + 1.5 * w, yaw])  # some outside the hull (x < 1 or x > 2)
    try:
        fast = synthesize(library, goal, system="quadrotor", rollout=False)  # the defaults: the per-simplex cache
    except OutsideHullError:
        with pytest.raises(OutsideHullError):
            general()
        return
    slow = general()
    assert "combined_goal" not in vars(fast) and "residual" not in vars(fast)  # computed when first read
    for f in dataclasses.fields(fast):
        a, b = getattr(fast, f.name), getattr(slow, f.name)
        if f.name in ("_warm", "_info", "_goals"):  # the same warm library; what the lazy fields are made of
            continue
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), f.name
        else:
            assert a == b, f.name
    np.testing.assert_array_equal(fast.maneuver(0.01).table()[1], slow.maneuver(0.01).table()[1])
    assert set(vars(fast)) == {f.name for f in dataclasses.fields(fast)}  # every field set, or made when read
