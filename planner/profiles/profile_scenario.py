"""The route a scenario's name stands for: ``profile NAME`` and ``check NAME`` plan it with
``skidsteer plan NAME``'s defaults and drive or check what was planned."""

from __future__ import annotations

from typing import Any

from skidsteer.model import params as P
from skidsteer.model.errors import InputError


def plan_scenario_route(name: str, vehicle: P.Vehicle | None = None, *, tmap: Any = None, seed: int = 1, time_s: float | None = None,
                        robot: Any = None, progress: Any = None) -> tuple[Any, Any]:
    """Plan the energy-optimal route on map ``name`` with ``skidsteer plan NAME``'s defaults.

    Parameters
    ----------
    name : str
        A scenario map (name or TOML file).
    vehicle : Vehicle, optional
        The vehicle as the caller has it (``--vehicle``, ``--params`` applied); default the map's.
    tmap : TerrainMap, optional
        The map as the caller has it (a parameter file's terrain values applied); default
        ``load_map(name)``.
    seed : int
        The planner's seed.
    time_s : float, optional
        The planning budget [s] (``plan.solve``'s ``time_s``); default ``skidsteer plan``'s.
    robot : RobotModel, optional
        The calibrated robot (a fit's effects), planned with as ``skidsteer plan --params`` plans.
    progress : callable, optional
        Called with a line of text as the planner proceeds.

    Returns
    -------
    (Route, TerrainMap)

    Raises
    ------
    InputError
        An unknown map, or no route found.
    """
    from ..world.maps import load_map
    from ..search.plan import solve
    from ..routes.route import Route

    tmap = tmap if tmap is not None else load_map(name)
    veh = vehicle if vehicle is not None else P.vehicle(tmap.vehicle_name)
    budget = {} if time_s is None else {"time_s": time_s}
    r = solve(tmap, veh, "energy", seed=seed, progress=progress, robot=robot, **budget)
    if not r.ok:
        raise InputError(f"scenario {name}: `skidsteer plan` found no route: {r.message}")
    return Route.from_result(r), tmap


__all__ = ["plan_scenario_route"]
