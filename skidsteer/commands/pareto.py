"""skidsteer pareto: the time-versus-energy trade-off along one path (minimum energy under a
sweep of deadlines), as a table and a PNG."""

from __future__ import annotations

import argparse


from . import _common as C
from skidsteer.figures.profile_figures import plot_profiles

from ._path_args import add_path_arguments, problem_from_args, route_from_args, route_settings

#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("*.png",)}
READS = {"path": "map"}
NAME = "pareto"
HELP = "time-versus-energy Pareto front of speed profiles along a path (table and PNG)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    add_path_arguments(p)
    p.add_argument("--points", type=int, default=8, help="number of deadlines on the front (default 8)")
    C.add_model_arguments(p)
    C.add_output_arguments(p)


def _speed_along(r):
    """(s, v) of a profile, or of a route's point with its runs end to end; (None, None) unsolved."""
    import numpy as np

    runs = getattr(r, "runs", None)
    if runs is None:
        return (r.s, r.v) if r.success else (None, None)
    s0, ss, vs = 0.0, [], []
    for x in runs:
        ss.append(np.asarray(x.s) + s0)
        vs.append(np.asarray(x.v))
        s0 += float(x.s[-1])
    return np.concatenate(ss), np.concatenate(vs)


def _plot(front, path) -> str:
    C.use_agg()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 8))
    T = [r.total_time_s for r in front.points if r.success]
    E = [r.total_energy_J for r in front.points if r.success]
    axes[0].plot(T, E, "o-", label="minimum energy under a deadline")
    axes[0].plot([front.min_time.total_time_s], [front.min_time.total_energy_J], "rs", label="minimum time")
    axes[0].plot([front.min_energy.total_time_s], [front.min_energy.total_energy_J], "g^", label="minimum energy")
    axes[0].set_xlabel("total time [s]")
    axes[0].set_ylabel("energy drawn [J]")
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    mid = front.points[len(front.points) // 2]
    for r, lab in ((front.min_time, "minimum time"), (mid, f"T <= {getattr(mid, 'deadline_s', None) or mid.time_limit_s:.2f} s"), (front.min_energy, "minimum energy")):
        s, v = _speed_along(r)
        if s is not None:
            axes[1].plot(s, v, label=lab)
    axes[1].set_xlabel("arc length s [m]" + (" (the route's runs end to end, each from rest to rest)" if hasattr(mid, "runs") else ""))
    axes[1].set_ylabel("speed [m/s]")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    return C.savefig(fig, path)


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
    from skidsteer.planner.profiles.profile_pareto import pareto_front, route_pareto_front

    found = route_from_args(args)
    if found is not None:  # a plan or a scenario: the route as planned, its runs from rest to rest
        notes = list(found.notes)
        prog = C.Progress("pareto", len(found.route.runs()))
        front = route_pareto_front(found.route, found.vehicle, tmap=found.tmap, terrains=found.terrains, settings=route_settings(args), points=args.points,
                                   transition_m=args.transition, progress=lambda k, n: prog.update(k))
        prog.done()
        report = front.to_dict()
        if notes:
            report["notes"] = notes
        if front.status != "ok":
            C.emit(args, report, f"no front: {front.message}")
            return 1
    else:
        pb = problem_from_args(args, objective="energy")
        prog = C.Progress("pareto", args.points)
        front = pareto_front(pb, points=args.points, progress=lambda k, n: prog.update(k))
        prog.done()
        report = front.to_dict()
        if front.status != "ok":
            C.emit(args, report, f"no front: {front.min_time.message or front.min_energy.message}")
            return 1
    d = C.out_dir(args)
    if d is not None:
        report["plots"] = [_plot(front, d / "pareto.png")]
        if found is None:
            report["plots"].append(plot_profiles([front.min_time, front.min_energy], ["minimum time", "minimum energy"], d / "pareto_profiles.png"))

    def text() -> str:
        lines = [f"{'time limit [s]':>14s} {'time [s]':>9s} {'energy [J]':>10s} {'copper [J]':>10s} {'discarded [J]':>13s} {'peak P l/r [W]':>15s}"]
        for row in front.table():
            if row["status"] not in ("optimal", "acceptable"):
                lines.append(f"{row['time_limit_s']:14.4f}  {row['status']}")
                continue
            lines.append(
                f"{row['time_limit_s']:14.4f} {row['total_time_s']:9.4f} {row['total_energy_J']:10.3f} {row['copper_J']:10.3f} {row['discarded_generation_J']:13.3f} {row['peak_P_l_W']:7.2f}/{row['peak_P_r_W']:<7.2f}"
            )
        df = report["differences"]
        saving = report["energy_saving_fraction"]
        lines.append("")
        lines.append(f"minimum time {front.min_time.total_time_s:.4f} s at {front.min_time.total_energy_J:.2f} J; minimum energy {front.min_energy.total_energy_J:.2f} J at {front.min_energy.total_time_s:.4f} s ({100 * saving:.1f} % less energy, {100 * (front.min_energy.total_time_s / front.min_time.total_time_s - 1):.1f} % more time)")
        lines.append("where the minimum-time profile spends the extra energy (by what it is doing there):")
        for k, v in df["gap_by_phase_J"].items():
            lines.append(f"  {k:<18s} {v:8.3f} J")
        lines.append(f"both profiles at the same speed on {100 * df['fraction_of_path_same_speed']:.0f} % of the path (shared limits: power on turns, wheel speed)")
        rw = df["resistance_work_per_m_J"]
        lines.append(f"work against resistance: {rw['min']:.1f} .. {rw['max']:.1f} J/m along this path, whatever the speed; the route sets this, the profile cannot change it")
        if report.get("plots"):
            lines.append("plots: " + ", ".join(report["plots"]))
        return "\n".join(lines)

    C.emit(args, report, text)
    return 0
