"""skidsteer check: can this vehicle do this? A constant arc (--speed, --radius), a timed
trajectory file (t,x,y[,heading] or t,v,radius), the commands of a measurement log, or the
output of `skidsteer plan` / `skidsteer profile`. Exit 0 feasible, 1 infeasible, 2 bad input."""

from __future__ import annotations

import argparse
import math
from pathlib import Path as FsPath
from typing import Any, Mapping

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.errors import InputError

from . import _common as C

NAME = "check"
HELP = "feasibility of a constant arc or a trajectory for each motor (exit 0 feasible, 1 infeasible)"


def add_arguments(p: argparse.ArgumentParser) -> None:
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
    n = v.get("samples_violating")
    return f"  {who} {v['quantity']}: requires {v['required']:.4g} {unit} > limit {v['limit']:.4g} {unit}{where}" + (f" [{n} evaluations]" if n else "")


def _arc(args: argparse.Namespace, vehicle: P.Vehicle, terrain: P.Terrain) -> tuple[dict, str]:
    from skidsteer.planner import check as K

    if args.speed is None or args.radius is None:
        raise InputError("a constant-arc check needs both --speed and --radius")
    speed = C.finite_arg(args.speed, "--speed")
    rad = C.parse_float_list(args.radius, "--radius")
    if len(rad) != 1:
        raise InputError(f"--radius: expected one value, got {args.radius!r}")
    res = K.check_arc(vehicle, terrain, speed, rad[0], pitch=args.pitch, law=args.friction)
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
        f"highest feasible speed at r_c = {rad[0]:g} m: " + (f"{mfs:.4f} m/s (set by {res.speed_interval.hi_limit})" if mfs is not None else f"none (infeasible at any speed: {res.speed_interval.hi_limit})")
    )
    rmin = res.min_feasible_radius_m
    lines.append(f"smallest feasible radius at {speed:g} m/s: " + ("none" if rmin is None else f"{rmin:.4f} m") + (f" ({res.radius_note})" if res.radius_note else ""))
    return d, "\n".join(lines)


def _from_table(path: FsPath, args: argparse.Namespace, vehicle: P.Vehicle, terrain: P.Terrain) -> Any:
    from skidsteer.planner import check as K
    from skidsteer.planner.paths import read_columns

    head = ""
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        if line.strip() and not line.strip().startswith("#"):
            head = line.lower()
            break
    cols_in = [c.strip() for c in head.replace("\t", ",").replace(" ", ",").split(",") if c.strip()]
    src = str(path)
    if "cmd_v" in cols_in and "cmd_radius" in cols_in:
        return _from_log(path, args, vehicle, terrain)
    if "t" in cols_in and "v" in cols_in and "radius" in cols_in:
        d = read_columns(path, ["t", "v", "radius"], ["pitch"])
        pitch = d.get("pitch", args.pitch)
        return K.check_speed_radius(vehicle, terrain, d["t"], d["v"], d["radius"], pitch, law=args.friction, source=src)
    if "t" in cols_in and "x" in cols_in and "y" in cols_in:
        d = read_columns(path, ["t", "x", "y"], ["heading", "pitch"])
        return K.check_poses(vehicle, terrain, d["t"], d["x"], d["y"], d.get("heading"), d.get("pitch", args.pitch), law=args.friction, source=src)
    raise InputError(f"{src}: unknown columns ({', '.join(cols_in) or 'none'}); expected t,x,y[,heading], t,v,radius, or a log with cmd_v,cmd_radius")


def _from_log(path: FsPath, args: argparse.Namespace, vehicle: P.Vehicle, terrain: P.Terrain) -> Any:
    """The commands of a measurement log (shared format): cmd_v, cmd_radius over t."""
    from skidsteer.planner import check as K

    notes = []
    try:
        from skidsteer.model.logs import read_log
    except ImportError:  # pragma: no cover - the reader ships with the model
        read_log = None
    if read_log is not None:
        log = C.read_log_for(args, path, vehicle)
        if not log.has("cmd_v"):
            raise InputError(f"{path}: no commands (cmd_v) in this log to check")
        t = np.asarray(log["t"], float)
        v = np.asarray(log.data.get("cmd_v"), float)
        rc = np.asarray(log.data.get("cmd_radius"), float)
        notes += log.repairs_text()
        pitch = np.asarray(log.data["pitch"], float) if log.has("pitch") else args.pitch
        lines = log.lines
    else:
        from skidsteer.planner.paths import read_columns

        d = read_columns(path, ["t", "cmd_v"], ["pitch"], text_columns=["cmd_radius"])
        t, v = d["t"], d["cmd_v"]
        rc = np.array([math.inf if c in ("", "inf") else float(c) for c in d["cmd_radius"]])
        pitch = d.get("pitch", args.pitch)
        lines = np.asarray(d["_rows"])
    rc = np.where(np.isnan(rc), math.inf, rc)  # empty cmd_radius is straight (format spec)
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        raise InputError(f"{path}: line {int(lines[bad[0]])}: column 'cmd_v' is not a number")
    # the commands are steps: hold each until the next sample (no acceleration is commanded)
    notes.append("log commands checked as given (cmd_v, cmd_radius), linear between samples")
    return K.check_speed_radius(vehicle, terrain, t, v, rc, pitch, law=args.friction, source=str(path), notes=notes)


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


def run(args: argparse.Namespace) -> int:
    from skidsteer.planner.paths import load_json

    vehicle, terrain = C.load_model(args)
    if args.file is None:
        C.refuse_out(args, "a constant-arc check (--speed/--radius) has no plot; --out DIR applies to a FILE check (log, table or profile)")
        report, text = _arc(args, vehicle, terrain)
        C.emit(args, report, text)
        return 0 if report["feasible"] else 1
    if args.speed is not None or args.radius is not None:
        raise InputError("give either FILE or --speed/--radius, not both")
    path = FsPath(args.file)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    plots = []
    from skidsteer.model.bags import is_bag

    if is_bag(path):
        res = _from_log(path, args, vehicle, terrain)
    elif path.suffix.lower() == ".json" or path.read_text(encoding="utf-8", errors="replace").lstrip()[:1] == "{":
        data = load_json(path)
        if not isinstance(data, Mapping):
            raise InputError(f"{path}: expected a JSON object")
        from skidsteer.planner import check as K

        from skidsteer.planner.paths import scenario_map

        tmap = scenario_map(data.get("scenario"))  # the map's terrains and grade along the path
        known = {t.name: t for t in tmap.terrains} if tmap is not None else {}
        if "segments" in data and "profile" not in data:
            C.refuse_out(args, f"{path} is a plan checked as steady arcs, which has no plot; --out DIR applies to a log, table or profile")
            report = K.check_plan_data(data, str(path), vehicle, terrain, known=known, tmap=tmap, law=args.friction)
            ck = report["checked"]
            text = "\n".join([f"{path}: plan with {report['segments_checked']} segments checked as steady arcs at {ck['points']} points (every {1e3 * ck['spacing_m']:.0f} mm)",
                              "FEASIBLE" if report["feasible"] else "INFEASIBLE"]
                             + [_fmt_violation(v, False) for v in report["violations"]] + [f"notes: {'; '.join(report['notes'])}"])
            C.emit(args, report, text)
            return 0 if report["feasible"] else 1
        if "profile" not in data:
            raise InputError(f"{path}: JSON with neither 'segments' (a plan) nor 'profile' (a profile): nothing to check")
        res = K.check_profile_data(data, str(path), vehicle, terrain, known=known, tmap=tmap, law=args.friction)
        report = res.to_dict()
        pk = report["peak"]
        ver = report["verified"]
        ex = ", ".join(f"{k} {v:+.2f} %" for k, v in ver["max_excess_pct"].items() if v is not None)
        text = "\n".join([f"{path}: profile checked at {res.points} points along its path (every {1e3 * res.spacing_m:.1f} mm or closer), {res.time_s:.3f} s, {res.energy_j:.2f} J",
                          f"  peak power left {pk['P_l_W']:.2f} W, right {pk['P_r_W']:.2f} W (limit {vehicle.P_max:g} W); peak |U| {max(pk['u_l_V'], pk['u_r_V']):.2f} V; largest excess over each limit: {ex}",
                          "FEASIBLE" if res.feasible else "INFEASIBLE"] + [_fmt_violation(v, False) for v in report["violations"]] + [f"notes: {'; '.join(res.notes)}"])
        C.emit(args, report, text)
        return 0 if res.feasible else 1
    else:
        res = _from_table(path, args, vehicle, terrain)
    report = res.to_dict()
    d = C.out_dir(args)
    if d is not None:
        plots.append(_plot_traj(res, vehicle, d / "check.png"))
        report["plots"] = plots
    pk = report["peak"]
    text = "\n".join(
        [f"{path}: {res.n_samples} samples over {res.duration_s:.3f} s, checked at {res.points} points (wheel rim travel <= {1e3 * (res.spacing_m or 0):.1f} mm between points)",
         f"  peak power left {pk['P_l_W']:.2f} W, right {pk['P_r_W']:.2f} W (limit {vehicle.P_max:g} W); peak |U| {max(pk['u_l_V'], pk['u_r_V']):.2f} V; peak |i| {max(pk['i_l_A'], pk['i_r_A']):.2f} A",
         "FEASIBLE" if res.feasible else "INFEASIBLE"]
        + [_fmt_violation(v, True) for v in report["violations"]]
        + ([f"notes: {'; '.join(res.notes)}"] if res.notes else [])
        + ([f"plots: {', '.join(plots)}"] if plots else [])
    )
    C.emit(args, report, text)
    return 0 if res.feasible else 1
