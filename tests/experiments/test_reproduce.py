"""The reproduce pipeline (reduced sizes): every agreement row against the computed values, determinism."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from aeroprim._errors import ValidationError
from aeroprim.experiments import FIGURE_KEYS, AgreementRow, ReproduceResult, reproduce
from aeroprim.experiments.reproduce import FIGURES, FigureResult
from aeroprim.primitives import primitive_feasibility


@pytest.fixture(scope="module")
def run() -> ReproduceResult:
    return reproduce(reduced=True, seed=3)


def _strip_seconds(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _strip_seconds(v) for k, v in obj.items() if k != "seconds"}
    if isinstance(obj, list):
        return [_strip_seconds(v) for v in obj]
    return obj


def _rows(run: ReproduceResult, figure: str) -> dict[str, AgreementRow]:
    return {r.claim: r for r in run.agreement if r.figure == figure}


def test_every_figure_is_computed_with_its_registered_title(run: ReproduceResult) -> None:
    assert tuple(run.figures) == FIGURE_KEYS == tuple(FIGURES)
    for key, outcome in run.figures.items():
        assert outcome.key == key and outcome.title == FIGURES[key].title and outcome.title.startswith("Figure ")
        assert FIGURES[key].number == int(key[3:])
        assert isinstance(outcome.result, FigureResult.__args__)  # type: ignore[attr-defined]
        assert outcome.numbers and outcome.seconds > 0
        assert "available" not in outcome.to_dict() and "reason" not in outcome.to_dict()
    assert run.to_dict()["schema"] == 3


def test_figure4_rows_match_the_helicopter_result(run: ReproduceResult) -> None:
    r = run.figures["fig4"].result
    rows = _rows(run, "fig4")
    start = rows["pitch maneuvers start at -5.7 deg"]
    np.testing.assert_allclose(start.measured, np.degrees(r.demos[:, 0, 0]))
    assert start.paper == (-5.7, -5.7) and start.agrees
    for claim, k, paper in (("first primitive elevates pitch to 13.7 deg", 0, 13.7),
                            ("second primitive elevates pitch to 20.3 deg", 1, 20.3)):
        row = rows[claim]
        assert row.paper == paper
        assert row.measured == pytest.approx(math.degrees(r.demos[k, -1, 0]))
        assert row.agrees == (abs(row.measured - paper) <= row.tolerance) and row.agrees
    peak = rows["combined reference pitch reaches 16.7 deg"]
    assert peak.measured == pytest.approx(math.degrees(float(r.reference.y[:, 0].max())))
    assert peak.agrees and peak.kind == "by_construction" and "target-peak" in peak.reason
    flown = rows["helicopter follows the combined reference to 16.7 deg"]
    assert flown.measured == pytest.approx(math.degrees(float(r.closed_loop.x[:, 0].max())))
    assert flown.agrees


def test_figure6_rows_match_the_mpc_run(run: ReproduceResult) -> None:
    mpc = run.figures["fig6"].result.run
    rows = _rows(run, "fig6")
    goal = rows["MPC reaches the goal (1.5, 1.5, 0)"]
    np.testing.assert_allclose(goal.measured, mpc.states[-1])
    assert goal.agrees == bool(np.all(np.abs(mpc.states[-1] - [1.5, 1.5, 0.0]) <= 1e-2))
    assert rows["MPC sample time 0.2 s (ref. [43])"].measured == mpc.settings.dt == 0.2
    assert rows["MPC horizon N = 10 (ref. [43])"].measured == mpc.predicted_states.shape[1] - 1 == 10
    assert rows["airspeed bounds v in [-0.6, 0.6] (ref. [43])"].measured == (-0.6, 0.6)
    inputs = rows["applied inputs stay within |v| <= 0.6, |w| <= pi/4"]
    assert inputs.measured == (np.max(np.abs(mpc.inputs[:, 0])), np.max(np.abs(mpc.inputs[:, 1])))
    assert all(r.agrees for r in rows.values())


def test_row_agreement_follows_its_comparison() -> None:
    assert AgreementRow("f", "c", 1.0, 1.05, 0.1).agrees
    assert not AgreementRow("f", "c", 1.0, 1.2, 0.1).agrees
    assert AgreementRow("f", "c", (1.0, 2.0), (1.0, 2.05), 0.1).agrees
    assert not AgreementRow("f", "c", (1.0, 2.0), (1.0, 2.5), 0.1).agrees
    assert AgreementRow("f", "c", 1.0, 1.0, 0.0, comparison="at_most").agrees
    assert not AgreementRow("f", "c", 1.0, 1.0, 0.0, comparison="below").agrees
    assert AgreementRow("f", "c", 1.0, 0.5, 0.0, comparison="below").agrees
    assert not AgreementRow("f", "c", 1.0, float("nan"), 1.0).agrees


def test_certificates_of_the_flown_primitives(run: ReproduceResult) -> None:
    by_name = {c.name: c for c in run.certificates}
    r = run.figures["fig4"].result
    rule = by_name["fig4/combination rule (B.4)"]
    assert rule.kind == "combination" and rule.certificate.contracting
    direct = by_name["fig4/combined"].certificate
    assert rule.certificate.rate <= direct.rate + 1e-12
    # DMP transformation system: the rate cannot exceed the critically damped pole alpha_z / (2 tau)
    tau = r.combined.duration
    assert 0 < direct.rate <= r.combined.params.alpha_z / (2 * tau) + 1e-12


def test_to_dict_is_strict_json_and_two_runs_with_one_seed_agree(run: ReproduceResult) -> None:
    data = run.to_dict()
    text = json.dumps(data, allow_nan=False)
    assert data["seed"] == 3 and data["reduced"] is True
    assert data["n_claims"] == len(run.measured) and data["n_agree"] == run.n_agree
    kinds = [row["kind"] for row in data["agreement"]]
    assert set(kinds) <= {"setting", "by_construction", "measured"}
    assert data["n_claims"] + data["n_settings"] + data["n_by_construction"] == len(kinds)
    assert data["headline"].startswith(f"{data['n_agree']} of {data['n_claims']} measured claims agree")
    assert all(row["reason"] for row in data["agreement"] if row["kind"] == "by_construction")
    # same seed, same numbers: tests/reliability/test_determinism.py runs the whole reduced pipeline twice
    assert _strip_seconds(json.loads(text)) == _strip_seconds(data)


def test_only_selects_figures_and_refuses_unknown_ones() -> None:
    calls: list[tuple[str, int, int]] = []
    res = reproduce(only="6,fig7", reduced=True, progress=lambda d, c, n: calls.append((d, c, n)))
    assert tuple(res.figures) == ("fig6", "fig7")
    assert calls[0][1:] == (0, 3) and calls[-1][1:] == (3, 3)
    with pytest.raises(ValidationError, match="only"):
        reproduce(only=["fig5"])


def test_pi2_rows_match_the_learning_results(run: ReproduceResult) -> None:
    r = run.figures["fig10"].result
    assert run.figures["fig11"].result is r and run.figures["fig12"].result is r
    first = r.primitives[0].learning
    rows = _rows(run, "fig10")
    updates = rows["100 PI^2 updates"]
    assert updates.paper == 100 and updates.measured == first.curve.size - 1 == run.settings.pi2_updates
    assert updates.agrees is (run.settings.pi2_updates == 100)  # the reduced run says it is not the protocol
    assert rows["10 rollouts (trials) per update"].measured == first.rollout_costs.shape[1] == 10
    assert rows["10 basis functions (weights) per dimension"].measured == first.dmp.weights.shape[1] == 10
    reuse = rows["the 5 best trials are rerun in the next update"]
    assert reuse.measured == np.max(np.sum(first.reused[1:], axis=1)) == 5 and reuse.agrees
    end = rows["learned maneuver ends at the goal (1.5, 1.5)"]
    np.testing.assert_allclose(end.measured, r.primitives[0].y_learned[-1, :2])
    assert end.agrees
    flyable = rows["the learned maneuver is flyable by the 2D UAV (speed, turn rate, heading along the path)"]
    feas = primitive_feasibility(r.primitives[0].learned, "uav2d")
    assert flyable.measured == pytest.approx(max(abs(c.maximum) / c.limit for c in feas.checks))
    assert flyable.agrees == feas.feasible
    for p, row in zip(r.primitives, _rows(run, "fig11").values(), strict=True):
        kept = p.learning.curve[p.chosen_update]  # the cheapest update within the limits, as `learn` keeps
        assert row.measured == pytest.approx(kept / p.learning.curve[0])
        assert row.agrees == (kept < p.learning.curve[0])
    rows12 = _rows(run, "fig12")
    goal = rows12["combined primitive has the goal (1.25, 1.25, 0)"]
    np.testing.assert_allclose(goal.measured, 0.5 * (r.primitives[0].learning.dmp.goal
                                                     + r.primitives[1].learning.dmp.goal))
    assert goal.agrees
    lower = next(v for k, v in rows12.items() if "starts at a lower cost" in k)
    assert lower.measured == pytest.approx(r.from_learned.curve[0] / r.from_unlearned.curve[0])
    assert lower.agrees == (r.from_learned.curve[0] < r.from_unlearned.curve[0])
    fewer = next(v for k, v in rows12.items() if "fewer updates" in k)
    target = r.from_unlearned.curve[-1]
    n_l = int(np.flatnonzero(r.from_learned.curve <= target)[0])
    n_u = int(np.flatnonzero(r.from_unlearned.curve <= target)[0])
    assert fewer.measured == pytest.approx(n_l / n_u) and fewer.agrees == (n_l < n_u)


def test_library_holds_the_runs_primitives_and_revises_them(tmp_path: Path) -> None:
    from aeroprim.library import open_library

    path = tmp_path / "lib.sqlite"
    first = reproduce(only="fig4", reduced=True, library_path=path)
    again = reproduce(only="fig4", reduced=True, library_path=path)
    assert first.library_entries == again.library_entries
    r = first.figures["fig4"].result
    with open_library(path) as lib:
        rec = lib.get("paper/fig4/combined-peak-16.7deg")
        assert rec.revision == 2 and rec.system == "helicopter"
        np.testing.assert_allclose(rec.dmp.goal, r.combined.goal)
        np.testing.assert_allclose(rec.dmp.weights, r.combined.weights)
        assert rec.provenance["seed"] == 0 and rec.certificate["contracting"] is True
        assert set(lib.names()) == set(first.library_entries)


def test_closed_loop_entries_report_what_the_analysis_found(run: ReproduceResult) -> None:
    by_kind = {c.kind: c for c in run.certificates if c.figure == "fig4"}
    cl = by_kind["closed-loop"]
    assert cl.summary["contracting"] == (cl.certificate.rate > 0)
    tube = by_kind["tube"]
    if tube.summary["computed"]:
        assert tube.tube is not None and isinstance(tube.summary["sound"], bool)
    else:
        assert tube.tube is None and tube.summary["reason"]


def test_figure8_and_9_rows_match_the_combination_and_tracking(run: ReproduceResult) -> None:
    r8 = run.figures["fig8"].result
    rows = _rows(run, "fig8")
    for claim, k, goal in (("demonstration reaches the goal (1, 1, 0)", 0, (1.0, 1.0, 0.0)),
                           ("demonstration reaches the goal (1.5, 1.5, 0)", 1, (1.5, 1.5, 0.0))):
        np.testing.assert_allclose(rows[claim].measured, r8.demo_states[k][-1])
        assert rows[claim].agrees == bool(np.all(np.abs(r8.demo_states[k][-1] - goal) <= 1e-2))
    assert rows["primitives combined with alpha = 0.5"].measured == (0.5, 0.5)
    goal = rows["combined primitive has the goal (1.25, 1.25, 0)"]
    np.testing.assert_allclose(goal.measured, 0.5 * (r8.primitives[0].goal + r8.primitives[1].goal))
    end = rows["combined trajectory ends at (1.25, 1.25, 0)"]
    np.testing.assert_allclose(end.measured, r8.combined_rollout.y[-1])
    assert all(r.agrees for r in rows.values())
    r9 = run.figures["fig9"].result
    assert r9.reference_t[-1] == r8.combined_rollout.t[-1]  # Figure 9 flies Figure 8's combination
    follow = _rows(run, "fig9")["MPC follows the combined trajectory to (1.25, 1.25, 0)"]
    np.testing.assert_allclose(follow.measured, r9.tracking.states[-1])
    assert follow.agrees == bool(np.all(np.abs(r9.tracking.states[-1] - [1.25, 1.25, 0.0]) <= 1e-2))


def test_the_library_keeps_the_learned_update_learn_would_store(run: ReproduceResult) -> None:
    from aeroprim.experiments.reproduce._library_store import primitives_of

    r = run.figures["fig10"].result
    entries = {name: dmp for name, dmp, *_ in primitives_of(run.figures)}
    for p in r.primitives:
        tag = "-".join(f"{v:g}" for v in p.goal)
        np.testing.assert_array_equal(entries[f"paper/fig11/learned-to-{tag}"].weights, p.learned.weights)
        assert primitive_feasibility(entries[f"paper/fig11/learned-to-{tag}"], "uav2d").feasible
    assert r.chosen_from_learned is not None
    np.testing.assert_array_equal(entries["paper/fig12/combined-learned-to-1.25-1.25-0"].weights,
                                  r.chosen_from_learned[0].weights)
