"""Figure 11: PI^2 learning curves of the two flight-maneuver primitives."""

from __future__ import annotations

from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure

__all__ = ["plot_figure11"]


def _cost_label(result: Any) -> str:
    """The y label: what the learning curve's cost is of (the UAV's flight, or the DMP rollout)."""
    if getattr(result, "closed_loop", False):
        return "cost J of the noiseless rollout as flown (eq. 47 scaled) [-]"
    return "cost J of the noiseless rollout (eq. 47) [-]"


def plot_figure11(result: Any) -> Any:
    """Draw the noiseless-rollout cost against the update for each primitive (log scale).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = new_figure(width=8.0, height=4.5, title="Figure 11: learning curves for flight maneuver primitives")
    colours = (PALETTE["demo_high"], PALETTE["demo_low"])
    for p, c in zip(result.primitives, colours, strict=False):
        curve = p.learning.curve
        ax.plot(np.arange(curve.size), curve, color=c, lw=1.8, label=f"primitive to ({p.goal[0]:g}, {p.goal[1]:g})")
    ax.set_yscale("log")
    ax.set_xlabel("update [-]")
    ax.set_ylabel(_cost_label(result))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig
