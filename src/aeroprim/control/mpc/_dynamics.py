"""CasADi symbolic model of the 2D UAV (eq. 34) and its one-sample prediction (Euler or RK4).

The numeric right-hand side is :meth:`aeroprim.systems.Unicycle2D.f` (one model, one implementation).

``x' = v cos(beta)``, ``y' = v sin(beta)``, ``beta' = w`` with state ``(x, y, beta)`` and input ``(v, w)``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array, check_choice, check_positive

__all__ = ["discrete_model", "predict", "unicycle_rhs"]


def unicycle_rhs(x: ca.SX, u: ca.SX) -> ca.SX:
    """Symbolic right-hand side of eq. 34.

    Parameters
    ----------
    x : casadi SX or MX, shape (3, 1)
        State ``(x, y, beta)`` in m, m, rad.
    u : casadi SX or MX, shape (2, 1)
        Input ``(v, w)`` in m/s, rad/s.

    Returns
    -------
    casadi expression, shape (3, 1)
    """
    return ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1])


def discrete_model(dt: float, integrator: str = "euler") -> ca.Function:
    """One-sample prediction ``x_{k+1} = F(x_k, u_k)`` with the input held over ``dt``.

    Parameters
    ----------
    dt : float
        Sample time in s.
    integrator : {"euler", "rk4"}
        Explicit Euler (ref. [43]) or one classical Runge-Kutta 4 step.

    Returns
    -------
    casadi.Function
        ``F(x (3,1), u (2,1)) -> (3,1)``, built on SX so it expands into the NLP.
    """
    h = check_positive(dt, "dt")
    check_choice(integrator, "integrator", ("euler", "rk4"))
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("u", 2)
    if integrator == "euler":
        x_next = x + h * unicycle_rhs(x, u)
    else:
        k1 = unicycle_rhs(x, u)
        k2 = unicycle_rhs(x + h / 2 * k1, u)
        k3 = unicycle_rhs(x + h / 2 * k2, u)
        k4 = unicycle_rhs(x + h * k3, u)
        x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("uav2d_step", [x, u], [x_next], ["x", "u"], ["x_next"])


def predict(x0: ArrayLike, inputs: ArrayLike, dt: float, integrator: str = "euler") -> np.ndarray:
    """Roll the prediction model out from ``x0`` under ``inputs`` (for checks and warm starts).

    Parameters
    ----------
    x0 : array_like, shape (3,)
    inputs : array_like, shape (n, 2)

    Returns
    -------
    ndarray, shape (n + 1, 3)
    """
    x = check_array(x0, "x0", shape=(3,))
    us = check_array(inputs, "inputs", ndim=2, shape=(None, 2))
    step = discrete_model(dt, integrator)
    out = [x]
    for u in us:
        x = np.asarray(step(x, u)).ravel()
        out.append(x)
    return np.vstack(out)
