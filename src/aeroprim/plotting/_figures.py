"""Draw every produced figure of a :class:`~aeroprim.experiments.ReproduceResult` to PNG files."""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from aeroprim.plotting._base import save_png
from aeroprim.plotting._beyond_quadrotor import plot_beyond_quadrotor_hop, plot_beyond_quadrotor_synthesis
from aeroprim.plotting._fig4 import plot_figure4
from aeroprim.plotting._fig6 import plot_figure6
from aeroprim.plotting._fig7 import plot_figure7
from aeroprim.plotting._fig8 import plot_figure8
from aeroprim.plotting._fig9 import plot_figure9
from aeroprim.plotting._fig10 import plot_figure10
from aeroprim.plotting._fig11 import plot_figure11
from aeroprim.plotting._fig12 import plot_figure12
from aeroprim.plotting._plan import plot_beyond_planning_2d, plot_beyond_planning_3d

__all__ = ["figure_plotter", "save_figures"]

logger = logging.getLogger(__name__)

#: The functions drawing the paper's figures, by name: figure ``fig<N>`` is drawn by ``plot_figure<N>``.
_PLOT_FUNCTIONS: dict[str, Callable[[Any], Any]] = {f.__name__: f for f in (
    plot_figure4, plot_figure6, plot_figure7, plot_figure8, plot_figure9, plot_figure10, plot_figure11, plot_figure12)}

#: The functions drawing the beyond-the-paper entries: entry ``beyond_<topic>`` is drawn by ``plot_beyond_<topic>``.
_BEYOND_PLOT_FUNCTIONS: dict[str, Callable[[Any], Any]] = {f.__name__: f for f in (
    plot_beyond_quadrotor_hop, plot_beyond_quadrotor_synthesis, plot_beyond_planning_2d, plot_beyond_planning_3d)}


def figure_plotter(key: str) -> Callable[[Any], Any] | None:
    """The function drawing figure ``key`` (``"fig<N>"`` -> ``plot_figure<N>``; a beyond-the-paper entry
    ``"beyond_<topic>"`` -> ``plot_beyond_<topic>``), or None if there is none.

    Figure keys are registered once, in :data:`aeroprim.experiments.reproduce.FIGURES`; a figure is drawn by
    the function named after its number, so there is no second list of keys to keep in step.
    """
    if key.startswith("beyond_"):
        return _BEYOND_PLOT_FUNCTIONS.get("plot_" + key)
    return _PLOT_FUNCTIONS.get("plot_figure" + key.removeprefix("fig"))


def save_figures(result: Any, out_dir: str | Path, *, on_figure: Callable[[str], None] | None = None
                 ) -> dict[str, Path]:
    """Write ``<out_dir>/<key>.png`` for every figure of ``result`` that was produced and can be drawn.

    Parameters
    ----------
    result : ReproduceResult
    out_dir : str or Path
        Created if missing.
    on_figure : callable, optional
        Called with each key before it is drawn (progress display).

    Returns
    -------
    dict of str to Path
        Key -> written PNG, in the figures' order, then the beyond-the-paper entries'.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    figures: Mapping[str, Any] = result.figures
    for key, outcome in figures.items():
        plot = figure_plotter(key)
        if plot is None:
            logger.warning("%s: no plot_figure%s in aeroprim.plotting; not drawn", key, key.removeprefix("fig"))
            continue
        if on_figure is not None:
            on_figure(key)
        fig = plot(outcome.result)
        written[key] = save_png(fig, out / f"{key}.png")
        logger.info("wrote %s", written[key])
    beyond: Mapping[str, Any] = getattr(result, "beyond", {})
    for key, outcome in beyond.items():
        if outcome.result is None:  # skipped (its reason is in the results)
            continue
        plot = figure_plotter(key)
        if plot is None:
            logger.warning("%s: no plot_%s in aeroprim.plotting; not drawn", key, key)
            continue
        if on_figure is not None:
            on_figure(key)
        written[key] = save_png(plot(outcome.result), out / f"{key}.png")
        logger.info("wrote %s", written[key])
    return written
