"""One line of the planning benchmark's table (2-D and 3-D alike): success, certified, time, clearance, path."""

from __future__ import annotations

from typing import Any

import numpy as np


def plan_row(name: str, r: dict[str, Any], n_ok: int) -> str:
    """The table's line for ``r`` (``n``, ``cert``, ``times`` s, ``clear`` m, ``path`` s, ``violated``), of which
    ``n_ok`` plans succeeded."""
    times = np.array(r["times"]) if r["times"] else np.array([np.nan])
    n = max(1, r["n"])
    clear = min(r["clear"]) if r["clear"] else float("nan")
    path = float(np.median(r["path"])) if r["path"] else float("nan")
    return (f"{name:<10}{n_ok / n:>9.0%}{r['cert'] / n:>11.0%}{np.median(times):>10.3g}"
            f"{np.quantile(times, 0.99):>9.3g}{clear:>11.3f}{path:>10.1f}{r['violated']:>10d}")
