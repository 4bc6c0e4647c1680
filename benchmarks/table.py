"""The README's performance table from one or two saved ``make bench`` runs (``python -m benchmarks --save``).

``python -m benchmarks.table out/bench-1.json [out/bench-2.json]`` prints Markdown: the machine figures of each
run, then one row per measured value (run 1, run 2, and their difference relative to the mean), grouped by
benchmark. Nothing is typed by hand: rerun ``make bench`` twice and paste the output.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def _fmt(value: float, unit: str) -> str:
    if unit != "s":
        return f"{value:.4g} {unit}".strip()
    for scale, name in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us")):
        if abs(value) >= scale or name == "us":
            return f"{value / scale:.3g} {name}"
    return f"{value:.3g} s"


def _machine(run: dict[str, Any], which: str) -> str:
    m = run[which]
    gemm = ", ".join(f"{k} threads {v:.1f}" for k, v in m["gemm_gflop_s"].items())
    skinny = ", ".join(f"{k} threads {v:.1f}" for k, v in m["skinny_gflop_s"].items())
    return (f"load {m['load'][0]:.1f}; writes {m['first_touch_gb_s']:.2f} GB/s first touch, "
            f"{m['rewrite_gb_s']:.2f} GB/s rewrite; GEMM GFLOP/s ({gemm}); skinny product GFLOP/s ({skinny})")


def render(runs: list[dict[str, Any]]) -> str:
    """Markdown for ``runs`` (one or two saved runs)."""
    lines = []
    for i, run in enumerate(runs, start=1):
        total = sum(run["module_seconds"].values())
        lines.append(f"- run {i}: {run['date']} on {run['host']} ({run['cpu_count']} cores, Python {run['python']}), "
                     f"{total / 60:.1f} min in all")
        for which in ("machine_before", "machine_after"):
            lines.append(f"  - {which.replace('_', ' ')}: {_machine(run, which)}")
    lines.append("")
    heads = [f"run {i}" for i in range(1, len(runs) + 1)] + (["run 2 vs run 1"] if len(runs) == 2 else [])
    lines.append("| benchmark | row | " + " | ".join(heads) + " |")
    lines.append("|---|---|" + "---|" * len(heads))
    keyed = [{(r["bench"], r["group"], r["name"]): r for r in run["rows"]} for run in runs]
    for key in dict.fromkeys(k for rows in keyed for k in rows):
        cells = [_fmt(rows[key]["value"], rows[key]["unit"]) + (f" ({rows[key]['note']})" if rows[key]["note"]
                 else "") if key in rows else "-" for rows in keyed]
        if len(runs) == 2:
            a, b = (rows.get(key, {}).get("value") for rows in keyed)
            cells.append(f"{(b - a) / ((a + b) / 2):+.0%}" if a and b else "-")
        bench, group, name = key
        lines.append(f"| {bench.removeprefix('bench_')} | {group + ': ' if group else ''}{name} | "
                     + " | ".join(cells) + " |")
    per_module = [f"{k.removeprefix('bench_')} " + " / ".join(f"{run['module_seconds'].get(k, 0):.0f}" for run in runs)
                  for k in runs[0]["module_seconds"]]
    lines.append("")
    lines.append("Wall time per module (s" + (", run 1 / run 2" if len(runs) == 2 else "") + "): "
                 + ", ".join(per_module))
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    if not 1 <= len(argv) <= 2:
        sys.stderr.write("usage: python -m benchmarks.table RUN.json [RUN2.json]\n")
        return 2
    sys.stdout.write(render([json.loads(Path(a).read_text(encoding="utf-8")) for a in argv]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
