"""Empirical checks of a tube and of a certificate: Monte-Carlo soundness, tightness, pairwise convergence.

:func:`validate_tube` simulates many trajectories from the tube's initial box (its corners included) with
random disturbances within the bound, counts those that leave the tube and compares the tube's width
with the width of the sampled hull (``tightness = tube width / hull width >= 1``; close to 1 is tight).
:func:`pairwise_convergence` measures ``||Theta (x_a(t) - x_b(t))||`` for pairs of trajectories, which a
certificate with rate ``lambda`` bounds by ``e^(-lambda t)`` times its initial value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.integrate
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_choice, check_int, check_rng
from aeroprim._errors import DivergenceError, ShapeError, ValidationError
from aeroprim.analysis._contraction_certificate import ContractionCertificate
from aeroprim.analysis._integrate import VectorField, simulate_batch
from aeroprim.analysis._rates import box_corners
from aeroprim.analysis._tube import ReachableTube

__all__ = ["PairConvergence", "TubeValidation", "pairwise_convergence", "validate_tube"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class TubeValidation:
    """Monte-Carlo soundness and tightness of a tube.

    Attributes
    ----------
    n_trajectories : int
    n_outside : int
        Trajectories that left the tube at some grid time.
    max_excess : float
        Largest ``|x - center| / radius`` over samples, components and times (<= 1: inside).
    sampled_low, sampled_high : ndarray, shape (N, n)
        Hull of the sampled trajectories.
    tightness : ndarray, shape (N, n)
        Tube width / sampled hull width (inf where the hull has zero width).
    """

    n_trajectories: int
    n_outside: int
    max_excess: float
    sampled_low: FloatArray
    sampled_high: FloatArray
    tightness: FloatArray

    @property
    def sound(self) -> bool:
        """True when no sampled trajectory left the tube."""
        return self.n_outside == 0

    @property
    def median_tightness(self) -> float:
        """Median of the finite tightness ratios (after the initial time)."""
        vals = self.tightness[1:][np.isfinite(self.tightness[1:])]
        return float(np.median(vals)) if vals.size else float("nan")

    @property
    def final_tightness(self) -> FloatArray:
        """Tightness at the final time, shape (n,)."""
        return self.tightness[-1]


def _rk38(f: VectorField, t: FloatArray, x0: FloatArray, substeps: int) -> FloatArray:
    """Kutta's 3/8-rule (fourth order, other stages than RK4), fixed steps, vectorized; returns (B, N, n)."""
    out = np.empty((*x0.shape[:-1], t.size, x0.shape[-1]))
    x = x0.copy()
    out[..., 0, :] = x
    for k in range(t.size - 1):
        grid = np.linspace(t[k], t[k + 1], substeps + 1)
        for j in range(substeps):
            s0, s1 = float(grid[j]), float(grid[j + 1])
            h = s1 - s0
            k1 = np.asarray(f(x, s0))
            k2 = np.asarray(f(x + h * k1 / 3.0, s0 + h / 3.0))
            k3 = np.asarray(f(x + h * (k2 - k1 / 3.0), s0 + 2.0 * h / 3.0))
            k4 = np.asarray(f(x + h * (k1 - k2 + k3), s1))
            x = x + (h / 8.0) * (k1 + 3.0 * k2 + 3.0 * k3 + k4)
        if not np.all(np.isfinite(x)):
            raise DivergenceError("validate_tube: state left the finite numbers", time=float(t[k + 1]))
        out[..., k + 1, :] = x
    return out


def _dop853(f: VectorField, t: FloatArray, x0: FloatArray) -> FloatArray:
    """Integrate a batch (B, n) with SciPy's DOP853 as one system; returns (B, N, n)."""
    shape = x0.shape

    def rhs(s: float, y: FloatArray) -> FloatArray:
        return np.asarray(f(y.reshape(shape), float(s)), dtype=np.float64).ravel()

    sol = scipy.integrate.solve_ivp(rhs, (float(t[0]), float(t[-1])), x0.ravel(), method="DOP853", t_eval=t,
                                    rtol=1e-10, atol=1e-12)
    if not sol.success:
        raise DivergenceError(f"validate_tube: DOP853 failed: {sol.message}", time=float(sol.t[-1]))
    return np.moveaxis(sol.y.reshape(*shape, t.size), -1, -2)


def validate_tube(
    tube: ReachableTube,
    f: VectorField,
    *,
    n_trajectories: int = 2000,
    disturbance: str = "piecewise",
    substeps: int = 4,
    rtol: float = 1e-6,
    rng: np.random.Generator | int | None = None,
    integrator: str = "rk4",
    chunk: int = 100_000,
) -> TubeValidation:
    """Simulate trajectories from the tube's initial box (vectorized) and measure soundness and tightness.

    Parameters
    ----------
    tube : ReachableTube
    f : callable
        The same vector field the tube was built for.
    n_trajectories : int
        Random initial states (the 2^n corners, n <= 10, are added).
    disturbance : {"piecewise", "constant", "extreme"}
        How ``w`` is drawn within the tube's bound: uniform per interval, uniform constant per trajectory,
        or a random corner of the bound box per interval.
    substeps : int
    rtol : float
        Relative slack on the radius for the integration error of the samples (RK4 on the same grid).
    rng : Generator, int or None
    integrator : {"rk4", "rk38", "dop853"}
        ``"rk4"``: the fixed-step RK4 on the tube's grid with ``substeps`` (as the tubes integrate their
        reference); independent of the tube's own integrator (no disturbance): ``"rk38"``, Kutta's 3/8 rule
        with ``4 * substeps`` steps per interval (vectorized, for 10^6 samples), or ``"dop853"``, SciPy's
        adaptive DOP853 (``rtol=1e-10``, ``atol=1e-12``; slow for large batches).
    chunk : int
        Trajectories integrated at once (memory bound for large Monte-Carlo runs).

    Returns
    -------
    TubeValidation
    """
    n_trajectories = check_int(n_trajectories, "n_trajectories", minimum=1)
    disturbance = check_choice(disturbance, "disturbance", ("piecewise", "constant", "extreme"))
    gen = check_rng(rng)
    lo, hi = tube.x0_low, tube.x0_high
    n = lo.size
    x0 = lo + (hi - lo) * gen.random((n_trajectories, n))
    if n <= 10:
        x0 = np.concatenate([box_corners(lo, hi), x0], axis=0)
    n_int = tube.t.size - 1
    w: FloatArray | None = None
    if np.any(tube.disturbance > 0):
        wb = tube.disturbance
        if disturbance == "constant":
            w = wb * (2.0 * gen.random((x0.shape[0], n)) - 1.0)
        elif disturbance == "piecewise":
            w = wb * (2.0 * gen.random((x0.shape[0], n_int, n)) - 1.0)
        else:
            w = wb * np.where(gen.random((x0.shape[0], n_int, n)) < 0.5, -1.0, 1.0)
    integrator = check_choice(integrator, "integrator", ("rk4", "rk38", "dop853"))
    if integrator != "rk4" and w is not None:
        raise ValidationError(f"integrator: {integrator!r} has no disturbance input; use 'rk4' for a tube with w")
    chunk = check_int(chunk, "chunk", minimum=1)
    parts = []
    for start in range(0, x0.shape[0], chunk):
        block = x0[start : start + chunk]
        if integrator == "rk4":
            w_block = None if w is None else w[start : start + chunk]
            parts.append(simulate_batch(f, tube.t, block, w=w_block, substeps=substeps))
        elif integrator == "rk38":
            parts.append(_rk38(f, tube.t, block, 4 * substeps))
        else:
            parts.append(_dop853(f, tube.t, block))
    xs = np.concatenate(parts, axis=0)
    dev = np.abs(xs - tube.center)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(tube.radius > 0, dev / tube.radius, np.where(dev > 1e-12, np.inf, 0.0))
    inside = tube.contains(xs, rtol=rtol, atol=1e-12)
    s_lo, s_hi = xs.min(axis=0), xs.max(axis=0)
    hull = s_hi - s_lo
    with np.errstate(divide="ignore", invalid="ignore"):
        tight = np.where(hull > 1e-12 * (1.0 + np.abs(s_hi)), tube.width / hull, np.inf)
    return TubeValidation(
        n_trajectories=int(x0.shape[0]),
        n_outside=int(np.sum(~inside)),
        max_excess=float(np.max(ratio)),
        sampled_low=s_lo,
        sampled_high=s_hi,
        tightness=tight,
    )


@dataclass(frozen=True, eq=False)
class PairConvergence:
    """Distances between pairs of trajectories in a certificate's metric.

    Attributes
    ----------
    t : ndarray, shape (N,)
    distance : ndarray, shape (P, N)
        ``||Theta (x_a - x_b)||`` in the certificate's norm.
    bound : ndarray, shape (P, N)
        ``e^(-rate (t - t0)) distance[:, 0]``.
    worst_ratio : float
        ``max distance / bound`` (<= 1 means the certified rate holds on these pairs).
    observed_rate : ndarray, shape (P,)
        ``-log(distance[-1] / distance[0]) / (t[-1] - t[0])`` per pair.
    """

    t: FloatArray
    distance: FloatArray
    bound: FloatArray
    worst_ratio: float
    observed_rate: FloatArray


def pairwise_convergence(
    f: VectorField,
    certificate: ContractionCertificate,
    t: ArrayLike,
    x0_a: ArrayLike,
    x0_b: ArrayLike,
    *,
    substeps: int = 8,
) -> PairConvergence:
    """Simulate pairs of trajectories and compare their distance with the certified decay.

    Parameters
    ----------
    f : callable
    certificate : ContractionCertificate
    t : array_like, shape (N,)
    x0_a, x0_b : array_like, shape (P, n)
    substeps : int

    Returns
    -------
    PairConvergence
    """
    a = check_array(x0_a, "x0_a", ndim=2)
    b = check_array(x0_b, "x0_b", shape=a.shape)
    if a.shape[1] != certificate.n_states:
        raise ShapeError(f"x0_a: expected {certificate.n_states} states, got shape {a.shape}")
    tt = check_array(t, "t", ndim=1)
    xs = simulate_batch(f, tt, np.concatenate([a, b]), substeps=substeps)
    diff = (xs[: a.shape[0]] - xs[a.shape[0] :]) @ certificate.transform.T
    order = {"2": 2.0, "1": 1.0, "inf": np.inf}[certificate.norm]
    dist = np.linalg.norm(diff, ord=order, axis=-1)
    bound = dist[:, :1] * np.exp(-certificate.rate * (tt - tt[0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(bound > 0, dist / bound, 1.0)
        observed = -np.log(dist[:, -1] / dist[:, 0]) / (tt[-1] - tt[0])
    return PairConvergence(t=tt, distance=dist, bound=bound, worst_ratio=float(np.max(ratio)), observed_rate=observed)
