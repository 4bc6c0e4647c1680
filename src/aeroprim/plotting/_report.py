"""The HTML report: one self-contained page (PNGs embedded as base64) of a ``reproduce`` run."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from aeroprim._format import format_short, format_value

__all__ = ["render_report", "write_report"]

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 1150px; margin: 2em auto; color: #222; line-height: 1.4; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
td.ok { background: #e3f6e3; font-weight: bold; } td.bad { background: #fbe0e0; font-weight: bold; }
img { max-width: 100%; border: 1px solid #ddd; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
"""


def _esc(value: Any) -> str:
    return html.escape(format_value(value))


def _table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(rows_cell for rows_cell in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _td(text: str, cls: str = "") -> str:
    return f'<td class="{cls}">{text}</td>' if cls else f"<td>{text}</td>"


_KIND_LABEL = {"measured": "measured", "setting": "setting (input)", "by_construction": "by construction"}


def _paper_cell(r: Mapping[str, Any]) -> str:
    unit = html.escape(r["unit"])
    if r["comparison"] == "below":
        return f"{unit} &lt; {_esc(r['paper'])}"
    if r["comparison"] == "at_most":
        return f"at most {_esc(r['paper'])} {unit}"
    return f"{_esc(r['paper'])} {unit}"


def _tolerance_cell(r: Mapping[str, Any]) -> str:
    tol = float(r["tolerance"])
    if r["comparison"] == "below":
        return "strictly below" if tol == 0 else f"below by more than {tol:g}"
    if r["comparison"] == "at_most":
        return "no slack" if tol == 0 else f"+ {tol:g}"
    return "exact" if tol == 0 else f"± {tol:g}"


def _agreement(data: Mapping[str, Any]) -> str:
    rows = []
    for r in data["agreement"]:
        kind = str(r.get("kind", "measured"))
        how = html.escape(r["note"])
        if r.get("reason"):
            how = f"<b>why it holds:</b> {html.escape(r['reason'])}" + (f"; {how}" if how else "")
        counted = kind == "measured"
        verdict = ("yes" if r["agrees"] else "no") if counted else ("(yes)" if r["agrees"] else "(no)")
        rows.append([
            _td(html.escape(r["figure"])), _td(html.escape(r["claim"])), _td(_KIND_LABEL.get(kind, kind)),
            _td(_paper_cell(r)), _td(_esc(r["measured"])), _td(_tolerance_cell(r)),
            _td(verdict, ("ok" if r["agrees"] else "bad") if counted else ""), _td(how),
        ])
    return _table(["figure", "paper says", "kind", "paper value", "measured", "tolerance", "agrees?",
                   "how measured"], rows)


def _numbers(numbers: Mapping[str, Any]) -> str:
    rows = [[_td(html.escape(k)), _td(_esc(v))] for k, v in numbers.items() if not isinstance(v, dict)]
    return _table(["quantity", "measured"], rows) if rows else ""


def _details(c: Mapping[str, Any]) -> str:
    s = c["summary"]
    if c.get("kind") == "tube":
        if not s.get("computed", True):
            return f"not computed: {s.get('reason', '')}"
        parts = [f"method {s.get('method', '')}", f"t in [0, {format_short(s.get('t_end_s'))}] s"]
        if s.get("initial_half_width_deg") is not None:
            parts.append(f"initial box ± {format_short(s['initial_half_width_deg'], 2)} deg (rates deg/s)")
        if s.get("n_trajectories") is not None:
            parts.append(f"{s['n_trajectories']} Monte-Carlo trajectories, {s.get('n_outside')} outside")
        if s.get("median_tightness") is not None:
            parts.append(f"median width / sampled hull {format_short(s['median_tightness'])}")
        if s.get("final_half_width_deg") is not None:
            parts.append(f"final half-width {format_short(s['final_half_width_deg'], 2)} deg")
        return "; ".join(parts)
    subject = {"transformation_system": "DMP transformation system only (not the vehicle)",
               "closed_loop": "closed loop: vehicle + controller + primitive"}.get(str(s.get("subject")), "system")
    parts = [subject, f"method {s.get('method', '')}",
             f"region {s.get('region', '')}"]
    if s.get("verified_rate") is not None:
        parts.append(f"re-verified rate {format_short(s['verified_rate'], 6)} 1/s")
    if s.get("interpolation_bound"):
        parts.append(f"between-sample bound {format_short(s['interpolation_bound'])} 1/s")
    if s.get("rate_of_combined_primitive") is not None:
        parts.append(f"combined primitive's own rate {format_short(s['rate_of_combined_primitive'], 4)} 1/s")
    if s.get("times_not_strictly_stable_s"):
        lo, hi = s["times_not_strictly_stable_s"]
        parts.append(f"not strictly stable for t in [{format_short(lo)}, {format_short(hi)}] s")
    if s.get("why_not"):
        parts.append(str(s["why_not"]))
    return "; ".join(parts)


def _certificates(data: Mapping[str, Any]) -> str:
    rows = []
    for c in data["certificates"]:
        s = c["summary"]
        ok = s.get("contracting", s.get("sound"))
        rig = s.get("rigorous")
        rows.append([
            _td(html.escape(c["name"])), _td(html.escape(c["kind"])),
            _td(format_short(ok), "ok" if ok else "bad"),
            _td(format_short(rig), "" if rig is None else ("ok" if rig else "bad")),
            _td(format_short(s.get("rate"), 4)), _td(format_short(s.get("condition_number"))),
            _td(format_short(s.get("overshoot"))),
            _td(html.escape(_details(c)))])
    return _table(["what", "kind", "contracting / sound", "rigorous", "rate [1/s]", "cond(M)",
                   "overshoot sqrt(cond M)", "details"], rows)


def _beyond_value(row: Mapping[str, Any]) -> str:
    value, unit = row["value"], row["unit"]
    units = [u.strip() for u in unit.split(",")] if unit else []
    if isinstance(value, list) and len(units) == len(value) > 1:
        return ", ".join(f"{format_short(v, 4)} {u}" for v, u in zip(value, units, strict=True))
    if isinstance(value, list):
        return " / ".join(format_short(v, 4) for v in value) + (f" {unit}" if unit else "")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{format_short(value, 4)} {unit}".rstrip()
    return f"{value} {unit}".rstrip()


def _beyond(data: Mapping[str, Any], pngs: Mapping[str, str | Path]) -> str:
    """The beyond-the-paper section: aeroprim's own experiments, each with its figure and measured rows."""
    section = data.get("beyond_paper") or {}
    entries = section.get("entries") or {}
    if not entries:
        return ""
    parts = ["<h2 id='beyond'>Beyond the paper</h2>",
             f"<p><b>Not the paper's figures.</b> {html.escape(section.get('note', ''))}.</p>"]
    for key, entry in entries.items():
        parts.append(f"<h3 id='{html.escape(key)}'>{html.escape(entry['title'])}</h3>")
        if entry.get("skipped"):
            parts.append(f"<p class='skipped'><b>skipped:</b> {html.escape(entry['skipped'])}</p>")
            continue
        if key in pngs:
            encoded = base64.b64encode(Path(pngs[key]).read_bytes()).decode("ascii")
            parts.append(f"<img alt='{html.escape(key)}' data-figure='{html.escape(key)}' "
                         f"src='data:image/png;base64,{encoded}'>")
        parts.append(f"<p>computed in {entry['seconds']:.2f} s</p>")
        rows = [[_td(html.escape(r["quantity"])), _td(html.escape(_beyond_value(r))), _td(html.escape(r["note"]))]
                for r in entry["rows"]]
        parts.append(_table(["quantity (aeroprim's own, not the paper's)", "measured", "how measured"], rows))
    return "".join(parts)


def _summary(data: Mapping[str, Any]) -> str:
    headline = data.get("headline") or f"{data['n_agree']} of {data['n_claims']} measured claims agree"
    from aeroprim.experiments.reproduce import failures  # the experiments load on first use, not on import

    failed = failures(data)
    disagree = [r for r in data["agreement"] if r.get("kind", "measured") == "measured" and not r["agrees"]]
    parts = [f"<h2>Summary</h2><p><b>{html.escape(headline)}</b> (settings and by-construction rows are not "
             "counted as agreement).</p>"]
    if disagree:
        items = "".join(f"<li>{html.escape(r['figure'])}: {html.escape(r['claim'])} — measured "
                        f"{_esc(r['measured'])} {html.escape(r['unit'])}</li>" for r in disagree)
        parts.append(f"<p>Measured claims that disagree:</p><ul>{items}</ul>")
    if failed:
        items = "".join(f"<li><b>{html.escape(n)}</b>: {html.escape(why)}</li>" for n, why in failed)
        parts.append(f"<p>Certificates and tubes that failed:</p><ul class='failed'>{items}</ul>")
    else:
        parts.append("<p>Every certificate is contracting and rigorous and every tube is sound.</p>")
    beyond = (data.get("beyond_paper") or {}).get("entries") or {}
    if beyond:
        ran = sum(not e.get("skipped") for e in beyond.values())
        parts.append(f"<p>Apart from the paper: <a href='#beyond'>{ran} of {len(beyond)} experiments beyond the "
                     "paper</a> (aeroprim's own; not counted above).</p>")
    return "".join(parts)


def render_report(data: Mapping[str, Any], pngs: Mapping[str, str | Path]) -> str:
    """The report's HTML text.

    Parameters
    ----------
    data : mapping
        ``ReproduceResult.to_dict()``.
    pngs : mapping of str to path
        Figure key -> PNG file to embed.
    """
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>aeroprim: reproduction of Perk &amp; Inalhan 2022</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>Reproduction of Perk &amp; Inalhan 2022, section 3</h1>",
        f"<p>{html.escape(data['paper'])}. aeroprim {html.escape(str(data['aeroprim_version']))}, "
        f"seed {data['seed']}, {'<b>reduced sizes</b> (not the paper protocol)' if data['reduced'] else 'full sizes'}"
        f", run time {data['seconds']:.1f} s.</p>",
        _summary(data),
        "<h2>Paper says / measured / agrees?</h2><p>Only <i>measured</i> rows are claims this run could "
        "refute; a <i>setting</i> is an input copied from the paper and a <i>by construction</i> row holds "
        "because of how it was computed (the reason is given).</p>",
        _agreement(data),
        "<h2>Figures</h2>",
    ]
    for key, fig in data["figures"].items():
        parts.append(f"<h3 id='{html.escape(key)}'>{html.escape(fig['title'])}</h3>")
        if key in pngs:
            encoded = base64.b64encode(Path(pngs[key]).read_bytes()).decode("ascii")
            parts.append(f"<img alt='{html.escape(key)}' data-figure='{html.escape(key)}' "
                         f"src='data:image/png;base64,{encoded}'>")
        parts.append(f"<p>computed in {fig['seconds']:.2f} s</p>")
        parts.append(_numbers(fig["numbers"]))
    parts += ["<h2>Contraction certificates and reachable tubes</h2>", _certificates(data)]
    parts.append(_beyond(data, pngs))
    lib = data["library"]
    if lib["path"] is not None:
        parts.append(f"<h2>Maneuver library</h2><p>{html.escape(str(lib['path']))}: "
                     f"{html.escape(', '.join(lib['entries'])) or 'nothing stored'}</p>")
    settings = {"seed": data["seed"], "reduced": data["reduced"], **data["settings"]}
    parts += ["<h2>Settings and seed</h2>", f"<pre>{html.escape(json.dumps(settings, indent=2), quote=False)}</pre>",
              "</body></html>"]
    return "\n".join(parts)


def write_report(data: Mapping[str, Any], pngs: Mapping[str, str | Path], path: str | Path) -> Path:
    """Write :func:`render_report` to ``path`` (UTF-8); returns the path.

    Parameters
    ----------
    data : mapping
        The results (``ReproduceResult.to_dict()``).
    pngs : mapping of str to path
        Figure name to its PNG, embedded as base64.
    path : str or Path
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render_report(data, pngs), encoding="utf-8")
    return out
