"""The paper's Figure 8: two 2D-UAV primitives combined in parallel reach a goal between theirs.

Two primitives are imitated from MPC point-stabilization demonstrations (ref. [43]; :func:`uav_demonstrations`)
from (0, 0, 0) to (1, 1, 0) and to (1.5, 1.5, 0), and combined with alpha = (0.5, 0.5) (eq. 25): goal
``sum alpha_i g_i = (1.25, 1.25, 0)``, forcing ``sum alpha_i s_i f_i``. The two MPC flights take different
times, so both primitives are first brought onto a common duration by temporal scaling (``duration``,
alpha-weighted by default); with the shared start the combined trajectory is then exactly the alpha-weighted
sum of the two retimed trajectories.

Each primitive's goal is the MPC's target (the flight stops within 1 cm of it; ``goal_from="demonstration"``
keeps the last flown state instead). The result reports what Figure 8 draws and how feasible the primitives and
the combination are for the unicycle (eq. 34; :func:`aeroprim.systems.check_feasibility`): speed and turn rate
against the MPC's limits, and the lateral velocity ``-x' sin(beta) + y' cos(beta)`` (zero for a path the vehicle
can fly exactly).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_choice, check_int, check_positive, check_probability_simplex
from aeroprim._errors import ShapeError
from aeroprim.primitives import DMP, FORMULATIONS, DMPParams, Rollout, combine_parallel, fit_dmp, rollout_feasibility
from aeroprim.systems import Feasibility

if TYPE_CHECKING:  # at run time imported only when tracking is asked for
    from aeroprim.experiments._figure6_figure9_mpc import Figure9Result

__all__ = ["Figure8Result", "figure8_combination"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
GOALS: tuple[tuple[float, float, float], ...] = ((1.0, 1.0, 0.0), (1.5, 1.5, 0.0))
STATE_NAMES = ("x", "y", "beta")
UNITS = ("m", "m", "rad")


@dataclass(frozen=True, eq=False)
class Figure8Result:
    """Figure 8: the demonstrations, the two primitives, and their combination.

    Attributes
    ----------
    demo_t : tuple of ndarray, each shape (n_i,)
    demo_states : tuple of ndarray, each shape (n_i, 3)
        The demonstrations as flown (``(x, y, beta)``).
    primitives : tuple of DMP
        Imitations of the demonstrations (own durations).
    rollouts : tuple of Rollout
        Each primitive rolled out over its own duration.
    retimed_rollouts : tuple of Rollout
        Each primitive on the combination's duration (what the combination weighs).
    combined : DMP
    combined_rollout : Rollout
    alpha : ndarray, shape (2,)
    goals : ndarray, shape (2, 3)
        The primitives' goals.
    combined_goal : ndarray, shape (3,)
        ``sum alpha_i g_i``: (1.25, 1.25, 0) in the paper.
    final_error : float
        ``||combined_rollout.y[-1] - combined_goal||`` in m (rolled out to ``t_end``).
    weighted_sum_error : float
        ``max |combined_rollout.y - sum alpha_i retimed_rollouts[i].y|`` (rounding for a shared start).
    imitation_rmse : ndarray, shape (2, 3)
        Each stored primitive rolled out from rest against its demonstration, per dimension.
    feasibility : tuple of aeroprim.systems.Feasibility
        Of the primitives' rollouts and of the combination, in that order, against the uav2d's limits.
    provenance : tuple of dict
        Per primitive: how its demonstration was made (the MPC setup and outcome, or the synthetic path).
    tracking : Figure9Result or None
        The combined rollout tracked by MPC (:class:`aeroprim.experiments.Figure9Result`) when asked for.
    """

    demo_t: tuple[FloatArray, ...]
    demo_states: tuple[FloatArray, ...]
    primitives: tuple[DMP, ...]
    rollouts: tuple[Rollout, ...]
    retimed_rollouts: tuple[Rollout, ...]
    combined: DMP
    combined_rollout: Rollout
    alpha: FloatArray
    goals: FloatArray
    combined_goal: FloatArray
    final_error: float
    weighted_sum_error: float
    imitation_rmse: FloatArray
    feasibility: tuple[Feasibility, ...]
    provenance: tuple[dict[str, Any], ...]
    tracking: Figure9Result | None = None

    def summary(self) -> dict[str, Any]:
        """The numbers of Figure 8 as plain data."""
        return {
            "alpha": self.alpha.tolist(),
            "goals": self.goals.tolist(),
            "combined_goal": self.combined_goal.tolist(),
            "combined_final": np.asarray(self.combined_rollout.y[-1]).tolist(),
            "final_error": self.final_error,
            "weighted_sum_error": self.weighted_sum_error,
            "durations": [d.duration for d in self.primitives],
            "combined_duration": self.combined.duration,
            "imitation_rmse": self.imitation_rmse.tolist(),
            "max_speed": [f.check("speed").maximum for f in self.feasibility],
            "max_turn_rate": [f.check("turn_rate").maximum for f in self.feasibility],
            "max_lateral_velocity": [f.check("lateral_velocity").maximum for f in self.feasibility],
            "feasibility": [f"{name}: {f.summary()}" for name, f in zip(
                [*(f"primitive {i + 1}" for i in range(len(self.primitives))), "combined"], self.feasibility,
                strict=True)],
        }


def _demonstrations(goals: Sequence[FloatArray], source: str) -> tuple[list[tuple[FloatArray, FloatArray]],
                                                                       list[dict[str, Any]], list[FloatArray]]:
    if source == "synthetic":
        from aeroprim.io import synthetic_unicycle_demo

        demos = [synthetic_unicycle_demo((float(g[0]), float(g[1]), float(g[2]))) for g in goals]
        prov = [{"kind": "synthetic_unicycle_path", "goal": g.tolist(), "duration": float(d[0][-1])}
                for g, d in zip(goals, demos, strict=True)]
        return demos, prov, [np.asarray(g) for g in goals]
    from aeroprim.experiments._figure6_figure9_mpc import uav_demonstrations

    runs = uav_demonstrations(goals=goals)
    demos = [(np.asarray(r.plant_t), np.asarray(r.plant_states)) for r in runs]
    prov = [{"kind": "mpc_point_stabilization", "mpc": r.settings.to_dict(), "start": r.start.tolist(),
             "goal": r.goal.tolist(), "steps": r.steps, "reached": r.reached, "final_error": r.final_error}
            for r in runs]
    return demos, prov, [np.asarray(r.goal) for r in runs]


def figure8_combination(
    *,
    alpha: ArrayLike = (0.5, 0.5),
    goals: Sequence[ArrayLike] = GOALS,
    source: Literal["mpc", "synthetic"] = "mpc",
    n_basis: int = 10,
    goal_from: Literal["target", "demonstration"] = "target",
    duration: float | Literal["max", "min", "weighted"] = "weighted",
    dt: float = 0.01,
    t_end: float | None = None,
    track: bool = False,
    formulation: str = "ijspeert2013",
    fit_limits: bool = True,
) -> Figure8Result:
    """Run Figure 8: imitate two demonstrations and combine the primitives in parallel.

    Parameters
    ----------
    alpha : array_like, shape (n_goals,)
        Combination weights (> 0, sum 1).
    goals : sequence of array_like, each shape (3,)
        Demonstration goals ``(x, y, beta)`` from the origin.
    source : {"mpc", "synthetic"}
        MPC point stabilization (the paper) or the analytic unicycle path of the PI^2 experiment.
    n_basis : int
        Basis functions per primitive (10 as in the paper's section 3.3).
    goal_from : {"target", "demonstration"}
        Each primitive's goal: the demonstration's target, or its last flown state.
    duration : float or {"max", "min", "weighted"}
        The combination's duration when the demonstrations' differ (see :func:`combine_parallel`).
    dt : float
        Rollout step, s.
    t_end : float, optional
        Roll the combination out until this time (default its duration).
    track : bool
        Also fly the combined rollout with tracking MPC (Figure 9).
    formulation : {"ijspeert2013", "perk2022"}
        The DMP form: ``aeroprim imitate``'s default (Ijspeert 2013) or the paper's Appendix A form.
    fit_limits : bool
        Keep each primitive imitated from an MPC flight within the uav2d limits (``fit_dmp(limits="uav2d")``,
        ``aeroprim imitate``'s default). The synthetic paths are faster than the limits and are fitted without.

    Returns
    -------
    Figure8Result
    """
    check_choice(source, "source", ("mpc", "synthetic"))
    check_choice(goal_from, "goal_from", ("target", "demonstration"))
    check_int(n_basis, "n_basis", minimum=1)
    dt = check_positive(dt, "dt")
    goal_arr = [check_array(g, f"goals[{i}]", shape=(3,)) for i, g in enumerate(goals)]
    a = check_probability_simplex(alpha, "alpha")
    if a.size != len(goal_arr):
        raise ShapeError(f"alpha: expected {len(goal_arr)} weights (one per goal), got {a.size}")
    demos, provenance, targets = _demonstrations(goal_arr, source)
    formulation = check_choice(formulation, "formulation", FORMULATIONS)
    params = DMPParams(n_basis=n_basis, formulation=formulation)  # type: ignore[arg-type]
    prims, rmse = [], []
    for (t, y), target in zip(demos, targets, strict=True):
        # Fitted for the goal it is stored with, so that the error reported is the stored primitive's.
        # The MPC stops within 1 cm of its target: the primitive is asked to arrive there at its duration.
        to_target = goal_from == "target"
        fit = fit_dmp(t, y, params=params, goal=target if to_target else None,
                      terminal_weight=1.0 if to_target else 0.0, state_names=STATE_NAMES, units=UNITS,
                      limits="uav2d" if fit_limits and source == "mpc" else None)
        assert fit.rmse is not None
        rmse.append(fit.rmse)
        prims.append(fit.dmp)
    same = all(p.duration == prims[0].duration for p in prims)
    combined = combine_parallel(prims, a, duration=None if same else duration)
    rollouts = tuple(p.rollout(dt) for p in prims)
    retimed = tuple(p.with_(duration=combined.duration).rollout(dt, t_end=t_end) for p in prims)
    ro = combined.rollout(dt, t_end=t_end)
    weighted = sum(ai * r.y for ai, r in zip(a, retimed, strict=True))
    tracking = None
    if track:
        from aeroprim.experiments._figure6_figure9_mpc import figure9_from_rollout

        tracking = figure9_from_rollout(ro)
    result = Figure8Result(
        demo_t=tuple(d[0] for d in demos), demo_states=tuple(d[1] for d in demos), primitives=tuple(prims),
        rollouts=rollouts, retimed_rollouts=retimed, combined=combined, combined_rollout=ro, alpha=a,
        goals=np.vstack([p.goal for p in prims]), combined_goal=np.asarray(combined.goal),
        final_error=float(np.linalg.norm(ro.y[-1] - combined.goal)),
        weighted_sum_error=float(np.max(np.abs(ro.y - weighted))),
        imitation_rmse=np.vstack(rmse),
        feasibility=tuple(rollout_feasibility(r, "uav2d", state_names=STATE_NAMES) for r in (*rollouts, ro)),
        provenance=tuple(provenance), tracking=tracking,
    )
    logger.info("Figure 8: combined goal %s, final error %.3g m", result.combined_goal.tolist(), result.final_error)
    return result
