"""Rigorous enclosures of a DMP's flat outputs (position to snap) over time intervals, from its closed form.

A primitive's derivatives satisfy, for ``k >= 0`` (:mod:`aeroprim.primitives._higher`; ``g`` enters at
``k = 0`` only, so the pair used here, ``k = 2``, has none)::

    perk2022:      tau^2 y^(k+2) = -alpha_z beta_z y^(k) - alpha_z tau y^(k+1) + alpha_z f^(k) + tau f^(k+1)
    ijspeert2013:  tau^2 y^(k+2) = -alpha_z beta_z y^(k) - alpha_z tau y^(k+1) + f^(k)

On an interval ``T = [t0, t0 + h]``, from the values ``c_m = y^(m)(t0)`` (``m = 0..4``, the exact rollout's
table, :func:`aeroprim.primitives.rollout_flat`):

1. the forcing term's derivatives ``f^(n)`` are enclosed over ``T`` by interval arithmetic on their closed
   form (phase and gate in closed form, Gaussian basis ``psi_i = exp(q_i)`` with ``psi^(n) / psi`` the
   complete Bell polynomials of ``q``'s derivatives, the normalization by the quotient rule), in the
   mean-value form ``f^(n)(t_mid) + f^(n+1)(T) (T - t_mid)`` intersected with the direct evaluation;
2. acceleration and jerk ``(Y2, Y3)`` get an a-priori (Picard) enclosure: a box ``X`` with
   ``c + [0, h] g(X, T) ⊆ X``, ``g = (y''', y'''')`` from the system above, is verified; then the solution
   stays in ``X`` on ``T`` (and in ``c + [0, h] g(X, T)``, iterated);
3. snap ``Y4`` follows from the system, and every hull is a Taylor form about ``t0``:
   ``y^(m)(t0 + s) in c_m + c_(m+1) s + Y_(m+2) s^2 / 2`` (``s in [0, h]``; jerk ``c_3 + Y4 s``).

All arithmetic is outward-rounded (:mod:`aeroprim.analysis._interval`), so each hull contains the
transformation system's solution through the tabulated state at ``t0``. The table itself is the exact
rollout (the linear system's exponential with the forcing integrated by Gauss-Legendre quadrature): its
values are what the reference hands the controller at the grid times, and they are taken as given.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import SolverError
from aeroprim.analysis._interval import Interval

__all__ = ["FlatEnclosure", "enclose_flat", "forcing_jets"]

FloatArray = NDArray[np.float64]
_EPS = float(np.finfo(np.float64).eps)
_PICARD_TRIES = 30


def _const(a: FloatArray | float) -> Interval:
    v = np.asarray(a, dtype=np.float64)
    return Interval(v, v)


def _isum(iv: Interval, axis: int = -1) -> Interval:
    """Sum over ``axis`` with the rounding bounded."""
    lo, hi = np.moveaxis(iv.lo, axis, -1), np.moveaxis(iv.hi, axis, -1)
    ones = np.ones((lo.shape[-1], 1))
    return Interval(lo, hi).matmul(ones)[..., 0]


def _phase_jets(t: Interval, tau: float, params: object, order: int) -> tuple[list[Interval], list[Interval]]:
    """Phase and gate and their time derivatives ``0..order`` over ``t`` (the recursions of
    :mod:`aeroprim.primitives._higher`), each (K,)."""
    a = float(params.phase_gain)  # type: ignore[attr-defined]
    inv = _const(tau).recip()
    s = t * inv
    if params.formulation == "ijspeert2013":  # type: ignore[attr-defined]
        x = (s * (-a)).exp()
        rate = inv * (-a)
        xs = [x]
        for _ in range(order):
            xs.append(xs[-1] * rate)
        return xs, xs
    lam = _const(a / 2.0)
    e = (s * (-(a / 2.0))).exp()
    x = 1.0 - (s * lam + 1.0) * e
    gate = s * lam.sqr() * e
    xs, vs = [x], [gate]
    vs.append(((1.0 - x) * (a / 4.0) - gate) * a * inv)
    xs.append(gate * inv)
    for k in range(1, order):
        xs.append(vs[k] * inv)
        vs.append((xs[k] * (-a / 4.0) - vs[k]) * a * inv)
    return xs, vs


def _normalized(q: Interval) -> Interval:
    """``psi_i / sum_j psi_j`` with ``psi = exp(q)`` (K, n_basis): each ratio is increasing in its own
    ``psi_i`` and decreasing in the others, so its range is taken at the ends (no dependency lost)."""
    shift = np.max(q.mid, axis=-1, keepdims=True)  # a point: the ratios do not depend on it
    psi = (q - _const(shift)).exp()
    n = psi.lo.shape[-1]
    gamma = 2.0 * n * _EPS / (1.0 - n * _EPS)
    top = np.nextafter(psi.hi.sum(axis=-1, keepdims=True) * (1.0 + gamma), np.inf)
    bottom = np.nextafter(psi.lo.sum(axis=-1, keepdims=True) * (1.0 - gamma), -np.inf)
    others_hi = np.nextafter(top - psi.hi, np.inf) * (1.0 + 2 * _EPS)
    others_lo = np.maximum(np.nextafter(bottom - psi.lo, -np.inf) * (1.0 - 2 * _EPS), 0.0)
    lo = Interval(psi.lo, psi.lo) / (Interval(psi.lo, psi.lo) + Interval(others_hi, others_hi))
    hi = Interval(psi.hi, psi.hi) / (Interval(psi.hi, psi.hi) + Interval(others_lo, others_lo))
    return Interval(np.maximum(lo.lo, 0.0), np.minimum(hi.hi, 1.0))


def _basis_jets(xs: list[Interval], params: object, order: int) -> list[Interval]:
    """Normalized basis and its time derivatives ``0..order`` over the phase jets, each (K, n_basis)."""
    from aeroprim.primitives import basis_centres

    c, h = basis_centres(params)  # type: ignore[arg-type]
    hh = _const(np.asarray(h)[None, :])
    col = [Interval(v.lo[:, None], v.hi[:, None]) for v in xs]
    d = [col[0] - _const(np.asarray(c)[None, :]), *col[1:]]  # derivatives of x - c_i
    q: list[Interval] = []
    for n in range(order + 1):
        acc = None
        for j in range(n + 1):
            term = (d[j].sqr() if 2 * j == n else d[j] * d[n - j]) * float(comb(n, j))
            acc = term if acc is None else acc + term
        assert acc is not None
        q.append(-(hh * acc))
    b = _normalized(q[0])
    r: list[Interval] = [_const(np.ones_like(b.lo))]
    for n in range(1, order + 1):  # psi^(n) / psi = sum_k C(n-1, k) q^(k+1) psi^(n-1-k) / psi
        acc = None
        for k in range(n):
            term = q[k + 1] * r[n - 1 - k] * float(comb(n - 1, k))
            acc = term if acc is None else acc + term
        assert acc is not None
        r.append(acc)
    m = [_isum(b * r[k])[:, None] for k in range(order + 1)]
    jets = [b]
    for n in range(1, order + 1):
        bn = b * r[n]
        for k in range(1, n + 1):
            bn = bn - m[k] * jets[n - k] * float(comb(n, k))
        jets.append(bn)
    return jets


def _centred_combination(b: Interval, sw: FloatArray, centre: FloatArray, *, first: bool) -> Interval:
    """``sum_i b_i w_i`` over the basis box ``b`` (K, n_basis), weights ``sw`` (n_dims, n_basis).

    The normalized basis sums to 1 and its derivatives to 0, so ``sum_i b_i w_i = c + sum_i b_i (w_i - c)``
    (the ``c`` only for the basis itself, ``first``) for any ``c``: about ``c`` (per interval and dimension,
    shape (K, n_dims)) the enclosure's width is ``sum_i rad(b_i) |w_i - c|``, not ``sum_i rad(b_i) |w_i|``.
    """
    dev = sw[None, :, :] - centre[:, :, None]  # (K, n_dims, n_basis), rounded: bounded below
    err = np.abs(dev) * (2.0 * _EPS) + 2.0 * float(np.finfo(np.float64).tiny)  # |fl(w - c) - (w - c)|
    n = b.lo.shape[-1]
    gamma = 2.0 * (n + 3) * _EPS / (1.0 - (n + 3) * _EPS)
    mid, rad = b.mid, b.rad
    value = np.einsum("kb,kdb->kd", mid, dev)
    spread = (np.einsum("kb,kdb->kd", rad, np.abs(dev) + err) * (1.0 + gamma)
              + gamma * np.einsum("kb,kdb->kd", np.abs(mid), np.abs(dev))
              + np.einsum("kb,kdb->kd", np.abs(mid), err) + n * float(np.finfo(np.float64).tiny))
    spread = np.nextafter(spread, np.inf)
    out = Interval(np.nextafter(value - spread, -np.inf), np.nextafter(value + spread, np.inf))
    return out + _const(centre) if first else out


def forcing_jets(dmp: object, t: Interval, order: int, *, goal: FloatArray | None = None,
                 start: FloatArray | None = None, duration: float | None = None) -> list[Interval]:
    """Enclosures of the forcing term's time derivatives ``f, f', ..., f^(order)`` over times ``t``.

    Parameters
    ----------
    dmp : DMP
    t : Interval
        Shape (K,): time intervals from the start, s.
    order : int
    goal, start : ndarray, shape (n_dims,), optional
        For the spatial scale.
    duration : float, optional

    Returns
    -------
    list of Interval
        ``order + 1`` of them, each (K, n_dims).
    """
    tau = float(dmp.duration if duration is None else duration)  # type: ignore[attr-defined]
    params = dmp.params  # type: ignore[attr-defined]
    xs, gates = _phase_jets(t, tau, params, order)
    bj = _basis_jets(xs, params, order)
    sw = np.asarray(dmp.weights * dmp.spatial_scale(start, goal)[:, None], dtype=np.float64)  # type: ignore[attr-defined]
    centre = np.einsum("kb,db->kd", bj[0].mid, sw)  # about f / gate at the intervals' middles
    combos = [_centred_combination(b, sw, centre, first=k == 0) for k, b in enumerate(bj)]  # (K, n_dims)
    out = []
    for n in range(order + 1):
        total = None
        for k in range(n + 1):
            g = gates[n - k]
            term = combos[k] * Interval(g.lo[:, None], g.hi[:, None]) * float(comb(n, k))
            total = term if total is None else total + term
        assert total is not None
        out.append(total)
    return out


@dataclass(frozen=True, eq=False)
class FlatEnclosure:
    """A primitive's derivatives over K intervals ``[t0, t0 + h]``.

    Attributes
    ----------
    t0 : ndarray, shape (K,)
        s.
    h : float
        s.
    start_values : list of 5 ndarrays, shape (K, n_dims)
        ``y^(m)(t0)``, ``m = 0..4`` (the table).
    over : list of 5 Interval, each (K, n_dims)
        A-priori enclosures of ``y^(m)`` over each interval (``m = 2, 3`` Picard-verified).
    """

    t0: FloatArray
    h: float
    start_values: list[FloatArray]
    over: list[Interval]

    def hull(self, m: int) -> Interval:
        """``y^(m)`` over each interval by its Taylor form about ``t0``, (K, n_dims), ``m`` in 0..4."""
        if m == 4:
            return self.over[4]
        s = Interval(np.zeros(1), np.full(1, self.h))
        c = [_const(v) for v in self.start_values]
        if m == 3:
            return (c[3] + self.over[4] * s).intersect(self.over[3])
        s2 = Interval(np.zeros(1), np.nextafter(np.full(1, 0.5 * self.h * self.h), np.inf))
        return (c[m] + c[m + 1] * s + self.over[m + 2] * s2).intersect(self.over[m])


def _snap(y2: Interval, y3: Interval, f2: Interval, f3: Interval | None, tau: float, params: object) -> Interval:
    az, bz, tt = _const(float(params.alpha_z)), _const(float(params.beta)), _const(tau)  # type: ignore[attr-defined]
    rhs = y2 * -(az * bz) - y3 * (az * tt)
    rhs = rhs + (f2 * az + f3 * tt if f3 is not None else f2)
    return rhs * tt.sqr().recip()


def enclose_flat(dmp: object, t0: FloatArray, h: float, start_values: list[FloatArray], *,
                 goal: FloatArray | None = None, start: FloatArray | None = None,
                 duration: float | None = None) -> FlatEnclosure:
    """Enclose a primitive's position to snap over the intervals ``[t0, t0 + h]``.

    Parameters
    ----------
    dmp : DMP
    t0 : ndarray, shape (K,)
        Interval starts, s.
    h : float
        Interval length, s.
    start_values : list of 5 ndarrays, shape (K, n_dims)
        ``y, y', y'', y''', y''''`` at ``t0`` (the exact rollout's table).
    goal, start, duration
        As the rollout was made.

    Returns
    -------
    FlatEnclosure

    Raises
    ------
    SolverError
        When the a-priori enclosure cannot be verified (an interval far too long for the primitive).
    """
    tau = float(dmp.duration if duration is None else duration)  # type: ignore[attr-defined]
    params = dmp.params  # type: ignore[attr-defined]
    perk = params.formulation == "perk2022"
    t0 = np.asarray(t0, dtype=np.float64)
    whole = Interval(t0, np.nextafter(t0 + h, np.inf))
    mid_t = 0.5 * (whole.lo + whole.hi)
    top = 4 if perk else 3
    kw: dict[str, Any] = {"goal": goal, "start": start, "duration": tau}
    direct = forcing_jets(dmp, whole, top, **kw)
    at_mid = forcing_jets(dmp, _const(mid_t), top - 1, **kw)
    off = Interval(whole.lo - mid_t, whole.hi - mid_t)
    off = Interval(np.nextafter(off.lo, -np.inf), np.nextafter(off.hi, np.inf))[:, None]
    f = [(at_mid[n] + direct[n + 1] * off).intersect(direct[n]) for n in range(top)]
    f2, f3 = f[2], (f[3] if perk else None)
    c = [np.asarray(v, dtype=np.float64) for v in start_values]
    c2, c3 = _const(c[2]), _const(c[3])
    span = Interval(np.zeros(1), np.full(1, float(h)))

    def step(y2: Interval, y3: Interval) -> tuple[Interval, Interval]:
        return c2 + y3 * span, c3 + _snap(y2, y3, f2, f3, tau, params) * span

    y2, y3 = step(c2, c3)
    ok = False
    for _ in range(_PICARD_TRIES):  # y2's image is y3's integral: it is inflated more (y3's map contracts)
        y2, y3 = _inflate(y2, 0.25), _inflate(y3, 0.1)
        n2, n3 = step(y2, y3)
        if bool(np.all(n2.subset(y2)) and np.all(n3.subset(y3))):
            ok = True
            break
        y2, y3 = n2.hull(c2), n3.hull(c3)
    if not ok:
        raise SolverError(f"flat enclosure: no a-priori enclosure verified on intervals of {h:g} s")
    y2, y3 = n2, n3  # the image of a valid enclosure is one (the solution is in it, so in its image)
    for _ in range(3):
        n2, n3 = step(y2, y3)
        y2, y3 = n2.intersect(y2), n3.intersect(y3)
    y4 = _snap(y2, y3, f2, f3, tau, params)
    y1 = _const(c[1]) + y2 * span
    y0 = _const(c[0]) + y1 * span
    return FlatEnclosure(t0=t0, h=float(h), start_values=c, over=[y0, y1, y2, y3, y4])


def _inflate(iv: Interval, rel: float) -> Interval:
    """Epsilon-inflation: widened by ``rel`` of its radius and a tiny absolute amount."""
    pad = rel * iv.rad + 1e-12 * (1.0 + np.abs(iv.mid))
    return Interval(iv.lo - pad, iv.hi + pad)
