"""``aeroprim learn NAME``: improve a stored primitive with PI^2 and store the result as a new revision."""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import typer

from aeroprim._errors import DivergenceError, ValidationError
from aeroprim.cli._limits import check_learn_size
from aeroprim.cli._output import emit_json, parse_vector, print_mapping

__all__ = ["register"]

log = logging.getLogger(__name__)

_COSTS = ("eq47", "eq47-raw", "via", "quadrotor")


def learn_command(
    name: str = typer.Argument(..., help="Name of the primitive in the maneuver library."),
    updates: int = typer.Option(100, "--updates", help="Number of PI^2 updates."),
    rollouts: int = typer.Option(10, "--rollouts", help="Rollouts per update."),
    reuse: int = typer.Option(5, "--reuse", help="Best rollouts of an update evaluated again in the next."),
    seed: int = typer.Option(0, "--seed", help="Seed of the exploration noise (same seed, same result)."),
    noise: float | None = typer.Option(
        None, "--noise", help="Initial noise std on the weights (default: from --noise-fraction)."
    ),
    noise_fraction: float = typer.Option(
        0.05, "--noise-fraction",
        help="Initial noise: the fraction of the primitive's speed scale (range / duration) by which it changes "
             "the velocities, RMS over time.",
    ),
    annealing: str = typer.Option("linear", "--annealing", help="Noise schedule: linear, exponential or constant."),
    dt: float = typer.Option(0.01, "--dt", help="Rollout step, s."),
    cost: str | None = typer.Option(
        None, "--cost",
        help="Cost: eq47 (the paper's eq. 47, each term scaled by the primitive: costs of order Q), eq47-raw "
             "(eq. 47 in SI units as printed), via (a via point) or quadrotor (jerk effort, thrust and tilt "
             "limits, the goal). Default: quadrotor for a quadrotor primitive, else eq47.",
    ),
    q: float = typer.Option(1000.0, "--q", help="eq47: weight Q of the squared velocity."),
    r: float = typer.Option(1.0, "--r", help="Weight R of the squared weights (control cost)."),
    terminal: float = typer.Option(1.0e4, "--terminal", help="eq47: weight of the squared final miss distance."),
    via: str | None = typer.Option(None, "--via", help="via: the point, comma-separated (one value per dim)."),
    via_time: float | None = typer.Option(None, "--via-time", help="via: when to pass the point, s."),
    limit_weight: float = typer.Option(
        1.0e6, "--limit-weight",
        help="Penalty e + e^2 on the relative excess e over the vehicle's limits (0: none; known systems only).",
    ),
    limit_margin: float = typer.Option(
        0.01, "--limit-margin",
        help="The limits penalty starts this fraction inside each limit (headroom for the learned result).",
    ),
    flown_weight: float = typer.Option(
        0.0, "--flown-weight",
        help="quadrotor: weight of the flown tracking error (every rollout flown in RotorPy; a maneuver flown at "
             "RMSE r adds W (r / 1 cm)^2). 0: off, nothing is flown.",
    ),
    flown_wind: str | None = typer.Option(
        None, "--flown-wind",
        help="quadrotor, with --flown-weight: wind of those flights, e.g. dryden:1,0,0,0.5,0.5,0.2 (seeded 0)."),
    workers: int = typer.Option(
        1, "--workers", help="Processes that evaluate the rollouts' costs (with --flown-weight: that fly them)."),
    force: bool = typer.Option(
        False, "--force", help="Store the result even if it is infeasible or not better than the stored revision."
    ),
    dry_run: bool = typer.Option(False, "--dry-run", help="Learn and report, but do not store a new revision."),
    library: Path | None = typer.Option(None, "--library", help="Library (else $AEROPRIM_LIBRARY, else user dir)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Improve a stored primitive with PI^2; the new weights become a new revision (the old one is kept)."""
    from aeroprim._checks import check_choice, check_int, check_positive
    from aeroprim.cli._feasibility import feasibility_entry
    from aeroprim.learning import (
        Eq47Cost,
        PI2Settings,
        QuadrotorCost,
        ScaledEq47Cost,
        ViaPointCost,
        WithLimits,
        best_feasible,
        learn,
    )
    from aeroprim.library import open_library
    from aeroprim.systems import FEASIBILITY_SYSTEMS

    if cost is not None:
        check_choice(cost, "--cost", _COSTS)
    check_positive(flown_weight, "--flown-weight", allow_zero=True)
    workers = check_int(workers, "--workers", minimum=1)
    if cost != "via" and (via is not None or via_time is not None):
        given = "--via" if via is not None else "--via-time"
        raise ValidationError(f"{given}: applies to --cost via only (the cost is {cost}); add --cost via or drop it")
    settings = PI2Settings(n_updates=updates, n_rollouts=rollouts, n_reuse=reuse, noise_std=noise,
                           noise_fraction=noise_fraction, noise_relative_to="velocity", annealing=annealing, dt=dt,
                           control_weight=None if cost in (None, "eq47", "quadrotor") else r)
    with open_library(library, readonly=dry_run) as lib:  # a dry run only reads
        record = lib.get(name)
        dmp = record.dmp
        check_learn_size(dmp.n_dims, dmp.n_basis, dmp.duration, dt, rollouts, reuse, updates)
        if via_time is not None and not (0.0 <= via_time <= dmp.duration):
            raise ValidationError(f"--via-time: expected a time within the primitive, 0 to {dmp.duration:g} s, "
                                  f"got {via_time:g}")
        known = record.system in FEASIBILITY_SYSTEMS and limit_weight > 0
        if cost is None:
            cost = "quadrotor" if record.system == "quadrotor" else "eq47"
        if (flown_weight > 0 or flown_wind is not None) and cost != "quadrotor":
            raise ValidationError(f"--flown-weight/--flown-wind: apply to --cost quadrotor only (the cost is {cost})")
        fn: Any
        if cost == "quadrotor":
            if record.system != "quadrotor":
                raise ValidationError(f"--cost quadrotor: expected a quadrotor primitive, {name!r} is of system "
                                      f"{record.system!r}")
            if flown_wind is not None:
                from aeroprim.sim import parse_wind

                parse_wind(flown_wind)  # refused here, not inside the first flight
            fn = QuadrotorCost.for_primitive(dmp, flown_weight=flown_weight, flown_wind=flown_wind)
        elif cost == "eq47":
            # Scaled by the first revision (the imitation), so that every revision is scored by the same cost.
            first = lib.history(name)[0].dmp
            fn = ScaledEq47Cost.for_primitive(dmp, system=record.system if known else None, q=q, r=r,
                                              terminal=terminal, limit_weight=limit_weight, limit_norm="exact",
                                              limit_margin=limit_margin,
                                              reference=first if first.weights.shape == dmp.weights.shape else None)
        else:
            if cost == "eq47-raw":
                fn = Eq47Cost(q=q, r=r, terminal=terminal)
            else:
                if via is None or via_time is None:
                    raise ValidationError("--via/--via-time: the via cost needs both a point and a time")
                point = parse_vector(via, "--via", size=dmp.n_dims)
                fn = ViaPointCost(point=tuple(point.tolist()), time=via_time, control_weight=r)
            if known:
                fn = WithLimits(fn, system=record.system, duration=dmp.duration, state_names=dmp.state_names,
                                limit_weight=limit_weight, limit_norm="exact", limit_margin=limit_margin)
        if workers > 1:
            from concurrent.futures import ProcessPoolExecutor

            with ProcessPoolExecutor(workers) as pool:  # same seed, same result, whatever the number of workers
                res = learn(dmp, fn, settings, rng=seed, executor=pool, chunks=workers)
        else:
            res = learn(dmp, fn, settings, rng=seed)
        if not (math.isfinite(res.initial_cost) and math.isfinite(res.final_cost)):
            raise DivergenceError(f"learn: no finite cost (initial {res.initial_cost:g}, final {res.final_cost:g}); "
                                  "the weights --q, --r or --terminal are too large for floating point")
        history = res.history()
        history["from_revision"] = record.revision
        previous = record.learning
        if previous is not None:
            runs = list(previous.get("previous_runs", []))
            runs.append({k: v for k, v in previous.items() if k != "previous_runs"})
            history["previous_runs"] = runs
        # What is chosen (and stored): the cheapest noiseless parameters of the run that the vehicle can fly (the
        # final ones unless a later update left the limits), else the final ones (refused below unless --force).
        chosen, chosen_update, chosen_cost = res.dmp, res.n_updates, res.final_cost
        if record.system in FEASIBILITY_SYSTEMS:
            sel = best_feasible(res, record.system, dt=dt)
            if sel.dmp is not None and sel.update is not None:
                chosen, chosen_update, chosen_cost = sel.dmp, sel.update, sel.cost
        history["chosen_update"] = chosen_update
        history["chosen_cost"] = chosen_cost if math.isfinite(chosen_cost) else None
        feasibility = feasibility_entry(chosen, record.system, dt=dt)
        before = feasibility_entry(dmp, record.system, dt=dt)
        problems = []
        if not chosen_cost < res.initial_cost:  # NaN (diverged) is not lower either
            problems.append(f"the cost did not go down ({res.initial_cost:.6g} -> {chosen_cost:.6g})")
        if feasibility["feasible"] is False:
            problems.append(f"the learned primitive is {feasibility['summary']}")
        history["feasibility"] = feasibility
        revision = record.revision
        stored = not dry_run and (not problems or force)
        if dry_run:
            reason = "dry run: nothing stored" + (f" (it would not be: {'; '.join(problems)})" if problems else "")
        elif problems and not force:
            reason = "not stored: " + "; ".join(problems) + " (--force stores it anyway)"
        elif problems:
            reason = "stored with --force although " + "; ".join(problems)
        else:
            reason = f"stored: the cost went down ({res.initial_cost:.6g} -> {chosen_cost:.6g})" + (
                "" if feasibility["feasible"] is None else " and it is feasible") + (
                "" if chosen_update == res.n_updates else
                f"; update {chosen_update} of {res.n_updates}, the cheapest within the limits")
        if stored:
            revision = lib.update(name, chosen, learning=history).revision
            log.info("stored %s revision %d", name, revision)
        else:
            log.info("%s: %s", name, reason)
    result = {
        "name": name,
        "from_revision": record.revision,
        "revision": revision,
        "stored": stored,
        "reason": reason,
        "cost": history["cost"],
        "seed": seed,
        "flown_weight": flown_weight if cost == "quadrotor" else None,
        "n_updates": updates,
        "n_rollouts": rollouts,
        "n_reuse": reuse,
        "initial_cost": res.initial_cost,
        "final_cost": res.final_cost,
        "chosen_update": chosen_update,
        "chosen_cost": chosen_cost,
        "costs": res.costs,
        "noise_first": res.noise[0] if updates else None,
        "noise_last": res.noise[-1] if updates else None,
        "skipped_updates": history["skipped_updates"],
        "feasibility": feasibility,
        "initial_feasibility": before,
    }
    if json_out:
        emit_json(result)
    else:
        print_mapping(f"PI^2 on {name}", {**result, "feasibility": feasibility["summary"],
                                          "initial_feasibility": before["summary"]})


def register(app: typer.Typer) -> None:
    """Add ``learn`` to the ``aeroprim`` command."""
    app.command("learn")(learn_command)
