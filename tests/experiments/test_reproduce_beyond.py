"""The beyond-the-paper section of ``reproduce``: its own registry, results key, rows, figures and report heading."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from aeroprim._errors import ValidationError
from aeroprim.experiments import QuadrotorHopResult, QuadrotorSynthesisResult, ReproduceResult, reproduce
from aeroprim.experiments.reproduce import BEYOND, BEYOND_KEYS, FIGURE_KEYS, BeyondOutcome
from aeroprim.plotting import render_report, save_figures
from aeroprim.plotting._figures import figure_plotter

PX4_DIR = Path(os.environ.get("AEROPRIM_PX4_DATA", Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
                                                   / "px4"))
HAVE_LOG = (PX4_DIR / "sample_px4_events.ulg").is_file()


@pytest.fixture(scope="module")
def run() -> ReproduceResult:
    log = PX4_DIR / "sample_px4_events.ulg" if HAVE_LOG else None
    return reproduce(only="beyond", reduced=True, seed=1, px4_log=log)


def _rows(outcome: BeyondOutcome) -> dict[str, object]:
    return {r.quantity: r.value for r in outcome.rows}


def test_the_registry_is_apart_from_the_figures_and_every_entry_has_a_plot() -> None:
    assert tuple(BEYOND) == BEYOND_KEYS and not set(BEYOND_KEYS) & set(FIGURE_KEYS)
    for key, spec in BEYOND.items():
        assert key.startswith("beyond_") and spec.key == key and spec.title.startswith("Beyond the paper")
        assert figure_plotter(key) is not None and figure_plotter(key).__name__ == f"plot_{key}"  # type: ignore[union-attr]


def test_beyond_entries_are_kept_apart_from_the_paper_rows(run: ReproduceResult) -> None:
    assert run.figures == {} and run.agreement == () and run.measured == ()
    assert tuple(run.beyond) == BEYOND_KEYS
    data = json.loads(json.dumps(run.to_dict(), allow_nan=False))
    assert data["schema"] == 3 and data["n_claims"] == 0
    section = data["beyond_paper"]
    assert "not in Perk & Inalhan 2022" in section["note"]
    assert list(section["entries"]) == list(BEYOND_KEYS)
    for key, entry in section["entries"].items():
        assert entry["title"] == BEYOND[key].title
        assert all(r["entry"] == key for r in entry["rows"])


def test_synthesis_rows_are_the_flights_as_rotorpy_flew_them(run: ReproduceResult) -> None:
    outcome = run.beyond["beyond_quadrotor_synthesis"]
    r = outcome.result
    assert isinstance(r, QuadrotorSynthesisResult) and not outcome.skipped
    rows = _rows(outcome)
    assert rows["flown, tracking RMSE / max"] == (r.flight.rmse, r.flight.max_error)
    assert rows["flown, max tilt"] == r.flight.max_tilt and rows["flown, peak thrust"] == r.flight.peak_thrust
    assert rows["flown, exit status"] == r.flight.exit_status and r.flight.ok
    assert rows["MinSnap flown, tracking RMSE / max"] == (r.minsnap_flight.rmse, r.minsnap_flight.max_error)
    assert rows["no wind, flown, tracking RMSE / max"] == (r.calm_flight.rmse, r.calm_flight.max_error)
    assert r.flight.wind.kind == "dryden" and r.calm_flight.wind.kind == "none"
    # the synthesized maneuver reaches its goal, and was flown there
    np.testing.assert_allclose(r.commanded.y[-1, :3], r.goal[:3], atol=0.01)
    assert np.linalg.norm(r.calm_flight.position[-1] - r.goal[:3]) < 0.05
    assert r.feasibility.feasible and math.isclose(float(np.sum(r.alpha)), 1.0)
    assert outcome.numbers["rmse"] == r.flight.rmse and outcome.numbers["minsnap_rmse"] == r.minsnap_flight.rmse
    # against MinSnap on the same goal and duration, tracking errors over the same window (the goal:
    # within 10 % of MinSnap's; measured 1.001x without wind, 1.000x in the gusts)
    for ours, theirs in ((r.flight, r.minsnap_flight), (r.calm_flight, r.minsnap_calm_flight)):
        assert theirs.maneuver_end == ours.maneuver_end and theirs.t[0] == ours.t[0] == 0.0
        assert ours.rmse <= 1.10 * theirs.rmse


@pytest.mark.skipif(not HAVE_LOG, reason="the PX4 sample log is in ../shared/data/px4/ (not in the repo)")
def test_hop_is_the_px4_log_retargeted_and_flown_in_wind(run: ReproduceResult) -> None:
    outcome = run.beyond["beyond_quadrotor_hop"]
    r = outcome.result
    assert isinstance(r, QuadrotorHopResult) and not outcome.skipped
    assert r.demo.system == "quadrotor" and r.flight.wind.kind == "dryden"
    np.testing.assert_allclose(r.goal, r.demo.y[0] + [1.0, 0.0, 1.0, 0.0], atol=1e-3)  # start + 1 m east, up
    np.testing.assert_allclose(r.commanded.goal, r.goal)
    climb = r.demo.y[:, 2].max() - r.demo.y[0, 2]
    assert climb > 1.5  # the hop climbs about 2 m (PX4 NED -> ENU)
    rows = _rows(outcome)
    assert rows["flown, tracking RMSE / max"] == (r.flight.rmse, r.flight.max_error)
    assert r.flight.ok and r.flight.max_error < 0.15


def test_a_missing_log_skips_the_hop_with_its_reason(monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroprim.experiments._beyond_quadrotor as bq

    monkeypatch.setattr(bq, "find_px4_log", lambda path=None: None)
    res = reproduce(only="beyond_quadrotor_hop", reduced=True)
    outcome = res.beyond["beyond_quadrotor_hop"]
    assert outcome.result is None and outcome.rows == () and "--px4-log" in outcome.skipped
    page = render_report(res.to_dict(), {})
    assert "skipped:" in page and "--px4-log" in page


def test_a_wrong_log_path_is_refused_before_any_work(tmp_path: Path) -> None:
    with pytest.raises(ValidationError, match="px4_log"):
        reproduce(only="fig7", reduced=True, px4_log=tmp_path / "absent.ulg")


def test_only_selects_beyond_entries_by_key() -> None:
    from aeroprim.experiments.reproduce._pipeline import _parse_only

    assert _parse_only(None) == (FIGURE_KEYS, BEYOND_KEYS)
    assert _parse_only("fig6,beyond_quadrotor_hop") == (("fig6",), ("beyond_quadrotor_hop",))
    assert _parse_only("7") == (("fig7",), ())
    with pytest.raises(ValidationError, match="beyond"):
        _parse_only("beyond_nothing")


def test_report_has_its_own_heading_after_the_paper_and_embeds_the_figures(run: ReproduceResult,
                                                                              tmp_path: Path) -> None:
    written = save_figures(run, tmp_path)
    ran = [k for k, o in run.beyond.items() if o.result is not None]
    assert list(written) == ran
    page = render_report(run.to_dict(), written)
    assert page.index("Contraction certificates") < page.index("<h2 id='beyond'>Beyond the paper</h2>")
    embedded = re.findall(r"data-figure='(\w+)'", page)
    assert embedded == ran
    assert "aeroprim&#x27;s own, not the paper&#x27;s" in page
