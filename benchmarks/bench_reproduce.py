"""Wall time of the whole ``aeroprim reproduce`` pipeline (target: under 60 s on the 2-core machine).

Measures, in one process: the full run (all figures, certificates, tube, library), drawing the PNGs and writing
the report, and each figure's own compute time. The pipeline reproduces the paper itself, so there is no other
library to compare with; the table shows medians over a few runs (the first one includes the imports and the
CasADi/IPOPT NLP construction).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from aeroprim.experiments import FIGURE_KEYS, reproduce
from aeroprim.plotting import save_figures, write_report
from benchmarks._record import record
from benchmarks._timing import fmt_time, full

#: Runs measured with ``--full`` (the default, ``make bench``: one run, which includes the imports).
REPEAT = 3


def _once(out: Path) -> tuple[float, float, dict[str, float]]:
    t0 = time.perf_counter()
    result = reproduce(library_path=out / "library.sqlite")
    t1 = time.perf_counter()
    written = save_figures(result, out)
    write_report(result.to_dict(), written, out / "report.html")
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, {k: o.seconds for k, o in result.figures.items()}


def main() -> None:
    runs = []
    for _ in range(REPEAT if full() else 1):
        with tempfile.TemporaryDirectory() as tmp:
            runs.append(_once(Path(tmp)))
    compute = [r[0] for r in runs]
    drawing = [r[1] for r in runs]
    total = [a + b for a, b in zip(compute, drawing, strict=True)]
    print(f"{'stage':<34}{'median':>12}{'first run':>12}")
    print(f"{'pipeline (compute)':<34}{fmt_time(statistics.median(compute)):>12}{fmt_time(compute[0]):>12}")
    print(f"{'figures + report (drawing)':<34}{fmt_time(statistics.median(drawing)):>12}{fmt_time(drawing[0]):>12}")
    print(f"{'total (target < 60 s)':<34}{fmt_time(statistics.median(total)):>12}{fmt_time(total[0]):>12}")
    for key in FIGURE_KEYS:
        seconds = [r[2].get(key, 0.0) for r in runs]
        print(f"{'  ' + key + ' (own compute)':<34}{fmt_time(statistics.median(seconds)):>12}"
              f"{fmt_time(seconds[0]):>12}")
    rest = [c - sum(r[2].values()) for c, r in zip(compute, runs, strict=True)]
    print(f"{'  certificates, tube, library':<34}{fmt_time(statistics.median(rest)):>12}{fmt_time(rest[0]):>12}")
    print(f"({len(runs)} run(s) in one process)")
    record("", "pipeline (compute)", statistics.median(compute))
    record("", "total (compute + drawing)", statistics.median(total))


if __name__ == "__main__":
    main()
