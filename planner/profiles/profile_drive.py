"""Routes of the planner as drivable trajectories: each run of a route profiled from rest to
rest, each turn in place evaluated at its yaw rate (``profile_route``, ``RouteProfile``),
and ``plan --compare``'s profiles of its routes (``profile_routes``)."""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.status import PlanStatus, ProfileStatus

from .profile import VERIFY_TOL_PCT, solve_profile
from .profile_nlp import _CANCEL
from .profile_problem import OBJECTIVES, ProfileProblem
from .profile_result import ProfileResult

@dataclass(frozen=True)
class RouteProfile:
    """A route driven: each run profiled from rest to rest, each turn in place evaluated at its yaw rate.

    Attributes
    ----------
    route : Route
    objective : str
    legs : tuple of ProfileResult or TurnEvaluation
        In the order driven (runs: ``ProfileResult``; turns in place: ``TurnEvaluation``).
    reverse : tuple of bool
        Per leg: a reversed run (its motors' figures swapped back to the vehicle's sides).
    status : str
        ``ok``, or the status of the first run that failed.
    message : str
    """

    route: Any
    objective: str
    legs: tuple[Any, ...]
    reverse: tuple[bool, ...]
    status: str = ProfileStatus.OK
    message: str = ""

    @property
    def success(self) -> bool:
        """Every run was profiled."""
        return self.status == ProfileStatus.OK

    @property
    def status_text(self) -> str:
        """The JSON ``status``."""
        return str(self.status)

    @property
    def runs(self) -> tuple[ProfileResult, ...]:
        """The runs' profiles, in order."""
        return tuple(x for x in self.legs if isinstance(x, ProfileResult))

    @property
    def turns(self) -> tuple[Any, ...]:
        """The turns in place's evaluations, in order."""
        return tuple(x for x in self.legs if not isinstance(x, ProfileResult))

    @property
    def energy_j(self) -> float:
        """Energy of the whole route [J]: the runs' profiles plus the turns in place."""
        return float(sum(x.total_energy_J if isinstance(x, ProfileResult) else x.energy_j for x in self.legs))

    @property
    def time_s(self) -> float:
        """Time of the whole route [s]."""
        return float(sum(x.total_time_s if isinstance(x, ProfileResult) else x.time_s for x in self.legs))

    @property
    def min_time_s(self) -> float | None:
        """The runs' minimum times plus the turns' times [s] (None when a run has none)."""
        mins = [r.min_time_s for r in self.runs]
        if any(m is None for m in mins):
            return None
        return float(sum(mins) + sum(t.time_s for t in self.turns))  # type: ignore[arg-type]

    @property
    def peak_power_w(self) -> dict[str, float | None]:
        """Largest power of each motor over the route, by the dense checks [W]."""
        from ..routes.route import driven_legs

        peak = {"left": -math.inf, "right": -math.inf}
        for dl in driven_legs(self.route, self.legs):
            x, rev = dl.result, dl.reverse
            if not dl.is_turn:
                chk = x.verification
                pl = float(np.max(chk.left.P)) if chk is not None else float(np.max(x.P_l))
                pr_ = float(np.max(chk.right.P)) if chk is not None else float(np.max(x.P_r))
                if rev:  # driven backwards: the profile's left motor is the vehicle's right
                    pl, pr_ = pr_, pl
            else:
                pl, pr_ = x.peak_power_w["left"], x.peak_power_w["right"]
            peak["left"], peak["right"] = max(peak["left"], pl), max(peak["right"], pr_)
        return {k: (v if math.isfinite(v) else None) for k, v in peak.items()}

    def verified(self) -> dict[str, Any]:
        """How the whole route was verified: ``points``, ``spacing_m``, ``turn_spacing_rad``,
        ``max_excess_pct`` over every run and turn in place, ``energy_j``, ``time_s``."""
        from ..routes.route_turns import merge_excess

        excess: dict[str, float] = {}
        points, spacing, turn = 0, 0.0, 0.0
        for x in self.legs:
            if isinstance(x, ProfileResult):
                if x.verification is not None:
                    points += x.verification.points
                    spacing = max(spacing, x.verification.spacing_m)
                    merge_excess(excess, x.verification.max_excess_pct)
            else:
                points += x.points
                turn = max(turn, x.turn_spacing_rad)
                merge_excess(excess, x.max_excess_pct)
        return {"points": points, "spacing_m": spacing, "turn_spacing_rad": turn, "max_excess_pct": excess, "energy_j": self.energy_j, "time_s": self.time_s}

    def text(self) -> str:
        """The readable report (``profile PLAN.json``'s text).

        Returns
        -------
        str
        """
        lines = [f"objective: {self.objective}   status: {self.status}"]
        if not self.success:
            return "\n".join(lines + [self.message])
        r = self.route
        lines.append(f"route: {r.scenario or 'plan'}  length {r.length_m:.3f} m, {len(self.runs)} run(s) from rest to rest, {len(self.turns)} turn(s) in place")
        lines.append(f"total time   {self.time_s:.4f} s" + (f"   (minimum time {self.min_time_s:.4f} s)" if self.min_time_s and self.objective != "time" else ""))
        lines.append(f"total energy {self.energy_j:.3f} J   ({self.energy_j / max(r.length_m, 1e-12):.2f} J/m)")
        pk = {k: ("-" if v is None else f"{v:.2f}") for k, v in self.peak_power_w.items()}
        lim = self.runs[0].problem.vehicle.P_max if self.runs else math.nan
        lines.append(f"peak power   left {pk['left']} W, right {pk['right']} W (limit {lim:g} W each)")
        ver = self.verified()
        ex = ", ".join(f"{k} {v:+.2f} %" for k, v in ver["max_excess_pct"].items() if k in ("power", "voltage", "current"))
        lines.append(f"verified     {ver['points']} points (runs every {1e3 * ver['spacing_m']:.1f} mm, turns every {ver['turn_spacing_rad']:.3f} rad) "
                     f"with the exact model: largest excess over each limit {ex}")
        from ..routes.route import driven_legs

        k = 0
        for dl in driven_legs(self.route, self.legs):
            leg, rev = dl.result, dl.reverse
            if not dl.is_turn:
                lines.append(f"  run {k}{' (reverse)' if rev else ''}: {leg.s[-1]:.3f} m, {leg.total_time_s:.3f} s, {leg.total_energy_J:.2f} J")
                k += 1
            else:
                lines.append(f"  turn in place: {math.degrees(leg.heading[-1] - leg.heading[0]):+.1f} deg, {leg.time_s:.3f} s, {leg.energy_j:.2f} J, "
                             f"peak {max(leg.peak_power_w.values()):.2f} W")
        return "\n".join(lines)

    def to_dict(self, samples: bool = False, legs: bool = True) -> dict[str, Any]:
        """The route profile's JSON (``profile PLAN.json --json``; ``plan --compare``'s ``profiled``).

        Parameters
        ----------
        samples : bool
            Each run's profile with its per-evaluation arrays.
        legs : bool
            With ``legs``: each run's profile object (``ProfileResult.to_dict``) and each
            turn in place's figures, in order.

        Returns
        -------
        dict
            ``kind`` ``"route-profile"``, ``status``, ``objective``, ``time_s``, ``energy_j``
            (and ``total_time_s``, ``total_energy_J``), ``peak_power_w``, ``runs`` and
            ``turns_in_place`` (counts), ``max_excess_pct``, ``verified``, ``note``.
        """
        if not self.success:
            return {"kind": "route-profile", "status": self.status, "success": False, "objective": self.objective, "message": self.message}
        ver = self.verified()
        nturn = len(self.turns)
        d: dict[str, Any] = {
            "kind": "route-profile", "status": self.status, "success": True, "objective": self.objective,
            "time_s": self.time_s, "energy_j": self.energy_j, "total_time_s": self.time_s, "total_energy_J": self.energy_j,
            "min_time_s": self.min_time_s, "peak_power_w": self.peak_power_w, "runs": len(self.runs), "turns_in_place": nturn,
            "max_excess_pct": ver["max_excess_pct"], "verified": ver, "message": self.message,
            "note": f"minimum-{self.objective} speed profile from rest to rest"
            + (" (stopping at each turn in place, evaluated at its planned yaw rate)" if nturn else "")
            + ", on the map's grade, verified every 5 mm (turns every 0.01 rad) with the exact model",
        }
        if legs:
            from ..routes.route import driven_legs

            out = []
            for dl in driven_legs(self.route, self.legs):
                x, rev = dl.result, dl.reverse
                if not dl.is_turn:
                    out.append({"kind": "run", "reverse": rev, "length_m": float(x.s[-1]), "energy_j": x.total_energy_J, "time_s": x.total_time_s,
                                "profile": x.to_dict(samples=samples)})
                else:
                    out.append({"kind": "turn-in-place", "yaw_rate_rps": x.yaw_rate_rps, "energy_j": x.energy_j, "time_s": x.time_s, "peak_power_w": x.peak_power_w,
                                "points": x.points, "turn_spacing_rad": x.turn_spacing_rad, "max_excess_pct": x.max_excess_pct,
                                "violations": [v.to_dict() | {"at_heading_change_rad": v.at} for v in x.violations]})
            d["legs"] = out
        return d


def _turn(x: Any, vehicle: P.Vehicle, terr: Mapping[str, P.Terrain], tmap: Any, law: str, robot: Any) -> Any:
    """A turn in place evaluated at its planned yaw rate or, over a limit there (another
    model than the plan's), at the fastest rate that holds them, as the profile of a run would
    slow down; ``None`` when no rate does."""
    from ..routes.route_turns import evaluate_turn, fastest_turn_rate

    ev = evaluate_turn(x, vehicle, terr, tmap, law=law, robot=robot)
    if max(ev.max_excess_pct.values(), default=-100.0) <= VERIFY_TOL_PCT:
        return ev
    w = fastest_turn_rate(x, vehicle, terr, tmap, law=law, robot=robot)
    if not math.isfinite(w):
        return None
    return evaluate_turn(replace(x, yaw_rate_rps=math.copysign(w, x.angle_rad)), vehicle, terr, tmap, law=law, robot=robot)


def _run_deadline(deadline_s: float | None, runs: int, turn_time: float) -> float | None:
    """The one run's share [s] of a route's deadline (the turns in place take ``turn_time``)."""
    if deadline_s is None:
        return None
    if runs != 1:
        raise InputError(f"deadline {deadline_s:g} s on a route of {runs} runs (it stops at turns in place and changes of direction): "
                         "a deadline applies to a route of one run; profile without --deadline, or each run's plan", param="deadline_s")
    if deadline_s <= turn_time:
        raise InputError(f"deadline {deadline_s:g} s: the route's turns in place alone take {turn_time:.3f} s", param="deadline_s")
    return deadline_s - turn_time


def _driven(route: Any, obj: str, legs: Sequence[Any], turned: Mapping[int, Any], problems: Mapping[int, ProfileProblem],
            solved: Mapping[int, ProfileResult]) -> RouteProfile:
    """The route's legs in order (runs: their profiles; turns: their evaluations), or the
    status of the first run that failed, with the legs before it."""
    out: list[Any] = []
    rev: list[bool] = []
    k = 0
    for i, x in enumerate(legs):
        if i in turned:
            out.append(turned[i])
            rev.append(False)
            continue
        res = solved[i]
        if not res.success:
            return RouteProfile(route, obj, tuple(out), tuple(rev), res.status_text, f"run {k} ({problems[i].path.length:.2f} m from "
                                f"({x.segments[0].start[0]:.2f}, {x.segments[0].start[1]:.2f})): {res.message}")
        out.append(res)
        rev.append(x.reverse)
        k += 1
    return RouteProfile(route, obj, tuple(out), tuple(rev))


def profile_route(route: Any, vehicle: P.Vehicle, *, tmap: Any = None, objective: str = "time", terrains: Mapping[str, P.Terrain] | None = None,
                  settings: Mapping[str, Any] | None = None, deadline_s: float | None = None, with_min_time: bool = False,
                  transition_m: float | None = None, robot: Any = None, parallel: bool = True) -> RouteProfile:
    """A planned route as a drivable trajectory: each run's speed profile from rest to rest, verified densely.

    Turns in place and changes between forward and reverse are stops: the route is split
    there. Each run is profiled on its own ground track (``RouteRun.path``: a reversed run as
    forward travel along it, the model being front-back symmetric), on the map's grade, and
    verified densely; each turn in place is evaluated every 0.01 rad of heading at its planned
    yaw rate, or at the fastest rate within the limits where that one exceeds them by more
    than ``VERIFY_TOL_PCT`` (``_turn``). The totals are those of the whole route.

    Parameters
    ----------
    route : Route
        The route (``Route.from_result`` or ``Route.from_dict``).
    vehicle : Vehicle
        The vehicle model.
    tmap : TerrainMap, optional
        The map (grade and terrains).
    objective : str
        ``time``, ``energy`` or ``weighted`` (each run's ``energy + weight_w * time``).
    terrains : mapping str -> Terrain, optional
        Default: the map's.
    settings : mapping, optional
        Further ``ProfileProblem`` fields for every run (``nodes``, ``weight_w``,
        ``accel_max``, ``decel_max``, ``v_cap``, ``law``); ``v_start`` applies to the first
        run, ``v_end`` to the last.
    deadline_s : float, optional
        Upper bound on the time [s] of a route of one run (``objective="energy"``).
    with_min_time : bool
        Also report each run's minimum time.
    transition_m : float, optional
        Curvature ramp between a run's pieces [m].
    robot : RobotModel, optional
        The calibrated robot: the turns in place are evaluated with every effect that draws
        power (the runs take its smooth effects through ``settings``).
    parallel : bool
        Called from the main thread, solve the runs in two threads (``_solve_runs``).

    Returns
    -------
    RouteProfile

    Raises
    ------
    InputError
        A deadline on a route of several runs, or shorter than the minimum time.
    """
    from ..routes.route import RouteRun
    from ..routes.route_map import route_terrains

    legs = route.legs()
    runs = [x for x in legs if isinstance(x, RouteRun)]
    terr = route_terrains(tmap, terrains, [s.terrain for s in route.segments])
    st = dict(settings or {})
    v0, v1 = st.pop("v_start", 0.0), st.pop("v_end", 0.0)
    obj = objective if objective in OBJECTIVES else "energy"
    turned = {}  # the turns' evaluations by leg
    for i, x in enumerate(legs):
        if not isinstance(x, RouteRun):
            turned[i] = _turn(x, vehicle, terr, tmap, st.get("law", "exponential"), robot)
            if turned[i] is None:
                return RouteProfile(route, obj, (), (), ProfileStatus.INFEASIBLE, f"the turn in place at ({x.start[0]:.2f}, {x.start[1]:.2f}) "
                                    f"of {math.degrees(x.angle_rad):+.1f} deg is infeasible at any yaw rate")
    run_deadline = _run_deadline(deadline_s, len(runs), float(sum(ev.time_s for ev in turned.values())))
    problems = {i: ProfileProblem(x.path(tmap, transition_m=transition_m, source=f"route run {k}"), vehicle, terrains=terr, objective=obj,  # type: ignore[arg-type]
                                  deadline_s=run_deadline, v_start=v0 if x is runs[0] else 0.0, v_end=v1 if x is runs[-1] else 0.0, **st)
                for k, (i, x) in enumerate((i, x) for i, x in enumerate(legs) if isinstance(x, RouteRun))}
    return _driven(route, obj, legs, turned, problems, _solve_runs(problems, with_min_time, parallel))


def _two_at_once(first: Callable[[], None], second: Callable[[], None], name: str) -> None:
    """Run ``second`` in a thread of its own (named ``name``) beside ``first`` in this one.

    CasADi releases the GIL while Ipopt works and each thread has its own solvers, so on two
    cores the two take about as long as the longer one, with the results of one after the
    other. A Ctrl-C (or an error) here stops the other's solve at its next iteration.
    """
    errors: list[BaseException] = []

    def work() -> None:
        try:
            second()
        except BaseException as e:  # noqa: BLE001  (re-raised below, in this thread)
            errors.append(e)

    worker = threading.Thread(target=work, name=name, daemon=True)
    worker.start()
    try:
        first()
        worker.join()
    except BaseException:
        _CANCEL.set()
        worker.join()
        _CANCEL.clear()
        raise
    if errors:
        raise errors[0]


def _solve_runs(problems: Mapping[int, ProfileProblem], with_min_time: bool, parallel: bool) -> dict[int, ProfileResult]:
    """Each run's profile (by leg index). With ``parallel``, from the main thread and for more
    than one run, in two lanes of about equal path length (the longest runs first), one
    per thread; each run's solve is its own, so the results are those of one after another."""
    ids = list(problems)
    out: dict[int, ProfileResult] = {}

    def lane(which: list[int]) -> None:
        for i in which:
            out[i] = solve_profile(problems[i], with_min_time=with_min_time)

    if not parallel or len(ids) < 2 or threading.current_thread() is not threading.main_thread():
        lane(ids)
        return out
    lanes: tuple[list[int], list[int]] = ([], [])
    length = [0.0, 0.0]
    for i in sorted(ids, key=lambda i: -problems[i].path.length):
        k = int(length[1] < length[0])
        lanes[k].append(i)
        length[k] += problems[i].path.length
    _two_at_once(lambda: lane(lanes[0]), lambda: lane(lanes[1]), "profile the route's second lane of runs")
    return out


def profile_routes(report: dict[str, Any], vehicle: P.Vehicle, tmap: Any, progress: Any = None, robot: Any = None) -> None:
    """``plan --compare``: add ``"profiled"`` to each route of ``report["routes"]``, in place.

    Minimum time for the time route, minimum energy for the others, rest to rest; the
    profiled differences go to ``report["difference"]``. Two routes are profiled at once
    (the second in a thread of its own; the results are those of one after the other).

    Parameters
    ----------
    report : dict
        The plan report (changed in place).
    vehicle : Vehicle
    tmap : TerrainMap
    progress : callable (str), optional
    robot : RobotModel, optional
        The calibrated robot the routes were planned with: each run optimised with its
        smooth effects, each turn evaluated with every effect.

    Returns
    -------
    None
    """
    from ..routes.route import Route
    from ..routes.calibrated_map import robot_profile_settings

    routes = report.get("routes") or {}
    jobs = [(name, rep) for name, rep in routes.items() if isinstance(rep, dict) and rep.get("status") == PlanStatus.OK]

    def one(name: str, rep: dict[str, Any]) -> None:
        try:
            prof = profile_route(Route.from_dict(rep, source=f"the {name} route"), vehicle, tmap=tmap, objective="time" if name == "time" else "energy",
                                 settings=robot_profile_settings(robot), robot=robot, parallel=False)
            rep["profiled"] = prof.to_dict(legs=False)
        except InputError as e:  # a segment kind the profile cannot read: say so, keep the plan
            rep["profiled"] = {"status": ProfileStatus.NOT_PROFILED, "message": str(e)}

    for name, _rep in jobs:
        if progress:
            progress(f"profiling the {name} route (minimum {'time' if name == 'time' else 'energy'}, rest to rest)")
    if len(jobs) == 2 and threading.current_thread() is threading.main_thread():
        # the second route in a thread of its own beside this one (each route's runs one after another)
        _two_at_once(lambda: one(*jobs[0]), lambda: one(*jobs[1]), f"profile the {jobs[1][0]} route")
    else:
        for job in jobs:
            one(*job)
    e, t = (routes.get("energy") or {}).get("profiled", {}), (routes.get("time") or {}).get("profiled", {})
    if e.get("status") == ProfileStatus.OK and t.get("status") == ProfileStatus.OK and isinstance(report.get("difference"), dict):
        report["difference"]["profiled"] = {"energy_saved_j": t["energy_j"] - e["energy_j"],
                                            "energy_saved_pct": 100.0 * (t["energy_j"] - e["energy_j"]) / t["energy_j"],
                                            "time_saved_s": e["time_s"] - t["time_s"]}


def profiled_text(prof: Mapping[str, Any]) -> str:
    """One text line for a route's ``profiled`` figures.

    Parameters
    ----------
    prof : mapping
        ``profile_route``'s result.

    Returns
    -------
    str
    """
    if prof.get("status") != ProfileStatus.OK:
        return f"  profiled: {prof.get('status')}: {prof.get('message', '')}"
    pk = {k: ("-" if v is None else f"{v:.1f}") for k, v in prof["peak_power_w"].items()}
    return (f"  profiled (minimum {prof['objective']}, rest to rest): time {prof['time_s']:.2f} s, energy {prof['energy_j']:.1f} J, "
            f"peak power left {pk['left']} W, right {pk['right']} W")


__all__ = ["RouteProfile", "profile_route", "profile_routes", "profiled_text"]
