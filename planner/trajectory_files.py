"""Trajectory files checked for feasibility (`skidsteer check FILE`): one reader per format,
one entry point, ``check_file``.

Formats: a timed table ``t,x,y[,heading][,pitch]`` (poses) or ``t,v,radius[,pitch]``
(commanded speed and radius); a measurement log (CSV with ``cmd_v``, ``cmd_radius``, or a
ROS bag through a topic mapping): its commands; the JSON of ``skidsteer plan`` (checked as
steady arcs) or of ``skidsteer profile`` (checked on its continuous path). With a fit's
parameter file the checked trajectory is also assessed against the calibration
(``assessment.assess_trajectory``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.params import Terrain, Vehicle
from skidsteer.model.status import CheckStatus

from . import check as K
from .assessment import RouteAssessment, Trajectory, assess_trajectory, distinct_samples


@dataclass(frozen=True)
class FileCheck:
    """A trajectory file checked.

    Attributes
    ----------
    kind : str
        ``trajectory`` (a table or a log's commands), ``profile`` or ``plan``.
    source : str
        The file.
    result : TrajectoryCheck, PathMotionCheck or dict
        The check (a plan's is its report dict).
    trajectory : Trajectory or None
        The checked samples (None for a plan checked as steady arcs).
    assessment : RouteAssessment or None
        Coverage and energy interval, when a parameter file was given and the check has a
        time axis.
    """

    kind: str
    source: str
    result: Any
    trajectory: Trajectory | None = None
    assessment: RouteAssessment | None = None

    @property
    def feasible(self) -> bool:
        """Whether every limit holds."""
        return bool(self.result["feasible"] if isinstance(self.result, Mapping) else self.result.feasible)

    @property
    def status(self) -> CheckStatus:
        """``feasible`` or ``infeasible``."""
        return CheckStatus.of(self.feasible)

    def to_dict(self) -> dict[str, Any]:
        """The check's JSON (the result's keys, plus ``coverage`` and ``energy_interval_j`` when assessed)."""
        d = dict(self.result) if isinstance(self.result, Mapping) else self.result.to_dict()
        return d | (self.assessment.to_dict() if self.assessment is not None else {})


def map_terrains(tmap: Any) -> dict[str, Terrain]:
    """The terrains of a map by name.

    A plan's segments name the map's terrains, which need not be embedded terrain files.

    Parameters
    ----------
    tmap : TerrainMap or None
        The map a plan or profile comes from.

    Returns
    -------
    dict of str to Terrain
        Empty for None.
    """
    return {} if tmap is None else {t.name: t for t in tmap.terrains}


def path_scenario(arg: str) -> str | None:
    """The map a path comes from: a map name or TOML file, or the ``scenario`` a plan's JSON names.

    Parameters
    ----------
    arg : str
        A path file (plan JSON, waypoint CSV) or a map scenario name or TOML file.

    Returns
    -------
    str or None
        The map's name or file; None when ``arg`` names no map.
    """
    import json

    from skidsteer.model.params import available

    fs = Path(arg)
    if fs.suffix == ".json" and fs.is_file():
        try:
            data = json.loads(fs.read_text())
        except (OSError, ValueError):
            return None
        name = data.get("scenario") if isinstance(data, dict) else None
        name = name.get("name") if isinstance(name, dict) else name
        return name if isinstance(name, str) else None
    if arg in available("maps") or (fs.suffix == ".toml" and fs.is_file()):
        return arg
    return None


def load_profile_path(arg: str, terrain_name: str, *, smoothing: float = 0.0, transition_m: float | None = None,
                      vehicle: str | None = None, progress: Any = None) -> Any:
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
        ``paths.DEFAULT_TRANSITION_M``).
    vehicle : str, optional
        Vehicle name or file for planning a scenario (default the map's).
    progress : callable(str), optional
        Told what is being done while a scenario is planned.

    Returns
    -------
    GroundPath
        With the map's grade along it when the path comes from a map.
    """
    from skidsteer.model.params import available

    from . import paths as pp
    from . import profile as pr

    trans = pp.DEFAULT_TRANSITION_M if transition_m is None else transition_m
    from .route_files import is_route_file

    if is_route_file(arg):  # route.mcap[@TOPIC], a bag folder with a nav_msgs/Path, route.geojson: their own grade
        return pp.load_path(arg, terrain=terrain_name, smoothing=smoothing, transition_m=trans)
    fs = Path(arg)
    if fs.exists():
        if fs.is_dir():
            raise InputError(f"{arg}: is a directory, not a path file")
        path = pp.load_path(fs, terrain=terrain_name, smoothing=smoothing, transition_m=trans)
        tmap = pp.scenario_map(path_scenario(arg))
        # a plan's segments carry a mean grade each: the map's grade along the path replaces it
        return pp.with_map(path, tmap) if tmap is not None and path.pitch_s is None else path
    maps = available("maps")
    if arg in maps or fs.suffix == ".toml":
        return pr.plan_scenario_path(arg, vehicle=vehicle, transition_m=trans, progress=progress)
    raise InputError(f"{arg}: no such path file, and not a map scenario (known: {', '.join(maps) or 'none yet'})")


def table_columns(path: Path) -> list[str]:
    """The lower-case column names of a table's header (the first line not a comment).

    Parameters
    ----------
    path : Path
        A CSV or whitespace-separated table.

    Returns
    -------
    list of str
        Empty when the file has no header line.
    """
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        s = line.strip()
        if s and not s.startswith("#"):
            return [c.strip() for c in s.lower().replace("\t", ",").replace(" ", ",").split(",") if c.strip()]
    return []


def _timed(res: Any, t_in: np.ndarray, pitch: Any, terrain: Terrain) -> Trajectory:
    t, wl, wr = distinct_samples(res.t_eval, res.left.omega, res.right.omega)
    th = np.interp(t, t_in, np.broadcast_to(np.asarray(pitch, float), t_in.shape))
    return Trajectory(t, wl, wr, th, [terrain] * t.size)


def _log_commands(path: Path, vehicle: Vehicle, terrain: Terrain, pitch: float, law: str, mapping: str | None) -> tuple[Any, Trajectory]:
    """The commands of a measurement log (``cmd_v``, ``cmd_radius`` over ``t``)."""
    from skidsteer.model.logs import read_any_log

    log = read_any_log(path, mapping, vehicle=vehicle)
    if not log.has("cmd_v"):
        raise InputError(f"{path}: no commands (cmd_v) in this log to check")
    t = np.asarray(log["t"], float)
    v = np.asarray(log.data.get("cmd_v"), float)
    rc = np.asarray(log.data.get("cmd_radius"), float)
    rc = np.where(np.isnan(rc), math.inf, rc)  # empty cmd_radius is straight (format spec)
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        raise InputError(f"{path}: line {int(log.lines[bad[0]])}: column 'cmd_v' is not a number")
    th = np.asarray(log.data["pitch"], float) if log.has("pitch") else pitch
    # the commands are steps: hold each until the next sample (no acceleration is commanded)
    notes = log.repairs_text() + ["log commands checked as given (cmd_v, cmd_radius), linear between samples"]
    res = K.check_speed_radius(vehicle, terrain, t, v, rc, th, law=law, source=str(path), notes=notes)
    return res, _timed(res, t, th, terrain)


def _route(path: Any, vehicle: Vehicle, terrain: Terrain, law: str) -> tuple[Any, Trajectory]:
    """A route file's poses checked as the timed trajectory they are (``route_files``)."""
    from .route_files import read_route

    tr = read_route(path)
    if not tr.timed:
        raise InputError(f"{tr.source}: the poses have no increasing times: nothing to check against the motors "
                         "(give `skidsteer profile` the file for a speed profile along it)")
    res = K.check_poses(vehicle, terrain, tr.t, tr.x, tr.y, tr.heading, tr.pitch, law=law, source=tr.source)
    return res, _timed(res, tr.t, tr.pitch, terrain)


def _table(path: Path, vehicle: Vehicle, terrain: Terrain, pitch: float, law: str, mapping: str | None) -> tuple[Any, Trajectory]:
    from .paths import read_columns

    cols = table_columns(path)
    src = str(path)
    if "cmd_v" in cols and "cmd_radius" in cols:
        return _log_commands(path, vehicle, terrain, pitch, law, mapping)
    if "t" in cols and "v" in cols and "radius" in cols:
        d = read_columns(path, ["t", "v", "radius"], ["pitch"])
        th = d.get("pitch", pitch)
        res = K.check_speed_radius(vehicle, terrain, d["t"], d["v"], d["radius"], th, law=law, source=src)
        return res, _timed(res, d["t"], th, terrain)
    if "t" in cols and "x" in cols and "y" in cols:
        d = read_columns(path, ["t", "x", "y"], ["heading", "pitch"])
        th = d.get("pitch", pitch)
        res = K.check_poses(vehicle, terrain, d["t"], d["x"], d["y"], d.get("heading"), th, law=law, source=src)
        return res, _timed(res, d["t"], th, terrain)
    raise InputError(f"{src}: unknown columns ({', '.join(cols) or 'none'}); expected t,x,y[,heading], t,v,radius, or a log with cmd_v,cmd_radius")


def _profile(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, law: str) -> tuple[Any, Trajectory]:
    from dataclasses import replace

    from . import paths as pp

    tmap = pp.scenario_map(data.get("scenario"))  # the map's terrains and grade along the path
    known = map_terrains(tmap)
    res = K.check_profile_data(data, src, vehicle, terrain, known=known, tmap=tmap, law=law)
    # the same path as the check's, for the grade and terrain at each checked point
    path = pp.path_from_dict(data["path"], src, terrain.name)
    if tmap is not None:
        path = pp.with_map(replace(path, pitch_s=None, pitch_values=None), tmap)
    t, s, wl, wr = distinct_samples(res.t, res.s, res.left.omega, res.right.omega)
    terrains = {**known, terrain.name: terrain}
    names = path.terrain_at(s)
    from skidsteer.model.params import terrain as load_terrain

    under = [terrains[n] if n in terrains else terrains.setdefault(n, load_terrain(n, vehicle=vehicle)) for n in names]
    return res, Trajectory(t, wl, wr, np.asarray(path.pitch(s), float), under, float(res.energy_j))


def check_file(path: str | Path, vehicle: Vehicle, terrain: Terrain, *, pitch: float = 0.0, law: str = "exponential",
               mapping: str | None = None, params: str | None = None) -> FileCheck:
    """Feasibility of the trajectory in a file (see the module's formats).

    Parameters
    ----------
    path : str or Path
        The file.
    vehicle, terrain : Vehicle, Terrain
        The model (a plan's or profile's map terrains take the place of ``terrain`` where
        the JSON names its map).
    pitch : float
        Grade [rad] for files without a ``pitch`` column.
    law : str
        Friction law, ``exponential`` or ``coulomb``.
    mapping : str, optional
        Topic mapping (name or TOML file) for a ROS bag.
    params : str, optional
        A fit's parameter file: the checked trajectory is assessed against its calibration.

    Returns
    -------
    FileCheck
    """
    from skidsteer.model.bags import is_bag

    from .paths import load_json

    from .route_files import is_route_file

    if mapping is None and is_route_file(path):  # a route file: its poses, timed
        kind, (res, tr) = "route", _route(path, vehicle, terrain, law)
        return FileCheck(kind, str(path), res, tr, assess_trajectory(params, tr, vehicle, law=law) if params else None)
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if is_bag(path):
        kind, (res, tr) = "trajectory", _log_commands(path, vehicle, terrain, pitch, law, mapping)
    elif path.suffix.lower() == ".json" or path.read_text(encoding="utf-8", errors="replace").lstrip()[:1] == "{":
        data = load_json(path)
        if not isinstance(data, Mapping):
            raise InputError(f"{path}: expected a JSON object")
        if "segments" in data and "profile" not in data:
            from .paths import scenario_map

            tmap = scenario_map(data.get("scenario"))
            report = K.check_plan_data(data, str(path), vehicle, terrain, known=map_terrains(tmap), tmap=tmap, law=law)
            return FileCheck("plan", str(path), report)
        if "profile" not in data:
            raise InputError(f"{path}: JSON with neither 'segments' (a plan) nor 'profile' (a profile): nothing to check")
        kind, (res, tr) = "profile", _profile(data, str(path), vehicle, terrain, law)
    else:
        kind, (res, tr) = "trajectory", _table(path, vehicle, terrain, pitch, law, mapping)
    assessment = assess_trajectory(params, tr, vehicle, law=law) if params else None
    return FileCheck(kind, str(path), res, tr, assessment)


__all__ = ["FileCheck", "check_file", "map_terrains", "path_scenario", "load_profile_path", "table_columns"]
