"""The flags of a path or a route to profile and the problems they describe, shared by
`profile` and `pareto`; the start time of the route files `plan` and `profile` write."""

from __future__ import annotations

import argparse
import math
from typing import Any

from skidsteer.model.errors import InputError

from . import _common as C
from ._limits import check_nodes

__all__ = ["add_path_arguments", "add_start_time_argument", "route_from_args", "route_settings", "problem_from_args"]


def add_path_arguments(p: argparse.ArgumentParser) -> None:
    """Add the flags of a path and its speed bounds (shared with `pareto`) to parser ``p``."""
    p.add_argument("path", metavar="PATHFILE|SCENARIO", help="`skidsteer plan --json` output (the route as planned: each run between turns in place and changes of direction profiled from rest to rest), a CSV of x,y[,heading] waypoints, or a map scenario name (planned with `skidsteer plan`, with --vehicle and --params)")
    p.add_argument("--nodes", type=int, default=None, help="number of nodes along the path (default: one per 5 cm, 50..400)")
    p.add_argument("--v-start", type=float, default=0.0, help="speed at the start [m/s] (default 0)")
    p.add_argument("--v-end", type=float, default=0.0, help="speed at the end [m/s] (default 0)")
    p.add_argument("--accel-max", type=float, default=math.inf, help="linear acceleration bound [m/s^2] (default none: the motors limit it)")
    p.add_argument("--decel-max", type=float, default=math.inf, help="linear deceleration bound [m/s^2] (default none)")
    p.add_argument("--v-cap", type=float, default=math.inf, help="extra cap on the linear speed [m/s] (default: only the wheel-speed limit v_max)")
    p.add_argument("--transition", type=float, default=None, help="curvature ramp between the plan's constant-curvature pieces [m] (default 0.2)")
    p.add_argument("--smoothing", type=float, default=0.0, help="smoothing of a waypoint spline (scipy splprep s, m^2; default 0: interpolate)")
    p.add_argument("--friction", choices=("exponential", "coulomb"), default="exponential", help="friction law (default exponential, eq 9)")
    p.add_argument("--plan-time", type=float, default=None, metavar="S",
                   help="for a SCENARIO: the planning budget [s], as `skidsteer plan --time` (default plan's, 2 s); not for a plan or a path file")


def route_from_args(args: argparse.Namespace) -> Any:
    """The route (``route.RouteInput``) when ``PATHFILE|SCENARIO`` is a plan or a map scenario, else None."""
    from skidsteer.model.robot_files import params_vehicle
    from skidsteer.planner.routes.route_input import load_route_input

    # the vehicle: --vehicle, else the one --params was fitted on, else the map's (or the plan's)
    vehicle, notes = params_vehicle(args.vehicle, args.params, None)
    for n in notes:
        C.say(getattr(args, "command", None) or "profile")(f"note: {n}")
    plan_time = getattr(args, "plan_time", None)
    if plan_time is not None and not (math.isfinite(plan_time) and plan_time > 0):
        raise InputError(f"--plan-time must be a positive number of seconds, got {plan_time}", param="plan_time")
    return load_route_input(args.path, vehicle, args.terrain, args.params, time_s=plan_time, progress=C.say(getattr(args, "command", None) or "profile"))


def route_settings(args: argparse.Namespace, effect_terrain: Any = None) -> dict[str, Any]:
    """The ``ProfileProblem`` settings the flags give a path, or every run of a route: with
    ``--params``, the fit's smooth effects on ``effect_terrain`` (the calibrated terrain)."""
    from skidsteer.model.robot_files import smooth_effects

    out = {"nodes": args.nodes, "weight_w": getattr(args, "time_cost", 10.0), "v_start": args.v_start, "v_end": args.v_end,
           "accel_max": args.accel_max, "decel_max": args.decel_max, "v_cap": args.v_cap, "law": args.friction}
    effects, fx_values, _ = smooth_effects(getattr(args, "params", None))
    if effects and effect_terrain is not None:
        out.update(effects=effects, effect_values=fx_values, effect_terrain=effect_terrain)
    return out


def problem_from_args(args: argparse.Namespace, objective: str | None = None, deadline: float | None = None) -> Any:
    """The speed-profile problem the flags describe.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags (``add_path_arguments`` and the model's).
    objective : str, optional
        Overrides ``--objective``.
    deadline : float, optional
        Upper bound on the total time [s].

    Returns
    -------
    ProfileProblem
    """
    from skidsteer.planner.profiles import profile_problem as pq
    from skidsteer.planner.routes.route_map import scenario_map
    from skidsteer.planner.routes.route_input import load_profile_path
    from skidsteer.planner.routes.route_map import map_terrains, path_scenario

    check_nodes(args.nodes)
    vehicle, terrain = C.load_model(args)
    path = load_profile_path(args.path, terrain.name, smoothing=args.smoothing, transition_m=args.transition, vehicle=vehicle, progress=C.say("profile"))
    # the map's terrains, the fitted one (with --params' values) over its own name
    terrains = dict(map_terrains(scenario_map(path_scenario(args.path))))
    terrains[terrain.name] = terrain
    return pq.ProfileProblem(path=path, vehicle=vehicle, terrains=terrains, objective=objective or getattr(args, "objective", "time"),  # type: ignore[arg-type]
                             deadline_s=deadline, **route_settings(args, terrain))


def add_start_time_argument(p: argparse.ArgumentParser) -> None:
    """``--start-time``: when the route in ``route.mcap`` starts (ISO 8601 or Unix seconds; default now)."""
    p.add_argument("--start-time", default="now", metavar="TIME",
                   help="start time of the route in route.mcap: ISO 8601 with a zone (2026-05-01T09:30:00Z), "
                        "Unix seconds, or now (default: when the file is written)")
