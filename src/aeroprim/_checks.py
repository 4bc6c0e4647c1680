"""Input checks shared by every public entry point.

Each ``check_*`` returns the validated (and converted) value or raises a subclass of
:class:`aeroprim.AeroprimError` whose message names the argument, what was expected and what came.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._errors import ShapeError, UnknownNameError, ValidationError

__all__ = [
    "check_array",
    "check_choice",
    "check_finite",
    "check_increasing",
    "check_int",
    "check_positive",
    "check_probability_simplex",
    "check_range",
    "check_rng",
    "check_samples",
    "check_scalar",
]

FloatArray = NDArray[np.float64]


def _describe_shape(shape: Sequence[int | None]) -> str:
    return "(" + ", ".join("*" if s is None else str(s) for s in shape) + (",)" if len(shape) == 1 else ")")


def check_array(
    value: ArrayLike,
    name: str,
    *,
    ndim: int | tuple[int, ...] | None = None,
    shape: Sequence[int | None] | None = None,
    finite: bool = True,
    min_size: int = 0,
) -> FloatArray:
    """Convert ``value`` to a float64 array and check its dimensions, shape and finiteness.

    Parameters
    ----------
    value : array_like
    name : str
        Argument name used in error messages.
    ndim : int or tuple of int, optional
        Allowed numbers of dimensions.
    shape : sequence of int or None, optional
        Required shape; ``None`` entries match any length.
    finite : bool
        Refuse NaN and infinity.
    min_size : int
        Minimum number of elements.

    Returns
    -------
    ndarray of float64
    """
    if type(value) is np.ndarray and value.dtype == np.float64:
        arr = value  # already what np.asarray would return
    else:
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValidationError(f"{name}: expected an array of numbers, got {type(value).__name__} "
                                  f"({exc})") from None
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else ndim
        if arr.ndim not in allowed:
            want = " or ".join(str(a) for a in allowed)
            raise ShapeError(f"{name}: expected {want} dimension(s), got {arr.ndim} (shape {arr.shape})")
    if shape is not None and (
        arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape, strict=False))
    ):
        raise ShapeError(f"{name}: expected shape {_describe_shape(shape)}, got {arr.shape}")
    if arr.size < min_size:
        raise ShapeError(f"{name}: expected at least {min_size} element(s), got {arr.size}")
    if finite and not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))
        first = tuple(int(i) for i in bad[0]) if arr.ndim else ()
        raise ValidationError(
            f"{name}: expected finite values, got {len(bad)} non-finite (first at index {first}: "
            f"{arr[first] if arr.ndim else arr!r})"
        )
    return arr


def check_scalar(value: Any, name: str, *, finite: bool = True) -> float:
    """Return ``value`` as a float; refuse non-numbers, arrays and (by default) NaN/inf."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValidationError(f"{name}: expected a number, got {type(value).__name__}") from None
        if arr.ndim != 0:
            raise ShapeError(f"{name}: expected a scalar, got an array of shape {arr.shape}")
        value = float(arr)
    out = float(value)
    if finite and not math.isfinite(out):
        raise ValidationError(f"{name}: expected a finite number, got {out}")
    return out


def check_finite(value: Any, name: str) -> float:
    """Alias of :func:`check_scalar` with finiteness required."""
    return check_scalar(value, name, finite=True)


def check_positive(value: Any, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float that is > 0 (or >= 0 with ``allow_zero``)."""
    out = check_scalar(value, name)
    if out < 0 or (out == 0 and not allow_zero):
        want = ">= 0" if allow_zero else "> 0"
        raise ValidationError(f"{name}: expected a number {want}, got {out}")
    return out


def check_range(
    value: Any, name: str, low: float | None = None, high: float | None = None, *, inclusive: bool = True
) -> float:
    """Return ``value`` as a finite float within ``[low, high]`` (or the open interval)."""
    out = check_scalar(value, name)
    lo_bad = low is not None and (out < low if inclusive else out <= low)
    hi_bad = high is not None and (out > high if inclusive else out >= high)
    if lo_bad or hi_bad:
        lb, rb = ("[", "]") if inclusive else ("(", ")")
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise ValidationError(f"{name}: expected a number in {lb}{lo}, {hi}{rb}, got {out}")
    return out


def check_int(value: Any, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """Return ``value`` as an int (no bools, no non-integral floats) within the bounds."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)
        else:
            raise ValidationError(f"{name}: expected an integer, got {value!r}")
    out = int(value)
    if minimum is not None and out < minimum:
        raise ValidationError(f"{name}: expected an integer >= {minimum}, got {out}")
    if maximum is not None and out > maximum:
        raise ValidationError(f"{name}: expected an integer <= {maximum}, got {out}")
    return out


def check_increasing(t: ArrayLike, name: str = "t", *, min_size: int = 2) -> FloatArray:
    """Return ``t`` as a finite, one-dimensional, strictly increasing float array.

    Parameters
    ----------
    t : array_like, shape (n,)
    """
    arr = check_array(t, name, ndim=1, min_size=min_size)
    d = np.diff(arr)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        raise ValidationError(
            f"{name}: expected strictly increasing values, got {name}[{i}] = {arr[i]:.9g} "
            f"followed by {name}[{i + 1}] = {arr[i + 1]:.9g}"
        )
    return arr


def check_choice(value: str, name: str, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`UnknownNameError`."""
    options = list(choices)
    if value not in options:
        raise UnknownNameError(f"{name}: expected one of {', '.join(map(repr, options))}, got {value!r}")
    return value


def check_probability_simplex(alpha: ArrayLike, name: str = "alpha", *, atol: float = 1e-9) -> FloatArray:
    """Check combination weights: one-dimensional, every entry > 0, sum 1 within ``atol``.

    Returns
    -------
    ndarray, shape (n,)
    """
    arr = check_array(alpha, name, ndim=1, min_size=1)
    if np.any(arr <= 0):
        i = int(np.argmax(arr <= 0))
        raise ValidationError(f"{name}: expected every weight > 0, got {name}[{i}] = {arr[i]:g}")
    total = float(arr.sum())
    if abs(total - 1.0) > atol:
        raise ValidationError(f"{name}: expected weights that sum to 1 (within {atol:g}), got sum {total:.12g}")
    return arr


def check_rng(rng: np.random.Generator | int | None, name: str = "rng") -> np.random.Generator:
    """Turn ``rng`` (a Generator, a seed or None) into a :class:`numpy.random.Generator`.

    The global numpy random state is never used.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng()
    if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)):
        raise ValidationError(
            f"{name}: expected a numpy.random.Generator, an int seed or None, got {type(rng).__name__}"
        )
    if rng < 0:
        raise ValidationError(f"{name}: expected a non-negative seed, got {rng}")
    return np.random.default_rng(int(rng))


def check_samples(
    duration: float, dt: float, n_basis: int, *, names: tuple[str, str, str] = ("duration", "dt", "n_basis")
) -> int:
    """Number of samples ``round(duration / dt) + 1`` of a demonstration, refused below ``n_basis``.

    A DMP with ``n_basis`` basis functions is fitted to at least as many samples, so the maneuver must last
    ``(n_basis - 1) * dt`` or longer. ``names`` are the three arguments' names in the caller's terms (the CLI
    passes its options), used in the message.

    Returns
    -------
    int
        The number of samples.
    """
    n = round(duration / dt) + 1
    if n < n_basis:
        d_name, dt_name, nb_name = names
        raise ValidationError(
            f"{d_name}: expected at least ({nb_name} - 1) * {dt_name} = {(n_basis - 1) * dt:g} s "
            f"(one sample per basis function, {nb_name} = {n_basis}, {dt_name} = {dt:g} s), got {duration:g} s"
        )
    return n
