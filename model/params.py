"""Vehicle and terrain parameters: small frozen dataclasses of SI floats, plus first-class
``Parameter`` objects (value, unit, bounds, free or fixed, source, standard error) for files,
fitting and reports.

Field names are the chapter's symbols, the same in TOML files, ``--json`` output,
``--free`` lists and code: ``m``, ``I``, ``B``, ``b``, ``r``, ``L``, ``C``, ``R_e``, ``K_T``,
``gear``, ``eta``, ``P_max`` (vehicle) and ``mu``, ``K``, ``c_rr``, ``alpha`` (terrain).

Vehicle and terrain files are read here (:func:`read_toml`, the one TOML reader of the
project's files); the parameter file a fit writes is read and written by
``skidsteer.model.params_file``; a parameter as a first-class object (value, unit, bounds,
free or fixed) is ``skidsteer.model.parameter.Parameter``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from .errors import InputError
from .parameter import Parameter
from .validate import nearest

G = 9.80665  # standard gravity [m/s^2]


# (unit, lower bound, upper bound, description): physical admissibility of each symbol.
_VEHICLE_SPEC: dict[str, tuple[str, float, float, str]] = {
    "m": ("kg", 0.0, math.inf, "vehicle mass"),
    "I": ("kg m^2", 0.0, math.inf, "yaw moment of inertia about the centre"),
    "B": ("m", 0.0, math.inf, "vehicle width (distance between left and right wheel centres)"),
    "b": ("m", 0.0, math.inf, "wheel (tread) width"),
    "r": ("m", 0.0, math.inf, "wheel radius"),
    "L": ("m", 0.0, math.inf, "distance between the outer ends of the front and rear patches"),
    "C": ("m", 0.0, math.inf, "distance between the inner ends of the front and rear patches"),
    "R_e": ("ohm", 0.0, math.inf, "motor armature (electrical) resistance"),
    "K_T": ("N m/A", 0.0, math.inf, "motor torque constant"),
    "gear": ("1", 0.0, math.inf, "gear ratio motor:wheel"),
    "eta": ("1", 0.0, 1.0, "motor and drive efficiency"),
    "P_max": ("W", 0.0, math.inf, "power limit of each side's drive"),
    "U_max": ("V", 0.0, math.inf, "voltage limit of each side's drive"),
    "i_max": ("A", 0.0, math.inf, "current limit of each side's drive"),
    "v_max": ("m/s", 0.0, math.inf, "top linear speed of a wheel"),
}
_TERRAIN_SPEC: dict[str, tuple[str, float, float, str]] = {
    "mu": ("1", 0.0, math.inf, "coefficient of friction"),
    "K": ("m", 0.0, math.inf, "shear deformation modulus"),
    "c_rr": ("1", 0.0, math.inf, "rolling-resistance coefficient: f_r = c_rr x side weight"),
    "alpha": ("1", 1.0, math.inf, "kinematic expansion factor (eq 2)"),
}
# Fields a file may leave out, with their defaults.
_VEHICLE_DEFAULTS = {"U_max": math.inf, "i_max": math.inf, "v_max": math.inf}


@dataclass(frozen=True)
class Vehicle:
    """A skid-steered vehicle, SI units; fields are validated against their physical ranges.

    Attributes
    ----------
    name : str
        The vehicle's name (an embedded file's stem, or the file's ``name``).
    m : float
        Mass [kg].
    I : float
        Yaw moment of inertia about the centre [kg m^2].
    B : float
        Width: distance between the left and right wheel centres [m].
    b : float
        Wheel (tread) width [m].
    r : float
        Wheel radius [m].
    L, C : float
        Distances between the outer and between the inner ends of the front and rear
        contact patches [m] (``L > C``).
    R_e : float
        Motor armature resistance [ohm].
    K_T : float
        Motor torque constant [N m/A].
    gear : float
        Gear ratio motor:wheel [1].
    eta : float
        Motor and drive efficiency [1], in (0, 1].
    P_max : float
        Power limit of each side's drive [W].
    U_max, i_max, v_max : float
        Voltage [V], current [A] and wheel-speed [m/s] limits of each side (``inf``: none).
    recover_regen : bool
        Whether power a motor generates flows back to the battery (False on the chapter's
        robot, eq 47).
    P_total_max : float or None
        The whole vehicle's drive limit [W] (102 W on the chapter's robot); None: twice
        ``P_max``.
    sources : mapping of str to str
        Where each value comes from (publication, measurement, fit).
    """
    name: str
    m: float
    I: float
    B: float
    b: float
    r: float
    L: float
    C: float
    R_e: float
    K_T: float
    gear: float
    eta: float
    P_max: float
    U_max: float = math.inf
    i_max: float = math.inf
    v_max: float = math.inf
    recover_regen: bool = False
    P_total_max: float | None = None
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        _validate(self, _VEHICLE_SPEC, f"vehicle {self.name!r}")
        if self.P_total_max is not None:
            ptm = self.P_total_max
            if isinstance(ptm, bool) or not isinstance(ptm, (int, float)) or not ptm > 0:
                raise InputError(f"vehicle {self.name!r}: P_total_max = {ptm!r} [W] must be a positive number (inf for no vehicle limit)")
        if not self.L > self.C:
            raise InputError(
                f"vehicle {self.name!r}: L ({self.L}) must exceed C ({self.C}): the patches "
                "lie between C/2 and L/2 from the axle midpoint"
            )

    @property
    def omega_max(self) -> float:
        """Top wheel angular speed [rad/s] from ``v_max``."""
        return self.v_max / self.r

    @property
    def total_power_limit(self) -> float:
        """The whole vehicle's drive limit [W]: ``P_total_max``, or twice ``P_max``."""
        return 2.0 * self.P_max if self.P_total_max is None else self.P_total_max

    @property
    def motor_constant(self) -> float:
        """K_T * gear * eta [N m/A at the wheel]: wheel torque per ampere (eq 36)."""
        return self.K_T * self.gear * self.eta


@dataclass(frozen=True)
class Terrain:
    """Terrain-dependent parameters of one vehicle on one surface.

    Attributes
    ----------
    name : str
        The terrain's name.
    mu : float
        Coefficient of friction [1].
    K : float
        Shear deformation modulus [m].
    c_rr : float
        Rolling-resistance coefficient [1]: ``f_r = c_rr`` times the side's weight.
    alpha : float
        Kinematic expansion factor [1], at least 1 (eq 2).
    sources : mapping of str to str
        Where each value comes from.
    """
    name: str
    mu: float
    K: float
    c_rr: float
    alpha: float
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        _validate(self, _TERRAIN_SPEC, f"terrain {self.name!r}")


def _validate(obj: Any, spec: Mapping[str, tuple[str, float, float, str]], what: str) -> None:
    for key, (unit, lo, hi, _desc) in spec.items():
        v = getattr(obj, key)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(f"{what}: {key} must be a number [{unit}], got {v!r}")
        if math.isnan(v):
            raise InputError(f"{what}: {key} is NaN")
        if key in _VEHICLE_DEFAULTS and v == math.inf:
            continue
        if not math.isfinite(v):
            raise InputError(f"{what}: {key} must be finite, got {v}")
        strict_lo = lo == 0.0 and key not in ("c_rr",)
        if (strict_lo and v <= lo) or v < lo or v > hi:
            rng = f"({lo}, {hi}]" if strict_lo else f"[{lo}, {hi}]"
            raise InputError(f"{what}: {key} = {v} [{unit}] is outside its physical range {rng}")


# ---------------------------------------------------------------------------------------
# Parameter sets (for files, fitting and reports)


def _as_parameters(obj: Any, spec: Mapping[str, tuple[str, float, float, str]]) -> dict[str, Parameter]:
    # one record's fields as fixed Parameters, with the spec's unit, bounds and description
    return {k: Parameter(k, float(getattr(obj, k)), u, lo, hi, False, obj.sources.get(k, ""), None, d) for k, (u, lo, hi, d) in spec.items()}


def vehicle_parameters(v: Vehicle) -> dict[str, Parameter]:
    """A vehicle's fields as ``Parameter`` objects (unit, physical bounds, source, description).

    Parameters
    ----------
    v : Vehicle
        The vehicle.

    Returns
    -------
    dict of str to Parameter
        By symbol, all fixed (``vary=False``).
    """
    return _as_parameters(v, _VEHICLE_SPEC)


def terrain_parameters(t: Terrain) -> dict[str, Parameter]:
    """A terrain's fields as ``Parameter`` objects (unit, physical bounds, source, description).

    Parameters
    ----------
    t : Terrain
        The terrain.

    Returns
    -------
    dict of str to Parameter
        By symbol, all fixed (``vary=False``).
    """
    return _as_parameters(t, _TERRAIN_SPEC)


def parameters_dict(vehicle: Vehicle, terrain: Terrain) -> dict[str, float]:
    """Every value used, SI, under the chapter's symbols (the ``parameters`` JSON object).

    Parameters
    ----------
    vehicle : Vehicle
    terrain : Terrain
        The models.

    Returns
    -------
    dict
        ``vehicle`` and ``terrain`` names, every symbol's value, ``recover_regen`` and
        ``P_total_max`` [W].
    """
    d: dict[str, Any] = {"vehicle": vehicle.name, "terrain": terrain.name}
    for k in _VEHICLE_SPEC:
        d[k] = getattr(vehicle, k)
    for k in _TERRAIN_SPEC:
        d[k] = getattr(terrain, k)
    d["recover_regen"] = vehicle.recover_regen
    d["P_total_max"] = vehicle.total_power_limit
    return d


def with_values(vehicle: Vehicle, terrain: Terrain, values: Mapping[str, float]) -> tuple[Vehicle, Terrain]:
    """Copies of a vehicle and a terrain with the named symbols replaced.

    Parameters
    ----------
    vehicle : Vehicle
    terrain : Terrain
        The models.
    values : mapping of str to float
        New values by symbol, SI (an unknown name is an ``InputError``; the new models are
        validated as a file's would be).

    Returns
    -------
    tuple of (Vehicle, Terrain)
    """
    vk = {k: float(v) for k, v in values.items() if k in _VEHICLE_SPEC}
    tk = {k: float(v) for k, v in values.items() if k in _TERRAIN_SPEC}
    unknown = set(values) - set(vk) - set(tk)
    if unknown:
        raise InputError(
            f"unknown parameter(s) {', '.join(sorted(unknown))}; known: "
            f"{', '.join(list(_VEHICLE_SPEC) + list(_TERRAIN_SPEC))}"
        )
    return (replace(vehicle, **vk) if vk else vehicle, replace(terrain, **tk) if tk else terrain)


PARAMETER_NAMES = tuple(_VEHICLE_SPEC) + tuple(_TERRAIN_SPEC)
PARAMETER_SPEC = {**_VEHICLE_SPEC, **_TERRAIN_SPEC}
#: the symbols a calibration frees by default: the terrain's friction and rolling resistance,
#: which the chapter does not publish (the one default of ``fit``, ``calibrate``, sweeps)
DEFAULT_FREE: tuple[str, ...] = ("mu", "K", "c_rr")


# ---------------------------------------------------------------------------------------
# TOML files


def read_toml(path: str | Path) -> dict[str, Any]:
    """The one TOML reader of scenario, program and parameter files.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    InputError
        Missing file, a folder, unreadable, not UTF-8, or not valid TOML (naming the file).
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, not a TOML file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: not valid TOML: {e}") from None
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from None


def entry_value(path: Path, key: str, entry: Any, unit: str) -> tuple[float, str]:
    """A TOML entry's ``(value, source)``: a number, or a table ``{ value, unit, source }`` in ``unit``."""
    if isinstance(entry, Mapping):
        if "value" not in entry:
            raise InputError(f"{path}: field {key!r} has no 'value'")
        val, src = entry["value"], str(entry.get("source", ""))
        file_unit = entry.get("unit")
        if file_unit is not None and unit and str(file_unit).replace(" ", "") != unit.replace(" ", ""):
            raise InputError(f"{path}: field {key!r} is in {file_unit!r}; expected {unit!r}")
    else:
        val, src = entry, ""
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        raise InputError(f"{path}: field {key!r} must be a number [{unit}], got {val!r}")
    return float(val), src


def _load_section(path: Path, data: Mapping[str, Any], spec, defaults, what: str):
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    known = set(spec) | {"name", "description", "recover_regen", "P_total_max", "limits", "source", "sources", "notes", "calibration"}
    unknown = [k for k in data if k not in known]
    if unknown:  # before the missing ones: a misspelt field is both
        near = nearest(unknown[0], known)
        raise InputError(f"{path}: unknown field(s) {', '.join(unknown)} in {what}" + (f"; did you mean {near!r}?" if near else ""))
    for key, (unit, *_rest) in spec.items():
        if key not in data:
            if key in defaults:
                values[key] = defaults[key]
                continue
            raise InputError(f"{path}: missing field {key!r} ({_rest[-1]}, {unit})")
        values[key], sources[key] = entry_value(path, key, data[key], unit)
    return values, sources


def load_vehicle(path: str | Path) -> Vehicle:
    """Read a vehicle TOML file (one entry per symbol: a number or ``{ value, unit, source }``).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Vehicle

    Raises
    ------
    InputError
        A missing or unknown field, a unit other than the symbol's SI unit, a value outside
        its physical range.
    """
    path = Path(path)
    data = read_toml(path)
    values, sources = _load_section(path, data, _VEHICLE_SPEC, _VEHICLE_DEFAULTS, "vehicle")
    extra: dict[str, Any] = {}
    if "recover_regen" in data:
        if not isinstance(data["recover_regen"], bool):
            raise InputError(f"{path}: field 'recover_regen' must be true or false")
        extra["recover_regen"] = data["recover_regen"]
    if "P_total_max" in data:
        extra["P_total_max"], sources["P_total_max"] = entry_value(path, "P_total_max", data["P_total_max"], "W")
    name = str(data.get("name", path.stem))
    try:
        return Vehicle(name=name, sources=sources, **values, **extra)
    except InputError as e:
        raise InputError(f"{path}: {e}") from None


def load_terrain(path: str | Path, vehicle: "str | Vehicle | None" = None) -> Terrain:
    """Read a terrain TOML file (``mu``, ``K``, ``c_rr``, ``alpha``) for one vehicle.

    The chapter's terrain parameters belong to a tyre on a ground, not to the ground alone, so
    a terrain file holds one table of values per vehicle (``[vehicles.pioneer3at]``,
    ``[vehicles.husky-a200]``). A file with the values at its top level is one vehicle's: an
    optional ``vehicle = "NAME"`` says whose, and a different vehicle is refused.

    Parameters
    ----------
    path : str or Path
        The file.
    vehicle : str or Vehicle, optional
        The vehicle (its name) the values are for. Without it a file with values for one
        vehicle gives those; one with several is refused (which vehicle is meant?).

    Returns
    -------
    Terrain

    Raises
    ------
    InputError
        As :func:`load_vehicle`; the file has no values for ``vehicle``.
    """
    path = Path(path)
    data = read_toml(path)
    section = _terrain_section(path, data, vehicle.name if isinstance(vehicle, Vehicle) else vehicle)
    values, sources = _load_section(path, section, _TERRAIN_SPEC, {}, "terrain")
    name = str(data.get("name", path.stem))
    try:
        return Terrain(name=name, sources=sources, **values)
    except InputError as e:
        raise InputError(f"{path}: {e}") from None


def _terrain_section(path: Path, data: Mapping[str, Any], vname: str | None) -> dict[str, Any]:
    """The values of ``vname`` in a terrain file (see :func:`load_terrain`)."""
    name = str(data.get("name", path.stem))
    tables = data.get("vehicles")
    if tables is None:
        owner = data.get("vehicle")
        if owner is not None and not isinstance(owner, str):
            raise InputError(f"{path}: vehicle must be the name of the vehicle the values are for, got {owner!r}")
        if owner is not None and vname is not None and owner != vname:
            raise InputError(f"{path}: terrain {name!r} holds values for vehicle {owner!r}, not {vname!r}: terrain parameters "
                             f"belong to a tyre on a ground; give a terrain file for {vname!r}")
        return {k: v for k, v in data.items() if k != "vehicle"}
    if not isinstance(tables, Mapping) or not tables or not all(isinstance(t, Mapping) for t in tables.values()):
        raise InputError(f"{path}: vehicles must hold one table of terrain values per vehicle ([vehicles.NAME])")
    top = {k: v for k, v in data.items() if k != "vehicles"}
    misplaced = sorted(set(top) & set(_TERRAIN_SPEC))
    if misplaced:
        raise InputError(f"{path}: {', '.join(misplaced)} at the top level beside [vehicles.*] tables: put each vehicle's values in its table")
    if vname is None:
        if len(tables) > 1:
            raise InputError(f"{path}: terrain {name!r} has values for several vehicles ({', '.join(sorted(tables))}): say which vehicle")
        vname = next(iter(tables))
    if vname not in tables:
        raise InputError(f"{path}: terrain {name!r} has no values for vehicle {vname!r} (values for: {', '.join(sorted(tables))}): "
                         f"terrain parameters belong to a tyre on a ground; give a terrain file for {vname!r}")
    return {**top, **tables[vname]}


def terrain_vehicles(name_or_path: str | Path) -> list[str]:
    """The vehicles a terrain file holds values for (empty: a top-level file for any vehicle).

    Parameters
    ----------
    name_or_path : str or Path
        An embedded terrain name or a terrain TOML file.

    Returns
    -------
    list of str
        Sorted vehicle names.
    """
    path = resolve("terrains", name_or_path)
    data = read_toml(path)
    tables = data.get("vehicles")
    if isinstance(tables, Mapping):
        return sorted(tables)
    owner = data.get("vehicle")
    return [owner] if isinstance(owner, str) else []


def _scenario_dir(kind: str) -> Path:
    return Path(str(resources.files("skidsteer.scenarios").joinpath(kind)))


def available(kind: str) -> list[str]:
    """Names of the embedded scenario files of one kind.

    Parameters
    ----------
    kind : str
        ``"vehicles"``, ``"terrains"``, ``"maps"``, ``"programs"``, ...

    Returns
    -------
    list of str
        Sorted names (file stems).
    """
    d = _scenario_dir(kind)
    return sorted(p.stem for p in d.glob("*.toml")) if d.is_dir() else []


def resolve(kind: str, name_or_path: str | Path) -> Path:
    """An embedded scenario file by name, or a path to a user's file.

    Parameters
    ----------
    kind : str
        ``"vehicles"``, ``"terrains"``, ``"maps"``, ...
    name_or_path : str or Path
        An embedded name (``"pioneer3at"``) or a path (anything ending in ``.toml`` or that
        exists).

    Returns
    -------
    Path

    Raises
    ------
    InputError
        No such file, or an unknown name (the known ones listed).
    """
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise InputError(f"{p}: no such file")
        return p
    cand = _scenario_dir(kind) / f"{name_or_path}.toml"
    if not cand.exists():
        singular = kind.rstrip("s")
        raise InputError(
            f"unknown {singular} {str(name_or_path)!r}; known: {', '.join(available(kind)) or 'none'}"
        )
    return cand


def vehicle(name_or_path: str | Path = "pioneer3at") -> Vehicle:
    """Load an embedded vehicle by name or a vehicle TOML file.

    Parameters
    ----------
    name_or_path : str or Path
        ``"pioneer3at"`` (the chapter's robot), ``"husky-a200"``, or a path.

    Returns
    -------
    Vehicle
    """
    return load_vehicle(resolve("vehicles", name_or_path))


def terrain(name_or_path: str | Path = "vinyl", vehicle: "str | Vehicle | None" = None) -> Terrain:
    """Load an embedded terrain by name or a terrain TOML file, for one vehicle.

    Parameters
    ----------
    name_or_path : str or Path
        ``"vinyl"`` (the chapter's floor), ``"asphalt"``, ... (``available("terrains")``),
        or a path.
    vehicle : str or Vehicle, optional
        The vehicle the values are for (see :func:`load_terrain`); a terrain without values
        for it is refused, never another vehicle's values used.

    Returns
    -------
    Terrain
    """
    return load_terrain(resolve("terrains", name_or_path), vehicle)


__all__ = [
    "G", "Vehicle", "Terrain", "vehicle", "terrain", "load_vehicle", "load_terrain", "terrain_vehicles",
    "available", "resolve", "parameters_dict", "with_values", "vehicle_parameters", "terrain_parameters",
    "PARAMETER_NAMES", "PARAMETER_SPEC", "DEFAULT_FREE", "read_toml"
]
