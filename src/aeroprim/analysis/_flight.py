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
  direction from its start to its goal.
* ``helicopter`` (eqs. 29-31): the primitive's ``alpha`` (pitch) and ``gamma`` (travel), by name, else its
  first two dimensions, are tracked by feedback linearization (``controller="fl"``, eqs. 32-33) from rest.
* ``quadrotor``: the primitive's x, y, z (and yaw) are tracked by RotorPy's SE3Control (``controller="se3"``)
  on the Crazyflie, certified over a tube around the nominal in reduced attitude coordinates
  (:func:`~aeroprim.analysis.certify_quadrotor`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from aeroprim._checks import check_choice, check_positive
from aeroprim._errors import IncompatibleError, ValidationError
from aeroprim.analysis._certify_jacobians import MetricChoice
from aeroprim.analysis._closed_loop_certificate import ClosedLoopCertificate, certify_closed_loop
from aeroprim.analysis._quadrotor_certificate import QuadrotorCertificate

__all__ = ["FLIGHT_CONTROLLERS", "certify_flight"]

#: Controllers :func:`certify_flight` knows per system; the first is the default.
FLIGHT_CONTROLLERS: dict[str, tuple[str, ...]] = {"uav2d": ("iol", "feedforward"), "helicopter": ("fl",),
                                                   "quadrotor": ("se3",)}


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
    return certify_closed_loop(
        model, ctrl, ref, x0, np.asarray(roll.t), metric=metric, kappa=kappa, required_rate=required_rate,
        require=require,
    )

