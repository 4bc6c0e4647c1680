"""The documented content of every command's ``--json`` object: its keys and their JSON types.

A schema maps each top-level key to a type: ``number`` (an integer or a float), ``integer``, ``string``,
``boolean``, ``object``, ``array`` (of anything), ``T[]`` (an array whose items are ``T``; ``T[][]`` nested),
and ``A|B`` for either (``number|null``: a number, or null where it does not apply). A key ending in ``?``
is present only in some runs (``stored_revision?``: only with ``certify --store``). Units are SI (radians;
keys ending ``_deg`` are in degrees, ``_ms`` in milliseconds). Every object has exactly its schema's keys.
``python -m aeroprim.cli._schemas`` prints them as Markdown (the README's JSON section is made from it).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["SCHEMAS", "check_json", "markdown"]

_FEAS = {"feasibility": "object"}  # {"system", "feasible": boolean|null, "summary", ...}, see feasibility_entry
_CERT = {
    "schema": "integer", "contracting": "boolean", "rate": "number", "metric": "number[][]|null",
    "transform": "number[][]|null", "norm": "string", "method": "string", "region": "string",
    "region_low": "number[]|null", "region_high": "number[]|null", "t_span": "number[]|null",
    "sampled_rate": "number|null", "interpolation_bound": "number", "rigorous": "boolean", "required_rate": "number",
    "condition_number": "number|null", "n_samples": "integer", "state_names": "string[]", "system": "string",
    "notes": "string", "verified_rate": "number|null", "rounding_margin": "number|null", "subject": "string",
}
_MPC_TIMING = {"solve_ms_median": "number", "solve_ms_max": "number", "out": "string|null", "settings": "object"}
_TRACKING = {"n_steps": "integer", "n_saturated": "integer", "saturation_counts": "object",
             "max_saturation_excess": "object"}


def _closed_loop(*states: str, deg: tuple[str, ...] = ()) -> dict[str, str]:
    keys: dict[str, str] = {}
    for s in states:
        suffix = "_deg" if s in deg else ""
        keys[f"final_{s}{suffix}"] = keys[f"peak_{s}{suffix}"] = "number"
    return keys


SCHEMAS: dict[str, dict[str, str]] = {
    "imitate": {
        "name": "string|null", "system": "string", "source": "string", "sha256": "string", "n_samples": "integer",
        "duration": "number", "n_basis": "integer", "formulation": "string", "state_names": "string[]",
        "units": "string[]", "start": "number[]", "goal": "number[]", "intended_goal": "number[]|null",
        "end_point_miss": "number|null", "fit": "string", "rmse": "number[]", "max_error": "number[]",
        "relative_rmse": "number[]", "error_of": "string", "demo_start_velocity": "number[]|null",
        "forcing_rmse": "number[]|null", "fit_limits": "object|null", **_FEAS, "defects": "integer",
        "repairs": "object[]|array", "out": "string|null",
    },
    "rollout": {
        "n_steps": "integer", "t_end": "number", "start": "number[]", "final": "number[]", "goal": "number[]",
        "final_velocity": "number[]", "peak": "number[]", "trough": "number[]", "out": "string|null", **_FEAS,
    },
    "learn": {
        "name": "string", "from_revision": "integer", "revision": "integer", "stored": "boolean", "reason": "string",
        "cost": "string", "seed": "integer", "flown_weight": "number|null", "n_updates": "integer",
        "n_rollouts": "integer", "n_reuse": "integer",
        "initial_cost": "number", "final_cost": "number", "chosen_update": "integer", "chosen_cost": "number|null",
        "costs": "number[]|array", "noise_first": "number[]|null",
        "noise_last": "number[]|null", "skipped_updates": "integer[]|array", **_FEAS, "initial_feasibility": "object",
    },
    "certify": {**_CERT, "margin": "number", "target": "string", "why_not": "string", "stored_revision?": "integer",
                "covered_region?": "object", "retimed?": "object"},
    "combine": {
        "name": "string", "system": "string", "parts": "string[]", "alpha": "number[]", "goal": "number[]",
        "start": "number[]", "duration": "number", **_FEAS,
    },
    "synthesize": {
        "name": "string|null", "system": "string", "goal": "number[]", "parts": "string[]", "alpha": "number[]",
        "combined_goal": "number[]", "residual": "number", "extrapolated": "boolean", "hull": "string[]",
        "n_candidates": "integer", "method": "string", "duration": "number", "final": "number[]", **_FEAS,
    },
    "sequence": {
        "name": "string", "parts": "string[]", "revisions": "integer[]", "blend": "number", "duration": "number",
        "junction_times": "number[]|array", "start": "number[]", "final": "number[]", "max_step_y": "number[]",
        "max_step_yd": "number[]", "max_step_ydd": "number[]",
    },
    "mpc stabilize": {
        "preset": "string", "steps": "integer", "reached": "boolean", "time": "number", "final_state": "number[]",
        "final_error": "number", "iterations_median": "number|null", **_MPC_TIMING,
    },
    "mpc track": {
        "steps": "integer", "time": "number", "final_state": "number[]", "reference_end": "number[]",
        "final_error": "number", "reached": "boolean", "rmse": "number[]", "max_error": "number[]",
        "position_rmse": "number", "max_position_error": "number", **_MPC_TIMING,
    },
    "demos list": {
        "file": "string", "sha256": "string", "size": "integer", "start_timestamp_us": "integer", "duration": "number",
        "sys_name": "string|null", "ver_hw": "string|null", "damage": "object|null", "n_dropouts": "integer",
        "time_origin": "string", "dropouts": "object[]|array", "topics": "object[]|array",
    },
    "demos segment": {
        "file": "string", "topic": "string|null", "field": "string", "unit": "string", "threshold": "number|null",
        "n_samples": "integer", "n_segments": "integer", "segments": "object[]|array", "defects": "string[]|array",
    },
    "simulate helicopter": {
        "system": "string", "scenario": "string", "alpha": "number[]", "target_peak_pitch_deg": "number",
        "reference_peak_pitch_deg": "number", "achieved_peak_pitch_deg": "number", "pitch_rmse_deg": "number",
        "pitch_max_error_deg": "number", "travel_rmse_deg": "number", "travel_max_error_deg": "number",
        "final_pitch_deg": "number", "final_travel_deg": "number", "peak_roll_deg": "number",
        **_closed_loop("alpha", "gamma", "phi", deg=("alpha", "gamma", "phi")),
        **_closed_loop("alpha_dot", "gamma_dot", "phi_dot"),
        "rmse_alpha_deg": "number", "max_error_alpha_deg": "number", "rmse_gamma_deg": "number",
        "max_error_gamma_deg": "number", **_TRACKING, "demo_goals_deg": "number[][]",
    },
    "simulate uav2d": {
        "system": "string", "controller": "string", "goal": "number[]", "primitive?": "string",
        **_closed_loop("x", "y"), **_closed_loop("beta", deg=("beta",)), "rmse_x": "number", "max_error_x": "number",
        "rmse_y": "number", "max_error_y": "number", **_TRACKING, "final_distance_to_goal": "number",
        "peak_v": "number", "peak_w_deg": "number",
    },
    "simulate quadrotor": {
        "primitive": "string", "params": "string", "wind": "object", "exit_status": "string", "ok": "boolean",
        "flight_time": "number", "maneuver_end": "number", "rmse": "number", "max_error": "number",
        "final_error": "number", "max_tilt?": "number", "max_tilt_deg?": "number", "peak_thrust": "number",
        "end_jump": "number", "peak_thrust_to_weight": "number", "saturation_time": "number", "goal": "number[]",
        "trajectory": "string",
        "goal_change": "string", "predicted": "object", "plot": "string|null", "out": "string|null",
    },
    "library list": {"library": "string", "primitives": "object[]|array", "sequences": "object[]|array"},
    "library show": {
        "name": "string", "revision": "integer", "system": "string", "created": "string|null",
        "state_names": "string[]", "units": "string[]", "start": "number[]", "goal": "number[]",
        "duration": "number", "formulation": "string", "n_basis": "integer", "weights_shape": "integer[]",
        "provenance": "object", "has_learning": "boolean", "has_certificate": "boolean", "metadata": "object",
        "learning": "object|null", "certificate": "object|null", **_FEAS, "history?": "object[]", "plot?": "string",
    },
    "library remove": {"removed": "string", "primitives_left": "integer"},
    "library retime": {
        "name": "string", "revision": "integer", "from_revision": "integer", "system": "string", "duration": "number",
        "previous_duration": "number", "factor": "number", **_FEAS,
    },
    "library export": {"name": "string", "revision": "integer", "path": "string", "sha256": "string"},
    "library import": {"name": "string", "revision": "integer", "system": "string", "source": "string"},
    "library build": {
        "library": "string", "n_goals": "integer", "n_stored": "integer", "n_failed": "integer", "failures": "object",
        "n_skipped": "integer", "n_new": "integer", "n_lost": "integer", "complete": "boolean", "seconds": "number",
        "tasks_per_second": "number|null", "stage_seconds": "object", "workers": "integer|null",
        "scheduler": "string|null",
    },
    "library coverage": {
        "system": "string", "state_names": "string[]", "box_low": "number[]", "box_high": "number[]",
        "n_stored": "integer", "n_failed": "integer", "failures": "object", "n_samples": "integer",
        "reachable_fraction": "number", "plot": "string|null",
    },
    "plan": {
        "system": "string", "world": "string", "certified": "boolean", "clearance_m": "number", "margin_m": "number",
        "tube_radius_m": "number|null", "tube_horizon_s": "number|null", "terminal_radius_m": "number|null",
        "tightest_at_m": "number[]|array", "tightest_time_s": "number|null", "duration_s": "number",
        "route_length_m": "number", "route_waypoints": "number[][]|array", "pieces": "integer",
        "extrapolated_pieces": "integer", "primitives": "string[]|array", "refine_updates": "integer",
        "planning_seconds": "object", "wind_m_s": "number|null", "start": "array", "goal": "number[]",
        "flights?": "integer", "flights_outside_tube?": "integer", "flights_touching_obstacles?": "integer",
        "flown_clearance_min_m?": "number", "plot?": "string",
        "wind?": "string", "tube_rigorous?": "boolean", "tube_method?": "string", "tube_calibration_error_m?": "number",
        "route_planner?": "string", "overlap?": "number", "stretch?": "number", "vehicle?": "string",
        "flights_failed?": "integer", "flights_reached_goal?": "integer",
        "tube_calibration?": "string", "tube_cache_file?": "string|null", "planning_timing?": "string",
    },
    "reproduce": {
        "schema": "integer", "aeroprim_version": "string", "paper": "string", "seed": "integer", "reduced": "boolean",
        "settings": "object", "figures": "object", "agreement": "object[]|array", "n_agree": "integer",
        "n_claims": "integer", "n_settings": "integer", "n_by_construction": "integer", "headline": "string",
        "certificates": "object[]|array", "library": "object", "seconds": "number", "outputs": "object",
        "beyond_paper": "object",
    },
}


def _is(value: Any, kind: str) -> bool:
    if kind.endswith("[]"):
        return isinstance(value, list) and bool(value) and all(_is(v, kind[:-2]) for v in value)
    return {
        "null": value is None,
        "boolean": isinstance(value, bool),
        "integer": isinstance(value, int) and not isinstance(value, bool),
        "number": isinstance(value, (int, float)) and not isinstance(value, bool),
        "string": isinstance(value, str),
        "object": isinstance(value, dict),
        "array": isinstance(value, list),
    }[kind]


def check_json(command: str, obj: Mapping[str, Any]) -> list[str]:
    """What in ``obj`` (a parsed ``--json`` object of ``command``) differs from :data:`SCHEMAS`; empty if none."""
    schema = SCHEMAS[command]
    required = {k for k in schema if not k.endswith("?")}
    known = {k.rstrip("?"): t for k, t in schema.items()}
    problems = [f"{command}: missing key {k!r}" for k in sorted(required - set(obj))]
    problems += [f"{command}: undocumented key {k!r}" for k in sorted(set(obj) - set(known))]
    for key, value in obj.items():
        kind = known.get(key)
        if kind is not None and not any(_is(value, k) for k in kind.split("|")):
            problems.append(f"{command}: {key!r} is {type(value).__name__} {str(value)[:40]!r}, expected {kind}")
    return problems


def markdown() -> str:
    """Every schema as Markdown: one section per command, one line per key."""
    lines = []
    for command, schema in SCHEMAS.items():
        lines.append(f"- `aeroprim {command} --json`: " + ", ".join(f"`{k}` {t}" for k, t in schema.items()))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    import sys

    sys.stdout.write(markdown())
