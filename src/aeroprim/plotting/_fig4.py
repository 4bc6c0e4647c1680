"""Figure 4: pitch and travel of the two demonstrations, the combined reference and the helicopter's flight."""

from __future__ import annotations

from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure

__all__ = ["plot_figure4"]


def plot_figure4(result: Any) -> Any:
    """Draw :class:`~aeroprim.experiments.Figure4Result` (pitch and travel against time).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_p, ax_t) = new_figure(1, 2, width=11.0, height=4.2,
                                   title="Figure 4: tracking of pitch (alpha) and travel (gamma) of a combined "
                                         "primitive")
    t_demo = result.demo_t
    demos = np.degrees(result.demos)
    cl = result.closed_loop
    ref = np.degrees(result.reference.y)
    colours = (PALETTE["demo_low"], PALETTE["demo_high"])
    for i, ax in enumerate((ax_p, ax_t)):
        for k in range(2):
            goal = demos[k, -1, 0]
            ax.plot(t_demo, demos[k, :, i], "--", color=colours[k], lw=1.2,
                    label=f"primitive to {goal:.1f} deg pitch")
        ax.plot(result.reference.t, ref[:, i], color=PALETTE["reference"], lw=1.6,
                label=f"combined reference (alpha = {result.alpha[0]:.3f}, {result.alpha[1]:.3f})")
        ax.plot(cl.t, np.degrees(cl.x[:, i]), ":", color=PALETTE["vehicle"], lw=2.0, label="helicopter")
        ax.set_xlabel("time t [s]")
        ax.grid(True, alpha=0.3)
    ax_p.axhline(result.reference_peak_deg, color=PALETTE["grey"], lw=0.8)
    ax_p.annotate(f"peak {result.reference_peak_deg:.1f} deg", (t_demo[-1], result.reference_peak_deg),
                  xytext=(-5, 4), textcoords="offset points", ha="right", fontsize=9)
    ax_p.set_ylabel("pitch alpha [deg]")
    ax_p.set_title("pitch")
    ax_t.set_ylabel("travel gamma [deg]")
    ax_t.set_title("travel")
    ax_p.legend(fontsize=8, loc="lower right")
    return fig
