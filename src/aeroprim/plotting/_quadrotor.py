"""A RotorPy flight: the path in 3-D (commanded and flown), the tracking error and the tilt over time."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, save_png

__all__ = ["flight_figure", "plot_flight"]


def plot_flight(flight: Any, path: str | Path, title: str | None = None) -> Path:
    """Write :func:`flight_figure` as a PNG.

    Parameters
    ----------
    flight : aeroprim.sim.Flight
    path : str or Path
    title : str, optional

    Returns
    -------
    Path
    """
    return save_png(flight_figure(flight, title), path)


def flight_figure(flight: Any, title: str | None = None) -> Any:
    """Draw an :class:`aeroprim.sim.Flight`: 3-D path, tracking error and tilt.

    Parameters
    ----------
    flight : aeroprim.sim.Flight
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.3, 1.0))
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    ax_e = fig.add_subplot(grid[0, 1])
    ax_t = fig.add_subplot(grid[1, 1], sharex=ax_e)
    ref, pos = flight.reference, flight.position
    ax3.plot(ref[:, 0], ref[:, 1], ref[:, 2], color=PALETTE["reference"], lw=1.6, label="commanded")
    ax3.plot(pos[:, 0], pos[:, 1], pos[:, 2], ":", color=PALETTE["vehicle"], lw=2.0, label="flown (RotorPy)")
    ax3.scatter(*ref[0], color=PALETTE["demo_low"], s=25, label="start")
    ax3.scatter(*ref[-1], color=PALETTE["combined"], s=25, label="goal")
    ax3.set_xlabel("x (east) [m]")
    ax3.set_ylabel("y (north) [m]")
    ax3.set_zlabel("z (up) [m]")
    ax3.legend(fontsize=8, loc="upper left")
    t = flight.t
    ax_e.plot(t, 100.0 * flight.error, color=PALETTE["vehicle"], lw=1.4)
    ax_e.axvline(flight.maneuver_end, color=PALETTE["grey"], lw=0.8, ls="--")
    ax_e.set_ylabel("tracking error [cm]")
    ax_e.set_title(f"RMSE {100 * flight.rmse:.2f} cm, max {100 * flight.max_error:.2f} cm "
                   f"(to {flight.maneuver_end:.2f} s)", fontsize=10)
    ax_e.grid(True, alpha=0.3)
    ax_t.plot(t, np.degrees(flight.tilt), color=PALETTE["demo_high"], lw=1.4)
    ax_t.set_ylabel("tilt [deg]")
    ax_t.set_xlabel("time t [s]")
    ax_t.set_title(f"max tilt {math.degrees(flight.max_tilt):.1f} deg; rotors saturated "
                   f"{flight.saturation_time:.2f} s", fontsize=10)
    ax_t.grid(True, alpha=0.3)
    fig.suptitle(title or f"{flight.params} in RotorPy, {flight.wind.describe()}: {flight.exit_status}",
                 fontsize=12)
    return fig
