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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from skidsteer.model import feasibility_trajectory as FT
from skidsteer.model.errors import InputError
from skidsteer.model.traction import traction_violations
from skidsteer.model.params import Terrain, Vehicle, available
from skidsteer.model.params import terrain as load_terrain
from skidsteer.model.status import CheckStatus

from ..routes import route_map as RM
from .assessment import RouteAssessment, Trajectory, assess_trajectory, distinct_samples
from ..routes.calibrated_map import robot_on_map
from .check_plan import check_plan_data
from .check_profile import check_profile_data, check_route_profile_data
from ..routes.ground_path import with_map
from ..routes.ground_path_files import path_from_dict
from ..routes.input_files import load_json, read_columns, table_columns
from ..routes.route_read import is_route_file, read_route, read_route_plan
from ..routes.samples import heading_radians, quantum, smooth_samples, smoothing_note


@dataclass(frozen=True)
class FileCheck:
    """A trajectory file checked.

    Attributes
    ----------
    kind : str
        ``trajectory`` (a table or a log's commands), ``profile``, ``route-profile`` or ``plan``.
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


def _with_traction(res: Any, t: Any, pitch: Any, terrain: Terrain) -> Any:
    """The trajectory check with the grades beyond the tyres' traction as violations
    (``traction.traction_violations``, the planner's rule; ``at`` the sample's time [s])."""
    t = np.asarray(t, float)
    th = np.broadcast_to(np.asarray(pitch, float), t.shape)
    ok = np.isfinite(th) & np.isfinite(t)
    slip = traction_violations(th[ok], terrain, at=t[ok]) if ok.any() else []
    return replace(res, feasible=False, violations=tuple(res.violations) + tuple(slip)) if slip else res


def _timed(res: Any, t_in: np.ndarray, pitch: Any, terrain: Terrain) -> Trajectory:
    t, wl, wr = distinct_samples(res.t_eval, res.left.omega, res.right.omega)
    th = np.interp(t, t_in, np.broadcast_to(np.asarray(pitch, float), t_in.shape))
    return Trajectory(t, wl, wr, th, [terrain] * t.size)


def _log_commands(path: Path, vehicle: Vehicle, terrain: Terrain, pitch: float, law: str, mapping: str | None) -> tuple[Any, Trajectory]:
    """The commands of a measurement log (``cmd_v``, ``cmd_radius`` over ``t``)."""
    from skidsteer.model.measurement.bags import read_any_log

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
    res = _with_traction(FT.check_speed_radius(vehicle, terrain, t, v, rc, th, law=law, source=str(path), notes=notes), t, th, terrain)
    return res, _timed(res, t, th, terrain)


#: a change of the direction of travel across a rest larger than this is a turn in place or a
#: reversal [rad] (above the chords' error: 1 mm of position noise over 3 cm, or a stop on an
#: arc of 0.3 m radius)
REST_TURN_RAD = 0.1
#: the direction of travel before and after a rest is measured over at least this chord [m]
DIRECTION_CHORD_M = 0.03


def turns_at_rest(t: np.ndarray, x: np.ndarray, y: np.ndarray, *, rest_m: float = 1e-6, chord_m: float = DIRECTION_CHORD_M,
                  tol_rad: float = REST_TURN_RAD) -> list[tuple[float, float]]:
    """Where a timed ``t,x,y`` trajectory turns while at rest (a turn in place or a reversal).

    The robot is at rest where two consecutive positions are within ``rest_m``, and at a
    sample where the direction of travel reverses (the chords either side differ by more
    than 90 degrees: it must stop there). Across each rest the direction of travel is
    measured over the last ``chord_m`` before it and the first ``chord_m`` after it; where
    they differ by more than ``tol_rad`` the heading changed with no travel, which positions
    alone cannot time.

    Parameters
    ----------
    t, x, y : ndarray (N,)
        Time [s] and position [m].
    rest_m : float
        Largest step between two positions at rest [m].
    chord_m : float
        Travel over which a direction is measured [m].
    tol_rad : float
        Largest change of direction across a rest that is not a turn [rad].

    Returns
    -------
    list of (float, float)
        ``(t [s], change of the direction of travel [rad], CCW positive in (-pi, pi])`` of
        each, in order; ``t`` is when the robot stops.
    """
    t, x, y = (np.asarray(a, float) for a in (t, x, y))
    dx, dy = np.diff(x), np.diff(y)
    step = np.hypot(dx, dy)
    moving = step > rest_m
    ang = np.arctan2(dy, dx)
    # a sample between two moving chords more than 90 degrees apart: the robot stopped there
    cusp = np.zeros(step.size + 1, bool)
    turn = np.abs(np.angle(np.exp(1j * np.diff(ang))))
    cusp[1:-1] = moving[:-1] & moving[1:] & (turn > math.pi / 2)
    out: list[tuple[float, float]] = []
    n = step.size  # intervals; samples 0..n
    k = 0
    while k < n:
        if moving[k] and not cusp[k + 1]:
            k += 1
            continue
        if moving[k]:  # a reversal at sample k + 1: it stops and restarts there
            stop_i = j = k + 1
        else:  # at rest over intervals k..j-1: stops at sample k, restarts from sample j
            stop_i = j = k
            while j < n and not moving[j]:
                j += 1
        if 0 < stop_i and j < n:  # a direction on both sides (not at rest at the start or the end)
            a = stop_i - 1
            while a > 0 and math.hypot(x[stop_i] - x[a], y[stop_i] - y[a]) < chord_m:
                a -= 1
            b_ = j + 1
            while b_ < n and math.hypot(x[b_] - x[j], y[b_] - y[j]) < chord_m:
                b_ += 1
            before = math.atan2(y[stop_i] - y[a], x[stop_i] - x[a])
            after = math.atan2(y[b_] - y[j], x[b_] - x[j])
            d = math.remainder(after - before, 2 * math.pi)
            if abs(d) > tol_rad:
                out.append((float(t[stop_i]), float(d)))
        k = max(j, k + 1)
    return out


def _refuse_turns_without_heading(src: str, t: np.ndarray, x: np.ndarray, y: np.ndarray) -> None:
    """Exit 2 (``InputError``) where a ``t,x,y`` trajectory turns at rest: the positions do not
    time the turn, so its power cannot be checked; a heading column lets it be."""
    found = turns_at_rest(t, x, y)
    if found:
        t0, d = found[0]
        what = "a change between forward and reverse" if abs(d) > math.radians(150) else "a turn in place"
        more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
        raise InputError(f"{src}: at t = {t0:g} s the robot is at rest and its direction of travel changes by {math.degrees(d):+.1f} deg "
                         f"({what}){more}: positions alone cannot time it, so it cannot be checked; add a heading column (t,x,y,heading [rad])")


def _route(path: Any, vehicle: Vehicle, terrain: Terrain, law: str) -> tuple[Any, Trajectory]:
    """A route file's poses checked as the timed trajectory they are (``route_read``)."""
    tr = read_route(path)
    if not tr.timed:
        raise InputError(f"{tr.source}: the poses have no increasing times: nothing to check against the motors "
                         "(give `skidsteer profile` the file for a speed profile along it)")
    res = _with_traction(FT.check_poses(vehicle, terrain, tr.t, tr.x, tr.y, tr.heading, tr.pitch, law=law, source=tr.source), tr.t, tr.pitch, terrain)
    return res, _timed(res, tr.t, tr.pitch, terrain)


def _table(path: Path, vehicle: Vehicle, terrain: Terrain, pitch: float, law: str, mapping: str | None) -> tuple[Any, Trajectory]:
    cols = table_columns(path)
    src = str(path)
    _one_format(src, cols)
    if "cmd_v" in cols and "cmd_radius" in cols:
        return _log_commands(path, vehicle, terrain, pitch, law, mapping)
    if "t" in cols and "v" in cols and "radius" in cols:
        d = read_columns(path, ["t", "v", "radius"], ["pitch"])
        _time_order(src, d)
        th = d.get("pitch", pitch)
        res = _with_traction(FT.check_speed_radius(vehicle, terrain, d["t"], d["v"], d["radius"], th, law=law, source=src), d["t"], th, terrain)
        return res, _timed(res, d["t"], th, terrain)
    if "t" in cols and "x" in cols and "y" in cols:
        d = read_columns(path, ["t", "x", "y"], ["heading", "pitch"])
        _time_order(src, d)
        if d.get("heading") is None:
            _refuse_turns_without_heading(src, d["t"], d["x"], d["y"])
        th = d.get("pitch", pitch)
        x, y, heading, notes = _sampled_poses(src, d, vehicle, terrain)
        res = _with_traction(FT.check_poses(vehicle, terrain, d["t"], x, y, heading, th, law=law, source=src, notes=notes), d["t"], th, terrain)
        return res, _timed(res, d["t"], th, terrain)
    raise InputError(f"{src}: unknown columns ({', '.join(cols) or 'none'}); expected t,x,y[,heading], t,v,radius, or a log with cmd_v,cmd_radius")


def _time_order(src: str, d: Mapping[str, Any]) -> None:
    """Refuse rows in reverse time order as such (the sample checks would name only the
    first step that does not increase)."""
    t = np.asarray(d["t"], float)
    dt = np.diff(t[np.isfinite(t)])
    if dt.size and np.sum(dt < 0) > np.sum(dt > 0):
        rows = d.get("_rows") or [0, 0]
        raise InputError(f"{src}: column 't' decreases in {int(np.sum(dt < 0))} of {dt.size} steps (lines {rows[0]} to {rows[-1]}): "
                         "the rows are in reverse time order; sort the file by t")


def _one_format(src: str, cols: list[str]) -> None:
    """Refuse a table that is both generic formats at once (poses and commands): which one
    it means cannot be told. A measurement log (cmd_v, cmd_radius) is its own format: its
    pose columns are measurements, its commands what is checked."""
    if "cmd_v" in cols and "cmd_radius" in cols:
        return
    formats = [name for name, need in (("t,x,y (poses)", ("t", "x", "y")), ("t,v,radius (commands)", ("t", "v", "radius")))
               if all(c in cols for c in need)]
    if len(formats) > 1:
        raise InputError(f"{src}: the columns ({', '.join(cols)}) are both {' and '.join(formats)}: ambiguous; keep the columns of one")


def _sampled_poses(src: str, d: Mapping[str, Any], vehicle: Vehicle, terrain: Terrain) -> tuple[np.ndarray, np.ndarray, Any, list[str]]:
    """A t,x,y table's positions smoothed to their resolution and its heading in radians
    (``planner.samples``), with the notes saying what was done."""
    t, x, y, h = d["t"], d["x"], d["y"], d.get("heading")
    notes: list[str] = []
    if not all(np.all(np.isfinite(a)) for a in (t, x, y) + ((h,) if h is not None else ())) or np.any(np.diff(t) <= 0):
        return x, y, h, notes  # check_poses refuses these, naming the sample
    h_res = None
    if h is not None:
        top = getattr(vehicle, "v_max", math.inf)
        yaw_max = 2.0 * top / (terrain.alpha * vehicle.B) if math.isfinite(top) else None
        h_res = quantum(h)  # in the file's unit: degrees lose their decimals in radians
        h, note = heading_radians(h, x, y, t, yaw_rate_max=yaw_max, source=src)
        if note:  # converted from degrees
            notes.append(note)
            h_res *= math.pi / 180.0
    out = []
    for name, a, unit in (("x", x, "m"), ("y", y, "m")) + ((("heading", np.unwrap(h), "rad"),) if h is not None else ()):
        sm = smooth_samples(t, a, h_res if name == "heading" else None)
        out.append(sm.values)
        if sm.smoothed:
            notes.append(smoothing_note(name, sm, unit))
    return out[0], out[1], (out[2] if h is not None else None), notes


def _map_and_robot(data: Mapping[str, Any], vehicle: Vehicle, robot: Any) -> tuple[Any, Vehicle, Any, list[str]]:
    """The map a plan's or profile's JSON names, loaded with the checked vehicle's terrain
    values, and the calibrated robot on it (``calibrated_map.robot_on_map``): the map's zones of
    the calibrated terrain with the fitted values, as ``plan`` and ``profile`` had them."""
    tmap = RM.scenario_map(RM.map_reference(data), vehicle=vehicle.name if vehicle.name in available("vehicles") else None)
    if robot is None:
        return tmap, vehicle, None, []
    tmap, robot, notes = robot_on_map(robot, tmap)
    return tmap, robot.vehicle, robot, notes


def _profile(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, law: str, robot: Any = None) -> tuple[Any, Trajectory]:
    tmap, vehicle, robot, _ = _map_and_robot(data, vehicle, robot)  # the map's terrains and grade along the path
    known = RM.map_terrains(tmap)
    res = check_profile_data(data, src, vehicle, terrain, known=known, tmap=tmap, law=law, robot=robot)
    # the same path as the check's, for the grade and terrain at each checked point
    path = path_from_dict(data["path"], src, terrain.name)
    if tmap is not None:
        path = with_map(replace(path, pitch_s=None, pitch_values=None), tmap)
    t, s, wl, wr = distinct_samples(res.t, res.s, res.left.omega, res.right.omega)
    terrains = {**known, terrain.name: terrain}
    names = path.terrain_at(s)
    under = [terrains[n] if n in terrains else terrains.setdefault(n, load_terrain(n, vehicle=vehicle)) for n in names]
    return res, Trajectory(t, wl, wr, np.asarray(path.pitch(s), float), under, float(res.energy_j))


def check_file(path: str | Path, vehicle: Vehicle, terrain: Terrain, *, pitch: float = 0.0, law: str = "exponential",
               mapping: str | None = None, params: str | None = None, robot: Any = None) -> FileCheck:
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
    robot : RobotModel, optional
        The calibrated robot (``model.robot_files.robot_from_params_file``): a plan, a profile and
        a profiled route (and a ``route.mcap`` that carries its plan) are evaluated with it,
        its fitted terrain values on the map's zones of that terrain, every effect that
        draws power in the torques, currents, limits and energy, as the planner has them.

    Returns
    -------
    FileCheck
    """
    from skidsteer.model.measurement.bags import is_bag  # reads ROS bags: loaded when a file is checked

    if mapping is None and is_route_file(path):  # a route file: the plan it carries, else its poses, timed
        planned = read_route_plan(path)
        if planned is not None:  # the route as planned (route.mcap of `plan`): checked as the plan's JSON is
            tmap, veh, rb, notes = _map_and_robot(planned, vehicle, robot)
            report = check_plan_data(planned, str(path), veh, terrain, known=RM.map_terrains(tmap), tmap=tmap, law=law, robot=rb)
            report["notes"] = ["the route as planned, read from the file's plan topic"] + list(report["notes"]) + notes
            return FileCheck("plan", str(path), report)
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
        if data.get("kind") == "route-profile":  # `skidsteer profile PLAN.json --json`: leg by leg
            tmap, veh, rb, notes = _map_and_robot(data, vehicle, robot)
            report = check_route_profile_data(data, str(path), veh, terrain, known=RM.map_terrains(tmap), tmap=tmap, law=law, robot=rb)
            report["notes"] = list(report["notes"]) + notes
            return FileCheck("route-profile", str(path), report)
        if "segments" in data and "profile" not in data:
            tmap, veh, rb, notes = _map_and_robot(data, vehicle, robot)
            report = check_plan_data(data, str(path), veh, terrain, known=RM.map_terrains(tmap), tmap=tmap, law=law, robot=rb)
            report["notes"] = list(report["notes"]) + notes
            return FileCheck("plan", str(path), report)
        if "profile" not in data:
            raise InputError(f"{path}: JSON with neither 'segments' (a plan) nor 'profile' (a profile): nothing to check")
        kind, (res, tr) = "profile", _profile(data, str(path), vehicle, terrain, law, robot)
    else:
        kind, (res, tr) = "trajectory", _table(path, vehicle, terrain, pitch, law, mapping)
    assessment = assess_trajectory(params, tr, vehicle, law=law) if params else None
    return FileCheck(kind, str(path), res, tr, assessment)


__all__ = ["FileCheck", "check_file", "turns_at_rest", "REST_TURN_RAD", "DIRECTION_CHORD_M"]
