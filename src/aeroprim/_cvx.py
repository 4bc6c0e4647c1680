"""One way to solve a cvxpy problem with Clarabel: the status is the caller's to judge, not a warning's.

cvxpy warns (``UserWarning: Solution may be inaccurate...``) whenever Clarabel ends ``optimal_inaccurate``. Every
caller in aeroprim reads ``problem.status`` and verifies what it gets (a metric's rate is recomputed from its
eigenvalues, a fit's limits from its exact rollout), so the warning says nothing the result does not; it is
logged at DEBUG instead of reaching a person's terminal.
"""

from __future__ import annotations

import logging
import warnings
from typing import Any

__all__ = ["solve_clarabel"]

logger = logging.getLogger(__name__)


def solve_clarabel(problem: Any) -> str:
    """Solve ``problem`` (a ``cvxpy.Problem``) with Clarabel; return its status.

    Raises whatever ``problem.solve`` raises (``cvxpy.error.SolverError`` on numerical failure).
    """
    import cvxpy as cp

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
        problem.solve(solver=cp.CLARABEL)
    status = str(problem.status)
    if status.endswith("inaccurate"):
        logger.debug("Clarabel ended %s; the caller verifies the result", status)
    return status
