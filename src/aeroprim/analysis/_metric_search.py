"""A constant contraction metric by semidefinite programming (cvxpy + Clarabel) and bisection on the rate.

For sampled Jacobians ``A_k`` find a symmetric ``M`` with ``I <= M <= kappa I`` and

    A_k^T M + M A_k <= -2 lambda M      for every k,

maximizing ``lambda`` by bisection (for fixed ``lambda`` the constraints are LMIs in ``M``; ``lambda`` enters
as a cvxpy parameter so the problem is canonicalized once). The normalization fixes the scale of ``M``
and bounds its condition number by ``kappa``. The reported rate is not the bisection value but the rate
*achieved* by the returned metric, ``-max_k mu_2(Theta A_k Theta^-1)`` with ``M = Theta^T Theta``,
recomputed in floating point, so a solver tolerance can never inflate it.

An upper bound for any constant metric is ``-max_k max Re eig(A_k)``: a metric with rate ``lambda`` makes
every ``A_k + lambda I`` Hurwitz. Bisection runs between the identity metric's rate and that bound.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_int, check_positive, check_range
from aeroprim._cvx import solve_clarabel
from aeroprim._errors import NotCertifiedError, ShapeError, SolverError
from aeroprim.analysis._measures import matrix_measure, metric_transform

__all__ = ["MetricSearchResult", "find_metric", "spectral_rate_bound"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

_FEASIBLE = {"optimal", "optimal_inaccurate"}
_INFEASIBLE = {"infeasible", "infeasible_inaccurate"}


@dataclass(frozen=True, eq=False)
class MetricSearchResult:
    """Outcome of :func:`find_metric`.

    Attributes
    ----------
    metric : ndarray, shape (n, n)
        The best metric found (the identity if nothing better was feasible).
    transform : ndarray, shape (n, n)
        ``Theta`` with ``Theta^T Theta = metric`` (upper Cholesky factor).
    rate : float
        Achieved rate ``-max_k mu_2(Theta A_k Theta^-1)`` (> 0 means contracting on the samples).
    identity_rate : float
        ``-max_k mu_2(A_k)``, the rate under the identity metric.
    upper_bound : float
        ``-max_k max Re eig(A_k)``: no constant metric does better.
    condition_number : float
        ``cond(metric)``, at most ``kappa``.
    kappa : float
    n_solves : int
        Number of SDPs solved.
    bisection_gap : float
        Width of the final bisection interval on ``lambda``.
    """

    metric: FloatArray
    transform: FloatArray
    rate: float
    identity_rate: float
    upper_bound: float
    condition_number: float
    kappa: float
    n_solves: int
    bisection_gap: float

    @property
    def contracting(self) -> bool:
        """True when the achieved rate is positive."""
        return self.rate > 0.0


def spectral_rate_bound(a: ArrayLike) -> float:
    """``-max_k max Re eig(A_k)`` for matrices of shape (..., n, n): the best rate any constant metric gives."""
    arr = check_array(a, "a", ndim=None)
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2]:
        raise ShapeError(f"a: expected square matrices (..., n, n), got {arr.shape}")
    return float(-np.max(np.linalg.eigvals(arr).real))


def _dedupe(a: FloatArray, tol: float) -> FloatArray:
    flat = a.reshape(a.shape[0], -1)
    scale = max(1.0, float(np.max(np.abs(flat))))
    keys = np.round(flat / (tol * scale)).astype(np.int64)
    _, idx = np.unique(keys, axis=0, return_index=True)
    return a[np.sort(idx)]


def _achieved(a: FloatArray, metric: FloatArray) -> float:
    return float(-np.max(matrix_measure(a, 2, metric)))


def _initial_subset(samples: FloatArray, k: int) -> NDArray[np.int64]:
    """Evenly spaced samples plus those with the largest identity measure, at most ``k`` in all."""
    n = len(samples)
    if n <= k:
        return np.arange(n)
    spread = np.linspace(0, n - 1, k // 2).round().astype(np.int64)
    worst = np.argsort(np.asarray(matrix_measure(samples, 2)))[::-1][: k - spread.size]
    return np.union1d(spread, worst).astype(np.int64)


def _bisect(
    active: FloatArray,
    samples: FloatArray,
    lo: float,
    hi: float,
    kappa: float,
    tol: float,
    max_iter: int,
    upper: float,
    failed_is_infeasible: bool = False,
) -> tuple[FloatArray, float, int, float]:
    """Bisection on lambda with the LMIs of ``active``.

    Returns
    -------
    metric : ndarray, shape (n, n)
        The best metric found (the identity if none beats it).
    rate : float
        Its rate on ``samples``.
    solves : int
        SDP solves spent.
    upper : float
        Final upper end of the bracket: an upper bound of the optimum on ``active`` and on any superset.
    """
    import cvxpy as cp  # here, not at module level: importing it costs ~0.3 s, and most commands never solve an SDP

    n = active.shape[-1]
    eye = np.eye(n)
    scale = max(1.0, float(np.max(np.abs(active))))  # lambda of order one for the solver
    mat = cp.Variable((n, n), symmetric=True)
    lam = cp.Parameter()
    cons = [mat >> eye, mat << kappa * eye]
    cons += [(a / scale).T @ mat + mat @ (a / scale) + 2 * lam * mat << 0 for a in active]
    problem = cp.Problem(cp.Minimize(0), cons)
    best_metric, best_rate = eye, _achieved(samples, eye)
    solves = 0
    width = tol * max(1.0, abs(upper))
    while solves < max_iter and hi - lo > width:
        mid = 0.5 * (lo + hi)
        lam.value = mid / scale
        try:
            solve_clarabel(problem)
        except cp.error.SolverError as exc:
            if not failed_is_infeasible:
                raise SolverError(f"find_metric: Clarabel failed at lambda = {mid:.6g}: {exc}", "error") from None
            logger.info("find_metric: Clarabel failed at lambda = %.6g (%s): taken as infeasible", mid, exc)
            solves += 1
            hi = mid
            continue
        solves += 1
        status = str(problem.status)
        if status in _FEASIBLE and mat.value is not None:
            cand = 0.5 * (mat.value + mat.value.T)
            try:
                sub = _achieved(active, cand)
                rate = _achieved(samples, cand)
            except ValueError:
                sub = rate = -np.inf
            if rate > best_rate:
                best_metric, best_rate = cand, rate
            if sub >= mid - width:
                lo = mid
            else:  # the solver claimed feasibility that the metric does not deliver
                hi = mid
        elif status in _INFEASIBLE:
            hi = mid
        else:
            raise SolverError(f"find_metric: unexpected SDP outcome at lambda = {mid:.6g}", status)
    return best_metric, best_rate, solves, hi


def find_metric(
    jacobians: ArrayLike,
    *,
    kappa: float = 1.0e3,
    tol: float = 1.0e-3,
    max_iter: int = 40,
    max_constraints: int = 24,
    max_rounds: int = 20,
    require: bool = False,
    failed_is_infeasible: bool = False,
) -> MetricSearchResult:
    """Search a constant metric that maximizes the contraction rate over sampled Jacobians.

    Parameters
    ----------
    jacobians : array_like, shape (n, n) or (K, n, n)
        Jacobians ``A_k`` (e.g. at every point of a trajectory or a grid over a region).
    kappa : float
        Bound on the condition number: ``I <= M <= kappa I``.
    tol : float
        Stop bisecting when the interval on ``lambda`` is shorter than ``tol * max(1, |bound|)``.
    max_iter : int
        Maximum number of SDP solves per bisection.
    max_constraints : int
        Samples in the first SDP (evenly spaced and the worst under the identity); each further round adds
        up to as many of the samples the current metric violates most (constraint generation). The rate is
        always evaluated on all samples.
    max_rounds : int
        Rounds of constraint generation.
    require : bool
        Raise :class:`NotCertifiedError` when no metric gives a positive rate.
    failed_is_infeasible : bool
        Take a Clarabel failure at some ``lambda`` as infeasible there (bisect lower) instead of raising; the
        rate is still the one the returned metric achieves, so this only costs rate, never soundness.

    Returns
    -------
    MetricSearchResult

    Raises
    ------
    SolverError
        When Clarabel returns a status other than (in)feasible; ``status`` carries it.
    NotCertifiedError
        With ``require=True`` when the best rate is not positive.
    """
    arr = check_array(jacobians, "jacobians", ndim=(2, 3))
    if arr.ndim == 2:
        arr = arr[None]
    if arr.shape[-1] != arr.shape[-2]:
        raise ShapeError(f"jacobians: expected square matrices (K, n, n), got {arr.shape}")
    kappa = check_range(kappa, "kappa", 1.0, None)
    tol = check_positive(tol, "tol")
    max_iter = check_int(max_iter, "max_iter", minimum=1)
    max_constraints = check_int(max_constraints, "max_constraints", minimum=1)
    max_rounds = check_int(max_rounds, "max_rounds", minimum=1)
    n = arr.shape[-1]
    eye = np.eye(n)
    samples = _dedupe(arr, 1e-10)
    upper = spectral_rate_bound(samples)
    identity_rate = _achieved(samples, eye)
    best_metric, best_rate = eye, identity_rate
    lo, hi = identity_rate, upper
    last_gap = hi - lo
    n_solves = 0
    if upper <= identity_rate + tol * max(1.0, abs(upper)) or kappa == 1.0:
        logger.debug("identity metric already within tolerance of the spectral bound %.6g", upper)
    else:
        # Constraint generation: bisect on a subset of the samples, then add the samples the metric violates
        # most and repeat; the rate is always evaluated on all samples, so the subset only affects speed.
        active = _initial_subset(samples, max_constraints)
        for _round in range(max_rounds):
            metric_r, rate_r, solves, hi_r = _bisect(samples[active], samples, lo, hi, kappa, tol, max_iter, upper,
                                                     failed_is_infeasible)
            n_solves += solves
            if rate_r > best_rate:
                best_metric, best_rate = metric_r, rate_r
            sub_rate = _achieved(samples[active], metric_r)
            last_gap = hi_r - max(lo, rate_r)
            if sub_rate - rate_r <= tol * max(1.0, abs(upper)) or active.size == len(samples):
                break
            per = np.asarray(matrix_measure(samples, 2, metric_r))
            worst = [int(i) for i in np.argsort(per)[::-1] if i not in set(active.tolist())][:max_constraints]
            active = np.union1d(active, worst)
            hi = min(upper, hi_r + tol * max(1.0, abs(upper)))
    theta = metric_transform(best_metric)
    cond = float(np.linalg.cond(best_metric))
    logger.info(
        "metric search: rate %.6g (identity %.6g, bound %.6g, cond %.3g, %d SDPs)",
        best_rate,
        identity_rate,
        upper,
        cond,
        n_solves,
    )
    if require and best_rate <= 0.0:
        raise NotCertifiedError(
            f"jacobians: no constant metric with condition number <= {kappa:g} contracts all {len(samples)} "
            f"samples (best rate {best_rate:.6g}; spectral bound {upper:.6g})"
        )
    return MetricSearchResult(
        metric=best_metric,
        transform=theta,
        rate=best_rate,
        identity_rate=identity_rate,
        upper_bound=upper,
        condition_number=cond,
        kappa=kappa,
        n_solves=n_solves,
        bisection_gap=float(last_gap),
    )
