"""The 2-D UAV's input-output linearizing coordinates: where its closed loop is linear, and a metric from them.

Under input-output linearization with dynamic extension (eqs. 43-46) the closed loop ``x = (x, y, beta, v)`` is,
in the coordinates ``z = phi(x) = (x, y, v cos beta, v sin beta)`` (the outputs and their rates), exactly the
linear error system ``z' = A z + (reference terms)`` with ``A = [[0, I], [-K_p, -K_d]]`` wherever the law of
eq. 44 is the exact inverse: ``|v| >= zeta_min``, no input clipped, ``v`` inside the speed limits. Generalized
contraction analysis (the paper's Appendix B.2, ``delta z = Theta delta x``) with the state-dependent
``Theta(x) = D phi(x)`` takes the generalized Jacobian

    F = (Theta' + Theta J) Theta^-1,     Theta' = d/dt Theta(x(t)) along the flow,

which there equals ``A`` (to the finite-difference error of ``J``); where an input saturates or the speed is
below ``zeta_min`` it does not, and the certificate says where. A constant metric ``P`` for ``F`` is the
state-dependent metric ``M(x) = Theta(x)^T P Theta(x)`` of the original states; ``det Theta = v``, so it
degenerates at rest (a unicycle at rest cannot move sideways: no metric certifies it there).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["IOL_COORDINATES", "iol_generalized_jacobian", "iol_transform"]

FloatArray = NDArray[np.float64]

#: Names of the coordinates ``phi(x)`` in which the certificate's metric ``P`` is stated.
IOL_COORDINATES = ("x", "y", "v_cos_beta", "v_sin_beta")


def iol_transform(x: FloatArray) -> FloatArray:
    """``Theta(x) = D phi(x)`` for states ``(x, y, beta, v)`` (..., 4): shape (..., 4, 4)."""
    b, v = x[..., 2], x[..., 3]
    out = np.zeros((*x.shape[:-1], 4, 4))
    out[..., 0, 0] = out[..., 1, 1] = 1.0
    out[..., 2, 2], out[..., 2, 3] = -v * np.sin(b), np.cos(b)
    out[..., 3, 2], out[..., 3, 3] = v * np.cos(b), np.sin(b)
    return out


def _transform_rate(x: FloatArray, xdot: FloatArray) -> FloatArray:
    """``d/dt Theta(x(t))`` for states (..., 4) moving at ``xdot`` (..., 4): shape (..., 4, 4)."""
    b, v = x[..., 2], x[..., 3]
    bd, vd = xdot[..., 2], xdot[..., 3]
    out = np.zeros((*x.shape[:-1], 4, 4))
    out[..., 2, 2] = -v * np.cos(b) * bd - np.sin(b) * vd
    out[..., 2, 3] = -np.sin(b) * bd
    out[..., 3, 2] = -v * np.sin(b) * bd + np.cos(b) * vd
    out[..., 3, 3] = np.cos(b) * bd
    return out


def iol_generalized_jacobian(field: Any) -> Any:
    """The generalized Jacobian ``jac(x, t)`` of a uav2d IO-linearization closed loop in ``phi`` coordinates.

    Parameters
    ----------
    field : ClosedLoopField
        The closed loop on ``(x, y, beta, v)`` (:func:`~aeroprim.analysis.closed_loop_field` of a
        :class:`~aeroprim.control.UnicycleIOLinearization`).

    Returns
    -------
    callable
        ``jac(x, t)``: states (N, 4) and times (N,) (or a float) -> ``F`` (N, 4, 4). Not defined at ``v = 0``
        (``Theta`` is singular there): callers certify where the UAV moves.
    """

    def jac(x: FloatArray, t: FloatArray | float) -> FloatArray:
        tt = np.broadcast_to(np.asarray(t, dtype=np.float64), x.shape[:-1])
        j = field.jac(x, tt)
        xdot = np.empty_like(x)
        for s in np.unique(tt):
            mask = tt == s
            xdot[mask] = field.f(x[mask], float(s))
        theta = iol_transform(x)
        return np.asarray(np.linalg.solve(np.swapaxes(theta, -1, -2),
                                          np.swapaxes(_transform_rate(x, xdot) + theta @ j, -1, -2)).swapaxes(-1, -2))

    return jac
