"""The DMP's own contraction certificate and the combination rule of Appendix B.4.

For a fixed phase the transformation system of one dimension, state ``(y, z)``, is linear with

    A = B / tau,   B = [[0, 1], [-k, -d]],   k = alpha_z beta_z,  d = alpha_z

in both formulations (the forcing term depends on the phase only). With ``beta_z = alpha_z / 4`` it is
critically damped: a double eigenvalue ``-alpha_z / (2 tau)`` with one Jordan block. The identity metric fails
(``mu_2(A) > 0``: the symmetric part is indefinite) although every solution converges.

The metric comes from the known Jordan structure, in closed form, never from a numerical Schur or Jordan
decomposition (LAPACK turns the defective double eigenvalue into a spurious 2x2 "complex" block at rounding
level, whose balancing then scales by ~1e9). ``v1 = (1, -d/2)`` is an eigenvector of ``B + (d/2) I`` when
critically damped, ``v2 = (0, 1)`` completes the chain, and with ``V = [v1, c v2]``, ``Theta = V^-1``:

    Theta B Theta^-1 = [[-d/2, c], [D/c, -d/2]],   D = d^2/4 - k,
    mu_2 = -d/2 + |c + D/c| / 2.

Because ``A = B / tau``, the metric does not depend on tau and the rate is ``-mu_2 / tau``. Critically damped
(``D = 0``) and with ``c = d / s`` (the scale ``s``): rate ``(alpha_z / (2 tau)) (1 - 1/s)``, tending to
``alpha_z / (2 tau)`` (12.5 for ``alpha_z = 25``, ``tau = 1``) as ``s -> inf`` while ``cond(M)`` grows like
``s^2``. Over- or under-damped, ``c = sqrt(|D|)`` attains the limit ``-max Re eig`` exactly. Every
certificate is re-verified from ``M`` alone (:func:`~aeroprim.analysis.verify_metric`) and is rigorous only if
``cond(M) <= 1e8``. The phase enters as a decaying input (a hierarchy), so the canonical system's own rate
(``alpha_x / tau``, or ``alpha_x / (2 tau)`` for the paper's second-order phase) is reported with it.

Combination (B.4): the measure is sub-additive and positively homogeneous, so for weights ``alpha_i > 0`` that
sum to 1 (constant or time-varying) ``mu_M(sum alpha_i J_i) <= max_i mu_M(J_i)``: primitives certified in a
common metric ``M`` give a combination certified in ``M`` with the minimum of their rates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from aeroprim._checks import check_int, check_positive, check_probability_simplex, check_range
from aeroprim._errors import IncompatibleError, ValidationError
from aeroprim.analysis._certify_jacobians import certify_linear, finalize
from aeroprim.analysis._contraction_certificate import ContractionCertificate
from aeroprim.analysis._measures import matrix_measure
from aeroprim.primitives import DMP, DMPParams, system_matrix

__all__ = ["certify_dmp", "combine_certificates", "dmp_chain_transform", "dmp_jacobian", "dmp_phase_rate"]

FloatArray = NDArray[np.float64]


def dmp_jacobian(alpha_z: float = 25.0, beta_z: float | None = None, tau: float = 1.0) -> FloatArray:
    """Jacobian of one dimension's transformation system in ``(y, z)``, shape (2, 2).

    ``beta_z=None`` gives ``alpha_z / 4`` (critical damping).

    Parameters
    ----------
    alpha_z : float
    beta_z : float, optional
        Defaults to ``alpha_z / 4`` (critical damping).
    tau : float
        Duration, s.
    """
    params = DMPParams(alpha_z=check_positive(alpha_z, "alpha_z"),
                       beta_z=None if beta_z is None else check_positive(beta_z, "beta_z"))
    return system_matrix(check_positive(tau, "tau"), params)


def dmp_phase_rate(alpha_x: float, tau: float = 1.0, formulation: str = "ijspeert2013") -> float:
    """Contraction rate of the canonical system: ``alpha_x / tau`` (first order) or ``alpha_x / (2 tau)`` (the
    paper's critically damped second-order phase, the limit of its Jordan metric).

    Parameters
    ----------
    alpha_x : float
        Canonical-system gain.
    tau : float
        Duration, s.
    formulation : {"ijspeert2013", "perk2022"}
    """
    ax = check_positive(alpha_x, "alpha_x")
    t = check_positive(tau, "tau")
    return ax / t if formulation == "ijspeert2013" else ax / (2.0 * t)


def dmp_chain_transform(
    alpha_z: float = 25.0,
    beta_z: float | None = None,
    *,
    scale: float | None = None,
    target_fraction: float = 0.99,
) -> tuple[FloatArray, float, float]:
    """The closed-form Jordan-chain transform of the transformation system (independent of tau).

    Parameters
    ----------
    alpha_z : float
    beta_z : float, optional
        Defaults to ``alpha_z / 4`` (critical damping).
    scale : float, optional
        ``s >= 1``: chain length ``c = alpha_z / s``. If omitted, ``c = max(sqrt(|D|), (1 - f) alpha_z)`` with
        ``f = target_fraction``: the smallest distortion that reaches the fraction ``f`` of the limit rate.
    target_fraction : float
        In (0, 1); only used when ``scale`` is omitted.

    Returns
    -------
    theta : ndarray, shape (2, 2)
        ``Theta = V^-1``; the metric is ``Theta^T Theta``.
    scale : float
        ``alpha_z / c``.
    limit_rate : float
        ``-max Re eig(B)`` (rate at tau = 1 that no constant metric exceeds).
    """
    d = check_positive(alpha_z, "alpha_z")
    k = d * d / 4.0 if beta_z is None else d * check_positive(beta_z, "beta_z")
    disc = d * d / 4.0 - k
    limit = d / 2.0 - (np.sqrt(disc) if disc > 0 else 0.0)
    if scale is not None:
        c = d / check_range(scale, "scale", 1.0, None)
    else:
        frac = check_range(target_fraction, "target_fraction", 0.0, 1.0)
        c = max(float(np.sqrt(abs(disc))), (1.0 - frac) * d)
    theta = np.array([[1.0, 0.0], [d / (2.0 * c), 1.0 / c]])
    return theta, d / c, float(limit)


def _resolve(
    dmp: DMP | DMPParams | None, alpha_z: float | None, beta_z: float | None, tau: float | None,
    n_dims: int | None,
) -> tuple[DMPParams, float, int, tuple[str, ...]]:
    """Gains, duration, dimensions and state names from ``dmp`` and the keywords (which override)."""
    if dmp is not None and not isinstance(dmp, (DMP, DMPParams)):
        raise ValidationError(f"dmp: expected a DMP, DMPParams or None, got {type(dmp).__name__}")
    params = dmp.params if isinstance(dmp, DMP) else (dmp if dmp is not None else DMPParams())
    if alpha_z is not None:
        params = replace(params, alpha_z=check_positive(alpha_z, "alpha_z"))
    if beta_z is not None:
        params = replace(params, beta_z=check_positive(beta_z, "beta_z"))
    tt = check_positive(tau, "tau") if tau is not None else (dmp.duration if isinstance(dmp, DMP) else 1.0)
    nd = check_int(n_dims if n_dims is not None else (dmp.n_dims if isinstance(dmp, DMP) else 1), "n_dims",
                   minimum=1)
    names = dmp.state_names if isinstance(dmp, DMP) and len(dmp.state_names) == nd else ()
    return params, float(tt), nd, names or tuple(f"y{i}" for i in range(nd))


def certify_dmp(
    dmp: DMP | DMPParams | None = None,
    *,
    alpha_z: float | None = None,
    beta_z: float | None = None,
    tau: float | None = None,
    n_dims: int | None = None,
    metric: str = "jordan",
    scale: float | None = None,
    target_fraction: float = 0.99,
    require: bool = False,
) -> ContractionCertificate:
    """Certificate of a DMP's transformation system, all dimensions stacked as ``(y_1, z_1, y_2, z_2, ...)``.

    Parameters
    ----------
    dmp : DMP or DMPParams, optional
        Gains (``params.alpha_z``, ``params.beta``), ``duration`` (tau), ``n_dims`` and state names are read
        from a DMP; DMPParams give the gains only. The keyword arguments override.
    alpha_z, beta_z, tau : float, optional
        Defaults 25, ``alpha_z / 4``, 1 when neither ``dmp`` nor the keyword gives them.
    n_dims : int, optional
    metric : {"jordan", "identity", "search"}
    scale : float, optional
        Jordan scaling ``s``; chosen so that the rate reaches ``target_fraction`` of the limit when omitted.
    target_fraction : float
    require : bool
        Raise :class:`NotCertifiedError` if not contracting (e.g. with ``metric="identity"``).

    Returns
    -------
    ContractionCertificate
        ``region="global"``, ``method="dmp-<metric>"``, metric block-diagonal over dimensions.
    """
    params, tt, nd, names = _resolve(dmp, alpha_z, beta_z, tau, n_dims)
    az, bz = params.alpha_z, params.beta
    if metric not in ("jordan", "identity", "search"):
        raise ValidationError(f"metric: expected 'jordan', 'identity' or 'search', got {metric!r}")
    a = system_matrix(tt, params)  # the primitive's own matrix, the one its rollouts use
    if metric == "jordan":
        block_theta, used, limit = dmp_chain_transform(az, bz, scale=scale, target_fraction=target_fraction)
        one = certify_linear(a, metric=block_theta.T @ block_theta, system="dmp")
        block_m = one.metric
        notes = (
            f"closed-form Jordan-chain metric, scale {used:.6g}; limit rate {limit / float(tt):.6g} as scale -> inf"
        )
        if "not rigorous" in one.notes:
            notes += "; " + one.notes[one.notes.index("not rigorous") :]
    else:
        one = certify_linear(a, metric=metric, kappa=1e6, system="dmp")
        block_theta, block_m = one.transform, one.metric
        notes = one.notes
    if metric == "identity" and not one.contracting:
        notes = f"identity metric fails: mu_2(A) = {float(matrix_measure(a, 2)):.6g} > 0"
    state_names = tuple(s for nm in names for s in (nm, f"{nm}_z"))
    if dmp is not None:  # the canonical system is the given primitive's (keywords change the transformation only)
        gain, form = (dmp.params if isinstance(dmp, DMP) else dmp).phase_gain, params.formulation
        notes += f"; phase (canonical) system rate {dmp_phase_rate(gain, tt, form):.6g} (hierarchy)"
    theta = scipy.linalg.block_diag(*([block_theta] * nd))
    m = scipy.linalg.block_diag(*([block_m] * nd))
    cert = ContractionCertificate(
        contracting=one.rate > 0.0,
        rate=one.rate,
        metric=m,
        transform=theta,
        norm="2",
        method=f"dmp-{metric}",
        region="global",
        sampled_rate=one.rate,
        rigorous=one.rigorous,
        condition_number=one.condition_number,
        verified_rate=one.verified_rate,
        rounding_margin=one.rounding_margin,
        subject="transformation_system",
        n_samples=1,
        state_names=state_names,
        system=f"DMP transformation system only, not the vehicle (alpha_z={float(az):g}, "
        f"beta_z={float(a[1, 0] * -tt / az):g}, tau={float(tt):g})",
        notes=notes,
    )
    return finalize(cert, require=require)


def combine_certificates(
    certificates: Sequence[ContractionCertificate],
    alpha: Sequence[float] | None = None,
    *,
    rtol: float = 1e-8,
) -> ContractionCertificate:
    """Certificate of a parallel combination (Appendix B.4): common metric, the minimum rate.

    Parameters
    ----------
    certificates : sequence of ContractionCertificate
        All in the same metric and norm (within ``rtol``), all contracting.
    alpha : sequence of float, optional
        Combination weights (> 0, sum 1); checked when given. The rule also holds for time-varying weights.
    rtol : float
        Relative tolerance when comparing the metrics.

    Returns
    -------
    ContractionCertificate
        ``method="combination"``; the region is the intersection of boxes (``"global"`` if all are global).

    Raises
    ------
    IncompatibleError
        If metrics, norms or dimensions differ, or a primitive is not contracting.
    """
    certs = list(certificates)
    if not certs:
        raise ValidationError("certificates: expected at least one certificate, got none")
    if alpha is not None:
        weights = check_probability_simplex(alpha, "alpha")
        if weights.size != len(certs):
            raise IncompatibleError(f"alpha: expected {len(certs)} weights (one per certificate), got {weights.size}")
    first = certs[0]
    for i, c in enumerate(certs[1:], start=1):
        if c.metric.shape != first.metric.shape:
            raise IncompatibleError(f"certificates[{i}]: {c.n_states} states, certificates[0]: {first.n_states}")
        if c.norm != first.norm:
            raise IncompatibleError(f"certificates[{i}]: norm {c.norm}, certificates[0]: norm {first.norm}")
        scale = float(np.max(np.abs(first.metric)))
        if not np.allclose(c.metric, first.metric, rtol=rtol, atol=rtol * scale):
            diff = float(np.max(np.abs(c.metric - first.metric)))
            raise IncompatibleError(
                f"certificates[{i}]: expected the same metric as certificates[0] (B.4 needs a common metric), "
                f"got max |M_i - M_0| = {diff:.3g}"
            )
    bad = [i for i, c in enumerate(certs) if not c.contracting]
    if bad:
        raise IncompatibleError(f"certificates: expected contracting primitives, got rate <= 0 at index {bad}")
    idx = int(np.argmin([c.rate for c in certs]))
    lows = [c.region_low for c in certs if c.region_low is not None]
    highs = [c.region_high for c in certs if c.region_high is not None]
    boxes = bool(lows) and len(lows) == len(highs)
    low = np.max(np.stack(lows), axis=0) if boxes else None
    high = np.min(np.stack(highs), axis=0) if boxes else None
    if low is not None and high is not None and np.any(high < low):
        raise IncompatibleError("certificates: the certified regions do not intersect")
    region = "global" if all(c.region == "global" for c in certs) else ("box" if boxes else certs[idx].region)
    return ContractionCertificate(
        contracting=True,
        rate=certs[idx].rate,
        metric=first.metric,
        transform=first.transform,
        norm=first.norm,
        method="combination",
        region=region,
        region_low=low,
        region_high=high,
        sampled_rate=min(c.sampled_rate for c in certs),
        interpolation_bound=certs[idx].interpolation_bound,
        rigorous=all(c.rigorous for c in certs),
        required_rate=max(c.required_rate for c in certs),
        condition_number=first.condition_number,
        n_samples=sum(c.n_samples for c in certs),
        state_names=first.state_names,
        system=f"parallel combination of {len(certs)} primitives",
        subject=first.subject if all(c.subject == first.subject for c in certs) else "system",
        verified_rate=min(c.verified_rate for c in certs),
        rounding_margin=max(c.rounding_margin for c in certs),
        notes=f"B.4: mu_M(sum alpha_i J_i) <= max_i mu_M(J_i); minimum rate from certificates[{idx}]",
    )
