"""What a ``make bench`` run measured, kept as data so that the README's table is regenerated from it.

Each benchmark module calls :func:`record` beside each row it prints (the printed tables stay as they are);
``python -m benchmarks --save FILE.json`` writes every recorded row with the machine figures measured before and
after, the load averages and the wall time of each module. ``python -m benchmarks.table A.json [B.json]`` prints
the README's performance table from one run, or two runs side by side with their difference.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path
from typing import Any

__all__ = ["ROWS", "record", "save"]

#: Rows recorded in this process: bench, group, name, value, unit and an optional note (a ratio, a cost).
ROWS: list[dict[str, Any]] = []
_CURRENT = {"bench": ""}


def begin(bench: str) -> None:
    """Rows recorded from now on belong to ``bench`` (``__main__`` calls this before each module)."""
    _CURRENT["bench"] = bench


def record(group: str, name: str, value: float, unit: str = "s", note: str = "") -> None:
    """Keep one measured row: ``value`` in ``unit`` (seconds unless said otherwise)."""
    ROWS.append({"bench": _CURRENT["bench"], "group": group, "name": name, "value": float(value), "unit": unit,
                 "note": note})


def machine_dict(mach: Any) -> dict[str, Any]:
    """The figures of a :class:`benchmarks._machine.Machine` as plain data."""
    return {"cores": mach.cores, "load": list(mach.load), "first_touch_gb_s": mach.first_touch / 1e9,
            "rewrite_gb_s": mach.rewrite / 1e9,
            "gemm_gflop_s": {f"{d} {t}": v / 1e9 for (d, t), v in mach.gemm.items()},
            "skinny_gflop_s": {f"{d} {t}": v / 1e9 for (d, t), v in mach.skinny.items()}}


def save(path: Path, before: Any, after: Any, seconds: dict[str, float]) -> None:
    """Write the run to ``path`` (JSON): rows, machine before/after, module wall times."""
    data = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "host": platform.node(),
            "python": platform.python_version(), "cpu_count": os.cpu_count(),
            "machine_before": machine_dict(before), "machine_after": machine_dict(after),
            "module_seconds": seconds, "rows": ROWS}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
