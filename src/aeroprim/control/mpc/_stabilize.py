"""Closed-loop point stabilization of the 2D UAV with MPC (the demonstrations of the paper's Figure 6)."""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array
from aeroprim._errors import SolverError, ValidationError
from aeroprim.control.mpc._loop import LoopRecorder, SolveStats
from aeroprim.control.mpc._nlp import MultipleShootingMPC
from aeroprim.control.mpc._plant import Plant, check_in_bounds
from aeroprim.control.mpc._settings import MPCSettings
from aeroprim.systems import Unicycle2D

__all__ = ["StabilizationResult", "stabilize"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class StabilizationResult(SolveStats):
    """A closed-loop MPC run from ``start`` towards ``goal``; ``n`` samples were taken.

    Attributes
    ----------
    t : ndarray, shape (n + 1,)
        Sample times in s.
    states : ndarray, shape (n + 1, 3)
        Plant states ``(x, y, beta)`` at the samples.
    inputs : ndarray, shape (n, 2)
        Applied inputs ``(v, w)``; ``inputs[k]`` is held on ``[t[k], t[k+1])``.
    predicted_states : ndarray, shape (n, N + 1, 3)
        The MPC's predicted state horizon at every sample (Figure 6 draws them).
    predicted_inputs : ndarray, shape (n, N, 2)
    solve_times : ndarray, shape (n,)
        Wall time of each IPOPT call in s.
    iterations : ndarray of int, shape (n,)
    costs : ndarray, shape (n,)
        Optimal objective at each sample.
    plant_t : ndarray, shape (n * plant_substeps + 1,)
    plant_states : ndarray, shape (n * plant_substeps + 1, 3)
        The plant's trajectory on its fine integration grid.
    start, goal : ndarray, shape (3,)
    reached : bool
        ``||states[-1] - goal|| <= goal_tolerance``.
    settings : MPCSettings
    """

    t: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    predicted_states: np.ndarray
    predicted_inputs: np.ndarray
    solve_times: np.ndarray
    iterations: np.ndarray
    costs: np.ndarray
    plant_t: np.ndarray
    plant_states: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    reached: bool
    settings: MPCSettings

    @property
    def final_state(self) -> np.ndarray:
        """Last plant state, shape (3,)."""
        return self.states[-1]

    @property
    def final_error(self) -> float:
        """Euclidean norm of ``final_state - goal`` (all three states)."""
        return float(np.linalg.norm(self.states[-1] - self.goal))


def stabilize(
    start: ArrayLike = (0.0, 0.0, 0.0),
    goal: ArrayLike = (1.5, 1.5, 0.0),
    settings: MPCSettings | None = None,
    *,
    system: Unicycle2D | None = None,
) -> StabilizationResult:
    """Drive the 2D UAV from ``start`` to ``goal`` with multiple-shooting MPC (ref. [43] of the paper).

    At every sample the NLP is solved from the measured state, the first input is held for ``dt`` on the
    plant (RK4, ``settings.plant_substeps`` steps), and the next solve starts from the shifted solution.
    The loop stops when ``||x - goal|| <= settings.goal_tolerance`` or after ``settings.max_time``.

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        ``(x, y, beta)`` in m, m, rad; both must lie within the state bounds.
    settings : MPCSettings, optional
        Defaults to the reference setup (``MPCSettings()``).
    system : Unicycle2D, optional
        The plant; by default a unicycle with the MPC's input limits.

    Returns
    -------
    StabilizationResult

    Raises
    ------
    ValidationError
        ``start`` or ``goal`` outside the state bounds (the problem could not be feasible).
    SolverError
        IPOPT failed at some sample (e.g. ``Infeasible_Problem_Detected`` with a terminal constraint that
        the horizon cannot reach, unless ``settings.relax_terminal``); carries IPOPT's status.
    """
    cfg = MPCSettings() if settings is None else settings
    if not isinstance(cfg, MPCSettings):
        raise ValidationError(f"settings: expected MPCSettings or None, got {type(cfg).__name__}")
    x = check_array(start, "start", shape=(3,))
    g = check_array(goal, "goal", shape=(3,))
    check_in_bounds(g, "goal", cfg)
    check_in_bounds(x, "start", cfg)
    mpc = MultipleShootingMPC(cfg)
    relaxed: MultipleShootingMPC | None = None
    loop = LoopRecorder(Plant(cfg, system), x)
    u_prev = np.zeros(2)
    for _ in range(cfg.max_steps):
        if np.linalg.norm(loop.x - g) <= cfg.goal_tolerance:
            break
        try:
            sol = mpc.solve(loop.x, g, u_prev=u_prev)
        except SolverError as exc:
            if not (cfg.terminal_constraint and cfg.relax_terminal):
                raise
            if relaxed is None:
                relaxed = MultipleShootingMPC(replace(cfg, terminal_constraint=False))
            logger.info("terminal constraint not met from %s (%s); this sample uses the terminal weight",
                        np.round(loop.x, 4).tolist(), exc.status)
            sol = relaxed.solve(loop.x, g, u_prev=u_prev)
        u_prev = loop.apply(sol)
    n, x = loop.n, loop.x
    reached = bool(np.linalg.norm(x - g) <= cfg.goal_tolerance)
    logger.info("MPC stabilization: %d samples, reached=%s, final error %.3g", n, reached, np.linalg.norm(x - g))
    return StabilizationResult(
        t=np.arange(n + 1) * cfg.dt,
        plant_t=np.arange(n * cfg.plant_substeps + 1) / cfg.plant_substeps * cfg.dt,
        **loop.arrays(cfg.horizon),
        start=check_array(start, "start", shape=(3,)),
        goal=g,
        reached=reached,
        settings=cfg,
    )
