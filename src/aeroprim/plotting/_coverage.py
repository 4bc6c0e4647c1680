"""Figure of a library's coverage: stored and failed goals, the hull of the stored ones, reachable share."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure, save_png

__all__ = ["coverage_figure", "plot_coverage"]


def _panel(ax: Any, report: Any, i: int, j: int) -> Any:
    names = report.state_names
    s, r = report.samples, report.reachable
    # share of the test samples that synthesis reaches, over the dimensions not drawn
    keys = np.round(s[:, [i, j]], 12)
    cells, inverse = np.unique(keys, axis=0, return_inverse=True)
    share = np.bincount(inverse.ravel(), weights=r.astype(float)) / np.bincount(inverse.ravel())
    sc = ax.scatter(cells[:, 0], cells[:, 1], c=share, cmap="Greens", vmin=0.0, vmax=1.0, marker="s", s=140,
                    alpha=0.45, linewidths=0, label="test points (reachable share)")
    g = report.stored_goals
    if g.shape[0] >= 3:
        from scipy.spatial import ConvexHull, QhullError

        try:
            hull = ConvexHull(g[:, [i, j]])
            loop = np.append(hull.vertices, hull.vertices[0])
            ax.plot(g[loop, i], g[loop, j], color=PALETTE["combined"], lw=1.5, label="hull of stored goals")
        except QhullError:
            pass
    ax.scatter(g[:, i], g[:, j], s=34, color=PALETTE["combined"], edgecolors="black", linewidths=0.5,
               label=f"stored ({g.shape[0]})", zorder=5)
    f = report.failed_goals
    if f.shape[0]:
        ax.scatter(f[:, i], f[:, j], s=18, marker="x", color=PALETTE["vehicle"], alpha=0.7,
                   label=f"failed ({f.shape[0]})", zorder=4)
    ax.set_xlabel(names[i])
    ax.set_ylabel(names[j])
    ax.grid(alpha=0.3)
    return sc


def coverage_figure(report: Any) -> Any:
    """The coverage of a :class:`aeroprim.library.CoverageReport` as a matplotlib Figure.

    One panel per pair (first state, second) and (first, last) when there are more than two states; the
    squares show, per drawn cell, the share of the test goals (over the other states) inside a hull.
    """
    d = report.samples.shape[1]
    pairs = [(0, 1)] if d == 2 else ([(0, 1), (0, d - 1)] if d > 2 else [(0, 0)])
    fig, axes = new_figure(1, len(pairs), width=5.2 * len(pairs), height=5.0,
                           title=f"{report.system}: {report.fraction:.0%} of the goal box reachable by synthesis")
    axes = np.atleast_1d(axes)
    sc = None
    for ax, (i, j) in zip(axes, pairs, strict=True):
        sc = _panel(ax, report, i, j)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8)
    if sc is not None:
        fig.colorbar(sc, ax=list(axes), label="reachable share", shrink=0.8)
    return fig


def plot_coverage(report: Any, path: str | Path) -> Path:
    """Write :func:`coverage_figure` as a PNG.

    Parameters
    ----------
    report : CoverageReport
    path : str or Path

    Returns
    -------
    Path
    """
    return save_png(coverage_figure(report), path)
