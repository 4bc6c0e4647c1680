"""Figure 7 of the paper: the internals of the DMP that imitates the MPC demonstration's x-axis."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_choice, check_int
from aeroprim.primitives import FIT_METHODS, FORMULATIONS, DMPParams, FitResult, fit_dmp

__all__ = ["Figure7Result", "figure7_dmp_internals"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Figure7Result:
    """What Figure 7 draws for one axis of the demonstration.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Demonstration times from its start, s.
    demo : ndarray, shape (n,)
        The demonstrated coordinate (x, m).
    reproduction : ndarray, shape (n,)
        The DMP's exact rollout on the same times.
    phase : ndarray, shape (n,)
    basis : ndarray, shape (n, n_basis)
        Normalized basis activations.
    forcing_target, forcing_fit : ndarray, shape (n,)
        The forcing term the demonstration needs (from its own initial velocity) and the one the fitted weights
        give. With the default trajectory-space fit they differ where the demonstration starts moving: the
        primitive starts from rest and its forcing is chosen to catch up with the demonstration.
    weights : ndarray, shape (n_basis,)
    rmse : float
        Imitation error of the stored primitive (rolled out from rest, as every consumer does), m.
    fit : FitResult
        The full fit (all axes).
    """

    t: FloatArray
    demo: FloatArray
    reproduction: FloatArray
    phase: FloatArray
    basis: FloatArray
    forcing_target: FloatArray
    forcing_fit: FloatArray
    weights: FloatArray
    rmse: float
    fit: FitResult


def figure7_dmp_internals(
    t: FloatArray,
    states: FloatArray,
    *,
    n_basis: int = 10,
    axis: int = 0,
    state_names: tuple[str, ...] = ("x", "y", "beta"),
    formulation: str = "ijspeert2013",
    method: str = "trajectory",
    goal: FloatArray | None = None,
    limits: str | None = None,
) -> Figure7Result:
    """Imitate a UAV demonstration and return the internals of one axis (x by default).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times of the demonstration (e.g. an MPC run's ``plant_t``), s.
    states : ndarray, shape (n, 3)
        ``(x, y, beta)`` along the demonstration.
    n_basis : int
        Basis functions (the paper's section 3.3 uses 10).
    axis : int
        Which coordinate to show (0: x).
    state_names : tuple of str
    formulation : {"ijspeert2013", "perk2022"}
        The DMP form: ``aeroprim imitate``'s default (Ijspeert 2013), or the paper's Appendix A form (second-order
        phase rising to 1, forcing gated by its velocity).
    method : {"trajectory", "forcing"}
        How the weights are fitted (see :func:`aeroprim.primitives.fit_dmp`).
    goal : ndarray, shape (n_dims,), optional
        The primitive's goal (an MPC's target); the primitive is fitted to arrive there (terminal weight 1).
    limits : {"uav2d"}, optional
        Keep the stored primitive within the vehicle's limits (``aeroprim imitate``'s default for a uav2d flight).
    """
    check_int(axis, "axis", minimum=0, maximum=np.shape(states)[1] - 1 if np.ndim(states) == 2 else 0)
    names = state_names if len(state_names) == np.shape(states)[1] else ()
    fit = fit_dmp(
        t,
        states,
        params=DMPParams(n_basis=n_basis, formulation=check_choice(formulation, "formulation", FORMULATIONS)),  # type: ignore[arg-type]
        state_names=names,
        units=("m", "m", "rad")[: np.shape(states)[1]] if names else (),
        method=check_choice(method, "method", FIT_METHODS),  # type: ignore[arg-type]
        goal=goal,
        terminal_weight=1.0 if goal is not None and method == "trajectory" else 0.0,
        limits=limits,
    )
    rep = fit.reproduction
    assert rep is not None and rep.forcing is not None and fit.rmse is not None
    return Figure7Result(
        t=fit.t,
        demo=fit.y[:, axis],
        reproduction=rep.y[:, axis],
        phase=rep.phase,
        basis=rep.basis,
        forcing_target=fit.forcing_target[:, axis],
        forcing_fit=rep.forcing[:, axis],
        weights=np.asarray(fit.dmp.weights[axis]),
        rmse=float(fit.rmse[axis]),
        fit=fit,
    )
