"""``aeroprim._cvx.solve_clarabel``: cvxpy's "inaccurate" warning is logged, not shown; other warnings pass."""

from __future__ import annotations

import logging
import warnings

import cvxpy as cp
import numpy as np
import pytest

from aeroprim._cvx import solve_clarabel


class _Inaccurate:
    """Stands in for a cvxpy Problem whose Clarabel solve ends optimal_inaccurate (as cvxpy reports it)."""

    status = "optimal_inaccurate"

    def __init__(self, other: str | None = None) -> None:
        self.other = other

    def solve(self, solver: str) -> None:
        assert solver == cp.CLARABEL
        warnings.warn("Solution may be inaccurate. Try another solver, adjusting the solver settings, or solve "
                      "with verbose=True for more information.", UserWarning, stacklevel=2)
        if self.other:
            warnings.warn(self.other, UserWarning, stacklevel=2)


def test_the_inaccurate_warning_is_logged_not_shown(caplog: pytest.LogCaptureFixture) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning that escapes fails the test
        with caplog.at_level(logging.DEBUG, logger="aeroprim._cvx"):
            assert solve_clarabel(_Inaccurate()) == "optimal_inaccurate"
    assert "optimal_inaccurate" in caplog.text


def test_other_warnings_still_reach_the_caller() -> None:
    with pytest.warns(UserWarning, match="something else"):
        solve_clarabel(_Inaccurate(other="something else"))


def test_a_real_problem_is_solved_and_its_status_returned() -> None:
    x = cp.Variable(2)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(x - np.array([1.0, -2.0]))), [x >= 0])
    assert solve_clarabel(problem) == "optimal"
    np.testing.assert_allclose(x.value, [1.0, 0.0], atol=1e-6)
