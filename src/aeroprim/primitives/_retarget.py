"""Goal changes: a fitted primitive aimed at the goal its demonstration was meant to reach (imitation error
re-measured), and a goal change without the acceleration step the DMP's own one has where it does not scale."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array
from aeroprim._errors import IncompatibleError
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._fit import FitResult

__all__ = ["aim_at", "retarget_smoothly"]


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


def retarget_smoothly(dmp: DMP, goal: ArrayLike) -> DMP:
    """``dmp`` sent to ``goal`` with its start unchanged and no step in the acceleration at the start.

    The DMP's own goal change (``dmp.with_(goal=goal)``) scales the forcing term by ``s = (g - y0) / (g_demo -
    y0_demo)`` where the demonstrated amplitude allows it (:attr:`DMPParams.min_amplitude_ratio`); there the
    start's acceleration scales with the motion and stays continuous. Elsewhere ``s = 1`` and the goal change
    ``dg = g - dmp.goal`` enters through the spring alone: at ``t = 0`` the acceleration jumps by
    ``alpha_z beta_z dg / tau^2`` (a hop sent 2 m north over 8.9 s: 3.9 m/s^2, which a vehicle at rest cannot
    follow). Here, in those dimensions, the change enters with the phase instead: the forcing gains
    ``-alpha_z beta_z dg x``, which cancels the spring's new pull at ``x = 1`` and vanishes as ``x -> 0``, so the
    primitive starts as before (same position, velocity and acceleration) and ends at ``goal`` (as Hoffmann et
    al. 2009 move the goal in their formulation). Since the normalized bases sum to 1, that term is the constant
    ``-alpha_z beta_z dg`` added to the dimension's weights: the result is an ordinary DMP (its rollout, flat
    outputs, feasibility and certificate are exact as for any other).

    Parameters
    ----------
    dmp : DMP
        The ``"ijspeert2013"`` formulation (its forcing term is multiplied by the phase ``x``).
    goal : array_like, shape (n_dims,)

    Returns
    -------
    DMP
        ``goal`` as its goal; weights changed only in the dimensions that do not scale and whose goal moves.

    Raises
    ------
    IncompatibleError
        For the ``"perk2022"`` formulation (its forcing enters the velocity, weighted by the phase velocity,
        which is 0 at the start: no weight offset cancels the spring there).
    """
    g = check_array(goal, "goal", shape=(dmp.n_dims,))
    if dmp.params.formulation != "ijspeert2013":
        raise IncompatibleError(f"dmp: a step-free goal change needs the ijspeert2013 formulation, got "
                                f"{dmp.params.formulation!r}")
    amp = np.abs(np.asarray(dmp.demo_amplitude, dtype=np.float64))  # where DMP.spatial_scale scales
    usable = dmp.params.spatial_scaling & (amp >= dmp.params.min_amplitude_ratio * np.asarray(dmp.demo_range)) \
        & (amp > 1e-12)
    dg = np.where(usable, 0.0, g - np.asarray(dmp.goal, dtype=np.float64))
    if not np.any(dg):
        return dmp.with_(goal=g)
    k = dmp.params.alpha_z * dmp.params.beta
    weights = np.asarray(dmp.weights, dtype=np.float64) - (k * dg)[:, None]
    return dmp.with_(goal=g, weights=weights)
