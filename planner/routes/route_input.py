"""What ``profile`` (and ``pareto``) drive: the route of a plan's JSON, of a ``route.mcap``
that ``plan`` wrote, or of a map scenario planned first, with the model every stage uses
(:func:`load_route_input`); or the one path of a path file or scenario
(:func:`load_profile_path`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.errors import InputError
from skidsteer.model.robot_files import robot_from_params_file

from . import route_map as RM
from .calibrated_map import map_with_params_file, robot_for_map
from .ground_path import DEFAULT_TRANSITION_M, with_map
from .ground_path_files import load_path
from .input_files import load_json
from ..world.maps import load_map
from ..profiles.profile_scenario import plan_scenario_route
from .route import Route
from .route_read import is_route_file, read_route_plan


@dataclass(frozen=True)
class RouteInput:
    """A route to drive with the model every stage uses.

    Attributes
    ----------
    route : Route
    tmap : TerrainMap or None
        The map (with a parameter file's terrain values), None for a plan that names none.
    vehicle : Vehicle
        With a parameter file's vehicle values.
    terrains : dict of str to Terrain
    notes : tuple of str
        What of a parameter file was applied.
    robot : RobotModel or None
        The calibrated robot of the parameter file on the map (None without one).
    """

    route: Route
    tmap: Any
    vehicle: P.Vehicle
    terrains: dict[str, P.Terrain]
    notes: tuple[str, ...] = ()
    robot: Any = None


def load_route_input(arg: str, vehicle: str | None, terrain: str | None, params: str | None = None, *, seed: int = 1, time_s: float | None = None,
                     progress: Any = None) -> RouteInput | None:
    """The route of a plan's JSON or of a map scenario (planned first), with its model.

    Every option that changes the model reaches every stage alike: the vehicle (``vehicle``
    with ``params``' vehicle values) and the map (``params``' terrain values on the map
    terrain the file was fitted on) plan a scenario's route and drive it.

    Parameters
    ----------
    arg : str
        ``skidsteer plan --json`` output, a ``route.mcap`` that ``plan --out`` wrote (its plan
        topic, ``route_read.read_route_plan``; ``FILE@TOPIC`` names one of several routes), or
        a map scenario name or TOML file.
    vehicle, terrain : str or None
        Vehicle and terrain names or files (the terrain only for a plan that names no map);
        None: the map's vehicle (``pioneer3at`` and ``vinyl`` for a plan that names no map).
    params : str, optional
        A fit's parameter file.
    seed : int
        The planner's seed for a scenario.
    time_s : float, optional
        A scenario's planning budget [s] (``plan.solve``'s ``time_s``; default its own). Only
        for a scenario: given with a plan or a path file it is an error, not ignored.
    progress : callable(str), optional

    Returns
    -------
    RouteInput or None
        None: ``arg`` is a file that is not a plan (waypoints, a path JSON, a route file
        without a plan topic: read as a path).

    Raises
    ------
    InputError
        A bad plan, an unknown map, or no route found.
    """
    fs = Path(arg)
    data = None
    if fs.is_file() and fs.suffix == ".json":
        data = load_json(fs)
        kind = "plan" if Route.is_route(data) else "path"
    elif is_route_file(arg):  # a route.mcap of `plan`: the route as planned (its turns in place kept), else a path
        data = read_route_plan(arg)
        kind = "path" if data is None else "plan"
    elif fs.exists() or not (arg in P.available("maps") or fs.suffix == ".toml"):
        kind = "path"
    else:
        kind = "scenario"
    if time_s is not None and kind != "scenario":
        raise InputError(f"{arg}: a planning budget (--plan-time) applies to a map scenario only, not to a {kind} file", param="plan_time")
    if kind == "path":
        return None
    tmap = load_map(arg, vehicle=vehicle) if data is None else RM.scenario_map(RM.map_reference(data), vehicle=vehicle)
    notes: list[str] = []
    robot = None
    if tmap is not None:
        veh = P.vehicle(vehicle or tmap.vehicle_name)  # no vehicle given: the map's own
        if params:
            tmap, veh, cal, notes = map_with_params_file(tmap, veh, params, None)
            robot = robot_for_map(params, tmap, veh, cal)
        terrains = RM.map_terrains(tmap)  # the map's terrains by one function (check finds them alike)
    else:
        veh = P.vehicle(vehicle or "pioneer3at")
        veh, terr = PF.apply_params_file(veh, P.terrain(terrain or "vinyl", vehicle=veh), params)
        terrains = {terr.name: terr}
        if params:
            robot = robot_from_params_file(params, veh, [terr])
    if data is None:
        route, tmap = plan_scenario_route(arg, veh, tmap=tmap, seed=seed, time_s=time_s, robot=robot, progress=progress)
    else:
        route = Route.from_dict(data, source=str(fs))
    return RouteInput(route, tmap, veh, terrains, tuple(notes), robot)


def load_profile_path(arg: str, terrain_name: str, *, smoothing: float = 0.0, transition_m: float | None = None,
                      vehicle: Any = None, progress: Any = None) -> Any:
    """The path a speed profile runs along: a path file, or a map scenario planned first.

    Parameters
    ----------
    arg : str
        ``skidsteer plan --json`` output, a CSV of ``x,y[,heading]`` waypoints, a route file
        (``route.mcap[@TOPIC]``, a bag's ``nav_msgs/msg/Path``, ``route.geojson[@NAME]``,
        ``route.local.json``), or a map scenario name or TOML file (planned with the map's defaults).
    terrain_name : str
        The terrain of a path file that names none.
    smoothing : float
        Smoothing of a waypoint spline (scipy ``splprep`` s) [m^2].
    transition_m : float, optional
        Curvature ramp between a plan's constant-curvature pieces [m] (default
        ``ground_path.DEFAULT_TRANSITION_M``).
    vehicle : Vehicle, optional
        The vehicle planning a scenario (default the map's).
    progress : callable(str), optional
        Told what is being done while a scenario is planned.

    Returns
    -------
    GroundPath
        With the map's grade along it when the path comes from a map.
    """
    trans = DEFAULT_TRANSITION_M if transition_m is None else transition_m
    if is_route_file(arg):  # route.mcap[@TOPIC], a bag folder with a nav_msgs/Path, route.geojson: their own grade
        return load_path(arg, terrain=terrain_name, smoothing=smoothing, transition_m=trans)
    fs = Path(arg)
    if fs.exists():
        if fs.is_dir():
            raise InputError(f"{arg}: is a directory, not a path file")
        path = load_path(fs, terrain=terrain_name, smoothing=smoothing, transition_m=trans)
        tmap = RM.scenario_map(RM.path_scenario(arg))
        # a plan's segments carry a mean grade each: the map's grade along the path replaces it
        return with_map(path, tmap) if tmap is not None and path.pitch_s is None else path
    maps = P.available("maps")
    if arg in maps or fs.suffix == ".toml":
        route, tmap = plan_scenario_route(arg, vehicle, progress=progress)
        runs = route.runs()
        if len(runs) != 1:
            raise InputError(f"scenario {arg}: the planned route has {len(runs)} runs (it stops at turns in place or changes of direction): "
                             "one path cannot hold it; profile the route (`skidsteer profile {arg}`)")
        return runs[0].path(tmap, transition_m=trans, source=f"scenario {arg} (skidsteer plan)")
    raise InputError(f"{arg}: no such path file, and not a map scenario (known: {', '.join(maps) or 'none yet'})")


__all__ = ["RouteInput", "load_route_input", "load_profile_path"]
