"""Figures 10-12 of the paper: PI^2 on the 2D-UAV primitives, and learning that carries over into a combination.

Two primitives in ``(x, y, beta)``, to (1.5, 1.5, 0) and to (1, 1, 0), are imitated from demonstrations (MPC point
stabilization, :func:`aeroprim.experiments.uav_demonstrations`, or fast synthetic unicycle paths) with
10 basis functions and learned with PI^2: 100 updates of 10 rollouts, the 5 best reused, cost eq. 47 (Figures 10
and 11). Both learned primitives are then combined with alpha = 0.5 (eq. 25) into a primitive to (1.25, 1.25, 0)
and learned further; so is the combination of the primitives before learning (Figure 12). The result reports
the combined primitive's cost before further learning against the un-learned combination's, and how many
updates each needs to reach the same cost.

With ``closed_loop=True`` every rollout is flown by the 2D UAV (eq. 34) under input-output linearization with
dynamic extension (eqs. 43-46) tracking ``(x, y)`` with their derivatives
(:class:`~aeroprim.learning.ClosedLoopRollouts`), so eq. 47 is the cost of what the vehicle flies, within its
speed and turn-rate limits.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_choice, check_int, check_positive
from aeroprim._errors import ValidationError
from aeroprim.control import UnicycleIOLinearization
from aeroprim.io import synthetic_unicycle_demo
from aeroprim.learning import ClosedLoopRollouts, Eq47Cost, LearningResult, LinearRoller, PI2Settings, learn
from aeroprim.primitives import DMP, FORMULATIONS, DMPParams, combine_parallel, fit_dmp
from aeroprim.systems import Unicycle2D

__all__ = ["Figure10Result", "PrimitiveLearning", "figure10_pi2_transfer", "uav_closed_loop"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
GOALS: tuple[tuple[float, float, float], ...] = ((1.5, 1.5, 0.0), (1.0, 1.0, 0.0))
STATE_NAMES = ("x", "y", "beta")
UNITS = ("m", "m", "rad")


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
        PI^2 on the combination of the primitives before learning, with the same seed and settings.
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

    def summary(self) -> dict[str, object]:
        """The headline numbers as a JSON-ready mapping (``closed_loop`` included only when True)."""
        out: dict[str, object] = {
            "source": self.source,
            "initial_costs": [p.learning.initial_cost for p in self.primitives],
            "final_costs": [p.learning.final_cost for p in self.primitives],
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

    runs = uav_demonstrations(goals=GOALS)
    return [(np.asarray(r.t), np.asarray(r.states)) for r in runs]


def _rollout(dmp: DMP, dt: float) -> tuple[FloatArray, FloatArray]:
    roller = LinearRoller.build(dmp, dt)
    return roller.t, roller.roll(np.asarray(dmp.weights)[None]).y[0]


def uav_closed_loop() -> ClosedLoopRollouts:
    """The 2D UAV under input-output linearization (eqs. 43-46) following ``(x, y, beta)`` rollouts."""
    return ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization(), names=STATE_NAMES)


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
    cost: Eq47Cost | None = None,
    closed_loop: bool = False,
    formulation: str = "perk2022",
) -> Figure10Result:
    """Run the paper's Figures 10-12 protocol.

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
    cost : Eq47Cost, optional
        Eq. 47 with ``Q = 1000``, ``R = 1`` and the terminal cost by default.
    closed_loop : bool
        Learn through the UAV's closed loop (:func:`uav_closed_loop`): the costs are those of the flown
        trajectories. False (the default) learns on the DMP rollouts themselves.
    formulation : {"perk2022", "ijspeert2013"}
        The DMP the paper learns with is its Appendix A form (forcing gated by the phase velocity), whose
        weights are O(1-10) m for these maneuvers, so eq. 47's ``R = 1`` on ``w^T w`` weighs against
        ``Q = 1000`` on the velocities as intended. The Ijspeert 2013 form needs weights of O(1e3-1e4) here
        (its forcing is gated by the decaying phase), and then the weight penalty dominates eq. 47.

    Returns
    -------
    Figure10Result
    """
    n_updates = check_int(n_updates, "n_updates", minimum=1)
    source = check_choice(source, "source", ("mpc", "synthetic"))
    seed = check_int(seed, "seed", minimum=0)
    dt = check_positive(dt, "dt")
    if not isinstance(closed_loop, bool):
        raise ValidationError(f"closed_loop: expected True or False, got {closed_loop!r}")
    loop = uav_closed_loop() if closed_loop else None
    fn = Eq47Cost() if cost is None else cost
    settings = PI2Settings(n_updates=n_updates, n_rollouts=n_rollouts, n_reuse=n_reuse, dt=dt)
    formulation = check_choice(formulation, "formulation", FORMULATIONS)
    params = DMPParams(n_basis=n_basis, formulation=formulation)  # type: ignore[arg-type]
    prims = []
    for i, (goal, (t, states)) in enumerate(zip(GOALS, _demonstrations(source), strict=True)):
        dmp = fit_dmp(t, states, params=params, state_names=STATE_NAMES, units=UNITS).dmp
        res = learn(dmp, fn, settings, rng=seed + i, closed_loop=loop)
        tt, y0 = _rollout(dmp, dt)
        _, y1 = _rollout(res.dmp, dt)
        prims.append(PrimitiveLearning(goal=np.array(goal), demo_t=t, demo_states=states, learning=res, t=tt,
                                       y_initial=y0, y_learned=y1, flown_initial=_flown(loop, dmp, dt),
                                       flown_learned=_flown(loop, res.dmp, dt)))
        logger.info("primitive to %s: cost %.6g -> %.6g", goal, res.initial_cost, res.final_cost)
    alpha = np.array([0.5, 0.5])
    learned = combine_parallel([p.learning.dmp for p in prims], alpha, duration="max")
    unlearned = combine_parallel([p.learning.initial_dmp for p in prims], alpha, duration="max")
    from_learned = learn(learned, fn, settings, rng=seed + 10, closed_loop=loop)
    from_unlearned = learn(unlearned, fn, settings, rng=seed + 10, closed_loop=loop)
    target = from_unlearned.final_cost
    return Figure10Result(
        primitives=tuple(prims), alpha=alpha, from_learned=from_learned, from_unlearned=from_unlearned,
        cost_from_learned=from_learned.initial_cost, cost_from_unlearned=from_unlearned.initial_cost,
        target_cost=target, updates_from_learned=from_learned.updates_to_reach(target),
        updates_from_unlearned=from_unlearned.updates_to_reach(target),
        head_start=from_unlearned.updates_to_reach(from_learned.initial_cost), source=source, settings=settings,
        closed_loop=closed_loop)
