"""Figures 10-12 of the paper: PI^2 on the 2D-UAV primitives, and learning that carries over into a combination.

Two primitives in ``(x, y, beta)``, to (1.5, 1.5, 0) and to (1, 1, 0), are imitated from demonstrations (MPC point
stabilization with the default preset, :func:`aeroprim.control.mpc.stabilize_preset`, or fast synthetic unicycle
paths) with 10 basis functions, as ``aeroprim imitate`` does by default: the trajectory fit for the MPC's target,
kept within the uav2d limits (``fit_dmp(limits="uav2d")``). They are learned with PI^2 (100 updates of 10 rollouts,
the 5 best reused; Figures 10 and 11) with ``aeroprim learn``'s defaults: eq. 47 made dimensionless per primitive
with the vehicle's limits as a penalty (:class:`~aeroprim.learning.ScaledEq47Cost`), exploration scaled to the
velocities it changes, and the cheapest update whose rollout is within the limits kept
(:func:`~aeroprim.learning.best_feasible`). Both learned primitives are then combined with alpha = 0.5 (eq. 25) into a
primitive to (1.25, 1.25, 0) and learned further; so is the combination of the primitives before learning (Figure
12). The result reports the combined primitive's cost before further learning against the un-learned combination's,
and how many updates each needs to reach the same cost.

By default (``closed_loop=True``) every rollout is flown by the 2D UAV (eq. 34) under input-output linearization
with dynamic extension (eqs. 43-46) tracking ``(x, y)`` with their derivatives, and turning to the primitive's
heading where it slows down (:func:`uav_closed_loop`), so eq. 47 is the cost of what the vehicle flies, within its
speed and turn-rate limits; the limits penalty is evaluated on the primitive the vehicle is asked to fly (speed,
turn rate and the lateral velocity ``-x' sin(beta) + y' cos(beta)`` a unicycle cannot have), so the learned
maneuver stays flyable with its heading along its path. ``closed_loop=False`` learns on the DMP rollouts alone.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_choice, check_int, check_positive
from aeroprim._errors import ValidationError
from aeroprim.control import UnicycleIOLGains, UnicycleIOLinearization
from aeroprim.io import synthetic_unicycle_demo
from aeroprim.learning import (
    ClosedLoopRollouts,
    Cost,
    LearningResult,
    LinearRoller,
    PI2Settings,
    ScaledEq47Cost,
    best_feasible,
    learn,
)
from aeroprim.primitives import DMP, FORMULATIONS, LIMIT_CHECK_DT, DMPParams, combine_parallel, fit_dmp
from aeroprim.systems import Unicycle2D

__all__ = ["HEADING_GAINS", "Figure10Result", "PrimitiveLearning", "figure10_pi2_transfer", "uav_closed_loop"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
GOALS: tuple[tuple[float, float, float], ...] = ((1.5, 1.5, 0.0), (1.0, 1.0, 0.0))
STATE_NAMES = ("x", "y", "beta")
UNITS = ("m", "m", "rad")

#: The IO linearization of the closed loop: the default gains, plus heading regulation (``k_beta`` 2 1/s) where the
#: reference slows below 0.2 m/s. Without it the flight of the imitated primitive to (1.5, 1.5, 0) (10 bases)
#: ended at beta = 0.074 rad still turning at 0.12 rad/s (0.004 rad, -0.003 rad/s with it), and at 0.89 rad turning
#: at 0.55 rad/s for the Appendix A form's: the regularized law turns the vehicle by its residual lateral error as
#: it stops.
HEADING_GAINS = UnicycleIOLGains(k_beta=2.0, heading_speed=0.2)


@dataclass(frozen=True, eq=False)
class PrimitiveLearning:
    """One primitive: its demonstration, the imitation, and PI^2 on it (Figures 10 and 11).

    Attributes
    ----------
    goal : ndarray, shape (3,)
    demo_t : ndarray, shape (m,)
    demo_states : ndarray, shape (m, 3)
    learning : LearningResult
        ``learning.initial_dmp`` is the imitation, ``learning.dmp`` the learned primitive, ``learning.curve``
        the learning curve (n_updates + 1,).
    t : ndarray, shape (n,)
    y_initial, y_learned : ndarray, shape (n, 3)
        Noiseless rollouts before and after learning (Figure 10).
    flown_initial, flown_learned : ndarray, shape (n, 3), or None
        With ``closed_loop=True``: the states ``(x, y, beta)`` the UAV flies following those rollouts.
    cost : Cost or None
        The cost the primitive was learned with (scaled by the imitation).
    chosen : DMP or None
        What is kept, as ``aeroprim learn`` stores it: the cheapest update whose rollout is within the uav2d limits
        (the final one when none is); ``y_learned`` and ``flown_learned`` are of it.
    chosen_update : int or None
        Its update (0: the imitation; ``n_updates``: the final weights).
    fit_rmse : ndarray, shape (3,), or None
        Imitation error of the stored primitive (rolled out from rest) against the demonstration, m, m, rad.
    """

    goal: FloatArray
    demo_t: FloatArray
    demo_states: FloatArray
    learning: LearningResult
    t: FloatArray
    y_initial: FloatArray
    y_learned: FloatArray
    flown_initial: FloatArray | None = None
    flown_learned: FloatArray | None = None
    cost: Cost | None = None
    chosen: DMP | None = None
    chosen_update: int | None = None
    fit_rmse: FloatArray | None = None

    @property
    def learned(self) -> DMP:
        """The learned primitive that is kept (``chosen``, else the final weights)."""
        return self.learning.dmp if self.chosen is None else self.chosen


@dataclass(frozen=True, eq=False)
class Figure10Result:
    """Figures 10-12 and the transfer numbers.

    Attributes
    ----------
    primitives : tuple of PrimitiveLearning
        To (1.5, 1.5, 0) and to (1, 1, 0).
    alpha : ndarray, shape (2,)
    from_learned : LearningResult
        PI^2 on the combination of the learned primitives (Figure 12).
    from_unlearned : LearningResult
        PI^2 on the combination of the primitives before learning, with the same seed, settings and cost.
    cost_from_learned, cost_from_unlearned : float
        Cost of each combination before further learning.
    target_cost : float
        The cost both runs are compared at: the un-learned combination's final cost.
    updates_from_learned, updates_from_unlearned : int or None
        Updates each run needs to reach ``target_cost`` (None: not within the run).
    head_start : int or None
        Updates the un-learned combination needs to reach the learned combination's starting cost.
    source : str
        ``"mpc"`` or ``"synthetic"`` demonstrations.
    settings : PI2Settings
    closed_loop : bool
        Whether the costs are those of the UAV's closed loop.
    combined_cost : Cost or None
        The cost both combinations are learned with (scaled by the un-learned combination).
    chosen_from_learned, chosen_from_unlearned : tuple of (DMP, int) or None
        What ``aeroprim learn`` would keep of each combination's run: the cheapest update within the uav2d limits
        (the final one when none is), and that update.
    """

    primitives: tuple[PrimitiveLearning, ...]
    alpha: FloatArray
    from_learned: LearningResult
    from_unlearned: LearningResult
    cost_from_learned: float
    cost_from_unlearned: float
    target_cost: float
    updates_from_learned: int | None
    updates_from_unlearned: int | None
    head_start: int | None
    source: str
    settings: PI2Settings
    closed_loop: bool = False
    combined_cost: Cost | None = None
    chosen_from_learned: tuple[DMP, int] | None = None
    chosen_from_unlearned: tuple[DMP, int] | None = None

    def summary(self) -> dict[str, object]:
        """The headline numbers as a JSON-ready mapping (``closed_loop`` included only when True)."""
        out: dict[str, object] = {
            "source": self.source,
            "initial_costs": [p.learning.initial_cost for p in self.primitives],
            "final_costs": [p.learning.final_cost for p in self.primitives],
            "chosen_updates": [p.chosen_update for p in self.primitives],
            "cost_from_learned": self.cost_from_learned,
            "cost_from_unlearned": self.cost_from_unlearned,
            "target_cost": self.target_cost,
            "updates_from_learned": self.updates_from_learned,
            "updates_from_unlearned": self.updates_from_unlearned,
            "head_start": self.head_start,
        }
        if self.closed_loop:
            out["closed_loop"] = True
        return out


def _demonstrations(source: str) -> list[tuple[FloatArray, FloatArray]]:
    if source == "synthetic":
        return [synthetic_unicycle_demo(g) for g in GOALS]
    from aeroprim.experiments._figure6_figure9_mpc import uav_demonstrations

    runs = uav_demonstrations(goals=GOALS)  # the default MPC preset, as `aeroprim mpc stabilize`
    return [(np.asarray(r.plant_t), np.asarray(r.plant_states)) for r in runs]


def _rollout(dmp: DMP, dt: float) -> tuple[FloatArray, FloatArray]:
    roller = LinearRoller.build(dmp, dt)
    return roller.t, roller.roll(np.asarray(dmp.weights)[None]).y[0]


def uav_closed_loop() -> ClosedLoopRollouts:
    """The 2D UAV under input-output linearization (eqs. 43-46) following ``(x, y, beta)`` rollouts, turning to
    the rollout's heading where it slows down (:data:`HEADING_GAINS`)."""
    return ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization(HEADING_GAINS), names=STATE_NAMES)


def _scaled(dmp: DMP) -> ScaledEq47Cost:
    """``aeroprim learn``'s default cost for a uav2d primitive (its limits penalized)."""
    return ScaledEq47Cost.for_primitive(dmp, system="uav2d")


def _chosen(res: LearningResult, dt: float) -> tuple[DMP, int]:
    """The cheapest update within the uav2d limits (as ``aeroprim learn`` stores), else the final weights."""
    sel = best_feasible(res, "uav2d", dt=dt)
    if sel.dmp is None or sel.update is None:
        return res.dmp, res.n_updates
    return sel.dmp, sel.update


def _flown(loop: ClosedLoopRollouts | None, dmp: DMP, dt: float) -> FloatArray | None:
    if loop is None:
        return None
    roller = LinearRoller.build(dmp, dt)
    return loop(roller.roll(np.asarray(dmp.weights)[None])).y[0]


def figure10_pi2_transfer(
    n_updates: int = 100,
    *,
    n_rollouts: int = 10,
    n_reuse: int = 5,
    n_basis: int = 10,
    source: str = "mpc",
    seed: int = 0,
    dt: float = 0.02,
    cost: Cost | None = None,
    closed_loop: bool = True,
    formulation: str = "ijspeert2013",
    fit_limits: bool = True,
) -> Figure10Result:
    """Run the paper's Figures 10-12 protocol (see the module docstring).

    Parameters
    ----------
    n_updates : int
        PI^2 updates for each primitive and for each combination (100 in the paper).
    n_rollouts, n_reuse, n_basis : int
        10, 5 and 10 in the paper.
    source : {"mpc", "synthetic"}
        Demonstrations by MPC point stabilization (CasADi/IPOPT, about a second) or synthetic unicycle paths.
    seed : int
        Seeds every run (each primitive and both combinations use ``seed`` + a fixed offset).
    dt : float
        Rollout grid step, s.
    cost : Cost, optional
        One cost for every run (e.g. the paper's raw :class:`~aeroprim.learning.Eq47Cost`). Default: ``aeroprim
        learn``'s, :meth:`ScaledEq47Cost.for_primitive <aeroprim.learning.ScaledEq47Cost.for_primitive>` of each
        imitation with the uav2d limits penalized (both combinations share the un-learned combination's).
    closed_loop : bool
        Learn through the UAV's closed loop (:func:`uav_closed_loop`, the default): the costs are those of the
        flown trajectories. False learns on the DMP rollouts themselves.
    formulation : {"ijspeert2013", "perk2022"}
        ``aeroprim imitate``'s default, the Ijspeert 2013 form. The paper's Appendix A form gates its forcing by
        the phase velocity, which is zero at the start: with 10 bases and the limits kept its imitation of the
        MPC flight to (1.5, 1.5, 0) misses by 7.1 cm RMSE in x (1.3 cm for the Ijspeert form) and the UAV flies
        it 7.9 cm off (2.4 cm).
    fit_limits : bool
        Fit the MPC demonstrations within the uav2d limits (``aeroprim imitate``'s default). The synthetic paths
        are faster than the limits and are fitted without.

    Returns
    -------
    Figure10Result
    """
    n_updates = check_int(n_updates, "n_updates", minimum=1)
    source = check_choice(source, "source", ("mpc", "synthetic"))
    seed = check_int(seed, "seed", minimum=0)
    dt = check_positive(dt, "dt")
    for flag, name in ((closed_loop, "closed_loop"), (fit_limits, "fit_limits")):
        if not isinstance(flag, bool):
            raise ValidationError(f"{name}: expected True or False, got {flag!r}")
    loop = uav_closed_loop() if closed_loop else None
    settings = PI2Settings(n_updates=n_updates, n_rollouts=n_rollouts, n_reuse=n_reuse, dt=dt,
                           noise_relative_to="velocity", noise_fraction=0.05)
    formulation = check_choice(formulation, "formulation", FORMULATIONS)
    params = DMPParams(n_basis=n_basis, formulation=formulation)  # type: ignore[arg-type]
    prims = []
    for i, (goal, (t, states)) in enumerate(zip(GOALS, _demonstrations(source), strict=True)):
        aimed = source == "mpc"  # the MPC stops within 1 cm of its target: the primitive arrives there
        fit = fit_dmp(t, states, params=params, state_names=STATE_NAMES, units=UNITS,
                      goal=np.array(goal) if aimed else None, terminal_weight=1.0 if aimed else 0.0,
                      limits="uav2d" if fit_limits and aimed else None)
        dmp = fit.dmp
        fn = _scaled(dmp) if cost is None else cost
        res = learn(dmp, fn, settings, rng=seed + i, closed_loop=loop)
        chosen, update = _chosen(res, LIMIT_CHECK_DT)
        tt, y0 = _rollout(dmp, dt)
        _, y1 = _rollout(chosen, dt)
        prims.append(PrimitiveLearning(goal=np.array(goal), demo_t=t, demo_states=states, learning=res, t=tt,
                                       y_initial=y0, y_learned=y1, flown_initial=_flown(loop, dmp, dt),
                                       flown_learned=_flown(loop, chosen, dt), cost=fn, chosen=chosen,
                                       chosen_update=update, fit_rmse=fit.rmse))
        logger.info("primitive to %s: cost %.6g -> %.6g, update %d kept", goal, res.initial_cost, res.final_cost,
                    update)
    alpha = np.array([0.5, 0.5])
    learned = combine_parallel([p.learned for p in prims], alpha, duration="max")
    unlearned = combine_parallel([p.learning.initial_dmp for p in prims], alpha, duration="max")
    fn12 = _scaled(unlearned) if cost is None else cost
    from_learned = learn(learned, fn12, settings, rng=seed + 10, closed_loop=loop)
    from_unlearned = learn(unlearned, fn12, settings, rng=seed + 10, closed_loop=loop)
    target = from_unlearned.final_cost
    return Figure10Result(
        primitives=tuple(prims), alpha=alpha, from_learned=from_learned, from_unlearned=from_unlearned,
        cost_from_learned=from_learned.initial_cost, cost_from_unlearned=from_unlearned.initial_cost,
        target_cost=target, updates_from_learned=from_learned.updates_to_reach(target),
        updates_from_unlearned=from_unlearned.updates_to_reach(target),
        head_start=from_unlearned.updates_to_reach(from_learned.initial_cost), source=source, settings=settings,
        closed_loop=closed_loop, combined_cost=fn12, chosen_from_learned=_chosen(from_learned, LIMIT_CHECK_DT),
        chosen_from_unlearned=_chosen(from_unlearned, LIMIT_CHECK_DT))
