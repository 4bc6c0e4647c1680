"""Figure of a stored primitive's learning history: PI^2 cost per update and exploration noise, per revision."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim._errors import ValidationError
from aeroprim.plotting._base import PALETTE, new_figure, save_png

__all__ = ["history_figure", "learned_revisions", "plot_history"]


def learned_revisions(revisions: Sequence[tuple[int, Mapping[str, Any] | None]]) -> list[tuple[int, Mapping[str, Any]]]:
    """The revisions whose learning record has a cost curve, in revision order."""
    out = []
    for revision, learning in revisions:
        if learning and np.asarray(learning.get("costs", []), dtype=np.float64).size:
            out.append((int(revision), learning))
    return sorted(out, key=lambda item: item[0])


def history_figure(name: str, revisions: Sequence[tuple[int, Mapping[str, Any] | None]],
                   state_names: Sequence[str] = ()) -> Any:
    """The learning curves of a primitive's revisions as a matplotlib Figure.

    Left: the noiseless rollout's cost after each PI^2 update (log scale; the cost before learning at
    update 0), one line per learned revision, each starting where its learning began. Right: the exploration
    noise (standard deviation per state, log scale) of the latest learned revision.

    Parameters
    ----------
    name : str
        The primitive's name (in the title).
    revisions : sequence of (int, mapping or None)
        ``(revision, learning)`` as the library stores them (``learning["costs"]`` of shape ``(n_updates,)``,
        ``learning["initial_cost"]``, ``learning["noise"]`` of shape ``(n_updates, n_dims)``); revisions
        without learning are skipped.
    state_names : sequence of str
        Labels of the noise curves (``n_dims`` names; default ``dim 0``, ...).

    Raises
    ------
    ValidationError
        If no revision has a learning history.
    """
    from matplotlib.ticker import MaxNLocator

    learned = learned_revisions(revisions)
    if not learned:
        raise ValidationError(f"history: {name} has no learning history (no revision was made by PI^2, "
                              "'aeroprim learn'); nothing to plot")
    fig, (ax_cost, ax_noise) = new_figure(1, 2, width=10.0, height=4.2, title=f"learning history of {name}")
    colors = [PALETTE["demo_low"], PALETTE["demo_high"], PALETTE["combined"], PALETTE["vehicle"],
              PALETTE["horizon"], PALETTE["grey"]]
    offset = 0
    for k, (revision, learning) in enumerate(learned):
        costs = np.asarray(learning["costs"], dtype=np.float64).ravel()
        initial = float(learning.get("initial_cost", costs[0]))
        curve = np.concatenate([[initial], costs])
        updates = offset + np.arange(curve.size)
        ax_cost.plot(updates, curve, color=colors[k % len(colors)], lw=1.6, marker="o" if curve.size < 30 else None,
                     ms=3, label=f"revision {revision} (from {learning.get('from_revision', '?')})")
        offset = int(updates[-1])
    ax_cost.set_yscale("log")
    ax_cost.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax_cost.set_xlabel("PI^2 update (0 = before learning)")
    ax_cost.set_ylabel("cost of the noiseless rollout")
    ax_cost.grid(alpha=0.3, which="both")
    ax_cost.legend(fontsize=8)
    revision, learning = learned[-1]
    noise = np.asarray(learning.get("noise", []), dtype=np.float64)
    noise = noise[:, None] if noise.ndim == 1 else noise
    if noise.size:
        for j in range(noise.shape[1]):
            label = state_names[j] if j < len(state_names) else f"dim {j}"
            ax_noise.plot(np.arange(1, noise.shape[0] + 1), noise[:, j], lw=1.4, label=label)
        ax_noise.set_yscale("log")
        ax_noise.legend(fontsize=8)
    ax_noise.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax_noise.set_xlabel(f"PI^2 update of revision {revision}")
    ax_noise.set_ylabel("exploration noise (std of the weights)")
    ax_noise.grid(alpha=0.3, which="both")
    return fig


def plot_history(name: str, revisions: Sequence[tuple[int, Mapping[str, Any] | None]], path: str | Path,
                 state_names: Sequence[str] = ()) -> Path:
    """Write :func:`history_figure` as a PNG.

    Parameters
    ----------
    name : str
    revisions : sequence of (int, mapping or None)
    path : str or Path
    state_names : sequence of str

    Returns
    -------
    Path
    """
    return save_png(history_figure(name, revisions, state_names), path)
