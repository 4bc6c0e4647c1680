"""Closed loops of :mod:`aeroprim.systems` models and :mod:`aeroprim.control` controllers as vector fields.

``x' = F(x, t) = f(x, sat(policy(t, x)))`` on the controller's plant (the model, or the model with
controller states such as the UAV's dynamic extension). The Jacobian ``dF/dx`` is taken by central
differences of ``F`` (the controllers do not expose their own derivatives), vectorized over the batch and the
perturbation directions; step ``h`` relative to ``1 + |x|``, error ``O(h^2)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_positive
from aeroprim._errors import ValidationError
from aeroprim.analysis._certify_jacobians import MetricChoice, certify_trajectory, finalize
from aeroprim.analysis._contraction_certificate import ContractionCertificate
from aeroprim.analysis._diagnose import ClosedLoopDiagnosis, diagnose_closed_loop
from aeroprim.analysis._integrate import simulate_batch

__all__ = ["ClosedLoopCertificate", "ClosedLoopField", "SpanChoice", "certify_closed_loop", "closed_loop_field"]

FloatArray = NDArray[np.float64]

#: The part of the nominal flight that is certified: ``(t_start, t_end)`` in s, or a function of the nominal
#: ``(t (N,), x (N, n)) -> (t_start, t_end)``; None: all of it.
SpanChoice = tuple[float, float] | Callable[[FloatArray, FloatArray], tuple[float, float]] | None


@dataclass(frozen=True, eq=False)
class ClosedLoopField:
    """A closed loop as a vectorized vector field with a finite-difference Jacobian.

    Attributes
    ----------
    plant : System
        The system integrated (``controller.plant(system)``).
    policy : callable
        ``u = policy(t, x)``.
    saturate : bool
    step : float
        Relative finite-difference step.
    """

    plant: Any
    policy: Any
    saturate: bool = True
    step: float = 1e-6

    @property
    def state_names(self) -> tuple[str, ...]:
        """The plant's state names."""
        return tuple(self.plant.state_names)

    def f(self, x: FloatArray, t: float) -> FloatArray:
        """``F(x, t)``, x (..., n) -> (..., n); ``t`` a float."""
        u = np.asarray(self.policy(float(t), x), dtype=np.float64)
        if self.saturate:
            u = np.clip(u, self.plant.input_lower, self.plant.input_upper)
        u = np.broadcast_to(u, (*x.shape[:-1], u.shape[-1]))
        return np.asarray(self.plant.f(x, u, check=False), dtype=np.float64)

    def _jac_at(self, x: FloatArray, t: float) -> FloatArray:
        n = x.shape[-1]
        h = self.step * (1.0 + np.abs(x))  # (..., n)
        eye = np.eye(n)
        pert = h[..., None, :] * eye  # (..., n, n): row j perturbs component j
        xs = np.concatenate([x[..., None, :] + pert, x[..., None, :] - pert], axis=-2)  # (..., 2n, n)
        fs = self.f(xs, t)
        diff = (fs[..., :n, :] - fs[..., n:, :]) / (2.0 * h[..., :, None])  # (..., j, i) = dF_i / dx_j
        return np.swapaxes(diff, -1, -2)

    def jac(self, x: FloatArray, t: FloatArray | float) -> FloatArray:
        """``dF/dx`` (..., n, n); ``t`` a float or an array with the leading shape of ``x``."""
        tt = np.asarray(t, dtype=np.float64)
        if tt.ndim == 0:
            return self._jac_at(x, float(tt))
        tt = np.broadcast_to(tt, x.shape[:-1])
        out = np.empty((*x.shape, x.shape[-1]))
        for s in np.unique(tt):
            mask = tt == s
            out[mask] = self._jac_at(x[mask], float(s))
        return out


def closed_loop_field(
    system: Any, controller: Any, reference: Any, *, saturate: bool = True, step: float = 1e-6
) -> ClosedLoopField:
    """The closed loop of ``controller`` tracking ``reference`` on ``system``.

    Parameters
    ----------
    system : aeroprim.systems.System
    controller : aeroprim.control.Controller
    reference : aeroprim.control.Reference
    saturate : bool
        Clip inputs to the plant's limits (as :func:`aeroprim.control.track` does).
    step : float
        Relative central-difference step of the Jacobian.

    Returns
    -------
    ClosedLoopField
    """
    plant = controller.plant(system)
    return ClosedLoopField(
        plant=plant, policy=controller.policy(system, reference), saturate=saturate, step=check_positive(step, "step")
    )


@dataclass(frozen=True, eq=False)
class ClosedLoopCertificate:
    """A closed-loop certificate with the nominal trajectory it was computed along.

    Attributes
    ----------
    certificate : ContractionCertificate
    t : ndarray, shape (N,)
    x : ndarray, shape (N, n)
        Nominal plant trajectory: the samples certified (all of the flight, or its ``span``).
    field : ClosedLoopField
    diagnosis : ClosedLoopDiagnosis
        The measure, spectrum and input saturation at every sample; ``why_not`` says where and why the loop
        is not contracting (also in the certificate's ``notes``).
    """

    certificate: ContractionCertificate
    t: FloatArray
    x: FloatArray
    field: ClosedLoopField
    diagnosis: ClosedLoopDiagnosis

    @property
    def why_not(self) -> str:
        """Empty when contracting, else where (times) and why (saturation, spectrum) not."""
        return self.diagnosis.why_not


def certify_closed_loop(
    system: Any,
    controller: Any,
    reference: Any,
    x0: ArrayLike,
    t: ArrayLike,
    *,
    metric: MetricChoice = "auto",
    kappa: float = 1e3,
    required_rate: float = 0.0,
    require: bool = False,
    saturate: bool = True,
    substeps: int = 4,
    state_names: Sequence[str] | None = None,
    span: SpanChoice = None,
    coordinates: Callable[[ClosedLoopField], Any] | None = None,
) -> ClosedLoopCertificate:
    """Simulate the closed loop from ``x0`` on the grid ``t`` and certify it along that trajectory.

    Parameters
    ----------
    system, controller, reference
        See :func:`closed_loop_field`.
    x0 : array_like, shape (n_vehicle,)
        Vehicle initial state (the controller adds its own states).
    t : array_like, shape (N,)
    metric, kappa, required_rate, require
        See :func:`~aeroprim.analysis.certify_trajectory`.
    saturate : bool
    substeps : int
        RK4 steps per interval of the nominal simulation.
    state_names : sequence of str, optional
        Defaults to the plant's.
    span : (float, float) or callable, optional
        Certify only the samples of the nominal flight with ``t_start <= t <= t_end`` (it is still flown from
        ``t[0]``); a callable gets the whole nominal ``(t, x)`` and returns the span. The certificate's ``t_span``
        says which part it covers. Default: the whole flight.
    coordinates : callable, optional
        ``coordinates(field)`` returns the generalized Jacobian ``jac(x, t)`` of the loop in other coordinates
        (``(Theta' + Theta J) Theta^-1``, e.g. :func:`~aeroprim.analysis.iol_generalized_jacobian`); the metric
        is then constant in those coordinates (give their ``state_names``). Default: the plant's states.

    Returns
    -------
    ClosedLoopCertificate
    """
    field = closed_loop_field(system, controller, reference, saturate=saturate)
    x_init = controller.initial_state(system, system.check_state(x0, "x0"))
    tt = check_array(t, "t", ndim=1)
    xs = simulate_batch(field.f, tt, x_init, substeps=substeps)
    if span is not None:
        lo, hi = span(tt, xs) if callable(span) else span
        keep = np.flatnonzero((tt >= float(lo) - 1e-12) & (tt <= float(hi) + 1e-12))
        if keep.size < 2:
            raise ValidationError(f"span: expected at least two samples of t in [{lo:g}, {hi:g}] s, got {keep.size}")
        tt, xs = tt[keep[0] : keep[-1] + 1], xs[keep[0] : keep[-1] + 1]
    jac = field.jac if coordinates is None else coordinates(field)
    cert = certify_trajectory(
        jac,
        tt,
        xs,
        metric=metric,
        kappa=kappa,
        required_rate=required_rate,
        require=False,
        state_names=tuple(state_names) if state_names is not None else field.state_names,
        system=f"{getattr(system, 'name', 'system')} + {type(controller).__name__}",
        subject="closed_loop",
    )
    diagnosis = diagnose_closed_loop(field, tt, xs, cert, jac=None if coordinates is None else jac)
    if diagnosis.why_not:
        cert = replace(cert, notes=(cert.notes + "; " if cert.notes else "") + diagnosis.why_not)
    finalize(cert, require=require)
    return ClosedLoopCertificate(certificate=cert, t=tt, x=xs, field=field, diagnosis=diagnosis)
