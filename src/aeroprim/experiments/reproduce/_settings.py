"""Sizes of the ``reproduce`` pipeline: the paper's (full) and a small one for tests (reduced)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from aeroprim._checks import check_int, check_positive
from aeroprim._errors import ValidationError

__all__ = ["ReproduceSettings"]


@dataclass(frozen=True)
class ReproduceSettings:
    """How big each experiment of the pipeline is.

    Attributes
    ----------
    helicopter_dt : float
        Sample and control step of Figure 4, s.
    helicopter_n_basis : int
        Basis functions of the helicopter primitives.
    dmp_n_basis : int
        Basis functions of the 2D-UAV primitives (the paper's section 3.3: 10).
    pi2_updates : int
        PI^2 updates per primitive (the paper: 100).
    pi2_rollouts : int
        Rollouts per update (the paper: 10).
    pi2_reuse : int
        Best rollouts carried into the next update (the paper: 5).
    tube_step : float
        Time step of the reachable-tube grid, s.
    tube_samples : int
        Monte-Carlo trajectories that check each tube's soundness.
    quadrotor_dt : float
        RotorPy's step in the beyond-the-paper quadrotor flights, s (RotorPy's own 100 Hz by default).
    planning_flights : int
        RotorPy flights of the beyond-the-paper 3-D plan (and its tube's calibration flights); 0 skips both
        planning entries (the reduced size: they build an MPC library and fly RotorPy for about two minutes).
    """

    helicopter_dt: float = 0.01
    helicopter_n_basis: int = 30
    dmp_n_basis: int = 10
    pi2_updates: int = 100
    pi2_rollouts: int = 10
    pi2_reuse: int = 5
    tube_step: float = 0.05
    tube_samples: int = 500
    quadrotor_dt: float = 0.01
    planning_flights: int = 2

    def __post_init__(self) -> None:
        object.__setattr__(self, "helicopter_dt", check_positive(self.helicopter_dt, "helicopter_dt"))
        object.__setattr__(self, "tube_step", check_positive(self.tube_step, "tube_step"))
        object.__setattr__(self, "quadrotor_dt", check_positive(self.quadrotor_dt, "quadrotor_dt"))
        object.__setattr__(self, "planning_flights", check_int(self.planning_flights, "planning_flights", minimum=0))
        for name, low in (("helicopter_n_basis", 2), ("dmp_n_basis", 2), ("pi2_updates", 1),
                          ("pi2_rollouts", 2), ("pi2_reuse", 0), ("tube_samples", 1)):
            object.__setattr__(self, name, check_int(getattr(self, name), name, minimum=low))
        if self.pi2_reuse >= self.pi2_rollouts:
            raise ValidationError(
                f"pi2_reuse: expected fewer reused rollouts than pi2_rollouts ({self.pi2_rollouts}), "
                f"got {self.pi2_reuse}"
            )

    @classmethod
    def full(cls) -> ReproduceSettings:
        """The paper's sizes."""
        return cls()

    @classmethod
    def reduced(cls) -> ReproduceSettings:
        """Small sizes for tests (seconds, not the paper's protocol: its agreement rows then disagree)."""
        return cls(helicopter_dt=0.02, helicopter_n_basis=20, pi2_updates=8, tube_step=0.1, tube_samples=100,
                   quadrotor_dt=0.02, planning_flights=0)

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping of the fields."""
        return asdict(self)
