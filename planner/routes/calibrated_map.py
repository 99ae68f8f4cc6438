"""A fit's parameter file on a map: its vehicle values on the vehicle, its terrain values on
the map terrain it was fitted on, its effects that draw power in the planner's model
(:func:`map_with_params_file`), and the calibrated robot on the map (:func:`robot_for_map`,
:func:`robot_on_map`) with the settings a speed profile takes of it
(:func:`robot_profile_settings`), so ``plan``, ``profile`` and ``check`` model it alike.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Sequence

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.effect_api import has_hook
from skidsteer.model.effects import candidates
from skidsteer.model.errors import InputError
from skidsteer.model.params_file import read_params_effects
from skidsteer.model.robot import RobotModel
from skidsteer.model.measurement.uncertainty_file import read_uncertainty

from ..world.maps import map_with_values

TERRAIN_KEYS = ("mu", "K", "c_rr", "alpha")  # the chapter's terrain symbols; the others are the vehicle's


def power_effects(names: Sequence[str]) -> tuple[list[Any], list[str]]:
    """The effects of a parameter file that the route's energy includes, and those it leaves out.

    Included are the effects that change the power the motors draw (every ``loads``,
    ``torques`` and ``electrical`` hook: ``robot.wheel_states``); left out are the
    ``reporting_only`` ones (what the drive reports, not what it draws) and names that are
    not effects of the library.

    Parameters
    ----------
    names : sequence of str
        The file's effect names.

    Returns
    -------
    (list of effects, list of str)
    """
    lib = candidates(None)
    used, left = [], []
    for k in names:
        e = lib.get(k)
        if e is None or getattr(e, "reporting_only", False) or not any(has_hook(e, h) for h in ("torques", "loads", "electrical")):
            left.append(k)
        else:
            used.append(e)
    return used, left


def map_with_params_file(tmap: Any, vehicle: P.Vehicle, path: str, terrain_name: str | None = None) -> tuple[Any, P.Vehicle, str | None, list[str]]:
    """A fit's parameter file applied to a map for planning.

    The file's vehicle symbols replace the vehicle's values, its terrain symbols those of one
    map terrain: ``terrain_name``, else the terrain the file was fitted on.

    Parameters
    ----------
    tmap : TerrainMap
        The map.
    vehicle : Vehicle
        The map's (or the user's) vehicle; the file must have been fitted on it.
    path : str
        The parameter file (``skidsteer fit --out``).
    terrain_name : str, optional
        The map terrain the file's terrain values describe.

    Returns
    -------
    tuple
        ``(map, vehicle, terrain, notes)``: the map and vehicle with the values, the map
        terrain that received the terrain values (None when the file has none), and one
        note per thing applied or ignored.
    """
    params = PF.load_params_file(path)
    PF.require_params_vehicle(path, vehicle)
    vals = {k: p.value for k, p in params.items()}
    tkeys = sorted(k for k in vals if k in TERRAIN_KEYS)
    notes = [f"{path}: vehicle values {', '.join(sorted(k for k in vals if k not in TERRAIN_KEYS)) or 'none'} applied"]
    name = None
    if tkeys:
        name = terrain_name or PF.params_file_terrain(path)
        names = [t.name for t in tmap.terrains]
        if name is None:
            raise InputError(f"{path}: the file does not say which terrain it was fitted on; pass `terrain_name` (one of {', '.join(names)})", param="terrain_name")
        if name not in names:
            raise InputError(f"{path}: terrain {name!r} is not on map {tmap.name!r} (its terrains: {', '.join(names)}); pass `terrain_name`", param="terrain_name")
        notes.append(f"{path}: terrain values {', '.join(tkeys)} applied to {name!r}")
    tmap, vehicle = map_with_values(tmap, vehicle, vals, name)
    eff_names, _ = read_params_effects(path)  # checked: an unknown effect is refused, not ignored
    if eff_names:
        used, left = power_effects(eff_names)
        if used:
            notes.append(f"{path}: effects {', '.join(e.name for e in used)} are in the planner's model (search cost, speeds, limits "
                         "and energy_j)")
        if left:
            notes.append(f"{path}: effects {', '.join(left)} are left out of the energy (a report of the drive, not what the motors draw)")
    return tmap, vehicle, name, notes


def robot_for_map(path: str, tmap: Any, vehicle: P.Vehicle, terrain_name: str | None = None) -> Any:
    """The calibrated robot of a parameter file on a map (after :func:`map_with_params_file`).

    Parameters
    ----------
    path : str
        The parameter file.
    tmap : TerrainMap
        The map with the file's values applied (its terrains are the robot's).
    vehicle : Vehicle
        The vehicle with the file's values applied.
    terrain_name : str, optional
        The map terrain the file's terrain values describe (default: the file's).

    Returns
    -------
    RobotModel
        Its effects are those of the file that draw power (:func:`power_effects`) and the
        reporting-only ones (left out of every energy).
    """
    names, values = read_params_effects(path)
    used, _ = power_effects(names)
    lib = candidates(None)
    reporting = [lib[n] for n in names if n in lib and getattr(lib[n], "reporting_only", False)]
    cal = terrain_name or PF.params_file_terrain(path)
    unc = read_uncertainty(path)
    return RobotModel(vehicle, {t.name: t for t in tmap.terrains}, tuple(used) + tuple(reporting), dict(values), (cal,) if cal else (), unc,
                      source=str(path))


def robot_on_map(robot: Any, tmap: Any) -> tuple[Any, Any, list[str]]:
    """A calibrated robot on a map: the map with the robot's fitted terrain values, and the robot with the map's terrains.

    The map's zones of the terrain the robot was calibrated on take its fitted values (the
    parameter file's, by :func:`map_with_params_file`, as ``plan`` applies them); the other
    zones keep their own values and lie outside the calibration. A map without the
    calibrated terrain keeps all its values (a note says so).

    Parameters
    ----------
    robot : RobotModel
        The robot (``model.robot.robot_from_params_file``).
    tmap : TerrainMap or None
        The map (None: nothing to apply).

    Returns
    -------
    tmap : TerrainMap or None
    robot : RobotModel
        Its ``terrains`` those of the map (the calibrated one with the fitted values).
    notes : list of str
    """
    if tmap is None:
        return None, robot, []
    names = [t.name for t in tmap.terrains]
    cal = robot.calibrated[0] if robot.calibrated else None
    notes: list[str] = []
    if robot.source and (cal is None or cal in names):
        tmap, veh, _, notes = map_with_params_file(tmap, robot.vehicle, robot.source, cal)
        robot = replace(robot, vehicle=veh)
    else:
        tmap = replace(tmap, terrains=tuple(robot.terrains.get(t.name, t) if t.name in robot.calibrated else t for t in tmap.terrains))
        if cal is not None and cal not in names:
            notes.append(f"map {tmap.name!r} has no {cal!r} (the terrain the robot was calibrated on): its terrains keep their own values, "
                         "outside the calibration")
    return tmap, replace(robot, terrains={t.name: t for t in tmap.terrains}), notes


def robot_profile_settings(robot: Any) -> dict[str, Any]:
    """The ``ProfileProblem`` settings that put a calibrated robot's smooth effects in a profile.

    The optimiser differentiates its objective and limits: it takes the effects that draw
    power and are smooth (``EffectBase.smooth``), their values, and the calibrated terrain
    their hooks see, as ``skidsteer profile --params`` does; the turns in place take every
    effect (``profile_route(robot=...)``).

    Parameters
    ----------
    robot : RobotModel or None

    Returns
    -------
    dict
        ``effects``, ``effect_values``, ``effect_terrain``; empty without smooth effects.
    """
    smooth = tuple(e for e in robot.drawing_effects if getattr(e, "smooth", True)) if robot is not None else ()
    if not smooth:
        return {}
    cal = robot.calibrated[0] if robot.calibrated else None
    return {"effects": smooth, "effect_values": dict(robot.values), "effect_terrain": robot.terrains.get(cal) if cal else None}


__all__ = ["TERRAIN_KEYS", "power_effects", "map_with_params_file", "robot_for_map", "robot_on_map", "robot_profile_settings"]
