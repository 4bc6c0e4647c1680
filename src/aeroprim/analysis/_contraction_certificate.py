"""The :class:`ContractionCertificate` result: what is certified, in which metric, where, how, with what margin.

It is what the maneuver library stores with a primitive, so it converts to and from a JSON-safe dict
(lists, floats, strings, booleans, None) with :meth:`ContractionCertificate.to_dict` and
:meth:`ContractionCertificate.from_dict`; nothing is pickled.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_array, check_choice
from aeroprim._errors import DataError, ShapeError, ValidationError

__all__ = ["CERTIFICATE_SCHEMA", "REGION_KINDS", "SUBJECTS", "ContractionCertificate"]

FloatArray = NDArray[np.float64]

#: Version of the dict layout written by :meth:`ContractionCertificate.to_dict`.
CERTIFICATE_SCHEMA = 1
#: Where a certificate holds: at one point (a linearization), along a sampled trajectory, over a box, everywhere.
REGION_KINDS = ("point", "trajectory", "box", "tube", "global")
#: What a certificate is about: a given system, a DMP's transformation system alone (not what flies), or the
#: closed loop vehicle + controller tracking a primitive's rollout (what flies).
SUBJECTS = ("system", "transformation_system", "closed_loop")


def _subject_of(method: str) -> str:
    """The subject of a certificate stored before subjects were recorded (schema 1 without the field)."""
    return "transformation_system" if method.startswith("dmp-") else "system"


def _float_or_none(value: float | None) -> float | None:
    if value is None:
        return None
    f = float(value)
    return f if math.isfinite(f) else None


@dataclass(frozen=True, eq=False)
class ContractionCertificate:
    """A contraction certificate (or the documented absence of one).

    Attributes
    ----------
    contracting : bool
        True when ``rate > 0``: virtual displacements shrink like ``||dx(t)||_M <= e^(-rate t) ||dx(0)||_M``.
    rate : float
        Certified rate ``lambda`` (1/s): ``mu(Theta J Theta^-1) <= -lambda`` on the region. May be <= 0.
    metric : ndarray, shape (n, n)
        Constant metric ``M = Theta^T Theta``.
    transform : ndarray, shape (n, n)
        ``Theta``.
    norm : str
        ``"1"``, ``"2"`` or ``"inf"``: the vector norm of ``||Theta dx||``.
    method : str
        How it was obtained, e.g. ``"identity"``, ``"sdp"``, ``"jordan"``, ``"dmp-analytic"``, ``"combination"``.
    region : str
        One of :data:`REGION_KINDS`.
    region_low, region_high : ndarray, shape (n,), optional
        Box bounds for ``region == "box"`` (also the hull of a trajectory for ``"trajectory"``; for ``"tube"``
        the box of deviations from the nominal trajectory).
    t_span : tuple of float, optional
        Time interval covered (trajectory certificates).
    sampled_rate : float
        ``-max mu`` over the samples alone (no bound on what lies between samples).
    interpolation_bound : float
        What was subtracted from ``sampled_rate`` for the points between samples (``rate =
        sampled_rate - interpolation_bound``); 0 for exact methods.
    rigorous : bool
        True only when the bound between samples is sound (interval enclosure, a given Lipschitz constant, an
        analytic result) *and* the numbers survived :func:`~aeroprim.analysis.verify_metric`: ``cond(M) <= 1e8``,
        the rate re-verified from ``M`` alone to 1e-6 (relative) and larger than the rounding margin.
    required_rate : float
        The rate that was asked for; ``margin = rate - required_rate``.
    condition_number : float
        ``cond(M)``: Euclidean distances are guaranteed to shrink like ``sqrt(cond M) exp(-rate t)``
        (:attr:`overshoot`, the amplification the certificate allows before the decay).
    n_samples : int
        Number of Jacobians evaluated.
    state_names : tuple of str
    system : str
        What was certified (a name, for people).
    notes : str
    verified_rate : float
        The sampled rate re-computed from ``M`` alone (generalized symmetric eigenproblem); NaN if not checked.
    rounding_margin : float
        Bound on the rounding error of the rate (1/s).
    subject : str
        One of :data:`SUBJECTS`.
    """

    contracting: bool
    rate: float
    metric: FloatArray
    transform: FloatArray
    norm: str = "2"
    method: str = "identity"
    region: str = "global"
    region_low: FloatArray | None = None
    region_high: FloatArray | None = None
    t_span: tuple[float, float] | None = None
    sampled_rate: float = math.nan
    interpolation_bound: float = 0.0
    rigorous: bool = True
    required_rate: float = 0.0
    condition_number: float = 1.0
    n_samples: int = 1
    state_names: tuple[str, ...] = field(default_factory=tuple)
    system: str = ""
    notes: str = ""
    verified_rate: float = math.nan
    rounding_margin: float = 0.0
    subject: str = "system"

    def __post_init__(self) -> None:
        metric = check_array(self.metric, "metric", ndim=2)
        transform = check_array(self.transform, "transform", ndim=2)
        n = metric.shape[0]
        if metric.shape != (n, n) or transform.shape != (n, n):
            raise ShapeError(
                f"metric, transform: expected equal square shapes, got {metric.shape} and {transform.shape}"
            )
        object.__setattr__(self, "metric", metric)
        object.__setattr__(self, "transform", transform)
        check_choice(self.norm, "norm", ("1", "2", "inf"))
        check_choice(self.region, "region", REGION_KINDS)
        check_choice(self.subject, "subject", SUBJECTS)
        for name in ("region_low", "region_high"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, check_array(value, name, shape=(n,)))
        if math.isnan(float(self.rate)):
            raise ValidationError("rate: expected a number, got NaN")
        if bool(self.contracting) != (float(self.rate) > 0.0):
            raise ValidationError(
                f"contracting: expected {float(self.rate) > 0.0} for rate {self.rate}, got {self.contracting}"
            )
        if self.state_names and len(self.state_names) != n:
            raise ShapeError(f"state_names: expected {n} names, got {len(self.state_names)}")
        object.__setattr__(self, "state_names", tuple(self.state_names))
        if self.t_span is not None:
            object.__setattr__(self, "t_span", (float(self.t_span[0]), float(self.t_span[1])))

    @property
    def n_states(self) -> int:
        """Dimension ``n``."""
        return int(self.metric.shape[0])

    @property
    def margin(self) -> float:
        """``rate - required_rate`` (negative: the requirement is not met)."""
        return float(self.rate - self.required_rate)

    @property
    def overshoot(self) -> float:
        """``sqrt(cond(M))``: Euclidean distances shrink like ``overshoot * exp(-rate t)``."""
        return float(np.sqrt(self.condition_number))

    def summary(self) -> dict[str, Any]:
        """Scalar fields for a table or a one-line JSON report."""
        return {
            "contracting": self.contracting,
            "rate": self.rate,
            "method": self.method,
            "norm": self.norm,
            "region": self.region,
            "rigorous": self.rigorous,
            "margin": self.margin,
            "sampled_rate": _float_or_none(self.sampled_rate),
            "interpolation_bound": self.interpolation_bound,
            "condition_number": self.condition_number,
            "overshoot": self.overshoot,
            "verified_rate": _float_or_none(self.verified_rate),
            "n_samples": self.n_samples,
            "subject": self.subject,
            "system": self.system,
        }

    def to_dict(self) -> dict[str, Any]:
        """A JSON-safe dict (lists, floats, strings, bools, None); inverse of :meth:`from_dict`."""

        def arr(a: FloatArray | None) -> list[Any] | None:
            return None if a is None else np.asarray(a, dtype=np.float64).tolist()

        return {
            "schema": CERTIFICATE_SCHEMA,
            "contracting": bool(self.contracting),
            "rate": float(self.rate),
            "metric": arr(self.metric),
            "transform": arr(self.transform),
            "norm": self.norm,
            "method": self.method,
            "region": self.region,
            "region_low": arr(self.region_low),
            "region_high": arr(self.region_high),
            "t_span": None if self.t_span is None else [float(v) for v in self.t_span],
            "sampled_rate": _float_or_none(self.sampled_rate),
            "interpolation_bound": float(self.interpolation_bound),
            "rigorous": bool(self.rigorous),
            "required_rate": float(self.required_rate),
            "condition_number": _float_or_none(self.condition_number),
            "n_samples": int(self.n_samples),
            "state_names": list(self.state_names),
            "system": self.system,
            "notes": self.notes,
            "verified_rate": _float_or_none(self.verified_rate),
            "rounding_margin": _float_or_none(self.rounding_margin),
            "subject": self.subject,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ContractionCertificate:
        """Rebuild a certificate from :meth:`to_dict` output.

        Raises
        ------
        DataError
            If the dict is not a certificate or of a newer schema.
        """
        if not isinstance(data, Mapping):
            raise DataError(f"certificate: expected a mapping, got {type(data).__name__}")
        schema = data.get("schema")
        if schema != CERTIFICATE_SCHEMA:
            raise DataError(f"certificate: expected schema {CERTIFICATE_SCHEMA}, got {schema!r}")
        missing = [k for k in ("contracting", "rate", "metric", "transform") if k not in data]
        if missing:
            raise DataError(f"certificate: missing field(s) {', '.join(missing)}")

        def num(key: str, default: float) -> float:
            value = data.get(key, default)
            return math.nan if value is None else float(value)

        def opt_arr(key: str) -> FloatArray | None:
            value = data.get(key)
            return None if value is None else np.asarray(value, dtype=np.float64)

        t_span = data.get("t_span")
        try:
            return cls(
                contracting=bool(data["contracting"]),
                rate=float(data["rate"]),
                metric=np.asarray(data["metric"], dtype=np.float64),
                transform=np.asarray(data["transform"], dtype=np.float64),
                norm=str(data.get("norm", "2")),
                method=str(data.get("method", "")),
                region=str(data.get("region", "global")),
                region_low=opt_arr("region_low"),
                region_high=opt_arr("region_high"),
                t_span=None if t_span is None else (float(t_span[0]), float(t_span[1])),
                sampled_rate=num("sampled_rate", math.nan),
                interpolation_bound=num("interpolation_bound", 0.0),
                rigorous=bool(data.get("rigorous", True)),
                required_rate=num("required_rate", 0.0),
                condition_number=num("condition_number", math.inf),
                n_samples=int(data.get("n_samples", 1)),
                state_names=tuple(str(s) for s in data.get("state_names", ())),
                system=str(data.get("system", "")),
                notes=str(data.get("notes", "")),
                verified_rate=num("verified_rate", math.nan),
                rounding_margin=num("rounding_margin", 0.0),
                subject=str(data.get("subject") or _subject_of(str(data.get("method", "")))),
            )
        except (TypeError, ValueError) as exc:
            if isinstance(exc, DataError):
                raise
            raise DataError(f"certificate: malformed field ({exc})") from None
