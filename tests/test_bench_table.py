"""``python -m benchmarks --save`` keeps the rows it printed; ``benchmarks.table`` renders the README's table."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

from benchmarks import _record
from benchmarks.table import render


def _machine(load: float) -> SimpleNamespace:
    return SimpleNamespace(cores=2, load=(load, load, load), first_touch=4e9, rewrite=7e9,
                           gemm={("float64", 1): 7e10, ("float64", 2): 1.2e11},
                           skinny={("float64", 1): 3.6e10, ("float32", 1): 7e10})


def _run(tmp_path: Path, name: str, seconds: float) -> dict:  # type: ignore[type-arg]
    _record.ROWS.clear()
    _record.begin("bench_dmp")
    _record.record("batch of 1,000", "aeroprim f64", seconds)
    _record.record("batch of 1,000", "mp_pytorch ProDMP", 200 * seconds, note="200x aeroprim's time")
    _record.begin("bench_mpc_presets")
    _record.record("36 goals", "default: reached", 36, "goals")
    path = tmp_path / name
    _record.save(path, _machine(1.0), _machine(2.0), {"bench_dmp": 60.0, "bench_mpc_presets": 30.0})
    return json.loads(path.read_text())


def test_two_saved_runs_make_one_table_with_their_difference(tmp_path: Path) -> None:
    a, b = _run(tmp_path, "a.json", 0.010), _run(tmp_path, "b.json", 0.012)
    text = render([a, b])
    rows = [line for line in text.splitlines() if line.startswith("| dmp") or line.startswith("| mpc_presets")]
    assert rows[0] == "| dmp | batch of 1,000: aeroprim f64 | 10 ms | 12 ms | +18% |"
    assert rows[1].startswith("| dmp | batch of 1,000: mp_pytorch ProDMP | 2 s (200x aeroprim's time) | 2.4 s")
    assert rows[2] == "| mpc_presets | 36 goals: default: reached | 36 goals | 36 goals | +0% |"
    assert "load 1.0; writes 4.00 GB/s first touch, 7.00 GB/s rewrite" in text
    assert "Wall time per module (s, run 1 / run 2): dmp 60 / 60, mpc_presets 30 / 30" in text
    assert "1.5 min in all" in text


def test_one_run_has_no_difference_column(tmp_path: Path) -> None:
    text = render([_run(tmp_path, "a.json", 0.010)])
    assert "| benchmark | row | run 1 |\n|---|---|---|" in text
    assert "| dmp | batch of 1,000: aeroprim f64 | 10 ms |" in text
