"""Test helper shared by the synthesizer tests: how far apart two RotorPy trajectories' flat outputs are."""

from __future__ import annotations

import numpy as np


def max_difference(a: object, b: object, times: np.ndarray) -> float:
    """Largest |difference| of any flat output of ``a.update(t)`` and ``b.update(t)`` over ``times`` (same keys)."""
    worst = 0.0
    for t in times:
        ua, ub = a.update(float(t)), b.update(float(t))  # type: ignore[attr-defined]
        assert set(ua) == set(ub)
        worst = max(worst, max(float(np.max(np.abs(np.asarray(ua[k]) - np.asarray(ub[k])))) for k in ua))
    return worst
