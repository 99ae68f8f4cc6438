"""The robot a parameter file (``--params``) describes: its effects with their values, the
vehicle and terrain it was fitted on, and the calibrated :class:`~skidsteer.model.robot.RobotModel`
(vehicle, terrains, effects, uncertainty) every stage evaluates.
"""

from __future__ import annotations

from typing import Any, Sequence

from . import params as P
from .effects import candidates
from .errors import InputError
from .friction import FrictionLaw
from .params import Terrain, Vehicle
from .params_file import apply_params_file, params_file_terrain, params_file_vehicle, read_params_effects
from .robot import RobotModel
from .measurement.uncertainty_file import read_uncertainty


def params_effects(path: str | None) -> tuple[tuple[Any, ...], dict[str, float], list[str]]:
    """The effects of a parameter file's ``[effects]``, with their values.

    Parameters
    ----------
    path : str or None
        The parameter file (None: none).

    Returns
    -------
    effects : tuple of effects
        The library effects the file names, in its order (reporting-only ones included:
        :func:`steady_wheels` leaves them out of what the motors draw).
    values : dict of str to float
        Their fitted values.
    notes : list of str
        What is in the model's energy, what is reporting-only, and names that are not
        library effects (left out, said so).
    """
    if not path:
        return (), {}, []
    names, values = read_params_effects(path)
    lib = candidates()
    effects = tuple(lib[n] for n in names if n in lib)
    notes = []
    drawing = [e.name for e in effects if not getattr(e, "reporting_only", False)]
    reporting = [e.name for e in effects if getattr(e, "reporting_only", False)]
    unknown = [n for n in names if n not in lib]
    if drawing:
        notes.append(f"{path}: effects {', '.join(drawing)} are in the model (torques, currents, power, limits)")
    if reporting:
        notes.append(f"{path}: effects {', '.join(reporting)} are a report of the drive, left out of what the motors draw")
    if unknown:
        notes.append(f"{path}: effects {', '.join(unknown)} are not library effects: left out of the model")
    return effects, dict(values), notes


def params_vehicle(vehicle: str | None, params: str | None, fallback: str | None) -> tuple[str | None, list[str]]:
    """The vehicle to use: the one a parameter file was fitted on, unless ``--vehicle`` names it.

    Parameters
    ----------
    vehicle : str or None
        ``--vehicle`` as given (None: not given).
    params : str or None
        ``--params``.
    fallback : str or None
        The command's default vehicle without a parameter file (a map's, a scenario's).

    Returns
    -------
    name : str or None
        Vehicle name or TOML file.
    notes : list of str
        Where the vehicle came from, when from the file.

    Raises
    ------
    InputError
        ``--vehicle`` names another vehicle than the file's ``[fit] vehicle``.
    """
    fitted = params_file_vehicle(params) if params else None
    if fitted is None:
        return vehicle or fallback, []
    if vehicle is not None:
        name = P.vehicle(vehicle).name
        if name != fitted:
            raise InputError(f"--vehicle {vehicle}: {params} was fitted on {fitted}, not on {name}; drop --vehicle (the file names "
                             f"its vehicle) or fit {name}'s own logs", param="vehicle")
        return vehicle, []
    if fitted not in P.available("vehicles"):
        raise InputError(f"{params}: fitted on vehicle {fitted!r}, which is not an embedded vehicle; pass --vehicle FILE.toml of it", param="vehicle")
    return fitted, [f"vehicle {fitted!r} from {params} (the vehicle it was fitted on)"]


def params_terrain(terrain: str | None, params: str | None, fallback: str | None) -> tuple[str | None, bool, list[str]]:
    """The terrain to use, and whether a parameter file's terrain values apply to it.

    Parameters
    ----------
    terrain : str or None
        ``--terrain`` as given (None: not given).
    params : str or None
        ``--params``.
    fallback : str or None
        The command's default terrain without a parameter file.

    Returns
    -------
    name : str or None
        Terrain name or TOML file: the file's ``[fit] terrain`` unless ``--terrain`` is given.
    calibrated : bool
        The file's terrain values describe it (the same terrain, or the file names none).
    notes : list of str
        Where the terrain came from; a terrain the file was not fitted on is outside its
        calibration (its values stay the terrain's own).
    """
    fitted = params_file_terrain(params) if params else None
    if fitted is None:
        return terrain or fallback, True, []
    if terrain is None:
        if fitted not in P.available("terrains"):
            raise InputError(f"{params}: fitted on terrain {fitted!r}, which is not an embedded terrain; pass --terrain FILE.toml of it", param="terrain")
        return fitted, True, [f"terrain {fitted!r} from {params} (the terrain it was fitted on)"]
    # an embedded terrain is its name (its values may be several vehicles'); a file names itself
    name = terrain if terrain in P.available("terrains") else P.terrain(terrain).name
    if name == fitted:
        return terrain, True, []
    return terrain, False, [f"terrain {name!r} is not the one {params} was fitted on ({fitted!r}): its fitted terrain values are not applied, "
                            "and the terrain is outside the calibration's coverage"]


def smooth_effects(path: str | None) -> tuple[tuple[Any, ...], dict[str, float], list[str]]:
    """The effects of a parameter file that an optimiser can use, their values, and notes.

    The velocity profile differentiates its objective and limits: it takes the effects that
    draw power and are smooth (``EffectBase.smooth``); the notes name what is in the model
    and what is left out of the optimiser (a hard switch, a report of the drive).

    Parameters
    ----------
    path : str or None
        The parameter file.

    Returns
    -------
    effects : tuple of effects
    values : dict of str to float
    notes : list of str
    """
    effects, values, notes = params_effects(path)
    rough = [e.name for e in effects if not getattr(e, "reporting_only", False) and not getattr(e, "smooth", True)]
    if rough:
        notes.append(f"effects {', '.join(rough)} switch at i omega = 0, which the profile's optimiser cannot differentiate: left out of "
                     "its objective and limits (plan, check and steady include them); energy_with_effects_j is the profile re-evaluated "
                     "with every effect")
    return tuple(e for e in effects if not getattr(e, "reporting_only", False) and getattr(e, "smooth", True)), values, notes


def robot_from_params_file(path: str, vehicle: Vehicle, terrains: Sequence[Terrain] = (), terrain_name: str | None = None,
                           law: FrictionLaw = "exponential") -> RobotModel:
    """The robot a parameter file describes.

    Parameters
    ----------
    path : str
        The parameter file (``skidsteer fit --out``).
    vehicle : Vehicle
        The vehicle the file was fitted on (its values are applied).
    terrains : sequence of Terrain
        The terrains to hold (a map's, at least one); the file's terrain values go to
        ``terrain_name`` (default: the terrain the file was fitted on).
    terrain_name : str, optional
    law : FrictionLaw

    Returns
    -------
    RobotModel
    """
    names, values = read_params_effects(path)
    lib = candidates()
    unknown = [n for n in names if n not in lib]
    if unknown:
        raise InputError(f"{path}: [effects] names unknown effect(s) {', '.join(unknown)}; known: {', '.join(lib)}", param="effects")
    effects = tuple(lib[n] for n in names)
    if not terrains:
        raise InputError(f"{path}: give the terrains the robot drives on", param="terrains")
    fitted = terrain_name or params_file_terrain(path)
    out: dict[str, Terrain] = {}
    veh = vehicle
    for t in terrains:
        v2, t2 = apply_params_file(vehicle, t, path)
        veh = v2
        out[t.name] = t2 if t.name == fitted else t
    unc = None
    try:

        unc = read_uncertainty(path)
    except InputError:  # a malformed table is reported where the uncertainty is used (assessment)
        unc = None
    return RobotModel(veh, out, effects, dict(values), (fitted,) if fitted else (), unc, law, str(path))


def resolve_models(vehicle: str | None, terrain: str | None, params: str | None, vehicle_default: str | None = "pioneer3at",
                   terrain_default: str | None = "vinyl") -> tuple[Any, Any, tuple[str, str], list[str]]:
    """The vehicle and terrain a command evaluates, with a parameter file's values applied.

    Those given, else those ``params`` was fitted on (:func:`params_vehicle`,
    :func:`params_terrain`), else the defaults; the file's terrain values apply only to the
    terrain it was fitted on.

    Parameters
    ----------
    vehicle, terrain : str or None
        ``--vehicle``, ``--terrain`` as given (None: not given).
    params : str or None
        ``--params``.
    vehicle_default, terrain_default : str or None
        The command's defaults without a parameter file.

    Returns
    -------
    vehicle : Vehicle
    terrain : Terrain
    names : (str, str)
        The vehicle's and the terrain's name or file, as resolved.
    notes : list of str
        Where each came from, when from the file.
    """
    vname, vnotes = params_vehicle(vehicle, params, vehicle_default)
    tname, calibrated, tnotes = params_terrain(terrain, params, terrain_default)
    v = P.vehicle(vname)
    t = P.terrain(tname, vehicle=v)
    v2, t2 = apply_params_file(v, t, params)
    return v2, (t2 if calibrated else t), (vname, tname), vnotes + tnotes


__all__ = ["params_effects", "params_vehicle", "params_terrain", "smooth_effects", "robot_from_params_file", "resolve_models"]
