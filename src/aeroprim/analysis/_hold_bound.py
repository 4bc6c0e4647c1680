"""RotorPy's sample-and-hold of the rotor speed command, bounded as a disturbance of the certified loop.

RotorPy (``rotorpy.simulate``) evaluates SE3Control at ``t_k = k dt_c`` (``aeroprim.sim.fly``: ``dt_c = 0.01`` s)
and holds the rotor speed command ``c_k = C(x(t_k), t_k)`` while its ``Multirotor`` integrates, so a flight solves
the certified loop with a disturbance on the rotor rows only::

    W' = (C(x(t), t) - W) / tau + delta,   delta = (C(x(t_k), t_k) - C(x(t), t)) / tau,   t in [t_k, t_k + dt_c)

and ``|delta_i(t)| <= (t - t_k) sup |dC_i/dt| / tau``: a sawtooth, whose integral over a step of the
certificate is :func:`sawtooth_integrals` times that sup. ``C`` does not depend on the rotor speeds, so along any
flight in the tube ``dC/dt = K(z) = grad C . (e_p', e_v', s', w') + dC/da_ref . jerk + dC/dyaw . yaw' +
dC/dyaw' . yaw''`` with ``z`` the states and the reference's acceleration, yaw and yaw rate. :func:`command_rates`
bounds ``|K|`` over each interval's tube twice and keeps the smaller, both sound:

* directly, each factor enclosed over the box (the gradient by :class:`~aeroprim.analysis._interval.Dual`
  numbers on the loop's own formulas, seeded in the states and the reference; the rates from the field's
  enclosure and the primitive's closed form);
* in mean-value form, ``|K(z_m)| + sum_l sup |dK/dz_l| reach_l`` about the interval's middle ``z_m``, with
  ``dK/dz = Hess C . rates + grad C . d rates / dz`` enclosed by
  :class:`~aeroprim.analysis._interval.Dual2` numbers over the box (about half the direct bound on the
  certificate's maneuvers: the direct form pays for the formulas' dependencies over the whole tube).

The certificate integrates ``|delta|_M`` with its rate per interval on top of the interpolant's defect: a flight
is covered when the sum stays below the tube's radius.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis._interval import Dual, Dual2, Interval
from aeroprim.analysis._nominal_enclosure import _Components
from aeroprim.analysis._quadrotor_bound import IntervalBoxes
from aeroprim.analysis._quadrotor_enclosure import SE3Gains, _terms

__all__ = ["command_rates", "sawtooth_integrals"]

FloatArray = NDArray[np.float64]


def _mag(iv: Interval) -> FloatArray:
    return np.asarray(np.maximum(np.abs(iv.lo), np.abs(iv.hi)))


def _parts(gains: SE3Gains, z: list[Any], v_ref: Interval, jerk: Interval, yaw_ddot: Interval,
           n: int) -> tuple[list[Any], list[Any]]:
    """The commanded speeds ``C`` and the rates of the variables ``z`` (n states, yaw, yaw rate, a_ref) along a
    solution of the loop, on seeded numbers ``z``: ``e_p' = e_v``, ``e_v' = v' - a_ref``, ``s'``, ``w'``, ``W'``
    (``C`` does not depend on ``W``: its gradient there is 0), ``yaw' = yaw_dot``, ``yaw''``, ``a_ref' = jerk``."""
    rm = gains.rotors
    assert rm is not None
    rows, thrusts = _terms(gains, z[:n], _Components(z[n + 2:n + 5]), v_ref, z[n], z[n + 1])
    cmd = [(f * (1.0 / rm.k_eta)).sqrt() for f in thrusts]
    rates: list[Any] = [z[3 + j] for j in range(3)] + [rows[3 + j] - z[n + 2 + j] for j in range(3)]
    rates += [rows[j] for j in range(6, n)] + [z[n + 1], yaw_ddot, jerk[:, 0], jerk[:, 1], jerk[:, 2]]
    return cmd, rates


def _value(r: Any) -> Interval:
    return r.val if isinstance(r, (Dual, Dual2)) else r


def _column(iv: Interval) -> Interval:
    return Interval(iv.lo[..., None], iv.hi[..., None])


def command_rates(gains: SE3Gains, boxes: IntervalBoxes, half: FloatArray, jerk: Interval,
                  yaw_ddot: Interval) -> FloatArray:
    """``sup |dC_i/dt|`` over each interval's tube along any solution of the loop, rad/s^2.

    Parameters
    ----------
    gains : SE3Gains
        With ``rotors`` (the loop has rotor speeds).
    boxes : IntervalBoxes
        K intervals' hulls of the tube's centre and the reference.
    half : ndarray, shape (n,)
        The tube's half-widths.
    jerk : Interval
        (K, 3): the reference's jerk over each interval.
    yaw_ddot : Interval
        (K,): the reference's yaw acceleration over each interval.

    Returns
    -------
    ndarray, shape (K, n_rotors)
        The smaller of the direct and the mean-value bound, per interval and rotor.
    """
    x = boxes.widened(half)  # (K, n)
    n = x.lo.shape[-1]
    extra = [boxes.yaw, boxes.yaw_dot, boxes.a_ref[:, 0], boxes.a_ref[:, 1], boxes.a_ref[:, 2]]
    box = Interval(np.concatenate([x.lo, *[e.lo[:, None] for e in extra]], axis=-1),
                   np.concatenate([x.hi, *[e.hi[:, None] for e in extra]], axis=-1))
    # directly: grad C and the rates, each over the whole box
    cmd, rates = _parts(gains, Dual.seed(box), boxes.v_ref, jerk, yaw_ddot, n)
    direct = np.empty((x.lo.shape[0], len(cmd)))
    for i, c in enumerate(cmd):
        total = c.grad[..., 0] * _value(rates[0])
        for j in range(1, len(rates)):
            total = total + c.grad[..., j] * _value(rates[j])
        direct[:, i] = _mag(total)
    # mean-value form about the middle z_m: K(z_m) + sum_l dK/dz_l (box) (z_l - z_m,l)
    mid_ref = [0.5 * (e.lo + e.hi) for e in extra]
    mid = np.concatenate([boxes.mid, *[m[:, None] for m in mid_ref]], axis=-1)
    reach = np.concatenate([boxes.reach(half), *[np.maximum(e.hi - m, m - e.lo)[:, None]
                                                 for e, m in zip(extra, mid_ref, strict=True)]], axis=-1)
    reach = reach * (1.0 + 1e-12)
    if np.any(mid < box.lo) or np.any(mid > box.hi):  # the middle must lie in the box (it does: a sample of it)
        return direct
    cmd_m, rates_m = _parts(gains, Dual.seed(Interval(mid, mid)), boxes.v_ref, jerk, yaw_ddot, n)
    cmd2, rates2 = _parts(gains, Dual2.seed(box), boxes.v_ref, jerk, yaw_ddot, n)
    mean_value = np.empty_like(direct)
    for i in range(len(cmd)):
        at_mid = cmd_m[i].grad[..., 0] * _value(rates_m[0])
        for j in range(1, len(rates_m)):
            at_mid = at_mid + cmd_m[i].grad[..., j] * _value(rates_m[j])
        slope = None
        for j, r in enumerate(rates2):
            hess_row = Interval(cmd2[i].hess.lo[..., j, :], cmd2[i].hess.hi[..., j, :])
            term = hess_row * _column(_value(r))
            if isinstance(r, Dual2):
                term = term + r.grad * _column(cmd2[i].grad[..., j])
            slope = term if slope is None else slope + term
        assert slope is not None
        mean_value[:, i] = (_mag(at_mid) + np.sum(_mag(slope) * reach, axis=-1)) * (1.0 + 1e-12)
    return np.asarray(np.minimum(direct, mean_value))


def sawtooth_integrals(n_steps: int, h: float, period: float) -> FloatArray:
    """``int (t - t_k(t)) dt`` over each step ``[j h, (j + 1) h]``, ``t_k(t)`` the last sample ``k period <= t``:
    how long the held command has been held, integrated (s^2), shape (n_steps,).

    With ``F(t) = floor(t / P) P^2 / 2 + (t mod P)^2 / 2`` the integral from 0, each step's is
    ``F(t_(j+1)) - F(t_j)`` (``h P / 2`` when ``P`` divides ``h``); widened for the rounding of the flight's own
    sample times: RotorPy adds ``dt`` to its clock every step, so a sample may be late by up to
    ``e = (t_end / P) eps t_end``, which adds at most ``P e`` per sample, ``h e`` per step (and 1e-6 of ``h P``).
    """
    t = np.arange(n_steps + 1, dtype=np.float64) * h
    k = np.floor(t / period)
    r = np.clip(t - k * period, 0.0, period)
    big = k * (0.5 * period * period) + 0.5 * r * r
    late = (t[-1] / period + 1.0) * float(np.finfo(np.float64).eps) * t[-1]
    return np.asarray(np.maximum(np.diff(big), 0.0) * (1.0 + 1e-9) + h * (1e-6 * period + late))
