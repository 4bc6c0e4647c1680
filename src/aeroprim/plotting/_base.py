"""Shared plotting helpers: a matplotlib ``Figure`` without pyplot (Agg canvas, no global state), PNG output.

matplotlib is imported inside the functions, so ``import aeroprim.plotting`` stays cheap and works without a
display.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["DPI", "PALETTE", "new_figure", "save_png"]

#: Resolution of the written PNGs.
DPI = 120

#: Colours used throughout: demonstrations, primitives, combination, vehicle, reference.
PALETTE: dict[str, str] = {
    "demo_low": "#1f77b4",
    "demo_high": "#ff7f0e",
    "combined": "#2ca02c",
    "vehicle": "#d62728",
    "reference": "#000000",
    "horizon": "#9467bd",
    "grey": "#7f7f7f",
}


def new_figure(nrows: int = 1, ncols: int = 1, *, width: float = 10.0, height: float = 4.5,
               title: str | None = None, **subplot_kw: Any) -> tuple[Any, Any]:
    """A figure with a grid of axes (squeezed like ``plt.subplots``), drawn by the Agg canvas.

    Parameters
    ----------
    nrows, ncols : int
    width, height : float
        Inches.
    title : str, optional
    **subplot_kw
        Passed to ``Figure.subplots``.

    Returns
    -------
    (matplotlib.figure.Figure, Axes or ndarray of Axes)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=True, subplot_kw=subplot_kw or None)
    if title:
        fig.suptitle(title, fontsize=12)
    return fig, axes


def save_png(fig: Any, path: str | Path) -> Path:
    """Write ``fig`` as a PNG at :data:`DPI`; returns the path.

    Parameters
    ----------
    fig : matplotlib Figure
    path : str or Path
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI, format="png")
    return out
