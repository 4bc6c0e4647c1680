"""Figures of the paper (matplotlib, Agg canvas, imported lazily) and the HTML report of a ``reproduce`` run.

- :func:`save_figures`: every produced figure of a ``ReproduceResult`` as ``<key>.png``.
- :func:`plot_figure4` ... : one function per figure, each taking that figure's experiment result and
  returning a ``matplotlib.figure.Figure``.
- :func:`coverage_figure` / :func:`plot_coverage`: a library's goal coverage (stored / failed / hull) as a
  ``Figure`` / written to a PNG.
- :func:`history_figure` / :func:`plot_history`: a primitive's learning history (PI^2 cost and noise per update,
  per revision).
- :func:`flight_figure` / :func:`plot_flight`: a quadrotor flight in RotorPy (3-D path, tracking error, tilt)
  as a ``Figure`` / written to a PNG.
- :func:`plot_beyond_quadrotor_hop`, :func:`plot_beyond_quadrotor_synthesis`: the beyond-the-paper entries of a
  ``reproduce`` run (``plot_<key>`` for entry ``<key>``).
- :func:`write_report` / :func:`render_report`: one self-contained HTML page.

Helpers (``new_figure``, ``save_png`` in ``_base``; ``figure_plotter`` in ``_figures``) stay in their modules.
"""

from __future__ import annotations

from aeroprim.plotting._beyond_quadrotor import plot_beyond_quadrotor_hop, plot_beyond_quadrotor_synthesis
from aeroprim.plotting._coverage import coverage_figure, plot_coverage
from aeroprim.plotting._fig4 import plot_figure4
from aeroprim.plotting._fig6 import plot_figure6
from aeroprim.plotting._fig7 import plot_figure7
from aeroprim.plotting._fig8 import plot_figure8
from aeroprim.plotting._fig9 import plot_figure9
from aeroprim.plotting._fig10 import plot_figure10
from aeroprim.plotting._fig11 import plot_figure11
from aeroprim.plotting._fig12 import plot_figure12
from aeroprim.plotting._figures import save_figures
from aeroprim.plotting._history import history_figure, learned_revisions, plot_history
from aeroprim.plotting._plan import (
    planning_forest_figure,
    plot_beyond_planning_2d,
    plot_beyond_planning_3d,
    plot_plan,
    plot_quadrotor_plan,
)
from aeroprim.plotting._quadrotor import flight_figure, plot_flight
from aeroprim.plotting._report import render_report, write_report

__all__ = [
    "coverage_figure",
    "flight_figure",
    "history_figure",
    "learned_revisions",
    "planning_forest_figure",
    "plot_beyond_planning_2d",
    "plot_beyond_planning_3d",
    "plot_beyond_quadrotor_hop",
    "plot_beyond_quadrotor_synthesis",
    "plot_coverage",
    "plot_figure4",
    "plot_figure6",
    "plot_figure7",
    "plot_figure8",
    "plot_figure9",
    "plot_figure10",
    "plot_figure11",
    "plot_figure12",
    "plot_flight",
    "plot_history",
    "plot_plan",
    "plot_quadrotor_plan",
    "render_report",
    "save_figures",
    "write_report",
]
