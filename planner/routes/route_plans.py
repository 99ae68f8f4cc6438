"""`skidsteer plan` as one library call: the route(s) of an objective, or the energy- and the
time-optimal route compared (each also profiled as a drivable trajectory), with the
calibration's coverage and an energy interval per route when a fit's parameter file is given."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping

from skidsteer.model.params import Vehicle
from skidsteer.model.status import PlanStatus

from .calibrated_map import robot_for_map
from ..search.plan import solve
from ..profiles.profile_drive import profile_routes

if TYPE_CHECKING:  # the assessment loads with a parameter file only (start-up)
    from ..checks.assessment import RouteAssessment


@dataclass(frozen=True)
class RoutePlans:
    """The routes of one `plan` request.

    Attributes
    ----------
    map : TerrainMap
        The map planned on (with a parameter file's values applied).
    results : tuple of PlanResult
        One per objective (energy then time when comparing).
    compare : bool
        Whether the energy- and the time-optimal routes are compared.
    assessments : dict of str to RouteAssessment
        Per objective whose route was found, when a parameter file was given.
    report : dict
        The JSON report (``to_dict``).
    """

    map: Any
    results: tuple[Any, ...]
    compare: bool
    assessments: Mapping[str, RouteAssessment] = field(default_factory=dict)
    report: Mapping[str, Any] = field(default_factory=dict, repr=False)

    @property
    def status(self) -> PlanStatus:
        """``ok`` when every route was found, else ``no feasible route``."""
        return PlanStatus.OK if all(r.ok for r in self.results) else PlanStatus.NO_FEASIBLE_ROUTE

    def route_reports(self) -> list[dict[str, Any]]:
        """The report of each route, in the order of ``results``."""
        if self.compare:
            return [self.report["routes"][r.objective] for r in self.results]
        return [dict(self.report)]

    def to_dict(self) -> dict[str, Any]:
        """The JSON report: one route's keys, or ``status``, ``scenario``, ``routes`` and
        ``difference`` when comparing."""
        return dict(self.report)


def _difference(e: Mapping[str, Any], t: Mapping[str, Any]) -> dict[str, float]:
    return {"energy_saved_j": t["energy_j"] - e["energy_j"], "energy_saved_pct": 100.0 * (t["energy_j"] - e["energy_j"]) / t["energy_j"],
            "time_saved_s": e["time_s"] - t["time_s"]}


def plan_routes(tmap: Any, vehicle: Vehicle, objective: str = "energy", *, compare: bool = False, params: str | None = None,
                calibrated_terrain: str | None = None, progress: Callable[[str], None] | None = None, **solve_kw: Any) -> RoutePlans:
    """Plan the route of ``objective``, or compare the energy- and the time-optimal routes.

    Further keyword arguments (``**solve_kw``) are passed to ``plan.solve`` (planner,
    weight_w, speed_mps, time_s, iterations, seed, start, goal, reverse).

    Parameters
    ----------
    tmap : TerrainMap
        The map.
    vehicle : Vehicle
        The vehicle.
    objective : str
        ``energy``, ``time``, ``weighted`` or ``length`` (ignored when comparing).
    compare : bool
        Plan the energy- and the time-optimal route; each is also profiled from rest to
        rest (``profile.profile_routes``) and the savings are reported.
    params : str, optional
        A fit's parameter file: the routes are planned with its calibrated robot (its
        effects that draw power in the search, the speeds, the limits and ``energy_j``;
        ``calibrated_map.robot_for_map``; the map and vehicle must already carry its values,
        ``calibrated_map.map_with_params_file``), and each route found is assessed against its
        calibration (``coverage``, ``energy_interval_j`` in its report).
    calibrated_terrain : str, optional
        The map terrain the file's terrain values describe.
    progress : callable(str), optional
        Told what is being done.

    Returns
    -------
    RoutePlans
    """
    objectives = ["energy", "time"] if compare else [objective]
    robot = None
    if params:
        robot = robot_for_map(params, tmap, vehicle, calibrated_terrain)
    results = [solve(tmap, vehicle, o, progress=progress, robot=robot, **solve_kw) for o in objectives]
    reports = [r.to_dict(tmap) for r in results]
    assessed: dict[str, RouteAssessment] = {}
    for r, rep in zip(results, reports):
        if params and r.ok:  # the calibration's coverage and the energy interval of each route found
            from ..checks.assessment import assess_trajectory
            from ..checks.assessment_routes import route_trajectory

            assessed[r.objective] = assess_trajectory(params, route_trajectory(r, tmap), vehicle, calibrated_terrain=calibrated_terrain,
                                                      energy_has_effects=bool(robot is not None and robot.drawing_effects))
            rep.update(assessed[r.objective].to_dict())
    if not compare:
        return RoutePlans(tmap, tuple(results), False, assessed, reports[0])
    ok = all(r.ok for r in results)
    report: dict[str, Any] = {"status": str(PlanStatus.OK if ok else PlanStatus.NO_FEASIBLE_ROUTE), "scenario": tmap.name,
                              "routes": dict(zip(objectives, reports))}
    if ok:
        report["difference"] = _difference(*reports)
    profile_routes(report, vehicle, tmap, progress=progress, robot=robot)  # the routes compared as drivable trajectories
    return RoutePlans(tmap, tuple(results), True, assessed, report)


__all__ = ["RoutePlans", "plan_routes"]
