"""Figure 12: learning curve of the combined primitive, started from learned and from un-learned primitives."""

from __future__ import annotations

from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure
from aeroprim.plotting._fig11 import _cost_label

__all__ = ["plot_figure12"]


def plot_figure12(result: Any) -> Any:
    """Draw both learning curves of the combination (log scale) with the transfer numbers.

    Returns
    -------
    matplotlib.figure.Figure
    """
    a = result.alpha
    goal = result.from_learned.dmp.goal
    fig, ax = new_figure(width=8.0, height=4.5,
                         title=f"Figure 12: learning curve for a combined primitive (alpha = {a[0]:g}, {a[1]:g}; "
                               f"goal ({goal[0]:.2f}, {goal[1]:.2f}))")
    for res, colour, label in ((result.from_learned, PALETTE["combined"], "combination of learned primitives"),
                               (result.from_unlearned, PALETTE["grey"], "combination of un-learned primitives")):
        ax.plot(np.arange(res.curve.size), res.curve, color=colour, lw=1.8, label=label)
    ax.axhline(result.target_cost, color=PALETTE["reference"], lw=0.8, ls=":",
               label=f"un-learned run's final cost (reached after {result.updates_from_learned} vs "
                     f"{result.updates_from_unlearned} updates)")
    ax.set_yscale("log")
    ax.set_xlabel("update [-]")
    ax.set_ylabel(_cost_label(result))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig
