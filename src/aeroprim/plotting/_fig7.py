"""Figure 7: the DMP internals for the x-axis (phase, basis activations, forcing term, reproduction)."""

from __future__ import annotations

from typing import Any

from aeroprim.plotting._base import PALETTE, new_figure

__all__ = ["plot_figure7"]


def plot_figure7(result: Any) -> Any:
    """Draw :class:`~aeroprim.experiments.Figure7Result` as a 2 x 2 grid.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = new_figure(2, 2, width=11.0, height=7.0, title="Figure 7: DMP internals for the x-axis")
    t = result.t
    ax = axes[0, 0]
    ax.plot(t, result.demo, color=PALETTE["reference"], lw=2.0, label="demonstration (MPC)")
    ax.plot(t, result.reproduction, "--", color=PALETTE["vehicle"], lw=1.5,
            label=f"DMP reproduction (RMSE {result.rmse:.2e} m)")
    ax.set_ylabel("x [m]")
    ax.set_title("trajectory")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    ax.plot(t, result.phase, color=PALETTE["demo_low"])
    ax.set_ylabel("phase x_c [-]")
    ax.set_title("canonical system (phase)")
    ax = axes[1, 0]
    ax.plot(t, result.basis, lw=1.0)
    ax.set_ylabel("normalized activation psi_i [-]")
    ax.set_title(f"{result.basis.shape[1]} basis functions")
    ax = axes[1, 1]
    ax.plot(t, result.forcing_target, color=PALETTE["reference"], lw=2.0,
            label="target (demonstration, its own start velocity)")
    ax.plot(t, result.forcing_fit, "--", color=PALETTE["vehicle"], lw=1.5, label="fitted (stored primitive, from rest)")
    where = "tau y' = z + f" if result.fit.dmp.params.formulation == "perk2022" else "tau z' = ... + f"
    ax.set_ylabel("forcing term f [m]")
    ax.set_title(f"forcing term ({where})")
    ax.legend(fontsize=8)
    for a in axes.ravel():
        a.set_xlabel("time t [s]")
        a.grid(True, alpha=0.3)
    return fig
