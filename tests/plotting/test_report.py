"""Figures and the HTML report of a reduced ``reproduce`` run."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

import pytest

from aeroprim._format import format_value
from aeroprim.experiments import FIGURE_KEYS, ReproduceResult, reproduce
from aeroprim.plotting import render_report, save_figures, write_report
from aeroprim.plotting._figures import figure_plotter

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run() -> ReproduceResult:
    return reproduce(reduced=True, only=("fig4", "fig6", "fig7", "fig8"))


def test_every_produced_figure_is_drawn_as_a_png(run: ReproduceResult, tmp_path: Path) -> None:
    written = save_figures(run, tmp_path)
    assert list(written) == list(run.figures) == ["fig4", "fig6", "fig7", "fig8"]
    for key, path in written.items():
        assert path == tmp_path / f"{key}.png"
        data = path.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 20_000  # a drawn figure, not an empty canvas


def test_report_embeds_every_figure_and_the_agreement_table(run: ReproduceResult, tmp_path: Path) -> None:
    written = save_figures(run, tmp_path)
    data = run.to_dict()
    page = write_report(data, written, tmp_path / "report.html").read_text(encoding="utf-8")
    embedded = dict(re.findall(r"data-figure='(\w+)' src='data:image/png;base64,([A-Za-z0-9+/=]+)'", page))
    assert set(embedded) == set(written)
    for key, b64 in embedded.items():
        assert base64.b64decode(b64) == written[key].read_bytes()
    for key, outcome in run.figures.items():
        assert f"id='{key}'" in page and html.escape(outcome.title) in page
    for row in run.agreement:
        assert html.escape(row.claim) in page
    assert page.count("<td class=\"ok\">yes</td>") + page.count("<td class=\"bad\">no</td>") >= len(run.agreement)
    assert "Settings and seed" in page and '"seed": 0' in page
    assert "src='http" not in page and "<script" not in page  # self-contained


def test_report_escapes_text() -> None:
    data = {"paper": "<b>x</b>", "aeroprim_version": "0", "seed": 1, "reduced": False, "seconds": 1.0,
            "n_agree": 0, "n_claims": 0, "agreement": [], "certificates": [], "settings": {},
            "library": {"path": None, "entries": []},
            "figures": {"fig8": {"title": "T a < b", "seconds": 0, "numbers": {"n": "c > d"}}}}
    page = render_report(data, {})
    assert "&lt;b&gt;x&lt;/b&gt;" in page and "T a &lt; b" in page and "c &gt; d" in page


def test_every_figure_of_the_paper_has_a_plotter() -> None:
    for key in FIGURE_KEYS:
        plot = figure_plotter(key)
        assert plot is not None and plot.__name__ == "plot_figure" + key[3:]
    assert figure_plotter("fig99") is None


def test_format_value() -> None:
    assert format_value(1.23456789) == "1.23457"
    assert format_value([1.0, 2.0]) == "(1, 2)"
    assert format_value(list(range(10))) == "[10 values]"
    assert format_value(True) == "True"


def test_headline_counts_measured_rows_and_the_summary_lists_failures(run: ReproduceResult) -> None:
    """results.json rows each have a kind; the headline counts measured rows only; every failed certificate
    or tube is named at the top with its reason."""
    from aeroprim.experiments.reproduce import failures

    data = run.to_dict()
    page = render_report(data, {})
    measured = [r for r in data["agreement"] if r["kind"] == "measured"]
    agree = sum(r["agrees"] for r in measured)
    n_set = sum(r["kind"] == "setting" for r in data["agreement"])
    n_con = sum(r["kind"] == "by_construction" for r in data["agreement"])
    headline = f"{agree} of {len(measured)} measured claims agree; {n_set} settings; {n_con} by construction"
    assert data["headline"] == headline and html.escape(headline) in page
    assert n_set > 0 and n_con > 0  # e.g. the MPC sample time (setting) and Figure 4's solved-for 16.7 deg peak
    summary = page[page.index("<h2>Summary</h2>"): page.index("<h2>Paper says")]
    for name, reason in failures(data):
        assert html.escape(name) in summary and html.escape(reason) in summary
    for c in data["certificates"]:
        s = c["summary"]
        failed = (s.get("contracting") is False or s.get("rigorous") is False or s.get("computed") is False
                  or s.get("sound") is False)
        assert failed == any(n == c["name"] for n, _ in failures(data))
    assert "final/initial" not in page and "&lt; paper −" not in page
