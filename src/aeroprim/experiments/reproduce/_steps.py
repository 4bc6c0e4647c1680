"""The figures of the ``reproduce`` pipeline: each step runs its experiment and measures its numbers.

Steps share intermediate results through :class:`PipelineContext` (Figure 7 imitates Figure 8's flight to
(1.5, 1.5, 0), Figure 9 flies Figure 8's combination, ...), so that ``only=("fig9",)`` still computes what Figure 9
needs but reports and draws only Figure 9.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim.experiments._figure4_helicopter import Figure4Result, figure4_helicopter
from aeroprim.experiments._figure6_figure9_mpc import (
    Figure6Result,
    Figure9Result,
    figure6_point_stabilization,
    figure9_from_rollout,
)
from aeroprim.experiments._figure7_dmp_internals import Figure7Result, figure7_dmp_internals
from aeroprim.experiments._figure8_combination import Figure8Result, figure8_combination
from aeroprim.experiments._figure10_pi2_transfer import Figure10Result, figure10_pi2_transfer
from aeroprim.experiments.reproduce._settings import ReproduceSettings
from aeroprim.experiments.reproduce._types import FigureResult
from aeroprim.learning import LearningResult
from aeroprim.primitives import DMP

__all__ = ["PipelineContext", "Step", "step_fig4", "step_fig6", "step_fig7", "step_fig8", "step_fig9", "step_fig10",
           "step_fig11", "step_fig12"]


#: A figure's step: run (or reuse) its experiment, measure its numbers.
Step = Callable[["PipelineContext"], tuple[FigureResult, dict[str, Any]]]


class PipelineContext:
    """Caches the experiments' results of one run so that each is computed once.

    Parameters
    ----------
    settings : ReproduceSettings
    seed : int
    px4_log : str or Path, optional
        The PX4 log of the beyond-the-paper hop (default: looked for, see
        :func:`aeroprim.experiments._beyond_quadrotor.find_px4_log`).
    """

    def __init__(self, settings: ReproduceSettings, seed: int, px4_log: str | Path | None = None) -> None:
        self.settings = settings
        self.seed = seed
        self.px4_log = px4_log
        self._cache: dict[str, Any] = {}

    def once(self, key: str, make: Callable[[], Any]) -> Any:
        """``make()`` the first time ``key`` is asked for, the cached value afterwards."""
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def fig4(self) -> Figure4Result:
        """The Figure 4 helicopter scenario."""
        s = self.settings
        result: Figure4Result = self.once(
            "fig4", lambda: figure4_helicopter(dt=s.helicopter_dt, n_basis=s.helicopter_n_basis)
        )
        return result

    def fig6(self) -> Figure6Result:
        """The Figure 6 MPC flight (the reference setup of ref. [43])."""
        result: Figure6Result = self.once("fig6", figure6_point_stabilization)
        return result

    def fig7(self) -> Figure7Result:
        """Figure 7: the DMP imitating the flight to Figure 6's goal (1.5, 1.5, 0), x-axis internals.

        The flight is Figure 8's demonstration (the default MPC preset, which ramps up from rest), not Figure 6's
        ref. [43] flight, which starts at full speed: a primitive starts from rest, as ``aeroprim imitate`` fits it.
        """
        fig8 = self.fig8()
        i = int(np.argmin([np.linalg.norm(d[-1, :2] - (1.5, 1.5)) for d in fig8.demo_states]))
        n = self.settings.dmp_n_basis
        result: Figure7Result = self.once("fig7", lambda: figure7_dmp_internals(
            fig8.demo_t[i], fig8.demo_states[i], n_basis=n, goal=np.asarray(fig8.goals[i]), limits="uav2d"))
        return result

    def fig8(self) -> Figure8Result:
        """Figure 8: primitives to (1, 1, 0) and (1.5, 1.5, 0) combined with alpha = (0.5, 0.5)."""
        n = self.settings.dmp_n_basis
        result: Figure8Result = self.once("fig8", lambda: figure8_combination(n_basis=n))
        return result

    def fig9(self) -> Figure9Result:
        """Figure 9: tracking MPC following Figure 8's combined rollout."""
        ro = self.fig8().combined_rollout
        result: Figure9Result = self.once("fig9", lambda: figure9_from_rollout(ro))
        return result

    def pi2(self) -> Figure10Result:
        """Figures 10-12: PI^2 on the two primitives and on their combinations (seeded by the run's seed)."""
        s = self.settings
        result: Figure10Result = self.once("pi2", lambda: figure10_pi2_transfer(
            s.pi2_updates, n_rollouts=s.pi2_rollouts, n_reuse=s.pi2_reuse, n_basis=s.dmp_n_basis, seed=self.seed))
        return result


def _feasibility(dmps: dict[str, DMP], system: str) -> dict[str, Any]:
    """Per primitive: the one-line verdict (shown in the report) and the full check (kept in results.json)."""
    from aeroprim.primitives import primitive_feasibility

    verdicts = {name: primitive_feasibility(d, system) for name, d in dmps.items()}
    return {"feasibility": [f"{name}: {f.summary()}" for name, f in verdicts.items()],
            "feasibility_detail": {name: f.to_dict() for name, f in verdicts.items()}}


def _flown(dmps: dict[str, DMP], cost: Any, dt: float) -> dict[str, Any]:
    """Each primitive flown by the UAV under IO linearization: DMP-only and flown cost (``cost``, the one it was
    learned with), tracking error."""
    from aeroprim.experiments._flight_check import flight_check

    out: dict[str, Any] = {}
    for name, d in dmps.items():
        fc = flight_check(d, cost, dt=dt)
        out[f"{name}_dmp_cost"] = fc.dmp_cost
        out[f"{name}_flown_cost"] = fc.flown_cost
        out[f"{name}_flown_tracking_rmse_m"] = fc.tracking_rmse
        out[f"{name}_flown_max_tracking_error_m"] = fc.max_tracking_error
        out[f"{name}_flown_final_error_m"] = fc.final_error
        out[f"{name}_flown_heading_rmse_rad"] = fc.heading_rmse
    return out


def _deg(x: Any) -> Any:
    return np.degrees(np.asarray(x, dtype=np.float64))


def step_fig4(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 4: its experiment's result and the numbers measured for it."""
    r = ctx.fig4()
    numbers: dict[str, Any] = dict(r.summary())
    numbers["demo_start_pitch_deg"] = _deg(r.demos[:, 0, 0])
    numbers["demo_final_pitch_deg"] = _deg(r.demos[:, -1, 0])
    numbers["demo_final_travel_deg"] = _deg(r.demos[:, -1, 1])
    numbers["primitive_goal_pitch_deg"] = _deg([d.goal[0] for d in r.dmps])
    numbers["demo_fit_rmse_deg"] = _deg(r.demo_fit_rmse)
    numbers["n_basis"] = r.combined.n_basis
    numbers["duration_s"] = r.combined.duration
    numbers.update(_feasibility({**{f"primitive {i + 1}": d for i, d in enumerate(r.dmps)},
                                 "combined": r.combined}, "helicopter"))
    return r, numbers


def step_fig6(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 6: its experiment's result and the numbers measured for it."""
    r = ctx.fig6()
    run = r.run
    numbers = {
        "start": run.start,
        "goal": run.goal,
        "reached": run.reached,
        "final_state": run.final_state,
        "final_error": run.final_error,
        "steps": run.steps,
        "duration_s": r.duration,
        "horizon_points": int(run.predicted_states.shape[1]),
        "settings": run.settings.to_dict(),
        "max_abs_v": float(np.max(np.abs(run.inputs[:, 0]))),
        "max_abs_w": float(np.max(np.abs(run.inputs[:, 1]))),
    }
    return r, numbers


def step_fig7(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 7: its experiment's result and the numbers measured for it."""
    r = ctx.fig7()
    numbers = {
        "n_basis": int(r.weights.size),
        "rmse_m": r.rmse,
        "max_error_m": float(np.max(np.abs(r.reproduction - r.demo))),
        "forcing_fit_rmse": float(np.sqrt(np.mean((r.forcing_fit - r.forcing_target) ** 2))),
        "final_phase": float(r.phase[-1]),
        "weights": r.weights,
        "demo_goal_m": float(r.demo[-1]),
        "duration_s": float(r.t[-1] - r.t[0]),
        "imitation_rmse": r.fit.rmse,
        "imitation_error_of": "the stored primitive rolled out from rest on the demonstration's times",
        **_feasibility({"primitive": r.fit.dmp}, "uav2d"),
    }
    return r, numbers


def step_fig8(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 8: its experiment's result and the numbers measured for it."""
    r = ctx.fig8()
    numbers: dict[str, Any] = dict(r.summary())
    numbers["demo_final_states"] = [d[-1] for d in r.demo_states]
    numbers["feasibility_detail"] = {name: f.to_dict() for name, f in zip(
        ("primitive 1", "primitive 2", "combined"), r.feasibility, strict=False)}
    return r, numbers


def step_fig9(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 9: its experiment's result and the numbers measured for it."""
    r = ctx.fig9()
    tr = r.tracking
    numbers = {
        "final_state": tr.states[-1],
        "reference_final_state": r.reference_states[-1],
        "rmse": r.rmse,
        "max_error": r.max_error,
        "position_rmse_m": tr.position_rmse,
        "max_position_error_m": tr.max_position_error,
        "steps": tr.steps,
        "settings": tr.settings.to_dict(),
        "max_abs_v": float(np.max(np.abs(tr.inputs[:, 0]))),
        "max_abs_w": float(np.max(np.abs(tr.inputs[:, 1]))),
    }
    return r, numbers


def _learning_numbers(res: LearningResult) -> dict[str, Any]:
    return {
        "n_updates": res.n_updates,
        "n_rollouts": res.settings.n_rollouts,
        "n_reuse": res.settings.n_reuse,
        "n_basis": res.dmp.n_basis,
        "reused_per_update": np.sum(res.reused, axis=1),
        "initial_cost": res.initial_cost,
        "final_cost": res.final_cost,
        "curve": res.curve,
    }


def step_fig10(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 10: its experiment's result and the numbers measured for it."""
    r = ctx.pi2()
    p = r.primitives[0]
    numbers = {"goal": p.goal, "source": r.source, **_learning_numbers(p.learning),
               "closed_loop": r.closed_loop, "chosen_update": p.chosen_update,
               "imitation_rmse": p.fit_rmse,
               "final_state_initial": p.y_initial[-1], "final_state_learned": p.y_learned[-1],
               "duration_s": float(p.t[-1]),
               **_feasibility({"initial": p.learning.initial_dmp, "learned": p.learned}, "uav2d"),
               **_flown({"initial": p.learning.initial_dmp, "learned": p.learned}, p.cost, r.settings.dt)}
    return r, numbers


def step_fig11(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 11: its experiment's result and the numbers measured for it."""
    r = ctx.pi2()
    numbers: dict[str, Any] = {}
    for p in r.primitives:
        tag = "goal_" + "_".join(f"{v:g}" for v in p.goal[:2])
        numbers[f"{tag}_initial_cost"] = p.learning.initial_cost
        numbers[f"{tag}_final_cost"] = p.learning.final_cost
        numbers[f"{tag}_chosen_update"] = p.chosen_update
        numbers[f"{tag}_chosen_cost"] = float(p.learning.curve[p.chosen_update]) if p.chosen_update is not None \
            else None
        numbers[f"{tag}_curve"] = p.learning.curve
    return r, numbers


def step_fig12(ctx: PipelineContext) -> tuple[FigureResult, dict[str, Any]]:
    """Figure 12: its experiment's result and the numbers measured for it."""
    r = ctx.pi2()
    numbers: dict[str, Any] = dict(r.summary())
    numbers["alpha"] = r.alpha
    numbers["combined_goal"] = r.from_learned.dmp.goal
    numbers["curve_from_learned"] = r.from_learned.curve
    numbers["curve_from_unlearned"] = r.from_unlearned.curve
    further = r.from_learned.dmp if r.chosen_from_learned is None else r.chosen_from_learned[0]
    unlearned = r.from_unlearned.dmp if r.chosen_from_unlearned is None else r.chosen_from_unlearned[0]
    numbers["chosen_update_from_learned"] = None if r.chosen_from_learned is None else r.chosen_from_learned[1]
    numbers["chosen_update_from_unlearned"] = None if r.chosen_from_unlearned is None else r.chosen_from_unlearned[1]
    numbers.update(_feasibility({"learned primitives combined": r.from_learned.initial_dmp,
                                 "that combination learned further": further,
                                 "imitations combined, then learned": unlearned}, "uav2d"))
    numbers.update(_flown({"combined_learned": r.from_learned.initial_dmp,
                           "combined_learned_further": further,
                           "combined_unlearned_learned": unlearned}, r.combined_cost, r.settings.dt))
    return r, numbers
