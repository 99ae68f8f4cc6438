"""skidsteer check: can this vehicle do this? A constant arc (--speed, --radius), a timed
trajectory file (t,x,y[,heading] or t,v,radius), the commands of a measurement log, or the
output of `skidsteer plan` / `skidsteer profile`. Exit 0 feasible, 1 infeasible, 2 bad input.
With --params: which share lies outside the calibration's coverage, and the energy's 95 % interval."""

from __future__ import annotations

import argparse
import math
from pathlib import Path as FsPath
from typing import Any, Mapping

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.errors import InputError

from . import _common as C

#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("*.png",)}
NAME = "check"
HELP = "feasibility of a constant arc or a trajectory for each motor (exit 0 feasible, 1 infeasible)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    p.add_argument("file", nargs="?", default=None, metavar="FILE", help="trajectory: CSV t,x,y[,heading] or t,v,radius; a measurement log (cmd_v, cmd_radius); or JSON from `skidsteer plan`/`skidsteer profile`")
    p.add_argument("--speed", type=str, default=None, help="constant-arc check: commanded linear speed [m/s]")
    p.add_argument("--radius", type=str, default=None, help="constant-arc check: commanded radius r_c [m] (signed, positive left; 'inf' straight)")
    p.add_argument("--pitch", type=float, default=0.0, help="grade along the heading for --speed/--radius and files without a pitch column [rad]")
    p.add_argument("--friction", choices=("exponential", "coulomb"), default="exponential")
    C.add_model_arguments(p)
    C.add_output_arguments(p)
    C.add_mapping_argument(p)


def _fmt_violation(v: Mapping[str, Any], time_axis: bool) -> str:
    unit = v.get("unit", "")
    who = v["motor"] + (f" ({v['role']})" if v.get("role") else "")
    where = ""
    if v.get("at") is not None:
        where = f" at t = {v['at']:.3f} s" if time_axis else f" at s = {v['at']:.3f} m"
        if v.get("at_s_m") is not None and time_axis:
            where += f" (s = {v['at_s_m']:.3f} m)"
    if v.get("at_heading_change_rad") is not None:  # a turn in place: where in the turn
        where = f" at {math.degrees(v['at_heading_change_rad']):.1f} deg into the turn in place"
    for k in ("segment", "leg"):
        if v.get(k) is not None:
            where += f" ({k} {v[k]})"
    n = v.get("samples_violating")
    return f"  {who} {v['quantity']}: requires {v['required']:.4g} {unit} > limit {v['limit']:.4g} {unit}{where}" + (f" [{n} evaluations]" if n else "")


def _arc(args: argparse.Namespace, vehicle: P.Vehicle, terrain: P.Terrain) -> tuple[dict, str]:
    from skidsteer.model import feasibility as K

    if args.speed is None or args.radius is None:
        raise InputError("a constant-arc check needs both --speed and --radius")
    speed = C.finite_arg(args.speed, "--speed")
    rad = C.parse_float_list(args.radius, "--radius")
    if len(rad) != 1:
        raise InputError(f"--radius: expected one value, got {args.radius!r}")
    from skidsteer.model.robot_files import params_effects

    effects, fx_values, fx_notes = params_effects(getattr(args, "params", None))
    res = K.check_arc(vehicle, terrain, speed, rad[0], pitch=args.pitch, law=args.friction, effects=effects, values=fx_values)
    d = res.to_dict()
    st = res.state
    lines = [
        f"{vehicle.name} on {terrain.name}: {speed:g} m/s on commanded radius {rad[0]:g} m" + (f", pitch {args.pitch:g} rad" if args.pitch else ""),
        f"  left  motor: P = {st['P_l']:7.2f} W  i = {st['i_l']:6.2f} A  U = {st['u_l']:6.2f} V  ({st['regime_l']})",
        f"  right motor: P = {st['P_r']:7.2f} W  i = {st['i_r']:6.2f} A  U = {st['u_r']:6.2f} V  ({st['regime_r']})",
        f"  total {st['P_total']:.2f} W (limit {vehicle.total_power_limit:g} W); per-motor limit {vehicle.P_max:g} W",
        "FEASIBLE" if res.feasible else "INFEASIBLE",
    ]
    lines += [_fmt_violation(v, False).replace(" at s = ", " at ") for v in d["violations"]]
    mfs = res.max_feasible_speed_mps
    lines.append(
        f"highest feasible speed at r_c = {rad[0]:g} m: " + (f"{mfs:.4f} m/s (set by {res.speed_interval.hi_limit or 'the limits with the effects'})" if mfs is not None else f"none (infeasible at any speed: {res.speed_interval.hi_limit})")
    )
    rmin = res.min_feasible_radius_m
    lines.append(f"smallest feasible radius at {speed:g} m/s: " + ("none" if rmin is None else f"{rmin:.4f} m") + (f" ({res.radius_note})" if res.radius_note else ""))
    if args.params:  # which share of the arc the calibration covers (an arc has no energy of its own)
        from skidsteer.planner.checks.assessment_routes import assess_arc

        a = assess_arc(args.params, vehicle, terrain, speed, rad[0], pitch=args.pitch, law=args.friction)
        d.update(a.to_dict())
        lines += a.text().splitlines()
    if fx_notes:
        d["notes"] = list(d.get("notes", [])) + fx_notes
        lines += [f"note: {n}" for n in fx_notes]
    return d, "\n".join(lines)


def _plot_traj(res: Any, vehicle: P.Vehicle, path: FsPath) -> str:
    C.use_agg()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, (name, lim, l, r) in zip(axes, (("power [W]", vehicle.P_max, res.left.P, res.right.P),
                                               ("|current| [A]", vehicle.i_max, np.abs(res.left.i), np.abs(res.right.i)),
                                               ("|voltage| [V]", vehicle.U_max, np.abs(res.left.U), np.abs(res.right.U)))):
        ax.plot(res.t_eval, l, label="left")
        ax.plot(res.t_eval, r, label="right")
        if math.isfinite(lim):
            ax.axhline(lim, color="r", ls="--", lw=1, label="limit")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    return C.savefig(fig, path)


def _trajectory_text(fc: Any, report: dict, vehicle: P.Vehicle, plots: list[str]) -> str:
    res, path = fc.result, fc.source
    pk = report["peak"]
    if fc.kind == "profile":
        ver = report["verified"]
        ex = ", ".join(f"{k} {v:+.2f} %" for k, v in ver["max_excess_pct"].items() if v is not None)
        lines = [f"{path}: profile checked at {res.points} points along its path (every {1e3 * res.spacing_m:.1f} mm or closer), {res.time_s:.3f} s, {res.energy_j:.2f} J",
                 f"  peak power left {pk['P_l_W']:.2f} W, right {pk['P_r_W']:.2f} W (limit {vehicle.P_max:g} W); peak |U| {max(pk['u_l_V'], pk['u_r_V']):.2f} V; largest excess over each limit: {ex}",
                 "FEASIBLE" if res.feasible else "INFEASIBLE"] + [_fmt_violation(v, False) for v in report["violations"]] + [f"notes: {'; '.join(res.notes)}"]
    else:
        lines = [f"{path}: {res.n_samples} samples over {res.duration_s:.3f} s, checked at {res.points} points (wheel rim travel <= {1e3 * (res.spacing_m or 0):.1f} mm between points)",
                 f"  peak power left {pk['P_l_W']:.2f} W, right {pk['P_r_W']:.2f} W (limit {vehicle.P_max:g} W); peak |U| {max(pk['u_l_V'], pk['u_r_V']):.2f} V; peak |i| {max(pk['i_l_A'], pk['i_r_A']):.2f} A",
                 "FEASIBLE" if res.feasible else "INFEASIBLE"]
        lines += [_fmt_violation(v, True) for v in report["violations"]] + ([f"notes: {'; '.join(res.notes)}"] if res.notes else [])
        lines += [f"plots: {', '.join(plots)}"] if plots else []
    if fc.assessment is not None:
        lines += fc.assessment.text().splitlines()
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
    from skidsteer.planner.checks.check_files import check_file

    vehicle, terrain = C.load_model(args)
    if args.file is None:
        C.refuse_out(args, "a constant-arc check (--speed/--radius) has no plot; --out DIR applies to a FILE check (log, table or profile)")
        report, text = _arc(args, vehicle, terrain)
        C.emit(args, report, text)
        return 0 if report["feasible"] else 1
    if args.speed is not None or args.radius is not None:
        raise InputError("give either FILE or --speed/--radius, not both")
    robot = None
    if args.params:  # the calibrated robot: plans, profiles and routes are evaluated with it, as planned
        from skidsteer.model.robot_files import robot_from_params_file

        robot = robot_from_params_file(args.params, vehicle, [terrain], law=args.friction)
    fc = check_file(args.file, vehicle, terrain, pitch=args.pitch, law=args.friction, mapping=args.mapping, params=args.params, robot=robot)
    report = fc.to_dict()
    if fc.kind == "plan":
        C.refuse_out(args, f"{fc.source} is a plan checked as steady arcs, which has no plot; --out DIR applies to a log, table or profile")
        ck = report["checked"]
        pk = report["peak_power_w"]
        lines = [f"{fc.source}: plan with {report['segments_checked']} segments checked as steady arcs at {ck['points']} points (every {1e3 * ck['spacing_m']:.0f} mm)",
                 f"  duration {report['duration_s']:.3f} s, energy {report['energy_j']:.2f} J, peak power left {pk['left']:.2f} W, right {pk['right']:.2f} W",
                 "FEASIBLE" if fc.feasible else "INFEASIBLE"] + [_fmt_violation(v, False) for v in report["violations"]] + [f"notes: {'; '.join(report['notes'])}"]
        if args.params:
            lines.append("coverage: not assessed for a plan checked as steady arcs (check its `skidsteer profile` output for coverage and an energy interval)")
        C.emit(args, report, "\n".join(lines))
        return 0 if fc.feasible else 1
    if fc.kind == "route-profile":
        C.refuse_out(args, f"{fc.source} is a profiled route checked leg by leg, which has no plot; --out DIR applies to a log, table or profile")
        ck = report["checked"]
        pk = report["peak_power_w"]
        lines = [f"{fc.source}: profiled route checked at {ck['points']} points (runs every {1e3 * ck['spacing_m']:.1f} mm, turns in place every {ck['turn_spacing_rad']:.3f} rad)",
                 f"  duration {report['duration_s']:.3f} s, energy {report['energy_j']:.2f} J, peak power left {pk['left']:.2f} W, right {pk['right']:.2f} W",
                 "FEASIBLE" if fc.feasible else "INFEASIBLE"] + [_fmt_violation(v, False) for v in report["violations"]] + [f"notes: {'; '.join(report['notes'])}"]
        C.emit(args, report, "\n".join(lines))
        return 0 if fc.feasible else 1
    plots: list[str] = []
    d = C.out_dir(args) if fc.kind == "trajectory" else None
    if d is not None:
        plots.append(_plot_traj(fc.result, vehicle, d / "check.png"))
        report["plots"] = plots
    C.emit(args, report, _trajectory_text(fc, report, vehicle, plots))
    return 0 if fc.feasible else 1
