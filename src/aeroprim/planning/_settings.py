"""Settings of the certified-clearance planner."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from aeroprim._checks import check_choice, check_int, check_positive, check_range
from aeroprim._errors import ValidationError
from aeroprim.control import UnicycleIOLGains
from aeroprim.planning._iol_tube import Uncertainty

__all__ = ["PlanSettings"]


@dataclass(frozen=True)
class PlanSettings:
    """How :func:`aeroprim.planning.plan` plans and what it certifies.

    Attributes
    ----------
    margin : float
        Clearance (m) the whole tube must keep from every obstacle and from the envelope's faces.
    uncertainty : Uncertainty
        Initial-state box and wind bound the tube covers.
    start_speed : float
        Speed (m/s) the UAV flies at when the plan starts (the input-output linearization needs ``v > 0``);
        ``start`` may give its own as a fourth component.
    gains : UnicycleIOLGains
        Of the tracking controller (eqs. 45-46); default the controller's, with the regularization speed
        ``zeta_min`` at 0.01 m/s (the tube needs every flight above it; the pieces fly at 0.05-0.3 m/s).
    dt : float
        Sample step of the maneuver and of its flights (s).
    handover : float
        Fraction of a piece's length left when the next piece takes over. Default 0.8: pieces hand over while
        still fast (at 0.5 the speed dipped below the tube's threshold between pieces on 2 of 24 forests) and
        are spaced 0.2 x the library's reach; 19 of 24 benchmark forests certified against 15 at 0.5.
    route_slack : float
        Extra clearance (m) asked of the OMPL route first (room for the maneuver's deviation from the
        polyline); dropped when no route keeps it.
    retry_slacks : tuple of float
        When the first route's tube comes short of the margin: further routes asked to keep these extra
        clearances (m), in order, until a tube keeps the margin; the best tube is kept. On the 24 benchmark
        forests every refusal left with one route was a tube 0.00-0.01 m short, and a route with 0.2 m or 0.3 m
        of slack certified each of them.
    planner : {"rrtstar", "informed-rrtstar", "rrtconnect"}
        Default RRT-Connect: a first route in tens of milliseconds, then shortened (``simplify``; RRT*'s 1,500
        iterations take about 0.7 s for routes about 5 % shorter).
    simplify : {"shortcut", "ompl"}
        How OMPL's route is shortened: ``"shortcut"`` (default), pulled taut with the free grid's motion check
        (:func:`aeroprim.planning._taut.pull_taut`: about 40 checks a route against the simplifier's 200, the
        same inflation guarantee); ``"ompl"``, OMPL's ``PathSimplifier``. On the 100 benchmark forests (100
        flights each) both certified 100 of 100 with no flight outside its tube; the taut routes needed no
        retry route (the simplifier's 7), path time median 81.4 against 81.9 s, flown clearance minimum 0.146
        against 0.143 m, plan CPU time p99 51 against 102 ms.
    max_turn : float
        Route corners turning by more than this (rad) are cut into two where the cut keeps the inflation.
    iterations : int
        OMPL planner iterations.
    time_limit : float
        OMPL wall-clock cap (s).
    input_fraction : float
        The nominal flight must keep its inputs within this fraction of their limits on the tube's horizon.
    refine_updates, refine_rollouts : int
        Sampling (PI^2-style) updates of the pieces' weights, and rollouts per update, when no maneuver tried
        is certified. Default 0 (opt-in): on 24 benchmark forests the updates took 30-60 s a plan and rarely
        turned a refusal into a plan.
    refine_noise : float
        Standard deviation of the weight perturbations, relative to each piece's largest weight.
    refine_time_limit : float
        Wall-clock budget of the updates (s): no candidate is built after it, and the best one so far is
        assessed (whatever it is, a plan counts only through its tube's clearance).
    """

    margin: float = 0.1
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    start_speed: float = 0.15
    gains: UnicycleIOLGains = field(default_factory=lambda: UnicycleIOLGains(zeta_min=0.01))
    dt: float = 0.1
    handover: float = 0.8
    route_slack: float = 0.1
    retry_slacks: tuple[float, ...] = (0.2, 0.3)
    planner: str = "rrtconnect"
    simplify: str = "shortcut"
    max_turn: float = math.radians(15.0)
    iterations: int = 1500
    time_limit: float = 5.0
    input_fraction: float = 0.9
    refine_updates: int = 0
    refine_rollouts: int = 8
    refine_noise: float = 0.1
    refine_time_limit: float = 1.0

    def __post_init__(self) -> None:
        from aeroprim.planning._route import ROUTE_PLANNERS

        for name in ("margin", "route_slack"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))
        for name in ("dt", "time_limit", "refine_noise", "max_turn", "refine_time_limit"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name))
        if not isinstance(self.uncertainty, Uncertainty):
            raise ValidationError(f"uncertainty: expected an Uncertainty, got {type(self.uncertainty).__name__}")
        if not isinstance(self.gains, UnicycleIOLGains):
            raise ValidationError(f"gains: expected UnicycleIOLGains, got {type(self.gains).__name__}")
        object.__setattr__(self, "start_speed", check_positive(self.start_speed, "start_speed"))
        check_range(self.handover, "handover", 0.0, 1.0)
        check_range(self.input_fraction, "input_fraction", 0.0, 1.0)
        check_choice(self.planner, "planner", ROUTE_PLANNERS)
        check_choice(self.simplify, "simplify", ("shortcut", "ompl"))
        object.__setattr__(self, "retry_slacks", tuple(check_positive(v, "retry_slacks", allow_zero=True)
                                                       for v in self.retry_slacks))
        check_int(self.iterations, "iterations", minimum=1)
        check_int(self.refine_updates, "refine_updates", minimum=0)
        check_int(self.refine_rollouts, "refine_rollouts", minimum=2)
