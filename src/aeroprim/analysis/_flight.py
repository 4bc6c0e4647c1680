"""Certify what flies: the closed loop vehicle + controller tracking a primitive's rollout.

The DMP certificate (:func:`~aeroprim.analysis.certify_dmp`) is about the transformation system alone: a
primitive that asks the vehicle for the impossible is still "certified" there. :func:`certify_flight` rolls
the primitive out, tracks the rollout with a controller on a vehicle model (inputs saturated at the model's
limits) and certifies that closed loop along the flown trajectory
(:func:`~aeroprim.analysis.certify_closed_loop`), or says where and why it is not contracting (times,
saturated inputs and which limit, eigenvalues that no constant metric can fix).

* ``uav2d`` (eq. 34): the primitive's ``x`` and ``y`` dimensions (by name, else its first two) are tracked by
  input-output linearization with dynamic extension (``controller="iol"``, eqs. 43-46) or by the feedforward
  of eqs. 37-41 (``"feedforward"``); the start heading is the primitive's ``beta`` if it has one, else the
  direction from its start to its goal. The vehicle starts at rest, as ``aeroprim simulate uav2d`` flies it.
  Under ``"iol"`` the certificate covers, by default (``span="moving"``), the part of the flight where the UAV
  flies at least the controller's least speed ``zeta_min``: a unicycle at rest cannot move sideways, so there
  the closed loop's Jacobian has a zero eigenvalue (no metric certifies it) and eq. 44 is regularized. A
  maneuver that starts and ends at rest is thus certified from when it is under way to when it comes to rest,
  and the certificate's ``t_span`` and notes say which part that is.
* ``helicopter`` (eqs. 29-31): the primitive's ``alpha`` (pitch) and ``gamma`` (travel), by name, else its
  first two dimensions, are tracked by feedback linearization (``controller="fl"``, eqs. 32-33) from rest.
* ``quadrotor``: the primitive's x, y, z (and yaw) are tracked by RotorPy's SE3Control (``controller="se3"``)
  on the Crazyflie, certified over a tube around the nominal in reduced attitude coordinates
  (:func:`~aeroprim.analysis.certify_quadrotor`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from aeroprim._checks import check_choice, check_positive
from aeroprim._errors import IncompatibleError, ValidationError
from aeroprim.analysis._certify_jacobians import MetricChoice, finalize
from aeroprim.analysis._closed_loop_certificate import ClosedLoopCertificate, SpanChoice, certify_closed_loop
from aeroprim.analysis._iol_coordinates import IOL_COORDINATES, iol_generalized_jacobian
from aeroprim.analysis._quadrotor_certificate import QuadrotorCertificate

__all__ = ["FLIGHT_CONTROLLERS", "FLIGHT_SPANS", "certify_flight", "flight_retime_factor"]

#: Controllers :func:`certify_flight` knows per system; the first is the default.
FLIGHT_CONTROLLERS: dict[str, tuple[str, ...]] = {"uav2d": ("iol", "feedforward"), "helicopter": ("fl",),
                                                   "quadrotor": ("se3",)}

#: Named spans of :func:`certify_flight`: ``"all"`` the whole flight, ``"moving"`` (uav2d under ``"iol"``, its
#: default) from the first to the last sample at which the UAV flies at least ``zeta_min``.
FLIGHT_SPANS = ("auto", "all", "moving")


def _moving_span(zeta_min: float) -> Any:
    """The span function of ``span="moving"``: first to last sample with ``|v| >= zeta_min`` (else all)."""

    def span(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
        fast = np.flatnonzero(np.abs(x[:, 3]) >= zeta_min)
        if fast.size < 2:
            raise IncompatibleError(
                f"primitive: the UAV flying it never reaches the controller's least speed {zeta_min:g} m/s on two "
                f"samples (at most {float(np.max(np.abs(x[:, 3]))):.3g} m/s): nothing it flies can be certified "
                "(at rest it cannot move sideways)")
        return float(t[fast[0]]), float(t[fast[-1]])

    return span


def _span_note(cert: Any, duration: float, zeta_min: float) -> str:
    lo, hi = cert.t_span
    if lo <= 1e-9 and hi >= duration - 1e-9:
        return ""
    return (f"certified on t in [{lo:.3g}, {hi:.3g}] s of the flight's [0, {duration:.3g}] s, where the UAV flies at "
            f"least the controller's least speed {zeta_min:g} m/s; before and after it the UAV is slower (it "
            "starts or comes to rest: at rest it cannot move sideways, its Jacobian has a zero eigenvalue and no "
            "metric certifies it)")


def _dims(names: tuple[str, ...], wanted: tuple[str, str]) -> list[int]:
    if all(w in names for w in wanted):
        return [names.index(w) for w in wanted]
    return [0, 1]


def _setup(dmp: Any, system: Any, name: str, controller: Any, roll: Any) -> tuple[Any, Any, Any, np.ndarray]:
    from aeroprim.control import (
        HelicopterFeedbackLinearization,
        Reference,
        UnicycleFeedforward,
        UnicycleIOLinearization,
    )

    names = tuple(getattr(dmp, "state_names", ()) or ())
    if len(names) != dmp.n_dims:
        names = tuple(f"y{i}" for i in range(dmp.n_dims))
    if dmp.n_dims < 2:
        raise IncompatibleError(f"primitive: expected at least 2 dimensions to fly on {name}, got {dmp.n_dims}")
    y, yd, ydd = np.asarray(roll.y), np.asarray(roll.yd), np.asarray(roll.ydd)
    if name == "uav2d":
        idx = _dims(names, ("x", "y"))
        ref = Reference(t=roll.t, y=y[:, idx], yd=yd[:, idx], ydd=ydd[:, idx], names=("x", "y"))
        if "beta" in names:
            beta0 = float(y[0, names.index("beta")])
        else:
            d = np.asarray(dmp.goal)[idx] - y[0, idx]
            beta0 = math.atan2(float(d[1]), float(d[0]))
        ctrl = (UnicycleIOLinearization() if controller == "iol" else UnicycleFeedforward()) if isinstance(
            controller, str) else controller
        x0 = np.array([y[0, idx[0]], y[0, idx[1]], beta0])
    else:
        idx = _dims(names, ("alpha", "gamma"))
        ref = Reference(t=roll.t, y=y[:, idx], yd=yd[:, idx], ydd=ydd[:, idx], names=("alpha", "gamma"))
        ctrl = HelicopterFeedbackLinearization() if isinstance(controller, str) else controller
        x0 = np.array([y[0, idx[0]], y[0, idx[1]], 0.0, 0.0, 0.0, 0.0])
    return system, ctrl, ref, x0


def certify_flight(
    dmp: Any,
    system: str | Any,
    controller: str | Any = None,
    *,
    dt: float | None = None,
    metric: MetricChoice = "auto",
    kappa: float | None = None,
    required_rate: float = 0.0,
    require: bool = False,
    span: str | SpanChoice = "auto",
) -> ClosedLoopCertificate | QuadrotorCertificate:
    """Certify the closed loop that flies ``dmp`` on ``system`` with ``controller`` along its rollout.

    Parameters
    ----------
    dmp : DMP
        The primitive; rolled out over its duration on the grid ``dt``.
    system : {"uav2d", "helicopter", "quadrotor"} or System
        A name (default model parameters) or a model instance of that kind (its limits are used).
    controller : str or Controller, optional
        One of :data:`FLIGHT_CONTROLLERS` for the system (default: the first, default gains), or a
        controller instance of that kind (e.g. with other gains or actuator limits).
    dt : float, optional
        Grid of the rollout and of the certificate, s (default 0.05; the quadrotor's: 0.02, see
        :func:`~aeroprim.analysis.certify_quadrotor`).
    metric, kappa, required_rate, require
        See :func:`~aeroprim.analysis.certify_closed_loop` (``kappa`` default 1e3; the quadrotor's: 100, in
        box-scaled states).
    span : {"auto", "all", "moving"}, (float, float) or callable
        The part of the flight certified (:data:`FLIGHT_SPANS`, or as
        :func:`~aeroprim.analysis.certify_closed_loop` takes it). ``"auto"``: ``"moving"`` for uav2d under
        input-output linearization, else ``"all"``. Not for the quadrotor (its certificate states its own span).

    Returns
    -------
    ClosedLoopCertificate or QuadrotorCertificate
        ``certificate.subject == "closed_loop"``; ``why_not`` says where and why it is not contracting.
    """
    from aeroprim.systems import get_system

    if system == "quadrotor" or getattr(system, "name", None) == "quadrotor":
        from aeroprim.analysis._quadrotor_certificate import certify_quadrotor

        if controller not in (None, "se3"):
            check_choice(controller, "controller", FLIGHT_CONTROLLERS["quadrotor"])
        if not (isinstance(metric, str) and metric in ("auto", "search")):
            raise ValidationError(f"metric: the quadrotor's certificate searches its metric (auto or search), "
                                  f"got {metric!r}")
        params = getattr(system, "params", "crazyflie")
        return certify_quadrotor(dmp, params, dt=0.02 if dt is None else dt, kappa=100.0 if kappa is None else kappa,
                                 require=require)
    model = get_system(system) if isinstance(system, str) else system
    name = str(getattr(model, "name", ""))
    check_choice(name, "system", tuple(FLIGHT_CONTROLLERS))
    choices = FLIGHT_CONTROLLERS[name]
    ctrl_name: Any = choices[0] if controller is None else controller
    if isinstance(ctrl_name, str):
        check_choice(ctrl_name, "controller", choices)
    h = check_positive(0.05 if dt is None else dt, "dt")
    kappa = 1e3 if kappa is None else kappa
    n = max(3, round(float(dmp.duration) / h) + 1)
    roll = dmp.rollout(t=np.linspace(0.0, float(dmp.duration), n))
    model, ctrl, ref, x0 = _setup(dmp, model, name, ctrl_name, roll)
    least = getattr(getattr(ctrl, "gains", None), "zeta_min", None)
    moving = name == "uav2d" and least is not None and hasattr(ctrl, "plant")
    zeta_min = float(least) if least is not None else 0.0
    if isinstance(span, str):
        check_choice(span, "span", FLIGHT_SPANS)
        if span == "moving" and not moving:
            raise ValidationError(f"span: 'moving' applies to uav2d under input-output linearization, not to {name} "
                                  f"with {type(ctrl).__name__}")
        chosen: SpanChoice = _moving_span(zeta_min) if moving and span in ("auto", "moving") else None
    else:
        chosen = span
    iol = moving and isinstance(span, str) and span in ("auto", "moving")  # certified where the UAV moves
    res = certify_closed_loop(
        model, ctrl, ref, x0, np.asarray(roll.t), metric=metric, kappa=kappa, required_rate=required_rate,
        require=False, span=chosen, coordinates=iol_generalized_jacobian if iol else None,
        state_names=IOL_COORDINATES if iol else None,
    )
    base = res.certificate.notes  # ends with the diagnosis (why not), said again at the end of the new notes
    if res.why_not:
        base = base.replace("; " + res.why_not, "").replace(res.why_not, "")
    notes = [base]
    if iol:
        notes.append("metric M(x) = Theta(x)^T P Theta(x), Theta = D phi, P constant in the IO linearization's "
                     "coordinates phi = (x, y, v cos beta, v sin beta), where the closed loop is linear while no "
                     "input saturates (generalized contraction, Appendix B.2)")
    if iol:
        notes.append(_span_note(res.certificate, float(roll.t[-1]), zeta_min))
    elif chosen is not None:
        lo, hi = res.certificate.t_span or (0.0, 0.0)
        end = float(roll.t[-1])
        notes.append(f"certified on t in [{lo:.3g}, {hi:.3g}] s of the flight's [0, {end:.3g}] s, as asked")
    why = _reference_beyond_limits(res, roll, ctrl, model) if moving and res.why_not else ""
    if why:
        res = replace(res, diagnosis=replace(res.diagnosis, why_not=res.why_not + "; " + why))
    notes.append(res.why_not)
    cert = replace(res.certificate, notes="; ".join(n for n in notes if n))
    if iol:  # the region in the coordinates the certificate is stated in
        z = np.stack([res.x[:, 0], res.x[:, 1], res.x[:, 3] * np.cos(res.x[:, 2]), res.x[:, 3] * np.sin(res.x[:, 2])],
                     axis=1)
        cert = replace(cert, region_low=z.min(axis=0), region_high=z.max(axis=0))
    res = replace(res, certificate=cert)
    finalize(res.certificate, require=require)
    return res


def _path_demands(roll: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The primitive's path speed, heading rate and tangential acceleration, each (N,) (uav2d: x, y by name)."""
    names = tuple(getattr(roll, "names", ()) or ())
    ix, iy = (names.index("x"), names.index("y")) if {"x", "y"} <= set(names) else (0, 1)
    yd, ydd = np.asarray(roll.yd), np.asarray(roll.ydd)
    vx, vy, ax, ay = yd[:, ix], yd[:, iy], ydd[:, ix], ydd[:, iy]
    speed = np.hypot(vx, vy)
    safe = np.maximum(speed, 1e-6)
    turn = np.where(speed > 1e-6, (vx * ay - vy * ax) / safe**2, 0.0)
    tangential = np.where(speed > 1e-6, (vx * ax + vy * ay) / safe, np.hypot(ax, ay))
    return speed, turn, tangential


def flight_retime_factor(dmp: Any, controller: Any = None, *, dt: float = 0.05) -> float:
    """A stretch ``k >= 1`` of a uav2d primitive's duration after which its path keeps within what the UAV flies.

    Under input-output linearization the UAV turns at the path's heading rate ``(x' y'' - y' x'') / |v|^2`` and
    accelerates at its tangential acceleration; stretching the duration by ``k`` (exact temporal scaling) divides
    the first by ``k`` and the second by ``k^2``. With the turn rate over the samples where the path moves at
    least ``zeta_min``,
    ``k = max(1, max |turn| / w_max, sqrt(max |a_t| / a_max))`` (the acceleration over all samples: from rest
    the law asks for ``a = x_d''``). Slowed down, fewer samples move faster than ``zeta_min``, so a smaller stretch
    may do; ``k`` is enough. It is a necessary condition for the loop not to
    saturate, not a sufficient one (the feedback needs headroom too): certify the retimed primitive.

    Parameters
    ----------
    dmp : DMP
        A uav2d primitive (x, y by name, else its first two dimensions).
    controller : UnicycleIOLinearization, optional
        Its gains' ``a_max`` and ``zeta_min`` (default gains).
    dt : float
        Grid of the rollout, s.

    Returns
    -------
    float
    """
    from aeroprim.control import UnicycleIOLinearization
    from aeroprim.systems import Unicycle2D

    ctrl = UnicycleIOLinearization() if controller is None else controller
    h = check_positive(dt, "dt")
    roll = dmp.rollout(t=np.linspace(0.0, float(dmp.duration), max(3, round(float(dmp.duration) / h) + 1)))
    speed, turn, tangential = _path_demands(roll)
    moving = speed >= ctrl.gains.zeta_min
    if not np.any(moving):
        return 1.0
    params = Unicycle2D().params
    w_max = float(min(abs(params.w_min), params.w_max))
    k_turn = float(np.max(np.abs(turn[moving]))) / w_max
    k_acc = math.sqrt(float(np.max(np.abs(tangential))) / float(ctrl.gains.a_max))  # from rest on: a = x_d'' there
    return max(1.0, k_turn, k_acc)


def _reference_beyond_limits(res: ClosedLoopCertificate, roll: Any, ctrl: Any, model: Any) -> str:
    """Where the loop saturates, whether the primitive's own path asks for more than the limits (uav2d)."""
    sat = res.diagnosis.saturated  # (N, 2): a, w on the certified samples
    if not np.any(sat):
        return ""
    k = np.searchsorted(np.asarray(roll.t), res.t - 1e-9)
    _, turn, tangential = (arr[k] for arr in _path_demands(roll))
    parts = []
    w_max = float(max(abs(model.params.w_min), model.params.w_max))
    over = sat[:, 1] & (np.abs(turn) > w_max)
    if np.any(over):
        j = int(np.argmax(np.where(over, np.abs(turn), -np.inf)))
        parts.append(f"the primitive's own path turns at {abs(turn[j]):.3g} rad/s at t = {res.t[j]:.3g} s, beyond the "
                     f"turn-rate limit {w_max:.4g} rad/s, so no feedback can follow it there")
    a_max = float(ctrl.gains.a_max)
    over = sat[:, 0] & (np.abs(tangential) > a_max)
    if np.any(over):
        j = int(np.argmax(np.where(over, np.abs(tangential), -np.inf)))
        parts.append(f"its path accelerates at {abs(tangential[j]):.3g} m/s^2 at t = {res.t[j]:.3g} s, beyond the "
                     f"controller's a_max {a_max:.3g} m/s^2")
    if not parts:
        return ""
    return "; ".join(parts) + " (a longer duration slows the path: turn rate and speed scale with 1/duration)"
