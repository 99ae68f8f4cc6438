"""``skidsteer plan``: plan an energy-efficient, time-optimal or weighted route on a terrain
map with an OMPL planner; ``--compare`` plans the energy- and the time-optimal route side by
side."""

from __future__ import annotations

import argparse
import math
from typing import Any

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.status import PlanStatus

from skidsteer.figures.plan_figures import plot_routes

from ._io import add_html_argument, html_path
from ._common import emit, out_dir, say, seed_type
from ._path_args import add_start_time_argument

FLAGS = {"terrain_name": "--params-terrain", "speed_mps": "--speed", "time_s": "--time"}
#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("*.png", "route.mcap", "route.geojson", "route.local.json"), "html": None}  # a folder; a file
READS = {"scenario": "map"}
NAME = "plan"
HELP = "plan a route on a terrain map (energy, time or weighted cost) with OMPL"
#: ``--planner``'s default and the OMPL planners its help names, as ``ompl_adapter.DEFAULT_PLANNER``
#: and ``PLANNERS`` say (a test holds them equal): written out so that parsing loads no OMPL
DEFAULT_PLANNER = "bitstar"
OMPL_PLANNERS = ("rrtstar", "bitstar", "prmstar", "aorrtc")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    from skidsteer.planner.world.maps import DEFAULT_MAP, available

    p.add_argument("scenario", nargs="?", default=DEFAULT_MAP, help=f"embedded map name or TOML file (default {DEFAULT_MAP}); known: {', '.join(available())}")
    p.add_argument("--objective", default="energy", help="energy | time | weighted | length (OMPL's path length: the shortest route) (default energy)")
    p.add_argument("--weight", type=float, default=20.0, help="weighted objective: joules charged per second of travel [J/s] (default 20)")
    p.add_argument("--speed", type=float, default=None, help="fixed planned speed [m/s] (default: the fastest feasible speed of each segment)")
    p.add_argument("--planner", default=DEFAULT_PLANNER, help=f"OMPL planner (default {DEFAULT_PLANNER}); known: {', '.join(OMPL_PLANNERS)}; or lattice (deterministic state lattice, A*: the reference)")
    p.add_argument("--time", type=float, default=2.0, help="planning time budget per route [s] (default 2): each route's OMPL search (75 %%) and its route refinement (25 %%); "
                   "the deterministic lattice check runs meanwhile in a second process where two cores allow (SKIDSTEER_PARALLEL=0: after it), "
                   "the dense verification and --compare's speed profiles follow, each bounded by its own work (docs/planner.md, \"Time budget\")")
    p.add_argument("--iterations", type=int, default=None, help="iteration budget (default per planner); a seeded run that stops on it is reproducible")
    p.add_argument("--seed", type=seed_type(1), default=1, help="OMPL random seed (default 1)")
    p.add_argument("--start", default=None, help="start pose X,Y,HEADING_DEG [m, m, deg] (default: the map's); a heading like 1.57 is refused as radians-looking: write 90, or 1.57rad")
    p.add_argument("--goal", default=None, help="goal pose X,Y,HEADING_DEG [m, m, deg] (default: the map's)")
    p.add_argument("--reverse", action="store_true", help="allow driving backwards (negative speed) even where the map says reverse = false")
    p.add_argument("--no-lattice", action="store_true", help="OMPL's own route: no deterministic state-lattice check after the OMPL search (the route is still refined locally and verified densely)")
    p.add_argument("--no-refine", action="store_true", help="no local descent of the planner's route (with --no-lattice: the route exactly as OMPL returned it, verified densely)")
    p.add_argument("--compare", action="store_true", help="plan the energy-optimal and the time-optimal route and compare them")
    p.add_argument("--vehicle", default=None, help="vehicle name or TOML file (default: the one --params was fitted on, else the map's)")
    p.add_argument("--params", default=None, help="parameter file written by `skidsteer fit`: vehicle values replace the vehicle's, terrain values the fitted terrain's on the map; each route also gets the calibration's coverage and a 95 %% energy interval")
    p.add_argument("--params-terrain", default=None, help="the map terrain that --params' terrain values describe (default: the terrain the file was fitted on)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--out", default=None, help="directory for the PNG plot and the route files (none by default)")
    add_start_time_argument(p)
    add_html_argument(p, "each route on its map; hover a segment for its speed, power per motor and energy (with --compare both routes)")


def run(args: argparse.Namespace) -> int:
    """Run the command on its parsed flags and print the report (text, or JSON with ``--json``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    int
        The exit status: 0 done, 1 a negative answer (infeasible, no route, failed), 2 bad input.
    """
    from skidsteer.planner.routes.calibrated_map import map_with_params_file
    from skidsteer.planner.world.maps import load_map, parse_pose
    from skidsteer.planner.routes.route_plans import plan_routes

    tmap = load_map(args.scenario, vehicle=args.vehicle)
    start = parse_pose(args.start, "--start") if args.start is not None else None
    goal = parse_pose(args.goal, "--goal") if args.goal is not None else None
    from skidsteer.model.robot_files import params_vehicle

    vname, notes = params_vehicle(args.vehicle, args.params, tmap.vehicle_name)
    if args.vehicle is None and vname != tmap.vehicle_name:  # the parameter file's vehicle: the map's terrains take its values
        tmap = load_map(args.scenario, vehicle=vname)
    veh = P.vehicle(vname)
    if veh.name != P.vehicle(tmap.vehicle_name).name:
        notes.append(f"map {tmap.name!r} was made for vehicle {tmap.vehicle_name!r}; planning with {veh.name!r}")
    calibrated = None
    if args.params:
        tmap, veh, calibrated, more = map_with_params_file(tmap, veh, args.params, args.params_terrain)
        notes += more
    if args.objective not in ("energy", "time", "weighted", "length"):
        raise InputError(f"--objective {args.objective!r}: use energy, time, weighted or length")
    if not (math.isfinite(args.weight) and args.weight >= 0):
        raise InputError(f"--weight {args.weight}: must be a finite number of J/s >= 0")
    if args.iterations is not None and args.iterations <= 0:
        raise InputError(f"--iterations {args.iterations}: must be a positive integer")
    kw = dict(planner=args.planner, weight_w=args.weight, speed_mps=args.speed, time_s=args.time, iterations=args.iterations, seed=args.seed, start=start, goal=goal, reverse=True if args.reverse else None,
              lattice_check=not args.no_lattice, shortcut=not args.no_refine)
    d = out_dir(args)  # before planning: a bad --out fails at once, not after the search
    html = html_path(args, WRITES["out"])
    from skidsteer.planner.routes.route_write import parse_start_time

    t0_ns = parse_start_time(args.start_time)
    plans = plan_routes(tmap, veh, args.objective, compare=args.compare, params=args.params, calibrated_terrain=calibrated, progress=say("plan"), **kw)
    results, report = list(plans.results), plans.to_dict()
    plot = None
    if d is not None and any(r.ok for r in results):
        plot = plot_routes(tmap, results, d / ("plan_compare.png" if args.compare else f"plan_{args.objective}.png"))
    if notes:
        report["notes"] = notes
    if plot:
        report["plot"] = plot
    if d is not None and any(r.ok for r in results):
        from skidsteer.planner.routes.route_write import write_route_files
        from skidsteer.planner.routes.timed_route import route_from_plan

        report["route_files"] = write_route_files(d, [route_from_plan(r, tmap) for r in results if r.ok], crs=tmap.crs, start_time_ns=t0_ns)
    if html is not None:  # no route: no view (as no plot), said in the report
        from skidsteer.figures.html_view import plan_view, write_view

        report["html"] = write_view(html, plan_view(tmap, results, plans.route_reports())) if any(r.ok for r in results) else None
    emit(args, report, lambda: _text(tmap, results, plans.route_reports(), plot, plans.assessments) + "".join(f"\nroute: {p}" for p in report.get("route_files", []))
         + ("" if "html" not in report else f"\nhtml: {report['html'] or 'not written (no route found)'}"))
    return 0 if plans.status == PlanStatus.OK else 1


def _fmt_route(rep: dict[str, Any]) -> list[str]:
    if rep["status"] != "ok":
        return [f"  status: {rep['status']}", f"  {rep['message']}"]
    pk, lim = rep["peak_power_w"], rep["limit_w"]
    terr = ", ".join(f"{k} {v:.1f} m" for k, v in rep["terrain_m"].items())
    g = rep["grade"]
    return [
        f"  length  {rep['length_m']:8.2f} m",
        f"  time    {rep['time_s']:8.2f} s",
        f"  energy  {rep['energy_j']:8.1f} J   (planner's fast-path estimate {rep['planner_estimate']['energy_j']:.1f} J)",
        f"  peak power  left {pk['left']:5.1f} W, right {pk['right']:5.1f} W  (limit {lim:g} W per motor)",
        f"  terrain {terr}",
        f"  grade   max uphill {math.degrees(g['max_uphill_rad']):.1f} deg, max downhill {math.degrees(g['max_downhill_rad']):.1f} deg, climb {g['climb_m']:.2f} m",
        f"  radii used {', '.join(f'{r:g}' for r in rep['radii_used_m'] if r > 0) or 'none'} m; "
        f"{sum(s['kind'] == 'turn-in-place' for s in rep['segments'])} turns in place; {len(rep['segments'])} segments (route from {rep['stats'].get('route_from')})",
        f"  within limits (exact model): {'yes' if rep['feasible'] else 'NO: ' + str(rep['violations'][:2])}",
    ] + ([_fmt_verified(rep["verified"])] if rep.get("verified") else [])


def _fmt_verified(v: dict[str, Any]) -> str:
    worst = max(v["max_excess_pct"].values(), default=float("nan"))
    return (f"  verified {v['points']} points (every {1e3 * v['spacing_m']:.1f} mm of wheel travel, {v['turn_spacing_rad']:.3f} rad of turn): "
            f"largest excess over a limit {worst:+.2f} %" + (f"; {v['repaired_chunks']} chunk(s) slowed to hold the limits" if v.get("repaired_chunks") else "")
            + (f"; least clearance {100 * v['min_clearance_m']:.1f} cm (every {100 * v['clearance_spacing_m']:g} cm)" if "min_clearance_m" in v else ""))


def _text(tmap: Any, results: list[Any], reports: list[dict[str, Any]], plot: str | None, assessed: dict[str, Any]) -> str:
    lines = [f"scenario {tmap.name}: {tmap.description}"]
    for r, rep in zip(results, reports):
        lines.append(f"{r.objective}-optimal route ({r.planner}, {rep['stats'].get('iterations', 0)} iterations, stopped by {rep['stats'].get('stopped_by')}):")
        lines += _fmt_route(rep)
        if r.objective in assessed:
            lines += [f"  {line}" for line in assessed[r.objective].text().splitlines()]
        if "profiled" in rep:  # plan --compare profiles each route
            from skidsteer.planner.profiles.profile_drive import profiled_text

            lines.append(profiled_text(rep["profiled"]))
    if len(reports) == 2 and all(r.ok for r in results):
        e, t = reports
        lines.append(
            f"energy-optimal saves {t['energy_j'] - e['energy_j']:.1f} J ({100 * (t['energy_j'] - e['energy_j']) / t['energy_j']:.0f} %) "
            f"and takes {e['time_s'] - t['time_s']:+.1f} s against the time-optimal route"
        )
    if plot:
        lines.append(f"plot: {plot}")
    return "\n".join(lines)
