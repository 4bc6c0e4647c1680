"""``aeroprim simulate helicopter`` and ``aeroprim simulate uav2d``: fly a primitive on a vehicle model.

With no further arguments, ``helicopter`` runs the paper's Figure 4 scenario and ``uav2d`` a default maneuver:
from rest at the origin to (1.5, 1.5) m along a smooth (quintic) path, tracked by input-output linearization
with dynamic extension (eqs. 43-46) or by the feedforward of eqs. 37-41.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from aeroprim._errors import ValidationError
from aeroprim.cli._output import emit_json, option_names, parse_vector, print_mapping

if TYPE_CHECKING:  # numpy and the models are imported when a command runs, not at start-up
    import numpy as np

    from aeroprim.control import ClosedLoopResult, Reference

__all__ = ["register"]

simulate_app = typer.Typer(help="Fly a primitive on a vehicle model and report the tracking.", no_args_is_help=True)

_JSON = typer.Option(False, "--json", help="Print one JSON object.")
_DEG = typer.Option(False, "--deg", help="Angle options in degrees (radians by default, as everywhere).")


def _degrees(values: np.ndarray) -> list[float]:
    return [math.degrees(float(v)) for v in values]


_MAX_CLI_STEPS = 1_000_000


def _units(out: dict[str, Any], extra: dict[str, str]) -> dict[str, str]:
    """Units of a simulation summary for people: ``*_deg`` in deg, ``*_x``, ``*_y``, distances in m, ``*_dot`` rad/s."""
    units = {k: "deg" for k in out if k.endswith("_deg")}
    units.update({k: "m" for k in out if k.endswith(("_x", "_y")) or "distance" in k})
    units.update({k: "rad/s" for k in out if k.endswith("_dot")})  # angular rates stay in SI
    return {**units, **extra}


def _check_step(dt: float, duration: float) -> float:
    """``--dt`` as a positive step that fits at least once and at most a million times in ``--duration``."""
    from aeroprim._checks import check_positive

    h, end = check_positive(dt, "--dt"), check_positive(duration, "--duration")
    if h > end:
        raise ValidationError(f"--dt: expected a step no longer than --duration ({end:g} s), got {h:g}")
    if end / h > _MAX_CLI_STEPS:
        raise ValidationError(f"--dt: {h:g} s gives {end / h:.3g} steps over {end:g} s, at most {_MAX_CLI_STEPS}")
    return h


def _closed_loop_summary(res: ClosedLoopResult, angles: tuple[str, ...]) -> dict[str, Any]:
    """Peak and final states, RMSE, max error and saturation; angles in degrees (``*_deg`` keys)."""
    import numpy as np

    out: dict[str, Any] = {}
    for i, name in enumerate(res.state_names):
        col = res.x[:, i]
        if name in angles:
            out[f"final_{name}_deg"] = math.degrees(float(col[-1]))
            out[f"peak_{name}_deg"] = math.degrees(float(col[np.argmax(np.abs(col))]))
        else:
            out[f"final_{name}"] = float(col[-1])
            out[f"peak_{name}"] = float(col[np.argmax(np.abs(col))])
    for j, name in enumerate(res.reference_names):
        if name in angles:
            out[f"rmse_{name}_deg"] = math.degrees(float(res.rmse[j]))
            out[f"max_error_{name}_deg"] = math.degrees(float(res.max_error[j]))
        else:
            out[f"rmse_{name}"] = float(res.rmse[j])
            out[f"max_error_{name}"] = float(res.max_error[j])
    out["n_steps"] = int(res.t.size - 1)
    out["n_saturated"] = res.n_saturated
    out["saturation_counts"] = {n: int(c) for n, c in zip(res.plant_input_names, res.saturation_counts, strict=True)}
    out["max_saturation_excess"] = {
        n: float(e) for n, e in zip(res.plant_input_names, res.max_saturation_excess, strict=True)
    }
    return out


@simulate_app.command("helicopter")
def helicopter(
    target_peak: float = typer.Option(round(math.radians(16.7), 6), "--target-peak",
                                      help="Peak pitch of the combined reference, rad (deg with --deg)."),
    duration: float = typer.Option(8.0, "--duration", help="Length of the maneuver, s."),
    dt: float = typer.Option(0.01, "--dt", help="Control and sample step, s."),
    n_basis: int = typer.Option(30, "--n-basis", help="Basis functions per DMP."),
    lambda_alpha: float = typer.Option(4.0, "--lambda-alpha", help="Pitch error rate, 1/s."),
    lambda_phi: float = typer.Option(8.0, "--lambda-phi", help="Roll error rate, 1/s."),
    lambda_gamma: float = typer.Option(1.0, "--lambda-gamma", help="Travel error rate, 1/s."),
    phi_max: float = typer.Option(round(math.radians(30.0), 6), "--phi-max",
                                  help="Largest roll the travel loop may ask for, rad (deg with --deg)."),
    v_max: float = typer.Option(24.0, "--v-max", help="Motor voltage bound 0 <= V <= v_max (no reverse thrust), V."),
    deg: bool = _DEG,
    json_out: bool = _JSON,
) -> None:
    """Figure 4: two pitch primitives (-5.7 -> 13.7 and -> 20.3 deg, with travel) combined and flown."""
    from aeroprim._checks import check_int, check_positive, check_range, check_samples
    from aeroprim.control import HelicopterFLGains
    from aeroprim.experiments import figure4_helicopter
    from aeroprim.systems import HelicopterParams

    _check_step(dt, duration)
    check_samples(duration, dt, check_int(n_basis, "--n-basis", minimum=2), names=("--duration", "--dt", "--n-basis"))
    phi_max_deg = phi_max if deg else math.degrees(phi_max)
    peak_deg = target_peak if deg else math.degrees(target_peak)
    check_range(phi_max_deg, "--phi-max", 0.0, 90.0, inclusive=False)  # checked in degrees (up to 90)
    names = {"lambda_alpha": "--lambda-alpha", "lambda_phi": "--lambda-phi", "lambda_gamma": "--lambda-gamma",
             "target_peak_deg": "--target-peak" if deg else "--target-peak (in degrees)"}
    with option_names(names):
        gains = HelicopterFLGains(
            lambda_alpha=lambda_alpha, lambda_phi=lambda_phi, lambda_gamma=lambda_gamma,
            phi_max=math.radians(phi_max_deg)
        )
        params = HelicopterParams(v_max=check_positive(v_max, "--v-max"))
        res = figure4_helicopter(
            target_peak_deg=peak_deg, duration=duration, dt=dt, n_basis=n_basis, gains=gains, params=params
        )
    out: dict[str, Any] = {"system": "helicopter", "scenario": "figure4", **res.summary()}
    out.update(_closed_loop_summary(res.closed_loop, ("alpha", "gamma", "phi")))
    out["demo_goals_deg"] = [_degrees(d[-1]) for d in res.demos]
    if json_out:
        emit_json(out)
    else:
        print_mapping("helicopter: Figure 4", {k: v for k, v in out.items() if not isinstance(v, dict)},
                      units=_units(out, {}))


def _uav_reference(goal: np.ndarray, t_move: float, t_end: float, dt: float) -> Reference:
    import numpy as np

    from aeroprim.control import Reference

    t = np.linspace(0.0, t_end, round(t_end / dt) + 1)
    s = np.clip(t / t_move, 0.0, 1.0)
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    rate = np.where(s < 1.0, 30 * s**2 * (1 - s) ** 2 / t_move, 0.0)
    acc = np.where(s < 1.0, 60 * s * (1 - s) * (1 - 2 * s) / t_move**2, 0.0)
    return Reference(t=t, y=np.outer(shape, goal), yd=np.outer(rate, goal), ydd=np.outer(acc, goal), names=("x", "y"))


def _primitive_reference(primitive: str, library: Path | None, goal: str | None, t_end: float,
                         dt: float) -> tuple[Reference, np.ndarray, np.ndarray]:
    """The reference (x, y) of a stored or saved uav2d primitive rolled out over ``t_end``; its start and goal."""
    import numpy as np

    from aeroprim.cli._names import resolve_primitive
    from aeroprim.control import Reference

    dmp, source, rec = resolve_primitive(primitive, library)
    if rec is not None and rec.system not in ("uav2d", "unknown"):
        raise ValidationError(f"PRIMITIVE: {source} is a {rec.system!r} primitive; simulate uav2d flies uav2d ones")
    if dmp.n_dims not in (2, 3):
        raise ValidationError(f"PRIMITIVE: expected a primitive of x, y (and beta), got {dmp.n_dims} dimensions")
    new_goal = None
    if goal is not None:
        xy = parse_vector(goal, "--goal", size=2)
        new_goal = np.concatenate([xy, np.asarray(dmp.goal)[2:]])
    r = dmp.rollout(dt=dt, t_end=max(t_end, dmp.duration), goal=new_goal)
    assert r.yd is not None and r.ydd is not None
    ref = Reference(t=r.t, y=r.y[:, :2], yd=r.yd[:, :2], ydd=r.ydd[:, :2], names=("x", "y"))
    return ref, np.asarray(dmp.start, dtype=float), np.asarray(r.goal, dtype=float)


@simulate_app.command("uav2d")
def uav2d(
    primitive: str | None = typer.Argument(None, help="A uav2d primitive to fly: a library name or a primitive "
                                           "file (default: a smooth path from the origin to --goal)."),
    goal: str | None = typer.Option(None, "--goal", help="Goal position x,y in m (default 1.5,1.5; with "
                                    "PRIMITIVE: its new goal).", show_default=False),
    library: Path | None = typer.Option(None, "--library", help="Library path (else $AEROPRIM_LIBRARY, else "
                                        "user dir)."),
    move_time: float = typer.Option(15.0, "--move-time", help="Time to reach the goal, s (the smooth path)."),
    duration: float = typer.Option(20.0, "--duration", help="Length of the simulation, s."),
    dt: float = typer.Option(0.05, "--dt", help="Control step, s."),
    controller: str = typer.Option("iol", "--controller", help="iol (eqs. 43-46) or feedforward (eqs. 37-41)."),
    heading: float | None = typer.Option(
        None, "--heading", help="Initial heading, rad (deg with --deg; default: 0 for iol, the path's direction "
        "for feedforward)."
    ),
    kp: float = typer.Option(1.0, "--kp", help="Position gain of eqs. 45-46, 1/s^2."),
    kd: float = typer.Option(2.0, "--kd", help="Velocity gain of eqs. 45-46, 1/s."),
    v_max: float = typer.Option(0.6, "--v-max", help="Airspeed bound |v| <= v_max, m/s."),
    w_max: float = typer.Option(round(math.pi / 4, 6), "--w-max",
                                help="Turn-rate bound |w| <= w_max, rad/s (deg/s with --deg)."),
    deg: bool = _DEG,
    json_out: bool = _JSON,
) -> None:
    """Fly the 2D UAV along a primitive (PRIMITIVE) or from rest at the origin to a goal along a smooth path."""
    import numpy as np

    from aeroprim._checks import check_choice, check_positive
    from aeroprim.control import UnicycleFeedforward, UnicycleIOLGains, UnicycleIOLinearization, track
    from aeroprim.systems import Unicycle2D, UnicycleParams

    check_choice(controller, "--controller", ("iol", "feedforward"))
    t_move = check_positive(move_time, "--move-time")
    t_end = check_positive(duration, "--duration")
    if primitive is None:
        g = parse_vector("1.5,1.5" if goal is None else goal, "--goal", size=2)
        if t_end < t_move:
            raise ValidationError(f"--duration: expected at least --move-time ({t_move:g} s), got {t_end:g}")
    vm, wm = check_positive(v_max, "--v-max"), check_positive(w_max, "--w-max")
    wm = math.radians(wm) if deg else wm
    system = Unicycle2D(UnicycleParams(v_min=-vm, v_max=vm, w_min=-wm, w_max=wm))
    x0 = np.zeros(3)
    if primitive is None:
        ref = _uav_reference(g, t_move, t_end, _check_step(dt, t_end))
    else:
        ref, start, goal_full = _primitive_reference(primitive, library, goal, t_end, _check_step(dt, t_end))
        t_end = float(ref.t[-1])
        g = goal_full[:2]
        x0[:2] = start[:2]
        if start.size == 3:
            x0[2] = start[2]
    with option_names({"kp1": "--kp", "kp2": "--kp", "kd1": "--kd", "kd2": "--kd"}):
        ctrl = (
            UnicycleIOLinearization(UnicycleIOLGains(kp1=kp, kd1=kd, kp2=kp, kd2=kd))
            if controller == "iol"
            else UnicycleFeedforward()
        )
    if heading is not None:
        x0[2] = math.radians(heading) if deg else heading
    elif controller == "feedforward" and primitive is None:
        x0[2] = math.atan2(g[1], g[0])
    elif controller == "feedforward":
        x0[2] = math.atan2(ref.yd[1, 1], ref.yd[1, 0]) if np.any(ref.yd[1] != 0) else x0[2]
    res = track(system, ctrl, ref, x0, dt=dt, t_end=t_end)
    out: dict[str, Any] = {"system": "uav2d", "controller": controller, "goal": [float(v) for v in g]}
    if primitive is not None:
        out["primitive"] = primitive
    out.update(_closed_loop_summary(res, ("beta",)))
    out["final_distance_to_goal"] = float(np.hypot(*(res.x[-1, :2] - g)))
    out["peak_v"] = float(np.max(np.abs(res.u[:, 0])))
    out["peak_w_deg"] = math.degrees(float(np.max(np.abs(res.u[:, 1]))))
    if json_out:
        emit_json(out)
    else:
        print_mapping(f"uav2d: {controller}", {k: v for k, v in out.items() if not isinstance(v, dict)},
                      units=_units(out, {"peak_v": "m/s", "peak_w_deg": "deg/s", "goal": "m"}))


def register(app: typer.Typer) -> None:
    """Add ``aeroprim simulate ...`` to the root application."""
    from aeroprim.cli._simulate_quadrotor import quadrotor  # ``simulate quadrotor`` (issue 18)

    if "quadrotor" not in {c.name for c in simulate_app.registered_commands}:
        simulate_app.command("quadrotor")(quadrotor)
    app.add_typer(simulate_app, name="simulate")
