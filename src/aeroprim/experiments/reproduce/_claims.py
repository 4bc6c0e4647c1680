"""The numbers the paper states (section 3), each next to what the pipeline measured.

Every row is computed from the figure outcomes' result objects; a figure that did not run has no rows.
Tolerances are stated in the row: angles to 0.05-0.1 deg, positions to the MPC's stopping tolerance 1e-2 m,
protocol sizes exactly.

Each row has a ``kind``: ``setting`` (an input copied from the paper: the run uses it, so it cannot disagree),
``by_construction`` (true because of how it was computed; the row says why) or ``measured`` (a result the run
could have got wrong). The headline counts measured rows only. Where the run's setting differs from the
paper's, the row's note says so.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from aeroprim.experiments._figure4_helicopter import Figure4Result
from aeroprim.experiments._figure6_figure9_mpc import Figure6Result, Figure9Result
from aeroprim.experiments._figure8_combination import Figure8Result
from aeroprim.experiments._figure10_pi2_transfer import Figure10Result
from aeroprim.experiments.reproduce._types import AgreementRow
from aeroprim.learning import LearningResult
from aeroprim.primitives import DMP

__all__ = ["PAPER", "claims_fig4", "claims_fig6", "claims_fig8", "claims_fig9", "claims_fig10", "claims_fig11",
           "claims_fig12"]

#: What the paper states, by name.
PAPER: dict[str, float | tuple[float, ...]] = {
    "start_pitch_deg": -5.7,
    "goal_pitch_low_deg": 13.7,
    "goal_pitch_high_deg": 20.3,
    "combined_peak_deg": 16.7,
    "uav_start": (0.0, 0.0, 0.0),
    "uav_goal_far": (1.5, 1.5, 0.0),
    "uav_goal_near": (1.0, 1.0, 0.0),
    "uav_goal_combined": (1.25, 1.25, 0.0),
    "mpc_dt": 0.2,
    "mpc_horizon": 10.0,
    "mpc_v_limits": (-0.6, 0.6),
    "mpc_w_limits": (-math.pi / 4, math.pi / 4),
    "pi2_updates": 100.0,
    "pi2_rollouts": 10.0,
    "pi2_basis": 10.0,
    "pi2_reuse": 5.0,
}

#: Positions: the MPC's stopping tolerance (norm of the state error), m.
POSITION_TOL = 1e-2


def _tuple(x: object) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x, dtype=np.float64).reshape(-1))


def _demo_setup(provenance: Mapping[str, Any]) -> str:
    """How a Figure 8 demonstration was made, with every setting that differs from ref. [43]."""
    mpc = provenance.get("mpc")
    if provenance.get("kind") != "mpc_point_stabilization" or not isinstance(mpc, Mapping):
        return f"demonstration: {provenance.get('kind', 'unknown')} (not the paper's MPC)"
    horizon = mpc.get("horizon")
    q_terminal = mpc.get("q_terminal")
    differs = []
    paper_n = 10  # ref. [43], PAPER["mpc_horizon"]
    if horizon is not None and int(horizon) != paper_n:
        differs.append(f"horizon N = {int(horizon)} (paper N = {paper_n})")
    if q_terminal is not None and any(float(v) != 0.0 for v in q_terminal):
        differs.append("terminal weight diag(" + ", ".join(f"{float(v):g}" for v in q_terminal)
                       + ") (paper: none)")
    if mpc.get("terminal_constraint"):
        differs.append("terminal constraint x_N = goal (paper: none)")
    r_delta = mpc.get("r_delta")
    if r_delta is not None and any(float(v) != 0.0 for v in r_delta):
        differs.append("input-rate weight diag(" + ", ".join(f"{float(v):g}" for v in r_delta)
                       + ") from rest (paper: none)")
    v_lim = mpc.get("v_limits")
    if v_lim is not None and not math.isclose(float(max(abs(float(v)) for v in v_lim)), 0.6):
        differs.append(f"|v| <= {max(abs(float(v)) for v in v_lim):.3g} m/s (paper 0.6)")
    return ("MPC differs from ref. [43]: " + ", ".join(differs)) if differs else "MPC as in ref. [43]"


def claims_fig4(r: Figure4Result) -> list[AgreementRow]:
    """Figure 4's rows."""
    start = np.degrees(r.demos[:, 0, 0])
    final = np.degrees(r.demos[:, -1, 0])
    return [
        AgreementRow("fig4", "pitch maneuvers start at -5.7 deg", (-5.7, -5.7), _tuple(start),
                     0.05, unit="deg", note="first sample of both demonstrations", kind="by_construction",
                     reason="the simulated demonstrations are started at the paper's -5.7 deg"),
        AgreementRow("fig4", "first primitive elevates pitch to 13.7 deg", PAPER["goal_pitch_low_deg"],
                     float(final[0]), 0.1, unit="deg", note="final pitch of the flown demonstration",
                     kind="by_construction",
                     reason="the demonstration is designed as a pilot's step command to the paper's 13.7 deg"),
        AgreementRow("fig4", "second primitive elevates pitch to 20.3 deg", PAPER["goal_pitch_high_deg"],
                     float(final[1]), 0.1, unit="deg", note="final pitch of the flown demonstration",
                     kind="by_construction",
                     reason="the demonstration is designed as a pilot's step command to the paper's 20.3 deg"),
        AgreementRow("fig4", "combined reference pitch reaches 16.7 deg", PAPER["combined_peak_deg"],
                     float(r.reference_peak_deg), 0.05, unit="deg",
                     note=f"peak pitch of the combined rollout, alpha = ({r.alpha[0]:.4f}, {r.alpha[1]:.4f})",
                     kind="by_construction",
                     reason=f"alpha is solved (root bracketing) for the --target-peak {r.target_peak_deg:g} deg"),
        AgreementRow("fig4", "helicopter follows the combined reference to 16.7 deg", PAPER["combined_peak_deg"],
                     float(r.achieved_peak_deg), 0.1, unit="deg",
                     note=f"peak pitch flown by feedback linearization; pitch RMSE {r.pitch_rmse_deg:.3f} deg; "
                          f"motors (K_f 0.1188 N/V, 0-24 V, no reverse thrust) saturated at {r.n_saturated} steps"),
    ]


def claims_fig6(r: Figure6Result) -> list[AgreementRow]:
    """Figure 6's rows."""
    run = r.run
    s = run.settings
    return [
        AgreementRow("fig6", "maneuver starts at (0, 0, 0)", PAPER["uav_start"], _tuple(run.states[0]), 1e-12,
                     unit="m, m, rad", note="initial state of the run", kind="setting"),
        AgreementRow("fig6", "MPC reaches the goal (1.5, 1.5, 0)", PAPER["uav_goal_far"], _tuple(run.final_state),
                     POSITION_TOL, unit="m, m, rad",
                     note=f"final state after {run.steps} samples; error norm {run.final_error:.2e}"),
        AgreementRow("fig6", "MPC sample time 0.2 s (ref. [43])", PAPER["mpc_dt"], float(s.dt), 0.0, unit="s",
                     note="settings of the run", kind="setting"),
        AgreementRow("fig6", "MPC horizon N = 10 (ref. [43])", PAPER["mpc_horizon"],
                     float(run.predicted_states.shape[1] - 1), 0.0, unit="samples",
                     note="length of every predicted horizon", kind="setting"),
        AgreementRow("fig6", "airspeed bounds v in [-0.6, 0.6] (ref. [43])", PAPER["mpc_v_limits"],
                     _tuple(s.v_limits), 0.0, unit="m/s", note="settings of the run", kind="setting"),
        AgreementRow("fig6", "turn-rate bounds w in [-pi/4, pi/4] (ref. [43])", PAPER["mpc_w_limits"],
                     _tuple(s.w_limits), 0.0, unit="rad/s", note="settings of the run", kind="setting"),
        AgreementRow("fig6", "applied inputs stay within |v| <= 0.6, |w| <= pi/4", (0.6, math.pi / 4),
                     (float(np.max(np.abs(run.inputs[:, 0]))), float(np.max(np.abs(run.inputs[:, 1])))), 1e-7,
                     comparison="at_most", unit="m/s, rad/s",
                     note="largest |v|, |w| applied; IPOPT relaxes bounds by 1e-8 (relative)"),
    ]


def claims_fig8(r: Figure8Result) -> list[AgreementRow]:
    """Figure 8's rows."""
    ro = np.asarray(r.combined_rollout.y)
    rows = [
        AgreementRow("fig8", f"demonstration reaches the goal {g}", PAPER[key], _tuple(d[-1]), POSITION_TOL,
                     unit="m, m, rad", note=f"final state of the MPC demonstration; {_demo_setup(prov)}")
        for g, key, d, prov in (("(1, 1, 0)", "uav_goal_near", r.demo_states[0], r.provenance[0]),
                                ("(1.5, 1.5, 0)", "uav_goal_far", r.demo_states[1], r.provenance[1]))
    ]
    rows += [
        AgreementRow("fig8", "primitives combined with alpha = 0.5", (0.5, 0.5), _tuple(r.alpha), 1e-12,
                     note="weights of the parallel combination (eq. 25)", kind="setting"),
        AgreementRow("fig8", "combined primitive has the goal (1.25, 1.25, 0)", PAPER["uav_goal_combined"],
                     _tuple(r.combined_goal), 1e-12, unit="m, m, rad",
                     note="sum alpha_i g_i of the MPC targets", kind="by_construction",
                     reason="eq. 25 sets the combined goal to sum alpha_i g_i of the two targets"),
        AgreementRow("fig8", "combined trajectory ends at (1.25, 1.25, 0)", PAPER["uav_goal_combined"],
                     _tuple(ro[-1]), POSITION_TOL, unit="m, m, rad",
                     note=f"last sample of the combined rollout (t = {float(r.combined_rollout.t[-1]):.2f} s)"),
    ]
    return rows


def claims_fig9(r: Figure9Result) -> list[AgreementRow]:
    """Figure 9's rows."""
    tr = r.tracking
    return [
        AgreementRow("fig9", "MPC follows the combined trajectory to (1.25, 1.25, 0)", PAPER["uav_goal_combined"],
                     _tuple(tr.states[-1]), POSITION_TOL, unit="m, m, rad",
                     note=f"final state; position RMSE along the way {tr.position_rmse:.3g} m, "
                          f"max {tr.max_position_error:.3g} m"),
        AgreementRow("fig9", "tracking MPC keeps the sample time 0.2 s and horizon 10",
                     (0.2, 10.0),
                     (float(tr.settings.dt), float(tr.predicted_states.shape[1] - 1)), 0.0, unit="s, samples",
                     note="settings of the run; length of every predicted horizon", kind="setting"),
        AgreementRow("fig9", "applied inputs stay within |v| <= 0.6, |w| <= pi/4", (0.6, math.pi / 4),
                     (float(np.max(np.abs(tr.inputs[:, 0]))), float(np.max(np.abs(tr.inputs[:, 1])))), 1e-7,
                     comparison="at_most", unit="m/s, rad/s",
                     note="largest |v|, |w| applied; IPOPT relaxes bounds by 1e-8 (relative)"),
    ]


def _protocol(figure: str, res: LearningResult) -> list[AgreementRow]:
    reused = np.sum(res.reused, axis=1)[1:] if res.n_updates > 1 else np.array([res.settings.n_reuse])
    return [
        AgreementRow(figure, "100 PI^2 updates", PAPER["pi2_updates"], float(res.n_updates), 0.0, unit="updates",
                     note="length of the learning curve minus the initial point", kind="setting"),
        AgreementRow(figure, "10 rollouts (trials) per update", PAPER["pi2_rollouts"],
                     float(res.rollout_costs.shape[1]), 0.0, unit="rollouts", note="rollouts costed per update",
                     kind="setting"),
        AgreementRow(figure, "10 basis functions (weights) per dimension", PAPER["pi2_basis"],
                     float(res.dmp.n_basis), 0.0, unit="basis functions", note="settings of the run", kind="setting"),
        AgreementRow(figure, "the 5 best trials are rerun in the next update", PAPER["pi2_reuse"],
                     float(np.max(reused)), 0.0, unit="rollouts",
                     note=f"most reused rollouts in any update after the first (min {int(np.min(reused))})",
                     kind="setting"),
    ]


def _how(r: Figure10Result) -> str:
    """How the costs were measured (closed loop or DMP only), for the rows' notes."""
    return ("costs of the UAV flying each rollout under IO linearization (eqs. 43-46), scaled eq. 47 with the uav2d "
            "limits penalized on the primitive" if r.closed_loop else "costs of the DMP rollouts alone")


def _flyable(figure: str, what: str, dmp: DMP, flown: object) -> AgreementRow:
    """A row: the primitive's rollout keeps the uav2d limits (worst value over its limit <= 1)."""
    from aeroprim.primitives import primitive_feasibility

    f = primitive_feasibility(dmp, "uav2d")
    ratios = [abs(c.maximum) / c.limit for c in f.checks]
    worst = max(f.checks, key=lambda c: abs(c.maximum) / c.limit)
    return AgreementRow(figure, f"{what} is flyable by the 2D UAV (speed, turn rate, heading along the path)", 1.0,
                        float(max(ratios)), 1e-9, comparison="at_most", unit="worst value / limit",
                        note=f"{f.summary()}; worst: {worst.describe()}; {flown}")


def claims_fig10(r: Figure10Result) -> list[AgreementRow]:
    """Figure 10's rows."""
    p = r.primitives[0]
    flown = "" if p.flown_learned is None else (
        f"flown under IO linearization it ends at ({p.flown_learned[-1, 0]:.3f}, {p.flown_learned[-1, 1]:.3f}) m, "
        f"heading {p.flown_learned[-1, 2]:.3f} rad")
    return [
        *_protocol("fig10", p.learning),
        AgreementRow("fig10", "learned maneuver ends at the goal (1.5, 1.5)", (1.5, 1.5),
                     _tuple(p.y_learned[-1, :2]), POSITION_TOL, unit="m",
                     note=f"final (x, y) of the noiseless learned rollout (update {p.chosen_update}, the cheapest "
                          "within the uav2d limits, as `aeroprim learn` keeps it)"),
        _flyable("fig10", "the learned maneuver", p.learned, flown),
    ]


def claims_fig11(r: Figure10Result) -> list[AgreementRow]:
    """Figure 11's rows."""
    rows = []
    for p in r.primitives:
        g = f"({p.goal[0]:g}, {p.goal[1]:g})"
        res = p.learning
        kept = float(res.curve[p.chosen_update]) if p.chosen_update is not None else res.final_cost
        rows.append(AgreementRow("fig11", f"learning lowers the cost of the primitive to {g}", 1.0,
                                 kept / res.initial_cost, 0.0, comparison="below",
                                 unit="cost ratio kept / initial",
                                 note=f"cost {res.initial_cost:.4g} -> {kept:.4g} (update {p.chosen_update} of "
                                      f"{res.n_updates}, the cheapest within the uav2d limits; final "
                                      f"{res.final_cost:.4g}); {_how(r)}"))
    return rows


def claims_fig12(r: Figure10Result) -> list[AgreementRow]:
    """Figure 12's rows."""
    n_l, n_u = r.updates_from_learned, r.updates_from_unlearned
    n_max = r.from_unlearned.n_updates
    ratio = math.inf if n_l is None else n_l / (n_u if n_u is not None else n_max + 1)
    return [
        AgreementRow("fig12", "combined primitive has the goal (1.25, 1.25, 0)", PAPER["uav_goal_combined"],
                     _tuple(r.from_learned.dmp.goal), POSITION_TOL, unit="m, m, rad",
                     note=f"goal of the alpha = ({r.alpha[0]:g}, {r.alpha[1]:g}) combination (eq. 25) of the "
                          "demonstrated goals (MPC demonstrations stop within 1e-2 of theirs)",
                     kind="by_construction",
                     reason="eq. 25 sets the combined goal to sum alpha_i g_i of the demonstrated goals"),
        AgreementRow("fig12", "learning is transferred: the combination of learned primitives starts at a lower "
                     "cost than the combination of un-learned ones", 1.0,
                     r.cost_from_learned / r.cost_from_unlearned, 0.0, comparison="below",
                     unit="cost ratio learned / un-learned",
                     note=f"initial cost {r.cost_from_learned:.4g} vs {r.cost_from_unlearned:.4g}"),
        AgreementRow("fig12", "learning is transferred: the combined learned primitive needs fewer updates", 1.0,
                     ratio, 0.0, comparison="below", unit="update ratio learned / un-learned",
                     note=f"updates to reach {r.target_cost:.4g} (the un-learned run's final cost): {n_l} vs {n_u}; "
                          f"{_how(r)}"),
        *([] if r.chosen_from_learned is None else
          [_flyable("fig12", "the combination of learned primitives, learned further", r.chosen_from_learned[0],
                    f"update {r.chosen_from_learned[1]} of {r.from_learned.n_updates}, the cheapest within the "
                    "limits")]),
    ]
