"""Coverage: the hull test against analytic cases and the synthesis it stands for."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim.library import library_coverage, open_library, synthesize
from aeroprim.library._coverage import inside_hull
from aeroprim.primitives import DMP, DMPParams

CUBE = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])


def test_the_unit_cube_contains_its_inside_and_not_its_outside() -> None:
    q = np.array([[0.5, 0.5, 0.5], [1.0, 1.0, 1.0], [0.0, 0.3, 1.0], [1.01, 0.5, 0.5], [-0.2, 0.0, 0.0]])
    assert inside_hull(CUBE, q).tolist() == [True, True, True, False, False]


def test_a_flat_set_covers_only_its_plane() -> None:
    square = CUBE[CUBE[:, 2] == 0.0]
    q = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 0.1], [1.5, 0.5, 0.0]])
    assert inside_hull(square, q).tolist() == [True, False, False]
    line = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    assert inside_hull(line, np.array([[0.5, 0.5, 0.0], [0.5, 0.4, 0.0], [1.2, 1.2, 0.0]])).tolist() == [
        True, False, False]


@given(st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8))
def test_convex_combinations_of_the_points_are_inside(w: list[float]) -> None:
    a = np.asarray(w) + 1e-3
    assert inside_hull(CUBE, (a / a.sum() @ CUBE)[None, :])[0]


def _dmp(goal: tuple[float, ...]) -> DMP:
    g = np.asarray(goal)
    return DMP(weights=np.zeros((3, 5)), start=np.zeros(3), goal=g, duration=2.0, params=DMPParams(n_basis=5),
               state_names=("x", "y", "beta"), units=("m", "m", "rad"))


@pytest.mark.parametrize("system", ["uav2d", "toy"])
def test_reachable_samples_are_exactly_where_synthesis_succeeds(tmp_path: Path, system: str) -> None:
    with open_library(tmp_path / "lib.sqlite") as lib:
        for i, g in enumerate([(1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)]):
            lib.add(f"p{i}", _dmp(g), system=system)
        rep = library_coverage(lib, system, resolution=3)
        assert rep.samples.shape == (27, 3) and rep.state_names == ("x", "y", "beta")
        for s, ok in zip(rep.samples, rep.reachable, strict=True):
            try:
                synthesize(lib, s, system=system, rollout=False)
                reached = True
            except ValueError:
                reached = False
            assert reached == ok, s
        fine = library_coverage(lib, system, resolution=21)
        # uav2d: the hull over (x, y) is the unit square, the heading comes by goal change: all of the box;
        # otherwise the hull is the square pyramid with apex (1, 1, 1): a third of the box
        assert abs(fine.fraction - (1.0 if system == "uav2d" else 1 / 3)) < 0.06
