"""Figure 6: the MPC flight in the plane with its predicted horizons and the start and goal postures."""

from __future__ import annotations

from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure

__all__ = ["draw_horizons", "draw_posture", "plot_figure6"]


def draw_posture(ax: Any, state: Any, colour: str, label: str | None = None, size: float = 0.12) -> None:
    """Draw a UAV posture ``(x, y, beta)`` as an arrow (the paper's '>' marker)."""
    x, y, b = (float(v) for v in np.asarray(state)[:3])
    ax.arrow(x, y, size * np.cos(b), size * np.sin(b), width=0.012, head_width=0.06, head_length=0.06,
             color=colour, length_includes_head=True, zorder=5, label=label)


def draw_horizons(ax: Any, predicted: Any, every: int, label: str, **style: Any) -> None:
    """Every ``every``-th MPC predicted horizon in the plane, labelled once.

    Parameters
    ----------
    ax : matplotlib Axes
    predicted : ndarray, shape (n_samples, horizon + 1, 3)
        The predicted ``(x, y, beta)`` of each sample's solve.
    every : int
    label : str
    **style
        Line style, passed to ``Axes.plot`` (colour and transparency are the horizon's).
    """
    for k in range(0, predicted.shape[0], every):
        pred = predicted[k]
        ax.plot(pred[:, 0], pred[:, 1], color=PALETTE["horizon"], alpha=0.5, label=label if k == 0 else None,
                **style)


def plot_figure6(result: Any, *, every: int = 2) -> Any:
    """Draw :class:`~aeroprim.experiments.Figure6Result`: path, horizons (every ``every``-th sample), postures.

    Parameters
    ----------
    result : Figure6Result
    every : int
        Draw every ``every``-th predicted horizon.

    Returns
    -------
    matplotlib.figure.Figure
    """
    run = result.run
    fig, (ax, ax_u) = new_figure(1, 2, width=11.0, height=5.0,
                                 title="Figure 6: MPC flight maneuver from (0, 0, 0) to (1.5, 1.5, 0)")
    draw_horizons(ax, run.predicted_states, every, "predicted horizon (*)", marker="*", ls="", ms=3)
    ax.plot(run.plant_states[:, 0], run.plant_states[:, 1], color=PALETTE["reference"], lw=1.6, label="UAV path")
    draw_posture(ax, run.states[-1], PALETTE["vehicle"], "current posture (red)")
    draw_posture(ax, run.goal, PALETTE["combined"], "desired posture (green)")
    draw_posture(ax, run.start, PALETTE["grey"], "start")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{run.steps} samples of {run.settings.dt:g} s, horizon N = {run.predicted_states.shape[1] - 1}")
    tt = run.t[:-1]
    ax_u.step(tt, run.inputs[:, 0], where="post", label="v [m/s]", color=PALETTE["demo_low"])
    ax_u.step(tt, run.inputs[:, 1], where="post", label="w [rad/s]", color=PALETTE["demo_high"])
    for lim, c in ((run.settings.v_limits, PALETTE["demo_low"]), (run.settings.w_limits, PALETTE["demo_high"])):
        for v in lim:
            ax_u.axhline(v, color=c, lw=0.8, ls="--")
    ax_u.set_xlabel("time t [s]")
    ax_u.set_ylabel("input")
    ax_u.set_title("inputs (dashed: bounds)")
    ax_u.grid(True, alpha=0.3)
    ax_u.legend(fontsize=8)
    return fig
