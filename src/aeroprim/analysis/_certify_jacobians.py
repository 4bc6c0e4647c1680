"""Certificates for linear systems, for Jacobians along a trajectory and over a box.

``metric`` chooses the metric: ``"identity"``; ``"search"`` (a constant metric by SDP over the sampled
Jacobians, :func:`~aeroprim.analysis.find_metric`, norm 2 only); ``"jordan"`` (linear systems only,
:func:`~aeroprim.analysis.jordan_metric`); ``"auto"`` (the identity if it certifies ``required_rate``, else a
search); or an explicit SPD matrix ``M``. A system that is not certified gives a certificate with
``contracting=False`` and the reason in ``notes``, or :class:`NotCertifiedError` with ``require=True``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from functools import partial

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_scalar
from aeroprim._errors import NotCertifiedError, ShapeError, ValidationError
from aeroprim.analysis._contraction_certificate import ContractionCertificate
from aeroprim.analysis._jordan import jordan_metric
from aeroprim.analysis._measures import NormName, matrix_measure, metric_transform, normalize_norm
from aeroprim.analysis._metric_search import find_metric
from aeroprim.analysis._rates import (
    JacobianBoundsFn,
    JacobianFn,
    evaluate_jacobian,
    measure_along,
    measure_over_box,
)
from aeroprim.analysis._verify import verify_metric

__all__ = ["MetricChoice", "certify_box", "certify_linear", "certify_trajectory", "finalize"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
MetricChoice = str | ArrayLike

_CHOICES = ("auto", "identity", "search", "jordan")


def _named(metric: MetricChoice) -> str | None:
    if isinstance(metric, str):
        if metric not in _CHOICES:
            raise ValidationError(f"metric: expected one of {', '.join(_CHOICES)} or an SPD matrix, got {metric!r}")
        return metric
    return None


def finalize(cert: ContractionCertificate, *, require: bool) -> ContractionCertificate:
    """Return ``cert``; raise :class:`NotCertifiedError` if ``require`` and it does not meet its requirement."""
    rate, required = cert.rate, cert.required_rate
    if require and (rate <= 0.0 or rate < required):
        raise NotCertifiedError(
            f"{cert.system or 'system'}: not certified: rate {rate:.6g} (need > 0 and >= {required:g}) "
            f"with method {cert.method!r}; {cert.notes}".rstrip("; ")
        )
    return cert


def _issue(
    chosen: tuple[FloatArray, FloatArray, str, str],
    *,
    jacobians: FloatArray,
    rate: float,
    sampled_rate: float,
    rigorous: bool,
    region: str,
    n_samples: int,
    norm: str,
    required: float,
    require: bool,
    state_names: Sequence[str],
    system: str,
    region_low: FloatArray | None = None,
    region_high: FloatArray | None = None,
    t_span: tuple[float, float] | None = None,
    subject: str = "system",
) -> ContractionCertificate:
    """The certificate of ``rate`` measured in the metric ``chosen`` = (M, Theta, method, notes), finalized.

    What every ``certify_*`` derives the same way is derived here: ``contracting`` (rate > 0), the
    interpolation bound (``sampled_rate - rate``), ``cond(M)`` and the verification of ``sampled_rate`` at
    ``jacobians`` (K, n, n) from ``M`` alone (:func:`~aeroprim.analysis.verify_metric`): a certificate that
    fails it is not rigorous, and the reason is in ``notes``.
    """
    m, theta, method, notes = chosen
    check = verify_metric(jacobians, m, sampled_rate)
    if not check.passed:
        notes = (notes + "; " if notes else "") + f"not rigorous: {check.reason}"
        logger.info("%s: certificate not rigorous: %s", system, check.reason)
    return finalize(
        ContractionCertificate(
            contracting=rate > 0.0,
            rate=rate,
            metric=m,
            transform=theta,
            norm=norm,
            method=method,
            region=region,
            region_low=region_low,
            region_high=region_high,
            t_span=t_span,
            sampled_rate=sampled_rate,
            interpolation_bound=sampled_rate - rate,
            rigorous=bool(rigorous and check.passed),
            required_rate=required,
            condition_number=check.condition_number,
            n_samples=n_samples,
            state_names=tuple(state_names),
            system=system,
            notes=notes,
            verified_rate=check.rate,
            rounding_margin=check.rounding_margin,
            subject=subject,
        ),
        require=require,
    )


def _metric_for_samples(
    jacs: FloatArray, metric: MetricChoice, norm: str, required: float, kappa: float
) -> tuple[FloatArray, FloatArray, str, str]:
    """Return (M, Theta, method, notes) for Jacobian samples (K, n, n)."""
    n = jacs.shape[-1]
    name = _named(metric)
    if name is None:
        m = check_array(metric, "metric", shape=(n, n))
        return m, metric_transform(m), "given-metric", ""
    if name == "jordan":
        raise ValidationError("metric: 'jordan' applies to a single linearization; use certify_linear")
    if name == "identity" or (name == "auto" and float(-np.max(matrix_measure(jacs, norm))) > max(required, 0.0)):
        return np.eye(n), np.eye(n), "identity", ""
    if norm != "2":
        raise ValidationError(f"metric: a metric search needs norm 2, got norm {norm}")
    found = find_metric(jacs, kappa=kappa)
    notes = (
        f"SDP metric: identity rate {found.identity_rate:.6g}, spectral bound {found.upper_bound:.6g}, "
        f"kappa {found.kappa:g}, {found.n_solves} SDPs"
    )
    return found.metric, found.transform, "sdp", notes


def certify_linear(
    a: ArrayLike,
    *,
    metric: MetricChoice = "auto",
    norm: NormName = 2,
    kappa: float = 1.0e6,
    jordan_scale: float | None = None,
    required_rate: float = 0.0,
    require: bool = False,
    state_names: Sequence[str] = (),
    system: str = "linear system",
) -> ContractionCertificate:
    """Certificate of the linear system ``x' = A x`` (exact: one Jacobian, valid globally).

    Parameters
    ----------
    a : array_like, shape (n, n)
    metric : {"auto", "identity", "search", "jordan"} or array_like (n, n)
        ``"auto"``: identity if it certifies, else the Jordan metric.
    norm : {1, 2, inf}
    kappa : float
        Condition-number bound for ``"search"``.
    jordan_scale : float, optional
        Scaling ``s`` of the Jordan metric (chosen automatically when omitted).
    required_rate : float
    require : bool
    state_names : sequence of str
    system : str

    Returns
    -------
    ContractionCertificate
    """
    arr = check_array(a, "a", ndim=2)
    if arr.shape[0] != arr.shape[1]:
        raise ShapeError(f"a: expected a square matrix, got {arr.shape}")
    norm_key = normalize_norm(norm)
    required = check_scalar(required_rate, "required_rate")
    n = arr.shape[0]
    name = _named(metric)
    notes = ""
    limit = float(-np.max(np.linalg.eigvals(arr).real))
    if name == "auto":
        name = "identity" if float(matrix_measure(arr, norm_key)) < -max(required, 0.0) else "jordan"
    if name == "jordan":
        if limit <= 0:
            m, theta, method = np.eye(n), np.eye(n), "jordan"
            notes = f"not Hurwitz: max Re eig = {-limit:.6g} (no metric can certify)"
        else:
            jm = jordan_metric(arr, scale=jordan_scale)
            m, theta, method = jm.metric, jm.transform, "jordan"
            notes = f"Jordan/Schur metric with scale {jm.scale:g}; limit rate {jm.limit_rate:.6g} as scale -> inf"
    else:
        m, theta, method, notes = _metric_for_samples(
            arr[None], metric if name is None else name, norm_key, required, kappa
        )
    rate = float(-matrix_measure(arr, norm_key, transform=theta))
    return _issue(
        (m, theta, method, notes),
        jacobians=arr[None],
        rate=rate,
        sampled_rate=rate,
        rigorous=True,
        region="global",
        n_samples=1,
        norm=norm_key,
        required=required,
        require=require,
        state_names=state_names,
        system=system,
    )


def certify_trajectory(
    jac: JacobianFn,
    t: ArrayLike,
    x: ArrayLike,
    *,
    metric: MetricChoice = "auto",
    norm: NormName = 2,
    kappa: float = 1.0e3,
    lipschitz: float | None = None,
    safety: float = 2.0,
    required_rate: float = 0.0,
    require: bool = False,
    state_names: Sequence[str] = (),
    system: str = "system",
    subject: str = "system",
) -> ContractionCertificate:
    """Certificate along a sampled trajectory: ``mu(Theta J(x(t), t) Theta^-1) <= -rate`` for t in the span.

    The metric (``"search"``/``"auto"``) is found from the Jacobians at the samples; the rate includes the
    bound between samples (:func:`~aeroprim.analysis.measure_along`). This certifies the linearization along
    the trajectory (local contraction); use :func:`certify_box` or a reachable tube for a neighbourhood.

    Parameters
    ----------
    jac : callable
        ``jac(x, t)``: (N, n), (N,) -> (N, n, n).
    t : array_like, shape (N,)
    x : array_like, shape (N, n)
    metric, norm, kappa, required_rate, require, state_names, system
        See :func:`certify_linear`.
    lipschitz, safety
        See :func:`~aeroprim.analysis.measure_along`.
    subject : str
        What is certified (:data:`~aeroprim.analysis.SUBJECTS`), e.g. ``"closed_loop"``.

    Returns
    -------
    ContractionCertificate
    """
    xx = check_array(x, "x", ndim=2)
    tt = check_array(t, "t", ndim=1)
    if xx.shape[0] != tt.size:
        raise ShapeError(f"x: expected {tt.size} rows (one per time in t), got shape {xx.shape}")
    norm_key = normalize_norm(norm)
    required = check_scalar(required_rate, "required_rate")
    jacs = evaluate_jacobian(jac, xx, tt)
    m, theta, method, notes = _metric_for_samples(jacs, metric, norm_key, required, kappa)
    prof = measure_along(
        lambda _x, _t: jacs, tt, xx, norm=norm_key, transform=theta, lipschitz=lipschitz, safety=safety
    )
    if not prof.rigorous:
        notes = (notes + "; " if notes else "") + "bound between samples from an estimated Lipschitz constant"
    return _issue(
        (m, theta, method, notes),
        jacobians=jacs,
        rate=prof.rate,
        sampled_rate=prof.sampled_rate,
        rigorous=prof.rigorous,
        region="trajectory",
        region_low=xx.min(axis=0),
        region_high=xx.max(axis=0),
        t_span=(float(tt[0]), float(tt[-1])),
        n_samples=int(tt.size),
        norm=norm_key,
        required=required,
        require=require,
        state_names=state_names,
        system=system,
        subject=subject,
    )


def certify_box(
    jac: JacobianFn,
    low: ArrayLike,
    high: ArrayLike,
    *,
    t: float = 0.0,
    n_per_dim: int = 9,
    metric: MetricChoice = "auto",
    norm: NormName = 2,
    kappa: float = 1.0e3,
    jac_bounds: JacobianBoundsFn | None = None,
    lipschitz: float | None = None,
    safety: float = 2.0,
    required_rate: float = 0.0,
    require: bool = False,
    state_names: Sequence[str] = (),
    system: str = "system",
) -> ContractionCertificate:
    """Certificate over the box ``[low, high]`` (at time ``t``) from a grid of cells.

    The metric is searched on the Jacobians at the cell centres; the rate bounds every cell
    (:func:`~aeroprim.analysis.measure_over_box`): sound with ``jac_bounds`` (interval enclosure) or
    ``lipschitz``, else resting on an estimated Lipschitz constant (``rigorous=False``).

    Parameters
    ----------
    jac : callable
        ``jac(x, t)``: (C, n), float -> (C, n, n).
    low, high : array_like, shape (n,)
        Corners of the box.
    t : float
        Time at which the Jacobian is evaluated.
    n_per_dim : int
        Cells per dimension (``n_per_dim ** n`` in all).
    jac_bounds, lipschitz, safety
        See :func:`~aeroprim.analysis.measure_over_box`; ``lipschitz`` only with the identity metric (it is
        metric dependent).
    metric, norm, kappa, required_rate, require, state_names, system
        See :func:`certify_linear`.

    Returns
    -------
    ContractionCertificate
        ``region_low``, ``region_high`` shape (n,); ``n_samples`` is the number of cells.
    """
    norm_key = normalize_norm(norm)
    required = check_scalar(required_rate, "required_rate")
    measure = partial(
        measure_over_box,
        jac,
        low,
        high,
        t=t,
        n_per_dim=n_per_dim,
        norm=norm_key,
        jac_bounds=jac_bounds,
        lipschitz=lipschitz,
        safety=safety,
    )
    probe = measure()
    m, theta, method, notes = _metric_for_samples(probe.jacobians, metric, norm_key, required, kappa)
    if lipschitz is not None and method not in ("identity",):
        raise ValidationError(
            "lipschitz: a Lipschitz constant is metric dependent; give it with metric='identity' or use jac_bounds"
        )
    box = measure(transform=theta)
    notes = (notes + "; " if notes else "") + f"bound between samples: {box.method}"
    return _issue(
        (m, theta, method, notes),
        jacobians=box.jacobians,
        rate=box.rate,
        sampled_rate=box.sampled_rate,
        rigorous=box.rigorous,
        region="box",
        region_low=np.asarray(low, dtype=float),
        region_high=np.asarray(high, dtype=float),
        n_samples=int(box.centers.shape[0]),
        norm=norm_key,
        required=required,
        require=require,
        state_names=state_names,
        system=system,
    )
