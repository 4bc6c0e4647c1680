"""Flights of the 2-D UAV tracking a maneuver under input-output linearization, batched, with constant wind.

The closed loop is the one the tube describes (:func:`aeroprim.analysis.closed_loop_field`: the unicycle with
the dynamic extension ``zeta = v``, inputs clipped to their limits as in :func:`aeroprim.control.track`), the
wind a velocity added to ``(x', y')`` (:func:`aeroprim.analysis.simulate_batch`'s disturbance).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis import closed_loop_field, simulate_batch
from aeroprim.control import UnicycleIOLGains, UnicycleIOLinearization
from aeroprim.planning._iol_tube import Uncertainty
from aeroprim.systems import Unicycle2D

__all__ = ["Flights", "beyond_limits", "fly", "sample_conditions"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Flights:
    """Closed-loop flights on one time grid.

    Attributes
    ----------
    t : ndarray, shape (N,)
    x : ndarray, shape (B, N, 4)
        ``(x, y, beta, v)``.
    u : ndarray, shape (B, N, 2)
        The commanded ``(a, w)`` before clipping.
    wind : ndarray, shape (B, 2)
    """

    t: FloatArray
    x: FloatArray
    u: FloatArray
    wind: FloatArray

    def saturated(self, system: Unicycle2D, gains: UnicycleIOLGains, fraction: float = 1.0) -> NDArray[np.bool_]:
        """(B, N): an input beyond ``fraction`` of its limit, or the speed outside ``[zeta_min, v_max)``."""
        return beyond_limits(self.u[..., 0], self.u[..., 1], self.x[..., 3], system, gains, fraction)


def beyond_limits(a: FloatArray, w: FloatArray, v: FloatArray, system: Unicycle2D, gains: UnicycleIOLGains,
                  fraction: float = 1.0) -> NDArray[np.bool_]:
    """Where ``|a|`` (m/s^2) or ``w`` (rad/s) is beyond ``fraction`` of its limit or the speed ``v`` (m/s) outside
    ``[zeta_min, v_max)``: :meth:`Flights.saturated` on the inputs' and speed's arrays (any shape, the same)."""
    p = system.params
    out = np.abs(a) > fraction * gains.a_max
    out |= w > fraction * p.w_max
    out |= w < fraction * p.w_min
    out |= v < gains.zeta_min
    out |= v >= p.v_max
    return out


def fly(reference: Any, x0: FloatArray, wind: FloatArray, *, gains: UnicycleIOLGains | None = None,
        system: Unicycle2D | None = None, substeps: int = 1) -> Flights:
    """Fly ``reference`` from initial states ``x0`` (B, 4) under constant winds ``wind`` (B, 2).

    Parameters
    ----------
    reference : aeroprim.control.Reference
        Names ``x``, ``y``; its time grid is the flights'.
    x0 : ndarray, shape (B, 4)
    wind : ndarray, shape (B, 2)
    gains : UnicycleIOLGains, optional
    system : Unicycle2D, optional
    substeps : int
        RK4 steps per sample.

    Returns
    -------
    Flights
    """
    sys_ = system if system is not None else Unicycle2D()
    ctrl = UnicycleIOLinearization(gains)
    field = closed_loop_field(sys_, ctrl, reference)
    w = np.zeros((x0.shape[0], 4))
    w[:, :2] = wind
    x = simulate_batch(field.f, reference.t, x0, w=w, substeps=substeps)
    u = np.stack([np.asarray(field.policy(float(tk), x[:, k]), dtype=np.float64)
                  for k, tk in enumerate(reference.t)], axis=1)
    return Flights(t=np.asarray(reference.t), x=x, u=u, wind=np.asarray(wind, dtype=np.float64))


def sample_conditions(start: FloatArray, uncertainty: Uncertainty, n: int,
                      rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
    """``n`` initial states uniformly in the box around ``start`` (4,) and constant winds in the bound.

    The 64 corners of the box and the wind bound come first (the extreme cases, in random order), then
    uniform draws.

    Parameters
    ----------
    start : ndarray, shape (4,)
        The box's centre ``(x, y, beta, v)``.
    uncertainty : Uncertainty
    n : int
    rng : Generator

    Returns
    -------
    x0 : ndarray, shape (n, 4)
    wind : ndarray, shape (n, 2)
    """
    hw = uncertainty.half_widths()
    signs = rng.permutation(np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T)
    draws = rng.uniform(-1.0, 1.0, size=(max(0, n - signs.shape[0]), 6))
    unit = np.concatenate([signs, draws])[:n]
    return start + unit[:, :4] * hw, unit[:, 4:] * uncertainty.wind
