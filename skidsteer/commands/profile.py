"""skidsteer profile: the speed along a path that minimises time, energy, or a weighted sum,
under each motor's power, current and voltage limits (CasADi + Ipopt)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from skidsteer.figures.profile_figures import plot_profiles

from . import _common as C
from ._limits import announce_build, check_nodes
from ._path_args import add_path_arguments, add_start_time_argument, problem_from_args, route_from_args, route_settings

FLAGS = {"deadline_s": "--deadline", "weight_w": "--time-cost"}
#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("*.png", "route.mcap", "route.geojson", "route.local.json")}
READS = {"path": "map"}
NAME = "profile"
HELP = "optimal speed profile along a path (minimum time, minimum energy, weighted, deadline)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    add_path_arguments(p)
    p.add_argument("--objective", choices=("time", "energy", "weighted"), default="time", help="what to minimise (default time); weighted: energy + TIME_COST x time")
    p.add_argument("--deadline", type=float, default=None, help="upper bound on the total time [s] (with --objective energy: minimum energy under a deadline)")
    p.add_argument("--time-cost", type=float, default=10.0, help="price of time for --objective weighted [J/s = W] (default 10)")
    C.add_model_arguments(p)
    p.add_argument("--effects-from", action="append", default=[], metavar="FILE.py",
                   help="Python file of your own effects, for a --params file fitted with them (their hooks must build CasADi expressions: the optimiser uses them)")
    C.add_output_arguments(p)
    add_start_time_argument(p)


def _verified_text(res: Any) -> str:
    ver = res.to_dict(samples=False).get("verified")
    if not ver:
        return ""
    ex = ", ".join(f"{k} {v:+.2f} %" for k, v in ver["max_excess_pct"].items() if v is not None and k in ("power", "voltage", "current"))
    return (f"verified     {ver['points']} points every {1e3 * ver['spacing_m']:.1f} mm with the exact model: largest excess over each limit {ex}"
            f" ({res.refinements} refinement(s)); energy {ver['energy_j']:.3f} J, time {ver['time_s']:.4f} s")


def summary_text(res: Any) -> str:
    """The text report of a solved (or failed) profile.

    Parameters
    ----------
    res : ProfileResult
        The profile.

    Returns
    -------
    str
    """
    lines = [f"objective: {res.objective}   status: {res.status_text}"]
    if not res.success:
        lines.append(res.message)
        for v in res.violations:
            lines.append(f"  {v.motor} {v.quantity}: required {v.required:.4g}, limit {v.limit:.4g}, at s = {v.at:.3f} m")
        return "\n".join(lines)
    pb = res.problem
    lines.append(f"path: {pb.path.source if hasattr(pb.path, 'source') else 'grid'}  length {res.s[-1]:.3f} m, {res.n} nodes")
    lines.append(f"total time   {res.total_time_s:.4f} s" + (f"   (minimum time {res.min_time_s:.4f} s)" if res.min_time_s and res.objective != "time" else ""))
    if res.deadline_s is not None:
        lines.append(f"deadline     {res.deadline_s:.4f} s")
    lines.append(f"total energy {res.total_energy_J:.3f} J   ({res.total_energy_J / max(res.s[-1], 1e-12):.2f} J/m)")
    ep = res.energy_parts
    lines.append(
        f"  = copper {ep['copper']:.2f} J + work against resistance {ep['resistance']:.2f} J + inertia {ep['inertia']:.2f} J"
        f" + generated-and-discarded {ep['discarded_generation']:.2f} J"
    )
    lines.append(f"peak power   left {np.max(res.left.P):.2f} W, right {np.max(res.right.P):.2f} W (limit {pb.vehicle.P_max:g} W each)")
    if _verified_text(res):
        lines.append(_verified_text(res))
    lines.append(f"solve time   {res.solve_time_s * 1e3:.1f} ms, {res.iterations} Ipopt iterations (model build {res.build_time_s * 1e3:.0f} ms, cached)")
    if res.active:
        lines.append("active limits:")
        for a in res.active:
            who = "" if a.motor == "both" else f"{a.motor}{' (' + a.role + ')' if a.role else ''} "
            lines.append(f"  {who}{a.constraint:<12s} s = {a.s_from:.3f} .. {a.s_to:.3f} m")
    if hasattr(pb.path, "notes") and pb.path.notes:
        lines.append("notes: " + "; ".join(pb.path.notes))
    return "\n".join(lines)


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
    from skidsteer.model.effects import user_effects

    with user_effects(args.effects_from):  # a parameter file's own effects, known wherever it is read
        return _run(args)


def _assessment() -> Any:
    # the calibration's coverage and energy interval: loaded with --params only (~50 ms of start-up)
    from skidsteer.planner.checks import assessment_routes

    return assessment_routes


def _run(args: argparse.Namespace) -> int:
    from skidsteer.planner.routes.route_write import parse_start_time

    t0_ns = parse_start_time(args.start_time)  # a bad --start-time fails before the solve
    from skidsteer.planner.profiles import profile as pr
    from skidsteer.planner.profiles import profile_drive as prt
    from skidsteer.planner.routes import route_write as RW
    from skidsteer.planner.routes import timed_route as TR
    from skidsteer.planner.routes.route_map import path_scenario

    check_nodes(args.nodes)
    found = route_from_args(args)
    if found is not None:  # a plan or a scenario: drive the route as planned, stopping at its turns in place
        from skidsteer.model.params_file import params_file_terrain

        cal = params_file_terrain(args.params) if args.params else None
        res = prt.profile_route(found.route, found.vehicle, tmap=found.tmap, objective=args.objective, terrains=found.terrains,
                               settings=route_settings(args, found.terrains.get(cal) if cal else None), deadline_s=args.deadline,
                               with_min_time=True, transition_m=args.transition, robot=found.robot)
        report = res.to_dict(samples=True) | {"route": found.route.to_dict()} | ({"notes": list(found.notes)} if found.notes else {})
        scen, runs, labels, summary = found.route.scenario, list(res.runs), [f"run {k}" for k in range(len(res.runs))], res.text
        timed = lambda: TR.route_from_route_profile(res, found.tmap)  # noqa: E731
        assess = lambda: _assessment().assess_route_profile(args.params, res, robot=found.robot, tmap=found.tmap)  # noqa: E731
    else:
        pb = problem_from_args(args, deadline=args.deadline)
        announce_build(pb)
        res = pr.solve_profile(pb, with_min_time=True)  # the user sees the minimum time beside the profile
        report = res.to_dict()
        scen, runs, labels, summary = path_scenario(args.path), [res], [res.objective], lambda: summary_text(res)
        timed = lambda: TR.route_from_profile(res)  # noqa: E731
        assess = lambda: _assessment().assess_profile(args.params, res)  # noqa: E731
    if scen:
        report["scenario"] = scen  # lets `check` find the map's terrains again
    d = C.out_dir(args)
    if d is not None and res.success:
        report["plots"] = [plot_profiles(runs, labels, d / f"profile_{res.objective}.png")]
        from skidsteer.planner.routes.route_map import scenario_map

        tm = found.tmap if found is not None and found.tmap is not None else (scenario_map(scen) if scen else None)
        report["route_files"] = RW.write_route_files(d, [timed()], crs=getattr(tm, "crs", None), start_time_ns=t0_ns)
    elif d is not None:
        report["plots"] = []
        report["notes"] = list(report.get("notes", [])) + [f"--out {d}: nothing written, the profile did not solve ({res.status_text})"]
        print(f"skidsteer profile: --out {d}: nothing written, the profile did not solve ({res.status_text})", file=sys.stderr)
    assessed = None
    if args.params:  # the calibration's coverage and the energy interval of the profile
        assessed = assess()
        report.update(assessed.to_dict())
        from skidsteer.model.robot_files import smooth_effects

        report["notes"] = list(report.get("notes", [])) + smooth_effects(args.params)[2]

    def text() -> str:
        out = summary() + ("\nplots: " + ", ".join(report.get("plots", [])) if report.get("plots") else "") + "".join(f"\nroute: {p}" for p in report.get("route_files", []))
        return out + ("\n" + assessed.text() if assessed is not None else "") + "".join(f"\nnote: {n}" for n in report.get("notes", []) if "effects" in n)

    C.emit(args, report, text)
    return 0 if res.success else 1
