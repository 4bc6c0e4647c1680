"""Figure of a plan: the world, OMPL's route, the maneuver, its certified tube and Monte-Carlo flights."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from aeroprim.plotting._base import PALETTE, new_figure, save_png

__all__ = ["plan_figure", "planning_forest_figure", "plot_beyond_planning_2d", "plot_beyond_planning_3d", "plot_plan",
           "plot_quadrotor_plan", "quadrotor_plan_figure"]


def plan_figure(world: Any, plan: Any, flights: Any | None = None, *, title: str | None = None) -> Any:
    """The 2-D world with a :class:`aeroprim.planning.Plan` and optional :class:`aeroprim.planning.Flights`.

    Parameters
    ----------
    world : World
    plan : Plan
    flights : Flights, optional
        Flown trajectories drawn thin.
    title : str, optional
    """
    from matplotlib.patches import Circle, Patch, Rectangle

    head = title or (f"{world.name}: certified clearance {plan.clearance:.2f} m (margin {plan.margin:.2f} m, "
                     f"tube radius {plan.tube_radius:.2f} m)")
    fig, ax = new_figure(1, 1, width=6.4, height=6.4, title=head)
    for b in world.boxes:
        ax.add_patch(Rectangle(tuple(b.low[:2]), *(b.high[:2] - b.low[:2]), color="0.35", zorder=2))
    for c in world.cylinders:
        ax.add_patch(Circle(tuple(c.center), c.radius, color="0.35", zorder=2))
    tube = plan.tube
    inside = tube.t <= plan.horizon
    for k in np.flatnonzero(inside)[:: max(1, int(inside.sum()) // 400)]:
        r = float(np.hypot(*tube.radius[k]))
        ax.add_patch(Circle(tuple(tube.center[k]), r, color=PALETTE["combined"], alpha=0.08, lw=0, zorder=3))
    if plan.terminal_radius > 0:
        ax.add_patch(Circle(tuple(plan.goal), plan.terminal_radius, fill=False, ls="--",
                            color=PALETTE["combined"], zorder=4, label="terminal ball"))
    wp = plan.route.waypoints
    ax.plot(wp[:, 0], wp[:, 1], "o--", color="0.55", ms=3, lw=1, label="OMPL route", zorder=4)
    ax.plot(plan.maneuver.y[:, 0], plan.maneuver.y[:, 1], color=PALETTE["combined"], lw=1.6,
            label="maneuver (library pieces)", zorder=5)
    if flights is not None:
        for i in range(flights.x.shape[0]):
            ax.plot(flights.x[i, :, 0], flights.x[i, :, 1], color=PALETTE["vehicle"], lw=0.5, alpha=0.5,
                    zorder=6, label="flights (box and wind draws)" if i == 0 else None)
    ax.plot(*plan.where, "x", color="black", ms=8, zorder=7, label="least clearance")
    ax.plot(*plan.start[:2], "s", color="black", ms=5, zorder=7)
    ax.plot(*plan.goal, "*", color="black", ms=10, zorder=7)
    ax.set_xlim(world.low[0], world.high[0])
    ax.set_ylim(world.low[1], world.high[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Patch(color=PALETTE["combined"], alpha=0.3, lw=0))
    labels.append("tube (error bound, not rigorous)")
    # below the map, not on it: an opaque legend in a corner hid the obstacles under it
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2, fontsize=7, frameon=False)
    return fig


def plot_plan(world: Any, plan: Any, path: str | Path, flights: Any | None = None) -> Path:
    """Save :func:`plan_figure` as a PNG at ``path``.

    Parameters
    ----------
    world : World
    plan : Plan
    path : path-like
    flights : Flights, optional
    """
    return save_png(plan_figure(world, plan, flights), path)


def quadrotor_plan_figure(world: Any, plan: Any, flights: Any | None = None, *, title: str | None = None) -> Any:
    """A 3-D world from above and the altitude over time, with a :class:`aeroprim.planning.QuadrotorPlan`.

    Parameters
    ----------
    world : World
        3-D (boxes drawn by their footprints and labelled with their tops).
    plan : QuadrotorPlan
    flights : QuadFlights, optional
        RotorPy flights drawn thin.
    title : str, optional
    """
    from matplotlib.patches import Circle, Patch, Rectangle

    head = title or (f"{world.name}: certified clearance {plan.clearance:.2f} m (margin {plan.margin:.2f} m, "
                     f"tube radius {plan.tube_radius:.2f} m, measured)")
    fig, (ax, az) = new_figure(1, 2, width=11.0, height=5.6, title=head)
    for b in world.boxes:
        ax.add_patch(Rectangle(tuple(b.low[:2]), *(b.high[:2] - b.low[:2]), color="0.35", zorder=2))
    for c in world.cylinders:
        ax.add_patch(Circle(tuple(c.center), c.radius, color="0.35", zorder=2))
    m, r = plan.maneuver, plan.tube_radius
    for k in range(0, m.t.size, max(1, m.t.size // 300)):
        ax.add_patch(Circle(tuple(m.y[k, :2]), r, color=PALETTE["combined"], alpha=0.06, lw=0, zorder=3))
    wp = plan.route.waypoints
    ax.plot(wp[:, 0], wp[:, 1], "o--", color="0.55", ms=3, lw=1, label=f"OMPL route ({plan.route.planner})",
            zorder=4)
    ax.plot(m.y[:, 0], m.y[:, 1], color=PALETTE["combined"], lw=1.6, label="maneuver (library pieces)", zorder=5)
    t_ref = m.t
    if flights is not None and flights.t[-1] > m.t[-1]:  # after the end: at rest at its last point
        t_ref = np.concatenate([m.t, flights.t[flights.t > m.t[-1]]])
    z_ref = np.concatenate([m.y[:, 2], np.full(t_ref.size - m.t.size, m.y[-1, 2])])
    az.fill_between(t_ref, z_ref - r, z_ref + r, color=PALETTE["combined"], alpha=0.25, lw=0)
    az.plot(t_ref, z_ref, color=PALETTE["combined"], lw=1.6)
    if flights is not None:
        for i in range(flights.position.shape[0]):
            lab = "RotorPy flights (wind, start draws)" if i == 0 else None
            ax.plot(flights.position[i, :, 0], flights.position[i, :, 1], color=PALETTE["vehicle"], lw=0.6,
                    alpha=0.6, zorder=6, label=lab)
            az.plot(flights.t, flights.position[i, :, 2], color=PALETTE["vehicle"], lw=0.6, alpha=0.6)
    ax.plot(*plan.where[:2], "x", color="black", ms=8, zorder=7, label="least clearance")
    ax.plot(*plan.start[:2], "s", color="black", ms=5, zorder=7)
    ax.plot(*plan.goal[:2], "*", color="black", ms=10, zorder=7)
    ax.set_xlim(world.low[0], world.high[0])
    ax.set_ylim(world.low[1], world.high[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("from above (trees in grey)", fontsize=9)
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Patch(color=PALETTE["combined"], alpha=0.3, lw=0))
    labels.append("tube (RotorPy Monte-Carlo, not rigorous)")
    # below the map, not on it: an opaque legend in a corner hid the obstacles under it
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2, fontsize=7, frameon=False)
    tops = sorted({round(float(b.high[2]), 2) for b in world.boxes})
    for z in tops[:3]:
        az.axhline(z, color="0.35", lw=0.8, ls=":")
    az.set_xlabel("t (s)")
    az.set_ylabel("z (m)")
    az.set_title("altitude: tube, flights" + (f"; tree tops dotted ({', '.join(f'{z:g}' for z in tops[:3])} m)"
                                              if tops else ""), fontsize=9)
    az.set_ylim(world.low[2], world.high[2])
    return fig


def plot_quadrotor_plan(world: Any, plan: Any, path: str | Path, flights: Any | None = None) -> Path:
    """Save :func:`quadrotor_plan_figure` as a PNG at ``path``.

    Parameters
    ----------
    world : World
    plan : QuadrotorPlan
    path : path-like
    flights : QuadFlights, optional
    """
    return save_png(quadrotor_plan_figure(world, plan, flights), path)


def planning_forest_figure(result: Any) -> Any:
    """The figure of a beyond-the-paper planning scenario (:class:`aeroprim.experiments.PlanningForestResult`).

    Parameters
    ----------
    result : PlanningForestResult
    """
    n = result.numbers
    clearance = f"certified clearance {n['certified_clearance_m']:.2f} m, tube {n['tube_radius_m']:.2f} m"
    flown = (f"{int(n['flights'])} flights, {int(n['flights_outside_tube'])} left the tube, flown clearance "
             f"{n['flown_clearance_min_m']:.2f} m")
    name = f"{result.world.name}, {result.kind} (beyond the paper)"
    if result.kind.startswith("3-D"):
        return quadrotor_plan_figure(result.world, result.plan, result.flights, title=f"{name}\n{clearance}; {flown}")
    # the 2-D figure is square and narrower: one line each, so the title fits its width
    return plan_figure(result.world, result.plan, result.flights, title=f"{name}\n{clearance}\n{flown}")


def plot_beyond_planning_2d(result: Any) -> Any:
    """The ``beyond_planning_2d`` entry of ``reproduce``: :func:`planning_forest_figure`.

    Parameters
    ----------
    result : PlanningForestResult
    """
    return planning_forest_figure(result)


def plot_beyond_planning_3d(result: Any) -> Any:
    """The ``beyond_planning_3d`` entry of ``reproduce``: :func:`planning_forest_figure`.

    Parameters
    ----------
    result : PlanningForestResult
    """
    return planning_forest_figure(result)
