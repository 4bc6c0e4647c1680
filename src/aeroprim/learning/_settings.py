"""Settings of PI^2 learning (the paper's section 3.3 protocol by default) and the exploration-noise schedule."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_array, check_choice, check_int, check_positive, check_range
from aeroprim._errors import ValidationError

__all__ = ["ANNEALING", "NOISE_REFERENCES", "PI2Settings", "noise_schedule"]

#: How the exploration noise shrinks over the updates.
ANNEALING: tuple[str, ...] = ("linear", "exponential", "constant")

#: What ``noise_std=None`` scales the exploration by: the weights' size, or the velocities it changes.
NOISE_REFERENCES: tuple[str, ...] = ("weights", "velocity")

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PI2Settings:
    """How PI^2 explores and updates (defaults: the paper's 100 updates x 10 rollouts, reuse 5, h = 10).

    Parameters
    ----------
    n_updates : int
        Number of parameter updates.
    n_rollouts : int
        Rollouts per update ``K`` (reused ones included).
    n_reuse : int
        Importance sampling: the ``n_reuse`` lowest-cost rollouts of an update are evaluated again, with their
        exploration recomputed against the new parameters, in the next one (``0 <= n_reuse < n_rollouts``).
    h : float
        Sharpness of ``exp(-h (S - min S) / (max S - min S))``, the probability of a rollout at a time step.
    noise_std : float, tuple of float or None
        Standard deviation of the exploration noise on the weights at the first update, in weight units, one for
        all dimensions or one per dimension. ``None``: derived from the primitive by ``noise_relative_to``.
    noise_relative_to : {"weights", "velocity"}
        How ``noise_std=None`` is derived. ``"weights"`` (default): ``noise_fraction`` times the largest absolute
        weight of each dimension; a dimension whose largest weight is below 1e-3 of the largest of all (a flat
        demonstration) uses the largest of all instead (1.0 when every weight is zero). ``"velocity"``: per
        dimension, the noise that changes the rollout's velocity by ``noise_fraction`` of the primitive's speed
        scale ``L_d / tau`` (``L_d`` its demonstration's range or amplitude, ``tau`` its duration: the scales of
        :class:`~aeroprim.learning.ScaledEq47Cost`), RMS over time:
        ``sigma_d = noise_fraction (L_d / tau) / (s_d rms_t ||Gd(t)||)`` with ``Gd(t)`` the velocity's response to
        unit weights (:class:`~aeroprim.learning.LinearRoller`). Velocities are what eq. 47 and the vehicle's
        limits see, and this noise does not depend on the formulation, the number of basis functions or the
        weights' own size: a trajectory fit's weights reach 1e5 on the late, phase-gated bases, which move little,
        so 2 % of them (``"weights"``, what ``aeroprim learn`` used) made the first update of an imitated MPC
        primitive about 250 times as costly as the imitation. ``aeroprim learn`` uses ``"velocity"`` with 0.05, which
        improved every imitated uav2d and helicopter primitive it was measured on (``tests/cli``); a via point far
        off the demonstration needs the larger ``"weights"`` exploration.
    noise_fraction : float
        The fraction ``noise_relative_to`` explores with (0.1).
    annealing : {"linear", "exponential", "constant"}
        ``"linear"`` (Schaal's reference code): ``max(noise_floor, (n_updates - u) / n_updates)`` at update ``u``;
        ``"exponential"``: ``max(noise_floor, noise_decay ** u)``; ``"constant"``: 1.
    noise_floor : float
        Smallest multiplier of the noise, in [0, 1].
    noise_decay : float
        Factor per update of the exponential schedule, in (0, 1].
    dt : float
        Step of the rollouts' time grid, s.
    control_weight : float or None
        ``R`` of the control cost ``0.5 (theta + M eps)^T R (theta + M eps)`` (eq. 19), times ``dt`` per step.
        ``None``: the cost's own ``control_weight`` (eq. 47's ``R = 1``), 0 when it has none.
    time_weighting : bool
        Average the per-step updates with ``(N - i) psi_j(t_i)`` (eq. 23); False gives ``psi_j(t_i)`` alone.
    """

    n_updates: int = 100
    n_rollouts: int = 10
    n_reuse: int = 5
    h: float = 10.0
    noise_std: float | tuple[float, ...] | None = None
    annealing: str = "linear"
    noise_fraction: float = 0.1
    noise_floor: float = 0.1
    noise_decay: float = 0.97
    dt: float = 0.01
    control_weight: float | None = None
    time_weighting: bool = True
    noise_relative_to: str = "weights"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "n_updates", check_int(self.n_updates, "n_updates", minimum=0, maximum=1_000_000))
        set_(self, "n_rollouts", check_int(self.n_rollouts, "n_rollouts", minimum=2, maximum=100_000))
        set_(self, "n_reuse", check_int(self.n_reuse, "n_reuse", minimum=0))
        if self.n_reuse >= self.n_rollouts:
            raise ValidationError(
                f"n_reuse: expected fewer reused rollouts than n_rollouts = {self.n_rollouts}, got {self.n_reuse}"
            )
        set_(self, "h", check_positive(self.h, "h"))
        if self.noise_std is not None:
            std = check_array(self.noise_std, "noise_std", ndim=(0, 1), min_size=1)
            if np.any(std < 0):
                raise ValidationError(f"noise_std: expected values >= 0, got {std.tolist()}")
            set_(self, "noise_std", float(std) if std.ndim == 0 else tuple(float(s) for s in std))
        set_(self, "annealing", check_choice(self.annealing, "annealing", ANNEALING))
        set_(self, "noise_relative_to", check_choice(self.noise_relative_to, "noise_relative_to", NOISE_REFERENCES))
        set_(self, "noise_fraction", check_positive(self.noise_fraction, "noise_fraction"))
        set_(self, "noise_floor", check_range(self.noise_floor, "noise_floor", 0.0, 1.0))
        set_(self, "noise_decay", check_range(self.noise_decay, "noise_decay", 0.0, 1.0))
        if self.noise_decay == 0.0:
            raise ValidationError("noise_decay: expected a number in (0, 1], got 0.0")
        set_(self, "dt", check_positive(self.dt, "dt"))
        if self.control_weight is not None:
            set_(self, "control_weight", check_positive(self.control_weight, "control_weight", allow_zero=True))
        if not isinstance(self.time_weighting, bool):
            raise ValidationError(f"time_weighting: expected True or False, got {self.time_weighting!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-compatible mapping of the settings."""
        out = asdict(self)
        if isinstance(out["noise_std"], tuple):
            out["noise_std"] = list(out["noise_std"])
        return out


def noise_schedule(settings: PI2Settings) -> FloatArray:
    """Multiplier of the exploration noise at each update.

    Returns
    -------
    ndarray, shape (n_updates,)
        In ``[noise_floor, 1]`` (1 everywhere for ``"constant"``).
    """
    n = settings.n_updates
    u = np.arange(n, dtype=np.float64)
    if settings.annealing == "constant":
        return np.ones(n)
    mult = (n - u) / max(n, 1) if settings.annealing == "linear" else settings.noise_decay ** u
    return np.asarray(np.maximum(mult, settings.noise_floor), dtype=np.float64)
