"""`skidsteer steady`: steady-state operating points at commanded speed and radii."""

from __future__ import annotations

import argparse
import math

from skidsteer.model.errors import InputError
from skidsteer.model.friction import FRICTION_LAWS
from skidsteer.model.steady import steady_state, turn_in_place

from ._common import add_model_arguments, emit, finite_arg, load_model, parse_float_list

NAME = "steady"
HELP = "wheel speeds, torques, currents, voltages and per-motor power of steady arcs"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    add_model_arguments(p)
    p.add_argument("--speed", required=True, help="commanded linear speed [m/s]")
    p.add_argument("--radius", required=True, help="commanded radius r1[,r2,...] [m]; negative = CW, inf = straight")
    p.add_argument("--yaw-rate", default=None, help="turn in place: actual yaw rate [rad/s], CCW positive; needs --speed 0 --radius 0")
    p.add_argument("--pitch", default="0", help="grade along the heading [rad], nose-up positive (default 0)")
    p.add_argument("--friction", default="exponential", choices=FRICTION_LAWS, help="shear-stress law: exponential (9) or coulomb (24)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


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
    from skidsteer.model.robot_files import params_effects

    vehicle, terrain = load_model(args)
    effects, fx_values, fx_notes = params_effects(getattr(args, "params", None))
    speed = finite_arg(args.speed, "--speed")
    radii = parse_float_list(args.radius, "--radius")
    pitch = finite_arg(args.pitch, "--pitch")
    if abs(pitch) >= math.pi / 2:
        raise InputError(f"--pitch {pitch} rad: a grade must lie within (-pi/2, pi/2)")
    # Far beyond any drivable speed the model's numbers overflow to inf/NaN: refuse rather
    # than print a table of NaN (100x the top wheel speed still shows the limits verdict).
    top = 100.0 * vehicle.omega_max * vehicle.r
    if abs(speed) > top:
        raise InputError(f"--speed {args.speed} m/s: beyond 100x the vehicle's top speed ({vehicle.omega_max * vehicle.r:.3g} m/s); not a speed the model can evaluate")
    if args.yaw_rate is not None:
        yaw = finite_arg(args.yaw_rate, "--yaw-rate")
        if abs(yaw) * terrain.alpha * vehicle.B / 2.0 > top:
            raise InputError(f"--yaw-rate {args.yaw_rate} rad/s: its wheel speeds are beyond 100x the vehicle's top speed; not a rate the model can evaluate")
        if speed != 0 or any(r != 0 for r in radii):
            raise InputError(f"--yaw-rate {args.yaw_rate}: a turn in place needs --speed 0 --radius 0 (got --speed {args.speed} --radius {args.radius})")
        st = turn_in_place(vehicle, terrain, yaw, pitch=pitch, law=args.friction, effects=effects, values=fx_values)
    elif any(r == 0 for r in radii):
        raise InputError("--radius 0: a turn in place has no linear speed; give --speed 0 --radius 0 --yaw-rate W (actual yaw rate, rad/s)")
    else:
        st = steady_state(vehicle, terrain, speed, radii, pitch=pitch, law=args.friction, effects=effects, values=fx_values)
    report = {"parameters": st.parameters(), "points": st.points()}
    if effects:  # the calibrated robot: which effects the numbers include
        report["effects"] = [e.name for e in effects if not getattr(e, "reporting_only", False)]
        report["reporting_only_effects"] = [e.name for e in effects if getattr(e, "reporting_only", False)]
        report["effect_values"] = {k: fx_values[k] for e in effects for k in e.params if k in fx_values}
    if fx_notes:
        report["notes"] = fx_notes
    emit(args, report, lambda: _text(report))
    return 0


def _text(report: dict) -> str:
    p = report["parameters"]
    fx = f" with effects {', '.join(report['effects'])}" if report.get("effects") else ""
    lines = [f"{p['vehicle']} on {p['terrain']} ({p['friction']} friction){fx}; wheel-side SI units; limits: {p['P_max']:g} W per side, {p['U_max']:g} V"]
    hdr = f"{'radius':>8s} {'w_l':>7s} {'w_r':>7s} {'tau_l':>7s} {'tau_r':>7s} {'i_l':>7s} {'i_r':>7s} {'u_l':>6s} {'u_r':>6s} {'P_l':>7s} {'(mech':>7s} {'elec)':>6s} {'P_r':>7s} {'(mech':>7s} {'elec)':>6s} {'P_tot':>7s}  limits"
    lines.append(hdr)
    for q in report["points"]:
        r = q["radius_m"]
        rs = f"{r:8.3g}" if isinstance(r, float) else f"{r:>8s}"
        viol = "; ".join(
            f"{v['motor']}{'/' + v['role'] if v['role'] else ''} {v['quantity']} {v['required']:.3g} > {v['limit']:.3g} {v['unit']}" for v in q["violations"]
        )
        lines.append(
            f"{rs} {q['omega_l']:7.3f} {q['omega_r']:7.3f} {q['tau_l']:7.3f} {q['tau_r']:7.3f} {q['i_l']:7.3f} {q['i_r']:7.3f} {q['u_l']:6.2f} {q['u_r']:6.2f} "
            f"{q['P_l']:7.2f} {q['P_l_mech']:7.2f} {q['P_l_elec']:6.2f} {q['P_r']:7.2f} {q['P_r_mech']:7.2f} {q['P_r_elec']:6.2f} {q['P_total']:7.2f}  {viol or 'ok'}"
        )
    lines += [f"note: {n}" for n in report.get("notes", [])]
    return "\n".join(lines)
