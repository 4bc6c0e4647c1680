"""Figures of the beyond-the-paper quadrotor entries of ``reproduce``: the PX4 hop and the synthesized maneuver.

Each shows the 3-D path (what was commanded and what RotorPy flew), the tracking error and the tilt over time.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE

__all__ = ["plot_beyond_quadrotor_hop", "plot_beyond_quadrotor_synthesis"]


def _layout(title: str) -> tuple[Any, Any, Any, Any]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12.0, 5.2), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1.0))
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    ax_e = fig.add_subplot(grid[0, 1])
    ax_t = fig.add_subplot(grid[1, 1], sharex=ax_e)
    fig.suptitle(title, fontsize=11)
    ax3.set_xlabel("x (east) [m]")
    ax3.set_ylabel("y (north) [m]")
    ax3.set_zlabel("z (up) [m]")
    ax_e.set_ylabel("tracking error [cm]")
    ax_t.set_ylabel("tilt [deg]")
    ax_t.set_xlabel("time t [s]")
    for ax in (ax_e, ax_t):
        ax.grid(True, alpha=0.3)
    return fig, ax3, ax_e, ax_t


def _flight_lines(ax3: Any, ax_e: Any, ax_t: Any, flight: Any, label: str, color: str, ls: str = "-") -> None:
    if ax3 is not None:
        pos = flight.position
        ax3.plot(pos[:, 0], pos[:, 1], pos[:, 2], ls, color=color, lw=1.8, label=f"{label} (flown in RotorPy)")
    ax_e.plot(flight.t, 100.0 * flight.error, ls, color=color, lw=1.3,
              label=f"{label}: RMSE {100 * flight.rmse:.2f} cm, max {100 * flight.max_error:.2f} cm")
    ax_t.plot(flight.t, np.degrees(flight.tilt), ls, color=color, lw=1.3,
              label=f"{label}: max {math.degrees(flight.max_tilt):.1f} deg, {flight.exit_status}")


def plot_beyond_quadrotor_hop(result: Any) -> Any:
    """The PX4 hop: as the pilot flew it, re-targeted, and flown by the Crazyflie in RotorPy in wind.

    Parameters
    ----------
    result : aeroprim.experiments.QuadrotorHopResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    f = result.flight
    fig, ax3, ax_e, ax_t = _layout(f"Beyond the paper: the PX4 hop ({result.log.name}, {result.window} s) "
                                   f"re-targeted by +1 m east, +1 m up\nflown by a Crazyflie in RotorPy, "
                                   f"{f.wind.describe()}")
    demo = result.demo.y
    ax3.plot(demo[:, 0], demo[:, 1], demo[:, 2], color=PALETTE["grey"], lw=1.4, label="PX4 log, as flown (ENU)")
    ref = result.commanded.y
    ax3.plot(ref[:, 0], ref[:, 1], ref[:, 2], color=PALETTE["reference"], lw=1.4, label="re-targeted primitive")
    _flight_lines(ax3, ax_e, ax_t, f, "Crazyflie", PALETTE["vehicle"], ":")
    ax3.scatter(*result.goal[:3], color=PALETTE["combined"], s=30, label="new goal")
    for ax in (ax_e, ax_t):
        ax.axvline(f.maneuver_end, color=PALETTE["grey"], lw=0.8, ls="--")
        ax.legend(fontsize=8, loc="upper left")
    ax3.legend(fontsize=8, loc="upper left")
    ax3.set_aspect("equal")
    return fig


def plot_beyond_quadrotor_synthesis(result: Any) -> Any:
    """The synthesized maneuver beside the library it came from and RotorPy's MinSnap to the same goal.

    Parameters
    ----------
    result : aeroprim.experiments.QuadrotorSynthesisResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    f = result.flight
    g = result.goal
    fig, ax3, ax_e, ax_t = _layout(f"Beyond the paper: synthesized to ({g[0]:g}, {g[1]:g}, {g[2]:g}) m, yaw "
                                   f"{g[3]:g} rad from {len(result.library_goals)} minimum-snap primitives\n"
                                   f"flown by a Crazyflie in RotorPy beside RotorPy's MinSnap to the same goal")
    for i, path in enumerate(result.library_paths):
        ax3.plot(path[:, 0], path[:, 1], path[:, 2], color=PALETTE["grey"], lw=0.8, alpha=0.6,
                 label="library primitives" if i == 0 else None)
    ref = result.commanded.y
    ax3.plot(ref[:, 0], ref[:, 1], ref[:, 2], color=PALETTE["reference"], lw=1.4, label="synthesized primitive")
    _flight_lines(ax3, ax_e, ax_t, f, "aeroprim, wind", PALETTE["vehicle"], ":")
    _flight_lines(ax3, ax_e, ax_t, result.minsnap_flight, "MinSnap, wind", PALETTE["demo_low"], "--")
    _flight_lines(None, ax_e, ax_t, result.calm_flight, "aeroprim, no wind", PALETTE["demo_high"], "-")
    _flight_lines(None, ax_e, ax_t, result.minsnap_calm_flight, "MinSnap, no wind", PALETTE["horizon"], "-.")
    ax3.scatter(*g[:3], color=PALETTE["combined"], s=30, label="goal")
    for ax in (ax_e, ax_t):
        ax.axvline(f.maneuver_end, color=PALETTE["grey"], lw=0.8, ls="--")
        ax.legend(fontsize=7, loc="upper right")
    ax_e.set_title(f"same gusts for both (seed {result.seed}): {f.wind.describe()}", fontsize=8)
    ax3.legend(fontsize=8, loc="upper left")
    ax3.set_aspect("equal")
    return fig
