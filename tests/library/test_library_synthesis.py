"""Synthesis of new maneuvers: the combined goal reproduces the request inside the hull; outside, a typed error."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from _libhelpers import make_dmp
from hypothesis import given
from hypothesis import strategies as st

from aeroprim._errors import NotFoundError, ValidationError
from aeroprim.library import Library, OutsideHullError, open_library, synthesize
from aeroprim.library._synthesis import hull_dims, hull_vertices
from aeroprim.primitives import DMPParams, combine_parallel

_RNG = np.random.default_rng(42)
#: 60 planar goals (x, y, heading 0) in [0.5, 2]^2, plus the unit square's corners to know the hull exactly
GOALS = np.vstack([
    np.column_stack([_RNG.uniform(0.6, 1.9, size=(56, 2)), np.zeros(56)]),
    [[0.5, 0.5, 0.0], [2.0, 0.5, 0.0], [2.0, 2.0, 0.0], [0.5, 2.0, 0.0]],
])


@pytest.fixture(scope="module")
def uav_lib(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Library]:
    path = tmp_path_factory.mktemp("synth") / "lib.sqlite"
    with open_library(path) as lib:
        for i, g in enumerate(GOALS):
            lib.add(f"g{i:03d}", make_dmp(g, seed=i, duration=2.0 + 0.01 * (i % 3)), system="uav2d")
        lib.add("heli", make_dmp((0.2, 0.4)), system="helicopter")
        lib.add("other-basis", make_dmp((3.0, 3.0, 0.0), params=DMPParams(n_basis=5)), system="uav2d")
        yield lib


@given(x=st.floats(0.5, 2.0), y=st.floats(0.5, 2.0))
def test_synthesis_reproduces_the_requested_goal(uav_lib: Library, x: float, y: float) -> None:
    goal = np.array([x, y, 0.0])
    res = synthesize(uav_lib, goal, system="uav2d", rollout=False)
    assert not res.extrapolated and res.residual < 1e-9
    np.testing.assert_allclose(res.dmp.goal, goal, atol=1e-9)
    # the combination is a convex one of stored primitives, at most n_dims + 1 of them (a vertex of the LP)
    assert np.all(res.alpha > 0) and res.alpha.sum() == pytest.approx(1.0, abs=1e-12)
    assert 1 <= len(res.names) <= 4 and "other-basis" not in res.names and "heli" not in res.names
    stored = np.array([uav_lib.get(n, r).goal for n, r in zip(res.names, res.revisions, strict=True)])
    np.testing.assert_allclose(res.alpha @ stored, goal, atol=1e-9)
    np.testing.assert_allclose(res.combined_goal, res.alpha @ stored, atol=1e-12)


def test_synthesis_of_the_paper_goal_from_its_two_primitives(tmp_path: Path) -> None:
    with open_library(tmp_path / "l.sqlite") as lib:
        a = make_dmp((1.0, 1.0, 0.0), seed=1)
        b = make_dmp((1.5, 1.5, 0.0), seed=2)
        lib.add("to_1_1", a, system="uav2d")
        lib.add("to_15_15", b, system="uav2d")
        res = synthesize(lib, (1.25, 1.25, 0.0), system="uav2d")
    assert sorted(res.names) == ["to_15_15", "to_1_1"]
    np.testing.assert_allclose(res.alpha, [0.5, 0.5], atol=1e-12)
    # the synthesized maneuver is exactly eq. 25's combination, rolled out
    ref = combine_parallel([a, b], [0.5, 0.5]).rollout(0.01)
    assert res.rollout is not None
    np.testing.assert_allclose(res.rollout.y, ref.y, atol=1e-12)


def test_near_primitives_are_preferred(uav_lib: Library) -> None:
    """A request at a stored goal is that primitive alone, even one of another basis (its own group)."""
    res = synthesize(uav_lib, GOALS[7], system="uav2d", rollout=False)
    assert res.names == ("g007",) and res.alpha.tolist() == [1.0]
    res = synthesize(uav_lib, (3.0, 3.0, 0.0), system="uav2d", rollout=False)
    assert res.names == ("other-basis",) and res.n_candidates == 1


def test_outside_the_hull_is_a_typed_error_naming_the_hull(uav_lib: Library) -> None:
    with pytest.raises(OutsideHullError) as info:
        synthesize(uav_lib, (2.5, 1.0, 0.0), system="uav2d")
    err = info.value
    assert "outside the convex hull" in str(err) and "extrapolate" in str(err) and "1 other group" in str(err)
    assert sorted(err.names) == ["g056", "g057", "g058", "g059"]  # the square's corners span it
    # the hull of a uav2d library is over the positions by default; the nearest goal inside is on its edge
    assert err.dims == (0, 1)
    np.testing.assert_allclose(err.low, [0.5, 0.5])
    np.testing.assert_allclose(err.high, [2.0, 2.0])
    np.testing.assert_allclose(err.nearest, [2.0, 1.0, 0.0], atol=1e-6)
    assert "nearest goal inside is [2, 1, 0]" in str(err)
    # a heading nobody flew is outside when the hull is asked to include it (flat in that dimension)
    with pytest.raises(OutsideHullError) as info:
        synthesize(uav_lib, (1.0, 1.0, 0.3), system="uav2d", dims=(0, 1, 2))
    np.testing.assert_allclose(info.value.nearest, [1.0, 1.0, 0.0], atol=1e-6)


def test_heading_outside_the_hull_dims_is_reached_by_a_goal_change(uav_lib: Library) -> None:
    res = synthesize(uav_lib, (1.0, 1.0, 0.3), system="uav2d", rollout=False)
    assert not res.extrapolated and res.residual < 1e-9 and res.dims == (0, 1)
    np.testing.assert_allclose(res.combined_goal[:2], [1.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(res.dmp.goal, [1.0, 1.0, 0.3], atol=1e-12)


def test_headings_wrap_around(tmp_path: Path) -> None:
    """Stored headings 3.0 and 3.4 rad (past pi): a request at -3.0832 rad is the heading 3.2 between them."""
    with open_library(tmp_path / "l.sqlite") as lib:
        lib.add("a", make_dmp((1.0, 1.0, 3.0), seed=1), system="uav2d")
        lib.add("b", make_dmp((1.5, 1.5, 3.4), seed=2), system="uav2d")
        res = synthesize(lib, (1.25, 1.25, 3.2 - 2 * np.pi), system="uav2d", dims=(0, 1, 2), rollout=False)
        np.testing.assert_allclose(res.alpha, [0.5, 0.5], atol=1e-9)
        np.testing.assert_allclose(res.dmp.goal, [1.25, 1.25, 3.2], atol=1e-9)
        # without wrap-around the request is 2 pi away from the stored headings
        with pytest.raises(OutsideHullError):
            synthesize(lib, (1.25, 1.25, 3.2 - 2 * np.pi), system="uav2d", dims=(0, 1, 2), angles=())


def test_hull_dims_are_validated(uav_lib: Library) -> None:
    for bad in ([3], [0, 0], [], [True]):
        with pytest.raises(ValidationError, match="dims"):
            synthesize(uav_lib, (1.0, 1.0, 0.0), system="uav2d", dims=bad, rollout=False)
    assert hull_dims("uav2d", 3) == ((0, 1), (2,)) and hull_dims("helicopter", 2) == ((0, 1), ())


def test_extrapolation_projects_onto_the_hull_and_changes_the_goal(uav_lib: Library) -> None:
    res = synthesize(uav_lib, (2.5, 1.0, 0.0), system="uav2d", extrapolate=True)
    assert res.extrapolated
    np.testing.assert_allclose(res.combined_goal, [2.0, 1.0, 0.0], atol=1e-6)  # nearest point of the hull
    assert res.residual == pytest.approx(0.5, abs=1e-6)
    np.testing.assert_allclose(res.dmp.goal, [2.5, 1.0, 0.0])
    assert res.rollout is not None
    np.testing.assert_allclose(res.rollout.y[-1], [2.5, 1.0, 0.0], atol=5e-2)


def test_unknown_system_and_dimension(uav_lib: Library) -> None:
    with pytest.raises(NotFoundError, match="no 3-dimensional primitives of 'quadrotor'"):
        synthesize(uav_lib, (1.0, 1.0, 0.0), system="quadrotor")
    res = synthesize(uav_lib, (0.2, 0.4), system="helicopter")
    assert res.names == ("heli",)


def test_hull_vertices_in_the_affine_span() -> None:
    square = np.array([[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1], [0.5, 0.5, 1]], dtype=float)
    assert hull_vertices(square).tolist() == [0, 1, 2, 3]
    line = np.array([[0.0, 0.0], [2.0, 2.0], [1.0, 1.0]])
    assert hull_vertices(line).tolist() == [0, 1]
    assert hull_vertices(np.ones((3, 2))).tolist() == [0]
