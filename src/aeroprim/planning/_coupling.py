"""Obstacle coupling terms for DMPs: Park et al. 2008 (dynamic potential) and Hoffmann et al. 2009 (steering).

A coupling term ``C(y, y')`` is added to the transformation system (Ijspeert 2013 formulation)::

    tau z' = alpha_z (beta_z (g - y) - z) + f(x) + C(y, y'),    tau y' = z,

over the first ``len(o)`` dimensions (the positions), for point obstacles ``o_j``. Being nonlinear it cannot use
the exact rollout; :func:`rollout_coupled` integrates it with RK4 on a fine grid (the forcing ``f`` taken from
the exact rollout's, linear in between), batched over rollouts.

* :class:`SteeringCoupling` (Hoffmann, Pastor, Park, Schaal, ICRA 2009, eq. 8):
  ``C = gamma sum_j R_j y' phi_j exp(-beta phi_j)``, ``phi_j`` the angle between ``y'`` and ``o_j - y``,
  ``R_j`` the rotation by +90 deg about ``(o_j - y) x y'`` (it turns the velocity away; it does no work:
  ``C . y' = 0``). Their values: ``gamma = 1000``, ``beta = 20 / pi``.
* :class:`PotentialCoupling` (Park, Hoffmann, Pastor, Schaal, Humanoids 2008, dynamic potential field):
  ``U = lambda (-cos theta)^beta ||y'|| / p`` for ``cos theta < 0`` (approaching), else 0, with ``x = y - o_j``,
  ``p = ||x||``, ``cos theta = y' . x / (||y'|| p)``; ``C = -grad_y U``. Their values: ``lambda = 1``, ``beta = 2``.

A coupling term changes the reference, nothing more: a plan counts as safe only through its tube's clearance
(:func:`aeroprim.planning.plan`), never through a coupling term alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_int, check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.primitives import DMP, Rollout

__all__ = ["CouplingTerm", "PotentialCoupling", "SteeringCoupling", "rollout_coupled"]

FloatArray = NDArray[np.float64]


class CouplingTerm(Protocol):
    """``term(y, yd) -> C``: positions and velocities (R, d) to accelerations (R, d)."""

    def __call__(self, y: FloatArray, yd: FloatArray) -> FloatArray: ...


def _obstacles(value: ArrayLike) -> FloatArray:
    o = check_array(value, "obstacles", ndim=2)
    if o.shape[1] not in (2, 3):
        raise ShapeError(f"obstacles: expected shape (n, 2) or (n, 3), got {o.shape}")
    return o


@dataclass(frozen=True)
class SteeringCoupling:
    """Hoffmann et al. 2009 steering angle (see the module docstring).

    Attributes
    ----------
    obstacles : ndarray, shape (n, d)
        Point obstacles (m), ``d`` 2 or 3.
    gamma : float
        Gain (1/s); 1000 in the paper.
    beta : float
        Decay with the angle (1/rad); 20/pi in the paper.
    """

    obstacles: FloatArray
    gamma: float = 1000.0
    beta: float = 20.0 / math.pi

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacles", _obstacles(self.obstacles))
        object.__setattr__(self, "gamma", check_positive(self.gamma, "gamma", allow_zero=True))
        object.__setattr__(self, "beta", check_positive(self.beta, "beta", allow_zero=True))

    def __call__(self, y: FloatArray, yd: FloatArray) -> FloatArray:
        out = np.zeros_like(yd)
        speed = np.linalg.norm(yd, axis=-1)
        for o in self.obstacles:
            r = o - y  # (R, d)
            dist = np.linalg.norm(r, axis=-1)
            cos = np.einsum("rd,rd->r", r, yd) / np.maximum(dist * speed, 1e-12)
            phi = np.arccos(np.clip(cos, -1.0, 1.0))
            if y.shape[-1] == 2:
                side = np.sign(r[:, 0] * yd[:, 1] - r[:, 1] * yd[:, 0])  # axis (o - y) x y' along +z or -z
                turned = side[:, None] * np.stack([-yd[:, 1], yd[:, 0]], axis=-1)
            else:
                axis = np.cross(r, yd)
                n = np.linalg.norm(axis, axis=-1, keepdims=True)
                k = np.divide(axis, n, out=np.zeros_like(axis), where=n > 1e-12)
                turned = np.cross(k, yd)  # rotation by +90 deg about k of a vector normal to k
            out += self.gamma * turned * (phi * np.exp(-self.beta * phi))[:, None]
        return out


@dataclass(frozen=True)
class PotentialCoupling:
    """Park et al. 2008 dynamic potential field (see the module docstring).

    Attributes
    ----------
    obstacles : ndarray, shape (n, d)
        Point obstacles (m).
    lam : float
        Gain ``lambda``; 1 in the paper.
    beta : float
        Exponent (>= 1); 2 in the paper.
    """

    obstacles: FloatArray
    lam: float = 1.0
    beta: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacles", _obstacles(self.obstacles))
        object.__setattr__(self, "lam", check_positive(self.lam, "lam", allow_zero=True))
        if not float(self.beta) >= 1.0:
            raise ValidationError(f"beta: expected an exponent >= 1, got {self.beta}")

    def __call__(self, y: FloatArray, yd: FloatArray) -> FloatArray:
        out = np.zeros_like(yd)
        speed = np.linalg.norm(yd, axis=-1)
        for o in self.obstacles:
            x = y - o
            p = np.maximum(np.linalg.norm(x, axis=-1), 1e-9)
            sp = np.maximum(speed, 1e-12)
            cos = np.einsum("rd,rd->r", x, yd) / (sp * p)
            act = (cos < 0) & (speed > 1e-12)
            m = np.where(act, -cos, 0.0)
            # grad cos = y'/(|y'| p) - (y'.x) x / (|y'| p^3);  grad (1/p) = -x / p^3
            gcos = yd / (sp * p)[:, None] - (np.einsum("rd,rd->r", x, yd) / (sp * p**3))[:, None] * x
            grad = self.lam * speed[:, None] * (
                (self.beta * m ** (self.beta - 1.0) / p)[:, None] * (-gcos) - (m**self.beta / p**3)[:, None] * x)
            out -= np.where(act[:, None], grad, 0.0)
        return out


def rollout_coupled(
    dmp: DMP,
    coupling: CouplingTerm,
    *,
    dt: float = 0.01,
    substeps: int = 10,
    starts: ArrayLike | None = None,
    start_velocities: ArrayLike | None = None,
) -> Rollout:
    """Roll ``dmp`` out with ``coupling`` added to its first ``d`` dimensions' accelerations, batched.

    Parameters
    ----------
    dmp : DMP
        ``formulation="ijspeert2013"``.
    coupling : CouplingTerm
        E.g. :class:`SteeringCoupling` or :class:`PotentialCoupling`.
    dt : float
        Output step (s).
    substeps : int
        RK4 steps per output step.
    starts, start_velocities : array_like, shape (R, n_dims) or (n_dims,), optional
        Default: the primitive's start, at rest.

    Returns
    -------
    Rollout
        ``y``, ``yd``, ``ydd`` of shape (R, n_steps, n_dims) (the coupling included in ``ydd``).
    """
    from aeroprim.primitives import rollout_batch

    if dmp.params.formulation != "ijspeert2013":
        raise ValidationError(f"dmp: coupling terms need formulation 'ijspeert2013', got {dmp.params.formulation!r}")
    dt = check_positive(dt, "dt")
    m = check_int(substeps, "substeps", minimum=1)
    n = dmp.n_dims
    y0 = dmp.start[None] if starts is None else check_array(starts, "starts", ndim=(1, 2)).reshape(-1, n)
    v0 = np.zeros_like(y0) if start_velocities is None else np.broadcast_to(
        check_array(start_velocities, "start_velocities", ndim=(1, 2)).reshape(-1, n), y0.shape)
    h = dt / m
    fine = rollout_batch(dmp, dt=h, starts=y0, start_velocities=v0, forcing=True)
    assert fine.forcing is not None
    forcing = fine.forcing.reshape(-1, fine.t.size, n)  # (R or 1, M, n)
    p = dmp.params
    az = p.alpha_z
    bz = p.beta_z if p.beta_z is not None else az / 4.0
    tau, g = dmp.duration, dmp.goal
    obstacles = getattr(coupling, "obstacles", None)
    d = int(obstacles.shape[1]) if obstacles is not None else n
    if d > n:
        raise ShapeError(f"coupling: its obstacles have {d} coordinates, the primitive only {n} dimensions")

    def accel(y: FloatArray, v: FloatArray, f: FloatArray) -> FloatArray:
        c = np.zeros_like(y)
        c[:, :d] = coupling(y[:, :d], v[:, :d])
        return (az * (bz * (g - y) - tau * v) + f + c) / tau**2

    rows = y0.shape[0]
    y, v = np.array(y0, dtype=np.float64), np.array(v0, dtype=np.float64)
    ys, vs, accs = [y.copy()], [v.copy()], [accel(y, v, forcing[:, 0])]
    for k in range(fine.t.size - 1):
        f0, f1 = forcing[:, k], forcing[:, k + 1]
        fm = 0.5 * (f0 + f1)
        k1v, k1y = accel(y, v, f0), v
        k2v, k2y = accel(y + 0.5 * h * k1y, v + 0.5 * h * k1v, fm), v + 0.5 * h * k1v
        k3v, k3y = accel(y + 0.5 * h * k2y, v + 0.5 * h * k2v, fm), v + 0.5 * h * k2v
        k4v, k4y = accel(y + h * k3y, v + h * k3v, f1), v + h * k3v
        y = y + h / 6.0 * (k1y + 2 * k2y + 2 * k3y + k4y)
        v = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if (k + 1) % m == 0:
            ys.append(y.copy())
            vs.append(v.copy())
            accs.append(accel(y, v, f1))
    y_out = np.stack(ys, axis=1)
    return Rollout(t=fine.t[::m], y=y_out, yd=np.stack(vs, axis=1), ydd=np.stack(accs, axis=1), forcing=None,
                   phase=fine.phase[::m], basis=fine.basis[::m], goal=np.broadcast_to(g, (rows, n)).copy(),
                   start=y0.copy())
