"""Figure 8: the (1, 1, 0) and (1.5, 1.5, 0) primitives and their combination to (1.25, 1.25, 0)."""

from __future__ import annotations

from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure

__all__ = ["plot_figure8"]


def plot_figure8(result: Any) -> Any:
    """Draw :class:`~aeroprim.experiments.Figure8Result`: the plane, and x, y against time.

    Returns
    -------
    matplotlib.figure.Figure
    """
    a = result.alpha
    g = result.combined_goal
    fig, axes = new_figure(1, 3, width=13.5, height=4.5,
                           title=f"Figure 8: combination of DMPs (alpha = {a[0]:g}, {a[1]:g}) to "
                                 f"({g[0]:g}, {g[1]:g}, {g[2]:g})")
    colours = (PALETTE["demo_low"], PALETTE["demo_high"])
    ax = axes[0]
    for k, (demo, ro, c) in enumerate(zip(result.demo_states, result.rollouts, colours, strict=True)):
        goal = result.goals[k]
        ax.plot(demo[:, 0], demo[:, 1], color=PALETTE["grey"], lw=4.0, alpha=0.35,
                label="MPC demonstrations" if k == 0 else None)
        ax.plot(ro.y[:, 0], ro.y[:, 1], "--", color=c, lw=1.6, label=f"primitive to ({goal[0]:g}, {goal[1]:g}, 0)")
        ax.plot([goal[0]], [goal[1]], "o", color=c)
    cy = np.asarray(result.combined_rollout.y)
    ax.plot(cy[:, 0], cy[:, 1], color=PALETTE["combined"], lw=2.0, label="combined primitive")
    ax.plot([g[0]], [g[1]], "*", color=PALETTE["combined"], ms=12)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("plane")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    t = result.combined_rollout.t
    for i, (ax, name) in enumerate(zip(axes[1:], ("x", "y"), strict=True)):
        for k, (ro, c) in enumerate(zip(result.retimed_rollouts, colours, strict=True)):
            ax.plot(ro.t, ro.y[:, i], "--", color=c, lw=1.5,
                    label=f"primitive to {result.goals[k][i]:g} m (retimed to {result.combined.duration:.2f} s)")
        ax.plot(t, cy[:, i], color=PALETTE["combined"], lw=2.0, label="combined")
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(f"{name} [m]")
        ax.set_title(f"{name}(t)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    return fig
