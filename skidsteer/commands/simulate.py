"""`skidsteer simulate`: a closed-loop run written as a measurement log, with effects of the
library acting in the plant and hidden from the file."""

from __future__ import annotations

import argparse
from pathlib import Path

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.effects import candidates, parse_effect_specs
from skidsteer.model.errors import InputError
from skidsteer.model.programs import available_programs, program
from skidsteer.model.scenario import read_scenario, simulate_log
from skidsteer.model.simulate import HILLY, Ground, Noise, SimResult
from skidsteer.model.simulate_control import Controller
from skidsteer.model.status import SimStatus

from skidsteer.figures.simulate_figures import plot_run

from ._common import emit, finite_arg, seed_type

FLAGS = {"specs": "--effect"}
#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": None, "plots": ("*.png",)}  # a log file; a folder of plots
NAME = "simulate"
HELP = "closed-loop run (PI speed loops, voltage and power limits) written as a measurement log; effects hidden in the plant"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    p.add_argument(
        "scenario", nargs="?", default=None, metavar="SCENARIO",
        help="VEHICLE[/TERRAIN] (e.g. pioneer3at/vinyl) or a scenario TOML file with vehicle, terrain, [ground], [controller] (default pioneer3at/vinyl)",
    )
    p.add_argument("--program", required=True, help=f"command program: an embedded name ({', '.join(available_programs())}) or a TOML file")
    p.add_argument("--effect", action="append", default=[], metavar="NAME[=VALUE],...", help="effects acting in the plant (VALUE sets the first parameter, NAME.PARAM=VALUE any); hidden from the log")
    p.add_argument("--effects-from", action="append", default=[], metavar="FILE.py", help="Python file defining more effects")
    p.add_argument("--noise", default="none", help="measurement noise: none, realistic (the practice logs' levels) or omega=..,i=..,u=..,pitch=.. (SI)")
    p.add_argument("--seed", type=seed_type(0), default=0, help="seed of the noise and of a random program (default 0)")
    p.add_argument("--vehicle", default=None, help="vehicle name or TOML file (overrides SCENARIO; default with --params: the one it was fitted on)")
    p.add_argument("--terrain", default=None, help="terrain name or TOML file (overrides SCENARIO; default with --params: the one it was fitted on)")
    p.add_argument("--params", default=None, help="parameter file written by `skidsteer fit` (chapter values of the plant)")
    p.add_argument("--ground", default=None, choices=["flat", "hilly"], help="ground shape (default: hilly when the grade effect is on, else flat)")
    p.add_argument("--kp", default="4", help="speed-loop proportional gain [V/(rad/s)] (default 4)")
    p.add_argument("--ki", default="40", help="speed-loop integral gain [V/rad] (default 40)")
    p.add_argument("--kd", default="0", help="speed-loop derivative gain [V s/rad] (default 0)")
    p.add_argument("--dt", default="0.001", help="control and integration step [s] (default 0.001: 1 kHz)")
    p.add_argument("--rate", default="50", help="log rate [Hz] (default 50)")
    p.add_argument("--duration", default=None, help="simulated time [s] (default: the program's)")
    p.add_argument("--out", required=True, metavar="LOG.csv", help="measurement log to write")
    p.add_argument("--plots", default=None, metavar="DIR", help="directory for PNG plots of the run")
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")


def _scenario(args: argparse.Namespace) -> tuple[P.Vehicle, P.Terrain, Ground | None, Controller | None]:
    from skidsteer.model.robot_files import params_terrain, params_vehicle

    from ._common import say

    sc = read_scenario(args.scenario)
    vname, vnotes = params_vehicle(args.vehicle, args.params, sc.vehicle)
    tname, calibrated, tnotes = params_terrain(args.terrain, args.params, sc.terrain)
    for n in vnotes + tnotes:
        say("simulate")(f"note: {n}")
    veh = P.vehicle(vname)
    vehicle, terrain = PF.apply_params_file(veh, P.terrain(tname, vehicle=veh), args.params)
    if not calibrated:
        terrain = P.terrain(tname, vehicle=veh)
    return vehicle, terrain, sc.ground, sc.controller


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
    vehicle, terrain, ground, ctrl = _scenario(args)
    seed = int(args.seed)
    prog = program(args.program, seed=seed)
    known = candidates(args.effects_from)
    effects, values = parse_effect_specs(args.effect, known)
    noise = Noise.parse(args.noise)
    if ctrl is None:
        ctrl = Controller(finite_arg(args.kp, "--kp"), finite_arg(args.ki, "--ki"), finite_arg(args.kd, "--kd"))
    if args.ground == "flat":
        ground = Ground()
    elif args.ground == "hilly":
        ground = HILLY
    dt = finite_arg(args.dt, "--dt")
    rate = finite_arg(args.rate, "--rate")
    if dt <= 0 or dt > 0.05:
        raise InputError(f"--dt {args.dt}: must be in (0, 0.05] s")
    if rate <= 0:
        raise InputError(f"--rate {args.rate}: must be positive")
    duration = None
    if args.duration is not None:
        duration = finite_arg(args.duration, "--duration")
        if duration <= 0:
            raise InputError(f"--duration {args.duration}: must be positive")
    span = duration if duration is not None else prog.duration
    if rate * span < 2.0:
        raise InputError(f"--rate {args.rate}: gives {rate * span:.3g} log rows over the {span:g} s run; a log needs at least 2 (raise --rate or --duration)")
    run_ = simulate_log(args.out, vehicle, terrain, prog, controller=ctrl, noise=noise, seed=seed, effects=effects, values=values,
                        dt=dt, rate_hz=rate, ground=ground, duration=duration)
    res = run_.result
    plots: list[str] = []
    if args.plots:
        d = Path(args.plots)
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise InputError(f"--plots {d}: cannot create directory: {e.strerror}") from None
        plots = plot_run(res, d, Path(args.out).stem)
    report = run_.to_dict() | {"plots": plots, "note": "the effects and the noise are not written to the log"}
    emit(args, report, lambda: _text(report, res))
    return 0 if run_.status == SimStatus.OK else 1


def _text(rep: dict, res: SimResult) -> str:
    s = rep["summary"]
    L = [
        f"simulated {s['duration_s']:.1f} s of program {rep['program']!r} on {rep['vehicle']}/{rep['terrain']}: {s['samples']} samples at {s['rate_hz']:.3g} Hz (step {1e3 * s['step_s']:.3g} ms) -> {rep['log']}",
        f"  PI gains kp {rep['controller']['kp']:g} V/(rad/s), ki {rep['controller']['ki']:g} V/rad; distance {s['distance_m']:.1f} m",
        f"  drive at its limit: left {100 * s['saturated_fraction']['left']:.1f} % of the time (power {100 * s['power_saturated_fraction']['left']:.1f} %),"
        f" right {100 * s['saturated_fraction']['right']:.1f} % (power {100 * s['power_saturated_fraction']['right']:.1f} %)",
        f"  power per side: left max {s['P_l']['max']:.1f} W, right max {s['P_r']['max']:.1f} W (limit {res.vehicle.P_max:g} W)",
    ]
    if rep["effects"]:
        L.append("  effects in the plant (not in the log): " + ", ".join(f"{e}" for e in rep["effects"]) + "; " + ", ".join(f"{k} = {v:g}" for k, v in rep["effect_values"].items()))
    n = rep["noise"]
    L.append(f"  noise: omega {n['omega']:g} rad/s, i {n['i']:g} A, u {n['u']:g} V, pitch {n['pitch']:g} rad (seed {rep['seed']}; not in the log)")
    for m in s["messages"]:
        L.append(f"  warning: {m}")
    for p in rep["plots"]:
        L.append(f"  plot: {p}")
    return "\n".join(L)
