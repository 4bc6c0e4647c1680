"""Figure 9: tracking MPC following the combined trajectory (the UAV drawn as squares)."""

from __future__ import annotations

from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure
from aeroprim.plotting._fig6 import draw_horizons

__all__ = ["plot_figure9"]


def plot_figure9(result: Any, *, every: int = 3) -> Any:
    """Draw :class:`~aeroprim.experiments.Figure9Result`: reference and flight in the plane, errors in time.

    Parameters
    ----------
    result : Figure9Result
    every : int
        Draw the vehicle every ``every``-th sample.

    Returns
    -------
    matplotlib.figure.Figure
    """
    tr = result.tracking
    fig, (ax, ax_e) = new_figure(1, 2, width=11.5, height=4.8,
                                 title="Figure 9: MPC to follow a new (combined) trajectory")
    ref = result.reference_states
    ax.plot(ref[:, 0], ref[:, 1], color=PALETTE["reference"], lw=1.5, label="combined primitive (reference)")
    draw_horizons(ax, tr.predicted_states, every, "predicted horizons", lw=0.8)
    ax.plot(tr.plant_states[:, 0], tr.plant_states[:, 1], color=PALETTE["vehicle"], lw=1.2, label="UAV path")
    ax.plot(tr.states[:, 0], tr.states[:, 1], "s", mfc="none", color=PALETTE["vehicle"], ms=6,
            label="UAV at the MPC samples")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{tr.steps} samples of {tr.settings.dt:g} s, horizon N = {tr.predicted_states.shape[1] - 1}")
    err = tr.errors
    ax_e.plot(tr.t, 100 * err[:, 0], label="x error [cm]", color=PALETTE["demo_low"])
    ax_e.plot(tr.t, 100 * err[:, 1], label="y error [cm]", color=PALETTE["demo_high"])
    ax_e.plot(tr.t, np.degrees(err[:, 2]), label="beta error [deg]", color=PALETTE["combined"])
    ax_e.axhline(0.0, color=PALETTE["grey"], lw=0.8)
    ax_e.set_xlabel("time t [s]")
    ax_e.set_ylabel("tracking error [cm, deg]")
    ax_e.set_title(f"errors (position RMSE {100 * tr.position_rmse:.2f} cm)")
    ax_e.grid(True, alpha=0.3)
    ax_e.legend(fontsize=8)
    return fig
