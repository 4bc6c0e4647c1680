"""A fitted primitive sent to the goal its demonstration was meant to reach, with its imitation error re-measured."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array
from aeroprim.primitives._fit import FitResult

__all__ = ["aim_at"]


def aim_at(fit: FitResult, goal: ArrayLike) -> FitResult:
    """``fit`` with its primitive's goal replaced by ``goal`` (the DMP's own goal change) and re-evaluated.

    A demonstration that stopped within its tolerance of the intended goal (an MPC run ends 1 cm short)
    is imitated as usual; the primitive is then aimed at the intended goal, so that the goals stored in a
    library are the ones asked for. The imitation error is measured again on the primitive that is returned
    (its rollout against the demonstration), not on the one fitted.

    Parameters
    ----------
    fit : FitResult
        An evaluated fit (``fit.reproduction`` not None).
    goal : array_like, shape (n_dims,)

    Returns
    -------
    FitResult
        Same demonstration and forcing target; ``dmp.goal == goal``; ``rmse``, ``max_error``,
        ``relative_rmse`` and ``reproduction`` of the aimed primitive (rolled out from ``fit.start_velocity``,
        rest, as :func:`fit_dmp` measures it).
    """
    g = check_array(goal, "goal", shape=(fit.dmp.n_dims,))
    dmp = fit.dmp.with_(goal=g)
    if fit.reproduction is None:
        return replace(fit, dmp=dmp)
    rep = dmp.rollout(t=fit.t, start_velocity=fit.start_velocity)
    err = rep.y - fit.y
    rmse = np.sqrt(np.mean(err**2, axis=0))
    scale = np.maximum(np.ptp(fit.y, axis=0), 1e-12)
    return replace(fit, dmp=dmp, rmse=rmse, max_error=np.max(np.abs(err), axis=0), relative_rmse=rmse / scale,
                   reproduction=rep)
