"""Wind for RotorPy flights: constant, or Dryden turbulence from a seeded generator.

RotorPy's own ``DrydenGust`` needs PyTorch (its ``dryden_utils`` imports it) and draws from NumPy's global
random state, so aeroprim generates the gusts itself: the MIL-F-8785C low-altitude Dryden forms
(longitudinal ``H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + L_u s / V)``, lateral and vertical
``H(s) = sigma sqrt(L / (pi V)) (1 + sqrt(3) L s / V) / (1 + L s / V)^2``; ``L_w = h``,
``L_u = L_v = h / (0.177 + 0.000823 h)^1.2`` with ``h`` in feet, as RotorPy's model), discretized by
Tustin's method on the simulator's step and driven by white noise from ``rng``, so that the same seed gives
the same gusts. ``V`` is the mean wind speed (at least 1 m/s, as RotorPy takes it). The gusts are generated
for the whole flight up front; ``update(t, position)`` looks them up (frozen in time, uniform in space).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_array, check_positive, check_rng
from aeroprim._errors import ValidationError

__all__ = ["DrydenWind", "WindSpec", "parse_wind"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class WindSpec:
    """A wind model for a flight.

    Attributes
    ----------
    kind : {"none", "constant", "dryden"}
    mean : tuple of 3 floats
        World ENU, m/s.
    sigma : tuple of 3 floats
        Dryden: turbulence intensities per axis, m/s.
    altitude : float
        Dryden: the altitude that sets the length scales, m.
    """

    kind: str = "none"
    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sigma: tuple[float, float, float] = (0.0, 0.0, 0.0)
    altitude: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in ("none", "constant", "dryden"):
            raise ValidationError(f"kind: expected none, constant or dryden, got {self.kind!r}")
        check_array(self.mean, "mean", shape=(3,))
        sig = check_array(self.sigma, "sigma", shape=(3,))
        if np.any(sig < 0):
            raise ValidationError(f"sigma: expected intensities >= 0, got {sig.tolist()}")
        check_positive(self.altitude, "altitude")

    def describe(self) -> str:
        """E.g. ``dryden mean (1, 0, 0) m/s, sigma (0.5, 0.5, 0.2) m/s``."""
        def vec(v: tuple[float, ...]) -> str:
            return "(" + ", ".join(f"{x:g}" for x in v) + ") m/s"
        if self.kind == "none":
            return "no wind"
        if self.kind == "constant":
            return f"constant {vec(self.mean)}"
        return f"dryden mean {vec(self.mean)}, sigma {vec(self.sigma)}, altitude {self.altitude:g} m"

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {"kind": self.kind, "mean": list(self.mean), "sigma": list(self.sigma), "altitude": self.altitude}


def parse_wind(text: str | None) -> WindSpec:
    """``none``, ``constant:VX,VY,VZ`` or ``dryden:VX,VY,VZ,SX,SY,SZ[,ALTITUDE]`` (m/s, m) -> :class:`WindSpec`."""
    if text is None or text.strip() in ("", "none"):
        return WindSpec()
    kind, _, rest = text.partition(":")
    try:
        nums = [float(v) for v in rest.split(",")] if rest else []
    except ValueError:
        raise ValidationError(f"wind: expected numbers after {kind}:, got {rest!r}") from None
    if kind == "constant" and len(nums) == 3:
        return WindSpec("constant", (nums[0], nums[1], nums[2]))
    if kind == "dryden" and len(nums) in (6, 7):
        return WindSpec("dryden", (nums[0], nums[1], nums[2]), (nums[3], nums[4], nums[5]),
                        nums[6] if len(nums) == 7 else 2.0)
    raise ValidationError(
        f"wind: expected none, constant:VX,VY,VZ or dryden:VX,VY,VZ,SX,SY,SZ[,ALTITUDE], got {text!r}")


def _tustin(num: list[float], den: list[float], dt: float) -> tuple[FloatArray, FloatArray]:
    return _tustin_cached(tuple(num), tuple(den), float(dt))


@functools.lru_cache(maxsize=64)
def _tustin_cached(num: tuple[float, ...], den: tuple[float, ...], dt: float) -> tuple[FloatArray, FloatArray]:
    """The filter's coefficients, kept: a Monte-Carlo batch draws many gusts of one spectrum (each 10-50 ms)."""
    from scipy.signal import cont2discrete

    b, a, _ = cont2discrete((list(num), list(den)), dt, method="bilinear")
    b, a = np.asarray(b, dtype=np.float64).ravel(), np.asarray(a, dtype=np.float64).ravel()
    b.flags.writeable = False
    a.flags.writeable = False
    return b, a


class DrydenWind:
    """Dryden turbulence on a mean wind, as a RotorPy wind profile (``update(t, position) -> (3,)``).

    Parameters
    ----------
    spec : WindSpec
        Of kind ``"dryden"``.
    dt : float
        The simulator's step, s.
    t_final : float
        Length of the flight, s (the gusts are generated for it; later times hold the last value).
    rng : numpy.random.Generator, int or None
    """

    def __init__(self, spec: WindSpec, dt: float, t_final: float,
                 rng: np.random.Generator | int | None = None) -> None:
        if spec.kind != "dryden":
            raise ValidationError(f"spec: expected a dryden wind, got {spec.kind!r}")
        self.dt = check_positive(dt, "dt")
        gen = check_rng(rng)
        n = math.ceil(check_positive(t_final, "t_final") / self.dt) + 2
        h_ft = 3.281 * spec.altitude
        lw = spec.altitude
        lu = h_ft / (0.177 + 0.000823 * h_ft) ** 1.2 / 3.281
        v = max(float(np.linalg.norm(spec.mean)), 1.0)
        from scipy.signal import lfilter

        gusts = np.zeros((n, 3))
        for axis, (length, sigma) in enumerate(zip((lu, lu, lw), spec.sigma, strict=True)):
            if sigma == 0.0:
                continue
            tl = length / v
            if axis == 0:
                num, den = [sigma * math.sqrt(2 * tl / math.pi)], [tl, 1.0]
            else:
                k = sigma * math.sqrt(tl / math.pi)
                num, den = [k * math.sqrt(3) * tl, k], [tl * tl, 2 * tl, 1.0]
            b, a = _tustin(num, den, self.dt)
            # The forms' spectra integrate to sigma^2 over omega in [0, inf) for white noise of one-sided PSD 1
            # (rad/s), i.e. samples of variance pi / dt; a run-in of 20 time constants is discarded.
            warm = math.ceil(20 * tl / self.dt)
            noise = gen.standard_normal(n + warm) * math.sqrt(math.pi / self.dt)
            gusts[:, axis] = lfilter(b, a, noise)[warm:]
        self.mean = np.asarray(spec.mean, dtype=np.float64)
        self.gusts = gusts
        """Turbulence per step, shape (n, 3), m/s (without the mean)."""

    def update(self, t: float, position: Any = None) -> FloatArray:
        """Wind velocity at time ``t`` (s), world ENU, m/s, shape (3,)."""
        i = min(max(round(float(t) / self.dt), 0), self.gusts.shape[0] - 1)
        return np.asarray(self.mean + self.gusts[i])
