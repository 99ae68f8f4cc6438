"""The time-versus-energy Pareto front along one path, by the epsilon-constraint method:
minimum energy subject to ``T <= T_k`` for deadlines between the minimum time and the time
of the unconstrained minimum-energy profile (beyond which the front is flat: going slower
saves nothing).

What the model says (and this module measures on each path): friction torque does not
depend on speed, so work against resistance per metre is fixed by the path and the copper
loss per metre, ``R_e i^2 / v``, *falls* with speed. Slowing down on a cruise does not save
energy; what the energy-optimal profile changes is how hard it accelerates (copper loss at
high current, ``i^2``), how much kinetic energy it builds up that braking then throws away
(``sigma`` discards generated power), and, on power-limited turns and grades, nothing at all
(both profiles sit on the same limit). ``differences`` splits the energy gap by where it
arises along the path.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.status import ProfileStatus

from .profile import solve_min_energy_at_time, solve_profile
from .profile_problem import ProfileProblem
from .profile_result import ProfileResult


@dataclass(frozen=True)
class ParetoFront:
    """Points (time [s], energy [J]) from the minimum-time to the minimum-energy profile.

    Attributes
    ----------
    min_time, min_energy : ProfileResult
        The two ends of the front.
    points : tuple of ProfileResult
        In order of increasing time limit.
    differences : dict
        The energy gap by cause (:func:`differences`).
    status : ProfileStatus
        ``OK``, or the status of the end profile that failed (``status_text`` then gives
        its JSON ``status``, e.g. ``"failed: <Ipopt reason>"``).
    """

    min_time: ProfileResult
    min_energy: ProfileResult
    points: tuple[ProfileResult, ...]
    differences: dict[str, Any] = field(default_factory=dict)
    status: ProfileStatus = ProfileStatus.OK

    @property
    def status_text(self) -> str:
        """The JSON ``status`` of the front."""
        if self.status == ProfileStatus.OK:
            return str(self.status)
        failed = self.min_time if not self.min_time.success else self.min_energy
        return failed.status_text

    def table(self) -> list[dict[str, Any]]:
        """One row per point (``pareto --json``'s points).

        Returns
        -------
        list of dict
            Time limit and result [s], energy [J] and its parts, peak power of each motor
            [W], status and solve time [s].
        """
        rows = []
        for r in self.points:
            ep = r.energy_parts
            rows.append(
                {
                    "time_limit_s": r.deadline_s,
                    "total_time_s": r.total_time_s,
                    "total_energy_J": r.total_energy_J,
                    "copper_J": ep.get("copper"),
                    "resistance_J": ep.get("resistance"),
                    "discarded_generation_J": ep.get("discarded_generation"),
                    "peak_P_l_W": float(np.max(r.left.P)) if r.success else None,
                    "peak_P_r_W": float(np.max(r.right.P)) if r.success else None,
                    "status": r.status_text,
                    "solve_time_s": r.solve_time_s,
                }
            )
        return rows

    def to_dict(self) -> dict[str, Any]:
        """The ``pareto --json`` object.

        Returns
        -------
        dict
        """
        return {
            "status": self.status_text,
            "min_time_s": self.min_time.total_time_s,
            "energy_at_min_time_J": self.min_time.total_energy_J,
            "min_energy_J": self.min_energy.total_energy_J,
            "time_at_min_energy_s": self.min_energy.total_time_s,
            "energy_saving_fraction": 1 - self.min_energy.total_energy_J / self.min_time.total_energy_J,
            "points": self.table(),
            "differences": self.differences,
        }


def _interval_energy(r: ProfileResult) -> np.ndarray:
    """Energy drawn in each interval [J] (N-1,)."""
    return r.interval_energy()


def differences(fast: ProfileResult, slow: ProfileResult, *, accel_tol: float = 0.02, curv_tol: float = 0.5) -> dict[str, Any]:
    """Where along the path the minimum-time profile spends more energy than the minimum-energy one.

    The gap is split by what the minimum-time profile is doing there: accelerating, braking,
    cruising on a turn (|commanded curvature| > ``curv_tol``), on a grade, or cruising
    straight. Also the steady energy per metre of the path's straightest and tightest nodes,
    the scale on which the *route* changes the energy.

    Parameters
    ----------
    fast, slow : ProfileResult
        The minimum-time and minimum-energy profiles.
    accel_tol : float
        |acceleration| [m/s^2] above which an interval accelerates or brakes.
    curv_tol : float
        |commanded curvature| [1/m] above which an interval turns.

    Returns
    -------
    dict
        ``energy_gap_J``, ``gap_by_phase_J``, ``fraction_of_path_same_speed``,
        ``resistance_work_per_m_J`` (``min``, ``max``) and a ``note``.
    """
    # per interval of the fast profile (refinement may have given the two different nodes:
    # the slow profile's cumulative energy is interpolated at the fast one's nodes)
    cum_slow = np.interp(fast.s, slow.s, np.concatenate([[0.0], np.cumsum(_interval_energy(slow))]))
    dE = _interval_energy(fast) - np.diff(cum_slow)
    nd = fast.nodes
    kc = np.abs((nd.curvature_cmd[:-1] + nd.curvature_cmd[1:]) / 2)
    grade = np.abs((nd.pitch[:-1] + nd.pitch[1:]) / 2) > 1e-3
    a = fast.a
    cls = np.where(a > accel_tol, "accelerating", np.where(a < -accel_tol, "braking", np.where(grade, "grade", np.where(kc > curv_tol, "turning", "cruising straight"))))
    by = {c: float(np.sum(dE[cls == c])) for c in ("accelerating", "braking", "turning", "grade", "cruising straight")}
    total = float(np.sum(dE))
    # power-limited stretches where both profiles sit on the same limit
    v_slow = np.sqrt(np.interp(fast.s, slow.s, slow.v**2))
    same = np.abs(fast.v - v_slow) <= 1e-3 * np.maximum(fast.v, 1e-3)
    # route scale: steady work against resistance per metre, straightest vs tightest node
    res = np.abs(nd.res_l) + np.abs(nd.res_r)
    veh = fast.problem.vehicle
    per_m = res / veh.r / veh.eta  # [J/m] mechanical part, speed-independent
    return {
        "energy_gap_J": total,
        "gap_by_phase_J": by,
        "fraction_of_path_same_speed": float(np.mean(same)),
        "resistance_work_per_m_J": {"min": float(np.min(per_m)), "max": float(np.max(per_m))},
        "note": (
            "positive gap = the minimum-time profile uses more energy there; the phases are those of the "
            "minimum-time profile. Work against resistance per metre does not depend on the speed, so its "
            "spread along the path (min..max) is what choosing another route can change."
        ),
    }


def pareto_front(problem: ProfileProblem, points: int = 8, progress: Callable[[int, int], None] | None = None) -> ParetoFront:
    """Epsilon-constraint sweep of minimum-energy profiles over ``points`` deadlines.

    The deadlines run from the minimum time to the time of the unconstrained
    minimum-energy profile; each solve is warm-started from the previous one.

    Parameters
    ----------
    problem : ProfileProblem
        The path and vehicle (its objective and deadline are replaced).
    points : int
        Number of deadlines, >= 2.
    progress : callable (done, total), optional
        Called with the number of deadlines solved and ``points`` as the sweep proceeds.

    Returns
    -------
    ParetoFront
        Its status is that of the minimum-time or minimum-energy solve when one of them
        fails (the front then holds only the minimum-time profile).

    Raises
    ------
    InputError
        ``points`` < 2.
    """
    if points < 2:
        raise InputError(f"points {points}: need at least 2", param="points")
    fast = solve_profile(replace(problem, objective="time", deadline_s=None))
    if not fast.success:
        return ParetoFront(fast, fast, (fast,), {}, status=fast.status)
    slow = solve_profile(replace(problem, objective="energy", deadline_s=None))
    if not slow.success:
        return ParetoFront(fast, slow, (fast,), {}, status=slow.status)
    T0, T1 = fast.total_time_s, slow.total_time_s
    out: list[ProfileResult] = []
    warm = None
    fr = np.linspace(0.0, 1.0, points)
    for k, f in enumerate(fr):
        # the first point: a hair above the minimum time, where the feasible set is not a point
        T = T0 * (1 + 1e-4) + f * max(T1 - T0 * (1 + 1e-4), 0.0)
        r = solve_min_energy_at_time(problem, T, warm=warm)
        if r.success:
            warm = r
        out.append(r)
        if progress:
            progress(k + 1, points)
    return ParetoFront(fast, slow, tuple(out), differences(fast, slow))


@dataclass(frozen=True)
class RoutePoint:
    """One point of a route's front: every run at one of its own front's profiles.

    Attributes
    ----------
    time_limit_s : float
        The route's time limit this point minimises the energy under [s].
    runs : tuple of ProfileResult
        Each run's profile, in order.
    turns_time_s, turns_energy_j : float
        The turns in place's time [s] and energy [J].
    turns_peak_w : (float, float)
        The turns in place's largest power of the left and the right motor [W].
    """

    time_limit_s: float
    runs: tuple[ProfileResult, ...]
    turns_time_s: float
    turns_energy_j: float
    turns_peak_w: tuple[float, float] = (-np.inf, -np.inf)

    @property
    def success(self) -> bool:
        """Every run's profile solved (a point of the front is a combination of solved ones)."""
        return all(r.success for r in self.runs)

    @property
    def total_time_s(self) -> float:
        """The route's time [s]."""
        return float(sum(r.total_time_s for r in self.runs) + self.turns_time_s)

    @property
    def total_energy_J(self) -> float:
        """The route's energy [J]."""
        return float(sum(r.total_energy_J for r in self.runs) + self.turns_energy_j)

    def row(self) -> dict[str, Any]:
        """The point as a row of ``pareto --json``'s ``points``."""
        parts = {k: float(sum(r.energy_parts.get(k, 0.0) for r in self.runs)) for k in ("copper", "resistance", "discarded_generation")}
        return {"time_limit_s": self.time_limit_s, "total_time_s": self.total_time_s, "total_energy_J": self.total_energy_J,
                "copper_J": parts["copper"], "resistance_J": parts["resistance"], "discarded_generation_J": parts["discarded_generation"],
                "peak_P_l_W": max([float(np.max(r.left.P)) for r in self.runs] + [self.turns_peak_w[0]]),
                "peak_P_r_W": max([float(np.max(r.right.P)) for r in self.runs] + [self.turns_peak_w[1]]),
                "status": "optimal" if all(r.success for r in self.runs) else "failed", "solve_time_s": float(sum(r.solve_time_s for r in self.runs)),
                "run_time_limits_s": [r.deadline_s for r in self.runs]}


@dataclass(frozen=True)
class RouteParetoFront:
    """The time-versus-energy front of a route of several runs, each from rest to rest.

    The runs end at turns in place and changes of direction.

    The route's minimum energy under a time limit splits the time among its runs where the
    energy each saves per second is equal. Each run's front (``pareto_front``) is a set of
    solved profiles; the route's points are the breakpoints of the greedy split over those
    fronts' lower convex hulls: every point is a combination of solved profiles, one per run.

    Attributes
    ----------
    fronts : tuple of ParetoFront
        Each run's.
    points : tuple of RoutePoint
        From the minimum time to the minimum energy.
    turns_time_s, turns_energy_j : float
    status : ProfileStatus
    message : str
    """

    fronts: tuple[ParetoFront, ...]
    points: tuple[RoutePoint, ...]
    turns_time_s: float = 0.0
    turns_energy_j: float = 0.0
    status: ProfileStatus = ProfileStatus.OK
    message: str = ""

    @property
    def status_text(self) -> str:
        """The JSON ``status`` of the front."""
        return str(self.status) if self.status == ProfileStatus.OK else self.message

    @property
    def min_time(self) -> RoutePoint:
        """Every run at its minimum time."""
        return self.points[0]

    @property
    def min_energy(self) -> RoutePoint:
        """Every run at its minimum energy."""
        return self.points[-1]

    def table(self) -> list[dict[str, Any]]:
        """One row per point (``pareto --json``'s points)."""
        return [p.row() for p in self.points]

    def differences(self) -> dict[str, Any]:
        """The energy gap by cause, summed over the runs (:func:`differences` of each)."""
        parts = [f.differences for f in self.fronts if f.differences]
        if not parts:
            return {}
        lengths = np.array([float(f.min_time.s[-1]) for f in self.fronts if f.differences])
        return {"energy_gap_J": float(sum(d["energy_gap_J"] for d in parts)),
                "gap_by_phase_J": {k: float(sum(d["gap_by_phase_J"][k] for d in parts)) for k in parts[0]["gap_by_phase_J"]},
                "fraction_of_path_same_speed": float(np.sum(lengths * [d["fraction_of_path_same_speed"] for d in parts]) / np.sum(lengths)),
                "resistance_work_per_m_J": {"min": min(d["resistance_work_per_m_J"]["min"] for d in parts), "max": max(d["resistance_work_per_m_J"]["max"] for d in parts)},
                "note": parts[0]["note"] + " Summed over the route's runs."}

    def to_dict(self) -> dict[str, Any]:
        """The ``pareto --json`` object of a route (the keys of a path's, plus ``runs``,
        ``turns_in_place_time_s`` and ``turns_in_place_energy_j``)."""
        if self.status != ProfileStatus.OK:
            return {"status": self.status_text, "points": [], "differences": {}}
        a, b = self.min_time, self.min_energy
        return {"status": self.status_text, "min_time_s": a.total_time_s, "energy_at_min_time_J": a.total_energy_J,
                "min_energy_J": b.total_energy_J, "time_at_min_energy_s": b.total_time_s,
                "energy_saving_fraction": 1 - b.total_energy_J / a.total_energy_J, "points": self.table(), "differences": self.differences(),
                "runs": len(self.fronts), "turns_in_place_time_s": self.turns_time_s, "turns_in_place_energy_j": self.turns_energy_j}


def _hull(front: ParetoFront) -> list[ProfileResult]:
    """The solved profiles of a run's front on its lower convex hull, by increasing time."""
    pts = sorted({id(r): r for r in (front.min_time, *front.points, front.min_energy) if r.success}.values(), key=lambda r: r.total_time_s)
    hull: list[ProfileResult] = []
    for r in pts:
        if hull and r.total_energy_J >= hull[-1].total_energy_J:
            continue  # slower and no cheaper: never the minimum under a time limit
        while len(hull) >= 2:
            a, b = hull[-2], hull[-1]
            # b above the chord from a to r: not on the lower hull
            if (b.total_energy_J - a.total_energy_J) * (r.total_time_s - a.total_time_s) >= (r.total_energy_J - a.total_energy_J) * (b.total_time_s - a.total_time_s):
                hull.pop()
            else:
                break
        hull.append(r)
    return hull


def route_pareto_front(route: Any, vehicle: Any, *, tmap: Any = None, terrains: Any = None, settings: Any = None, points: int = 8,
                       transition_m: float | None = None, progress: Callable[[int, int], None] | None = None) -> RouteParetoFront:
    """The time-versus-energy front of a planned route (``route.Route``), its runs from rest to rest.

    Parameters
    ----------
    route : Route
    vehicle : Vehicle
    tmap : TerrainMap, optional
        The map (grade and terrains).
    terrains : mapping str -> Terrain, optional
    settings : mapping, optional
        ``ProfileProblem`` fields for every run (as ``profile.profile_route``).
    points : int
        Points of the route's front, and of each run's, >= 2.
    transition_m : float, optional
    progress : callable (done, total), optional
        Told the runs done.

    Returns
    -------
    RouteParetoFront

    Raises
    ------
    InputError
        ``points`` < 2.
    """
    from ..routes.route import RouteRun
    from ..routes.route_map import route_terrains
    from ..routes.route_turns import evaluate_turn

    if points < 2:
        raise InputError(f"points {points}: need at least 2", param="points")
    terr = route_terrains(tmap, terrains, [s.terrain for s in route.segments])
    st = dict(settings or {})
    st.pop("v_start", None), st.pop("v_end", None)
    legs = route.legs()
    runs = [x for x in legs if isinstance(x, RouteRun)]
    turns = [evaluate_turn(x, vehicle, terr, tmap, law=st.get("law", "exponential")) for x in legs if not isinstance(x, RouteRun)]
    tt, te = float(sum(t.time_s for t in turns)), float(sum(t.energy_j for t in turns))
    tp = (max([t.peak_power_w["left"] for t in turns], default=-np.inf), max([t.peak_power_w["right"] for t in turns], default=-np.inf))
    fronts = []
    for k, run in enumerate(runs):
        pb = ProfileProblem(run.path(tmap, transition_m=transition_m, source=f"route run {k}"), vehicle, terrains=terr, objective="energy", **st)
        f = pareto_front(pb, points=points)
        if f.status != ProfileStatus.OK:
            return RouteParetoFront(tuple(fronts), (), tt, te, f.status, f"run {k}: {f.status_text}: {f.min_time.message or f.min_energy.message}")
        fronts.append(f)
        if progress:
            progress(k + 1, len(runs))
    hulls = [_hull(f) for f in fronts]
    idx = [0] * len(hulls)
    # each hull edge: (energy saved per second, run); taken in order of the saving per second
    edges = sorted(((h[j + 1].total_energy_J - h[j].total_energy_J) / (h[j + 1].total_time_s - h[j].total_time_s), k, j)
                   for k, h in enumerate(hulls) for j in range(len(h) - 1))
    combos = [tuple(h[0] for h in hulls)]
    for _, k, _j in edges:
        idx[k] += 1
        combos.append(tuple(h[i] for h, i in zip(hulls, idx)))
    times = np.array([sum(r.total_time_s for r in c) + tt for c in combos])
    T0, T1 = float(times[0]), float(times[-1])
    chosen: list[RoutePoint] = []
    for f in np.linspace(0.0, 1.0, points):
        T = T0 + f * (T1 - T0)
        i = int(np.flatnonzero(times <= T * (1 + 1e-9))[-1])
        p = RoutePoint(T, combos[i], tt, te, tp)
        if not chosen or chosen[-1].runs != p.runs:
            chosen.append(p)
    return RouteParetoFront(tuple(fronts), tuple(chosen), tt, te)


__all__ = ["ParetoFront", "pareto_front", "differences", "RouteParetoFront", "RoutePoint", "route_pareto_front"]
