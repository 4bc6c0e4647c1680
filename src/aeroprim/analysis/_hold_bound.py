"""RotorPy's sample-and-hold of the rotor speed command, bounded as a disturbance of the certified loop.

RotorPy (``rotorpy.simulate``) evaluates SE3Control every ``dt_c`` (``aeroprim.sim.fly``: 0.01 s) and holds the
rotor speed command ``c_k = C(x(t_k), t_k)`` while its ``Multirotor`` integrates, so a flight solves the certified
loop with a disturbance on the rotor rows only::

    W' = (C(x(t), t) - W) / tau + delta,   delta = (C(x(t_k), t_k) - C(x(t), t)) / tau,   t in [t_k, t_k + dt_c)

and ``|delta_i| <= dt_c sup |dC_i/dt| / tau``. ``C`` does not depend on the rotor speeds, so along any flight in
the tube ``dC/dt = grad C . (e_p', e_v', s', w') + dC/da_ref . jerk + dC/dyaw . yaw' + dC/dyaw' . yaw''``, each
factor enclosed over the interval's tube (the gradient by :class:`~aeroprim.analysis._interval.Dual` numbers on
the loop's own formulas, seeded in the states and the reference; the rates from the field's enclosure and the
primitive's closed form). The certificate integrates ``|delta|_M`` at its rate on top of the interpolant's
defect: a flight is covered when the sum stays below the tube's radius.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis._interval import Dual, Interval
from aeroprim.analysis._nominal_enclosure import _Components
from aeroprim.analysis._quadrotor_bound import IntervalBoxes
from aeroprim.analysis._quadrotor_enclosure import SE3Gains, _terms

__all__ = ["command_rates"]

FloatArray = NDArray[np.float64]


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
    """
    rm = gains.rotors
    assert rm is not None
    x = boxes.widened(half)  # (K, n)
    n = x.lo.shape[-1]
    extra = [boxes.yaw, boxes.yaw_dot, boxes.a_ref[:, 0], boxes.a_ref[:, 1], boxes.a_ref[:, 2]]
    seeds = Interval(np.concatenate([x.lo, *[e.lo[:, None] for e in extra]], axis=-1),
                     np.concatenate([x.hi, *[e.hi[:, None] for e in extra]], axis=-1))
    d = Dual.seed(seeds)
    rows, thrusts = _terms(gains, d[:n], _Components(d[n + 2:n + 5]), boxes.v_ref, d[n], d[n + 1])
    cmd = [(f * (1.0 / rm.k_eta)).sqrt() for f in thrusts]
    # the variables' rates along a solution: e_p' = v - v_ref, e_v' = v' - a_ref, s', w', W' (C does not depend
    # on the rotor-speed states W / unit: its gradient there is 0), yaw' = yaw_dot, yaw'', a_ref' = jerk
    rates = [rows[j].val - boxes.v_ref[:, j] for j in range(3)]
    rates += [rows[3 + j].val - boxes.a_ref[:, j] for j in range(3)]
    rates += [rows[j].val for j in range(6, n)]
    rates += [boxes.yaw_dot, yaw_ddot, jerk[:, 0], jerk[:, 1], jerk[:, 2]]
    out = np.empty((x.lo.shape[0], rm.n))
    for i, c in enumerate(cmd):
        total = None
        for j, rate in enumerate(rates):
            term = c.grad[..., j] * rate
            total = term if total is None else total + term
        assert total is not None
        out[:, i] = np.maximum(np.abs(total.lo), np.abs(total.hi))
    return out
