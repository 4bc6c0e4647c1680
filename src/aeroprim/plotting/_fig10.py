"""Figure 10: the PI^2-learned flight maneuver to (1.5, 1.5): x and y against time, and the path."""

from __future__ import annotations

from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure

__all__ = ["plot_figure10"]


def plot_figure10(result: Any) -> Any:
    """Draw the first primitive of :class:`~aeroprim.experiments.Figure10Result` before and after PI^2 (and, when
    learned through the closed loop, the learned maneuver as the UAV flies it, with its heading).

    Returns
    -------
    matplotlib.figure.Figure
    """
    p = result.primitives[0]
    res = p.learning
    fig, axes = new_figure(1, 3, width=13.0, height=4.2,
                           title=f"Figure 10: flight maneuver to ({p.goal[0]:g}, {p.goal[1]:g}) learned by PI^2 "
                                 f"({res.n_updates} updates, {res.settings.n_rollouts} rollouts, "
                                 f"{res.dmp.n_basis} basis functions)")
    for i, (ax, name) in enumerate(zip(axes[:2], ("x", "y"), strict=True)):
        ax.plot(p.demo_t, p.demo_states[:, i], color=PALETTE["grey"], lw=3.0, alpha=0.5,
                label=f"demonstration ({result.source})")
        ax.plot(p.t, p.y_initial[:, i], "--", color=PALETTE["demo_low"], lw=1.5, label="imitated (before PI^2)")
        ax.plot(p.t, p.y_learned[:, i], color=PALETTE["vehicle"], lw=1.8, label="learned (after PI^2)")
        if p.flown_learned is not None:
            ax.plot(p.t, p.flown_learned[:, i], ":", color=PALETTE["reference"], lw=1.4,
                    label="learned, flown by the UAV (IO lin.)")
        ax.axhline(p.goal[i], color=PALETTE["combined"], lw=0.8, ls=":")
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(f"{name} [m]")
        ax.set_title(f"{name}(t)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")
    ax = axes[2]
    ax.plot(p.demo_states[:, 0], p.demo_states[:, 1], color=PALETTE["grey"], lw=3.0, alpha=0.5)
    ax.plot(p.y_initial[:, 0], p.y_initial[:, 1], "--", color=PALETTE["demo_low"], lw=1.5)
    ax.plot(p.y_learned[:, 0], p.y_learned[:, 1], color=PALETTE["vehicle"], lw=1.8)
    if p.flown_learned is not None:
        ax.plot(p.flown_learned[:, 0], p.flown_learned[:, 1], ":", color=PALETTE["reference"], lw=1.4)
        step = max(1, p.t.size // 12)  # the flown heading, every ~1/12 of the maneuver
        b = p.flown_learned[::step, 2]
        ax.quiver(p.flown_learned[::step, 0], p.flown_learned[::step, 1], np.cos(b), np.sin(b), angles="xy",
                  scale_units="xy", scale=8.0, width=0.006, color=PALETTE["horizon"], zorder=3,
                  label="flown heading (UAV, IO lin.)")
    ax.plot([p.goal[0]], [p.goal[1]], "o", color=PALETTE["combined"], label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("path")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig
