"""``aeroprim certify``: a contraction certificate for a primitive (file or library) or a named system."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import typer

from aeroprim._errors import UnknownNameError, ValidationError
from aeroprim.cli._names import library_path, looks_like_path, stored_name
from aeroprim.cli._output import emit_json, print_mapping

__all__ = ["SYSTEM_TARGETS", "register"]

log = logging.getLogger(__name__)

#: Names that ``aeroprim certify`` understands besides primitive files and library entries.
SYSTEM_TARGETS = ("dmp", "uav2d")


def _uav_certificate(kappa: float | None, metric: str) -> Any:
    import numpy as np

    from aeroprim.analysis import certify_closed_loop
    from aeroprim.control import Reference, UnicycleIOLGains, UnicycleIOLinearization
    from aeroprim.systems import get_system

    t = np.linspace(0.0, 10.0, 100)
    ref = Reference.from_samples(t, np.stack([0.3 * t, 0.5 * np.sin(0.2 * t)], 1), names=("x", "y"))
    ctrl = UnicycleIOLinearization(UnicycleIOLGains(v0=float(np.hypot(0.3, 0.1))))
    x0 = np.array([0.0, 0.0, np.arctan2(0.1, 0.3)])
    return certify_closed_loop(get_system("uav2d"), ctrl, ref, x0, t, metric=metric,
                               kappa=1e3 if kappa is None else kappa).certificate


def _parse_span(text: str | None) -> Any:
    """``--span``: ``auto`` (None), ``all``, ``moving`` or ``T0:T1`` (s)."""
    if text is None or text in ("auto", "all", "moving"):
        return text or "auto"
    from aeroprim.cli._output import parse_vector

    lo, hi = (float(v) for v in parse_vector(text.replace(":", ","), "--span", size=2))
    if not 0.0 <= lo < hi:
        raise ValidationError(f"--span: expected auto, all, moving or T0:T1 with 0 <= T0 < T1 (s), got {text!r}")
    return (lo, hi)


def _flight_certificate(dmp: Any, system: str, controller: str | None, dt: float | None, kappa: float | None,
                        metric: str, tube: str | None = None, span: str | None = None,
                        flight_dt: float | None = None) -> Any:
    from aeroprim.analysis import certify_flight

    if tube is None and flight_dt is None:
        return certify_flight(dmp, system, controller, dt=dt, kappa=kappa, metric=metric, span=_parse_span(span))
    import math

    from aeroprim.analysis import DeviationBox, certify_quadrotor
    from aeroprim.cli._output import parse_vector

    box = None
    if tube is not None:
        p, v, a_deg, w = (float(x) for x in parse_vector(tube, "--tube", size=4))
        box = DeviationBox(position=p, velocity=v, attitude=math.radians(a_deg), rate=w)
    return certify_quadrotor(dmp, dt=0.02 if dt is None else dt, kappa=100.0 if kappa is None else kappa, box=box,
                             flight_dt=0.01 if flight_dt is None else flight_dt)


#: Units of the certificate's rates (contraction rates are in 1/s, as are their margins and bounds).
_CERT_UNITS = {key: "1/s" for key in ("rate", "margin", "sampled_rate", "interpolation_bound", "verified_rate")}


def _region_text(block: dict[str, float]) -> str:
    """``+-p m, +-v m/s, +-a deg, +-w rad/s`` of a region block (SI inside, degrees at the edge)."""
    import math

    return (f"+-{block['position_m']:.3g} m, +-{block['velocity_m_s']:.3g} m/s, "
            f"+-{math.degrees(block['attitude_rad']):.3g} deg, +-{block['rate_rad_s']:.3g} rad/s")


def _region_rows(region: dict[str, Any] | None) -> dict[str, Any]:
    """The quadrotor certificate's region for a person: the tube and the initial deviations it covers."""
    if region is None:
        return {}
    return {"tube": _region_text(region["tube"]), "covers_all_axes": _region_text(region["initial_all_axes"]),
            "covers_one_axis": _region_text(region["initial_one_axis"]), "certified_model": region.get("model"),
            "certified_time_span": _span_text(region), "rotorpy_flight": _flight_text(region)}


def _flight_text(region: dict[str, Any]) -> str | None:
    """Whether a RotorPy flight at the asked control period is covered, and the longest period that is."""
    period, longest = region.get("flight_dt_s"), region.get("longest_covered_flight_dt_s")
    if period is None or (region.get("hold_drift") is None and longest is None):
        return None
    text = (f"covered at a {period:g} s control period (from within {region['flight_initial_radius']:.3g} of the "
            f"nominal in the metric)" if region.get("rotorpy_flight_covered") else
            f"not covered at a {period:g} s control period")
    return text + (f"; covered up to {longest:g} s ({1.0 / longest:.3g} Hz, --flight-dt)" if longest else "")


def _span_text(region: dict[str, Any]) -> str | None:
    """``[0, 3.12] s of the maneuver's 3.125 s`` (nothing after the span is certified)."""
    span, end = region.get("t_span_s"), region.get("maneuver_end_s")
    if not span:
        return None
    text = f"[{span[0]:.4g}, {span[1]:.4g}] s"
    return text + (f" of the maneuver's {end:.4g} s, nothing after" if end is not None else "")


#: Stretches tried after :func:`~aeroprim.analysis.flight_retime_factor` (which is necessary, not sufficient).
_RETIME_STEPS = (1.0, 1.2, 1.5, 2.0)


def _retimed(dmp: Any, name: str | None, controller: str | None, dt: float | None, kappa: float | None,
             metric: str) -> dict[str, Any] | None:
    """A uav2d primitive whose flight is not certified: the shortest duration tried (0.1 s steps) at which it is."""
    import math

    from aeroprim.analysis import certify_flight, flight_retime_factor

    base = flight_retime_factor(dmp)
    tried: list[float] = []
    for step in _RETIME_STEPS:
        duration = math.ceil(base * step * float(dmp.duration) * 10.0 - 1e-9) / 10.0
        if duration <= float(dmp.duration) + 1e-9 or duration in tried:
            continue
        tried.append(duration)
        cert = certify_flight(dmp.with_(duration=duration), "uav2d", controller, dt=dt, kappa=kappa,
                              metric=metric).certificate
        if cert.contracting:
            return {"duration_s": duration, "factor": duration / float(dmp.duration), "contracting": True,
                    "rate": cert.rate,
                    "command": None if name is None else f"aeroprim library retime {name} --duration {duration:g}"}
    if not tried:
        return None
    return {"duration_s": tried[-1], "factor": tried[-1] / float(dmp.duration), "contracting": False, "rate": None,
            "command": None}


def _retimed_text(block: dict[str, Any]) -> str:
    head = f"to {block['duration_s']:.4g} s (x{block['factor']:.3g})"
    if not block["contracting"]:
        return head + ": still not contracting"
    return f"{head}: contracting at {block['rate']:.3g} 1/s" + (f"; {block['command']}" if block["command"] else "")


def _flight_span_text(t_span: tuple[float, float], duration: float) -> str:
    """``[0.35, 9.2] s of the maneuver's 10 s`` (a closed-loop certificate along a flight)."""
    return f"[{t_span[0]:.3g}, {t_span[1]:.3g}] s of the maneuver's {duration:.4g} s"


def _notes_without(notes: str, why_not: str, model: str | None = None) -> str | None:
    """The certificate's notes for a person, without what the table already shows (``why not``, the model)."""
    if why_not:
        notes = notes.replace("; " + why_not, "").replace(why_not, "")
    if model:
        notes = notes.replace("; model: " + model, "").replace("model: " + model, "")
    return notes.strip().strip(";").strip() or None


def register(app: typer.Typer) -> None:
    """Add the ``certify`` command to ``app``."""

    @app.command("certify")
    def certify(
        target: str = typer.Argument(
            ...,
            help="A primitive file (.npz from 'imitate --out'), a library primitive name (with --library), "
            "or a system: 'dmp' (the transformation system) or 'uav2d' (IO-linearization closed loop along a "
            "100-point reference).",
        ),
        library: Path | None = typer.Option(None, "--library", help="Maneuver library holding TARGET."),
        store: bool = typer.Option(False, "--store", help="Save the certificate with the library primitive."),
        metric: str = typer.Option(
            "auto", help="jordan | identity | search | auto (DMPs: auto = jordan; systems: identity, else SDP)."
        ),
        scale: float | None = typer.Option(None, help="Jordan-metric scaling s (DMPs; automatic if omitted)."),
        kappa: float | None = typer.Option(
            None, help="Condition-number bound of an SDP metric (default 1e3; quadrotor: 100, in box-scaled "
            "states)."),
        alpha_z: float = typer.Option(25.0, "--alpha-z", help="alpha_z of the 'dmp' target."),
        tau: float = typer.Option(1.0, help="tau (s) of the 'dmp' target."),
        system: str | None = typer.Option(
            None, "--system", help="Certify what flies: the closed loop of this vehicle (uav2d | helicopter | "
            "quadrotor) and --controller tracking the primitive's rollout. Without it, only the DMP transformation "
            "system."
        ),
        controller: str | None = typer.Option(
            None, "--controller", help="With --system: uav2d: iol (default) | feedforward; helicopter: fl; "
            "quadrotor: se3."
        ),
        dt: float | None = typer.Option(
            None, "--dt", help="With --system: grid of the rollout and certificate, s (default 0.05; quadrotor: "
            "0.02)."),
        span: str | None = typer.Option(
            None, "--span", help="With --system uav2d or helicopter: the part of the flight certified: auto (uav2d "
            "iol: moving, else all), all, moving (where the UAV flies at least the controller's least speed; at "
            "rest it cannot move sideways) or T0:T1 in s."),
        tube: str | None = typer.Option(
            None, "--tube", help="With --system quadrotor: the tube's half-widths P,V,A,W (position m, velocity m/s, "
            "attitude deg, rate rad/s; default 0.005,0.015,0.344,0.3)."),
        flight_dt: float | None = typer.Option(
            None, "--flight-dt", help="With --system quadrotor: RotorPy's control period the flight is certified "
            "for, s (its sample-and-hold; default 0.01 as 'simulate quadrotor --dt'); the longest covered is "
            "reported either way."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Certify contraction: rate, metric, method, region and margins, or why there is none."""
        from aeroprim._checks import check_choice
        from aeroprim.analysis import certify_dmp

        check_choice(metric, "metric", ("auto", "jordan", "identity", "search"))
        if library is None and not looks_like_path(target) and stored_name(target, None):
            library = library_path(None)  # a name in $AEROPRIM_LIBRARY (or the user's library) comes first
        if store and library is None:
            raise ValidationError("--store: expected --library as well (the certificate is kept with the primitive)")
        if system is not None:
            from aeroprim.analysis import FLIGHT_CONTROLLERS

            check_choice(system, "--system", tuple(FLIGHT_CONTROLLERS))
            if controller is not None:
                check_choice(controller, "--controller", FLIGHT_CONTROLLERS[system])
            if metric == "jordan":
                raise ValidationError("--metric: 'jordan' applies to the DMP alone, not to a closed loop (--system)")
        elif controller is not None:
            raise ValidationError("--controller: expected --system as well (the controller flies a vehicle)")
        if span is not None and system not in ("uav2d", "helicopter"):
            raise ValidationError("--span: expected --system uav2d or helicopter (the quadrotor's certificate states "
                                  "its own span; the DMP alone is certified for all time)")
        if tube is not None and system != "quadrotor":
            raise ValidationError("--tube: expected --system quadrotor (the tube is the quadrotor certificate's)")
        if flight_dt is not None and system != "quadrotor":
            raise ValidationError("--flight-dt: expected --system quadrotor (RotorPy's control period)")
        dmp_metric = "jordan" if metric == "auto" else metric
        why_not = ""
        region: dict[str, Any] | None = None
        spans: list[str] = []  # the certified time span of a uav2d or helicopter flight, for people
        retimed: list[dict[str, Any] | None] = []  # a uav2d flight not certified: at which duration it is

        def certify_primitive(dmp: Any) -> Any:
            nonlocal why_not, region
            if system is None:
                return certify_dmp(dmp, metric=dmp_metric, scale=scale)
            flown = _flight_certificate(dmp, system, controller, dt, kappa, metric, tube, span, flight_dt)
            why_not = flown.why_not
            region = flown.region() if hasattr(flown, "region") else None  # the quadrotor's tube
            if region is None and flown.certificate.t_span is not None:
                spans.append(_flight_span_text(flown.certificate.t_span, float(dmp.duration)))
            if system == "uav2d" and controller in (None, "iol") and span in (None, "auto", "moving") and \
                    not flown.certificate.contracting:
                retimed.append(_retimed(dmp, target if library is not None else None, controller, dt, kappa, metric))
            return flown.certificate

        source: str
        stored_revision: int | None = None
        if library is not None:
            from aeroprim.library import open_library

            with open_library(library, readonly=not store) as lib:  # only --store writes
                record = lib.get(target)
                cert = certify_primitive(record.dmp)
                if store:
                    stored = lib.update(target, certificate=cert.to_dict())
                    stored_revision = stored.revision
                    typer.echo(f"aeroprim: stored the certificate as revision {stored.revision} of {target} "
                               f"(revision {record.revision} is kept)", err=True)
            source = f"library:{target}"
        elif Path(target).is_file():
            from aeroprim.cli._primitive_file import read_primitive

            cert = certify_primitive(read_primitive(target))
            source = str(target)
        elif system is not None:
            raise UnknownNameError(
                f"target: expected a primitive file or a library name (with --library) to fly with --system, "
                f"got {target!r}"
            )
        elif target == "dmp":
            cert = certify_dmp(alpha_z=alpha_z, tau=tau, metric=dmp_metric, scale=scale)
            source = "dmp"
        elif target == "uav2d":
            if metric == "jordan":
                raise UnknownNameError("metric: 'jordan' applies to linear systems and DMPs, not to 'uav2d'")
            cert = _uav_certificate(kappa, metric)
            source = "uav2d"
        else:
            raise UnknownNameError(
                f"target: expected a primitive file, a library name (with --library) or one of "
                f"{', '.join(SYSTEM_TARGETS)}, got {target!r}"
            )
        if system is not None:
            source += f" flown on {system}"
        payload = {**cert.to_dict(), "margin": cert.margin, "target": source, "why_not": why_not}
        if region is not None:
            payload["covered_region"] = region
        if stored_revision is not None:
            payload["stored_revision"] = stored_revision
        if retimed and retimed[0] is not None:
            payload["retimed"] = retimed[0]
        if as_json:
            emit_json(payload)
        else:
            print_mapping(f"contraction certificate: {source}",
                          {**cert.summary(), **_region_rows(region),
                           "certified_time_span": spans[0] if spans else _span_text(region) if region else None,
                           "why_not": why_not or None,
                           "if_retimed": _retimed_text(payload["retimed"]) if "retimed" in payload else None,
                           "notes": _notes_without(cert.notes, why_not, region.get("model") if region else None),
                           "stored_revision": stored_revision}, units=_CERT_UNITS)
