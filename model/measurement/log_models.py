"""Measurement logs with the model they are compared against: the vehicle and terrain a log
names (unless given), checked against the log's terrain column and the derivative filter,
and ``compare_logs``, the comparison of several logs in one call (`skidsteer compare`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .. import params as P
from .. import params_file as PF
from ..errors import InputError
from .bags import any_log_meta, read_any_log
from .compare import compare_log
from .coverage import read_region
from .logs import MeasurementLog, require_terrain_column, terrain_labels
from .predict import V_STILL
from .signals import DerivativeFilter, require_window_fits
from .uncertainty_file import read_uncertainty

DEFAULT_VEHICLE, DEFAULT_TERRAIN = "pioneer3at", "vinyl"


def _resolve(kind: str, given: str | None, meta_name: str | None, default: str, where: str) -> str:
    if given:
        return given
    if meta_name:
        one = kind.rstrip("s")
        try:
            P.resolve(kind, meta_name)
        except InputError:
            raise InputError(f"{where}: the log names {one} {meta_name!r}, which is not known ({', '.join(P.available(kind))}); "
                             f"pass `{one}` NAME_OR_FILE", param=one) from None
        return meta_name
    return default


def _params_named(kind: str, given: str | None, meta_name: str | None, params: str | None, where: str, notes: list[str] | None) -> str | None:
    """The vehicle or terrain a parameter file was fitted on, for a log that names none (or
    one the library does not know), with a note; None when the file does not apply."""
    if given or not params:
        return None
    one = kind.rstrip("s")
    fitted = (PF.params_file_vehicle if one == "vehicle" else PF.params_file_terrain)(params)
    if not fitted or fitted not in P.available(kind):
        return None
    if meta_name:
        try:
            P.resolve(kind, meta_name)
            return None  # the log's own, known: it is used (a mismatch is refused downstream)
        except InputError:
            why = f"names {one} {meta_name!r}, which is not a library {one}"
    else:
        why = f"names no {one}"
    if notes is not None:
        notes.append(f"{where}: the log {why}: using {fitted!r}, the {one} {params} was fitted on")
    return fitted


def log_models(meta: Mapping[str, str], *, vehicle: str | None = None, terrain: str | None = None, params: str | None = None,
               where: str = "", notes: list[str] | None = None) -> tuple[P.Vehicle, P.Terrain]:
    """The vehicle and terrain of a log: those given, else the log's metadata, else the defaults.

    Parameters
    ----------
    meta : dict of str to str
        The log's metadata (``bags.any_log_meta``).
    vehicle, terrain : str, optional
        Names or TOML files that override the metadata.
    params : str, optional
        A fit's parameter file applied to both.
    where : str
        The log, named in errors.
    notes : list of str, optional
        Told (appended) when the parameter file supplies what the log does not name: a log
        without a vehicle or terrain (or with one the library does not know), read with a
        file fitted on one, uses the file's.

    Returns
    -------
    tuple of Vehicle, Terrain
    """
    vname = _params_named("vehicles", vehicle, meta.get("vehicle"), params, where, notes) or \
        _resolve("vehicles", vehicle, meta.get("vehicle"), DEFAULT_VEHICLE, where)
    from_params = _params_named("terrains", terrain, meta.get("terrain"), params, where, notes)
    tname = from_params or _resolve("terrains", terrain, meta.get("terrain"), DEFAULT_TERRAIN, where)
    veh = P.vehicle(vname)
    owners = P.terrain_vehicles(tname)
    if not from_params and not terrain and not meta.get("terrain") and owners and veh.name not in owners:
        # the default floor is the Pioneer's vinyl: never another robot's values in silence
        raise InputError(f"{where + ': ' if where else ''}the log names no terrain ('# terrain:') and the default {tname!r} has no values for vehicle "
                         f"{veh.name!r}: pass `terrain` NAME_OR_FILE", param="terrain")
    return PF.apply_params_file(veh, P.terrain(tname, vehicle=veh), params)


def read_log_models(path: str | Path, *, mapping: str | None = None, vehicle: str | None = None, terrain: str | None = None,
                    params: str | None = None, filt: DerivativeFilter = DerivativeFilter(),
                    notes: list[str] | None = None) -> tuple[MeasurementLog, P.Vehicle, P.Terrain]:
    """A log and its model, checked: its terrain column agrees, the filter window fits.

    The metadata is read first (cheap), so the reader can check the wheel speeds against
    the vehicle's top speed; a ``terrain`` column with one label names the terrain when
    nothing else does.

    Parameters
    ----------
    path : str or Path
        A CSV log or a ROS bag.
    mapping : str, optional
        The topic mapping of a bag.
    vehicle, terrain, params : str, optional
        As for ``log_models``.
    filt : DerivativeFilter
        The derivative filter the log will be differentiated with.
    notes : list of str, optional
        As for ``log_models``.

    Returns
    -------
    tuple of MeasurementLog, Vehicle, Terrain
    """
    pre = any_log_meta(path, mapping)
    told: list[str] = []
    v, t = log_models(pre, vehicle=vehicle, terrain=terrain, params=params, where=str(path), notes=told)
    log = read_any_log(path, mapping, vehicle=v)
    runs = terrain_labels(log)
    if runs and not terrain and not pre.get("terrain") and len({lab for lab, _, _ in runs}) == 1:
        told = []  # the column names the terrain
        v, t = log_models(pre | {"terrain": runs[0][0]}, vehicle=vehicle, params=params, where=str(path), notes=told)
    if notes is not None:
        notes += told
    require_terrain_column(log, t.name)
    require_window_fits(filt, log.t, log.segments, str(path))
    return log, v, t


@dataclass(frozen=True)
class LogsComparison:
    """The model against several logs.

    Attributes
    ----------
    results : list of LogComparison
        One per log, in the order given.
    effects : list
        The effects included.
    values : dict of str to float
        Their values.
    """

    results: list[Any]
    effects: list[Any] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def to_dict(self, plots: Mapping[str, Sequence[str]] | None = None) -> dict[str, Any]:
        """The report of `skidsteer compare`; ``plots`` lists the plot files per log file."""
        plots = plots or {}
        return {
            "command": "compare",
            "logs": [c.to_dict() | {"plots": list(plots.get(c.log.path, []))} for c in self.results],
            "effects": [{"name": e.name, "explain": getattr(e, "explain", "")} for e in self.effects],
            "values": dict(self.values),
            "parameters": P.parameters_dict(self.results[0].vehicle, self.results[0].terrain) if self.results else {},
            "notes": list(self.notes),
        }


def compare_logs(paths: Sequence[str | Path], *, mapping: str | None = None, vehicle: str | None = None, terrain: str | None = None,
                 params: str | None = None, effects: Sequence[Any] = (), values: Mapping[str, float] | None = None,
                 filt: DerivativeFilter = DerivativeFilter(), v_still: float | None = None, charge_window_s: float = 10.0,
                 rollout: bool = True, progress: Callable[[int, str], None] | None = None) -> LogsComparison:
    """Compare the model with each log (``compare.compare_log``).

    The parameter file's coverage and uncertainty are used when it records them.

    Parameters
    ----------
    paths : sequence of str or Path
        The logs (CSV or bags).
    mapping, vehicle, terrain, params : str, optional
        As for ``read_log_models``.
    effects : sequence of effects
        Included in the model.
    values : dict of str to float, optional
        The effects' (and chapter symbols') values.
    filt : DerivativeFilter
        The derivative filter.
    v_still : float, optional
        Standstill threshold [m/s] (default ``predict.V_STILL``).
    charge_window_s : float
        Window of the windowed charge error [s]; at least two samples of every log.
    rollout : bool
        Also run the closed loop from the logged commands where they are logged.
    progress : callable(int, str), optional
        Told the number of logs done and the last one's name.

    Returns
    -------
    LogsComparison
        One ``LogComparison`` per log, in the order given, with the effects and their values.

    Raises
    ------
    InputError
        When ``charge_window_s`` is not positive, or a log cannot be read or modelled.
    """
    if not charge_window_s > 0:
        raise InputError(f"charge_window_s {charge_window_s}: must be positive", param="charge_window_s")
    region, unc = read_region(params), read_uncertainty(params)
    results = []
    notes: list[str] = []
    for k, path in enumerate(paths):
        log, v, t = read_log_models(path, mapping=mapping, vehicle=vehicle, terrain=terrain, params=params, filt=filt, notes=notes)
        if charge_window_s < 2.0 * log.dt_median:
            raise InputError(f"charge_window_s {charge_window_s:g} s: shorter than two samples of {path} ({log.dt_median:.3g} s each); "
                             "a charge error needs a longer window", param="charge_window_s")
        results.append(compare_log(log, v, t, list(effects), dict(values or {}), filt=filt, v_still=V_STILL if v_still is None else v_still,
                                   window_s=charge_window_s, rollout=rollout, region=region, uncertainty=unc))
        if progress is not None:
            progress(k + 1, Path(path).name)
    return LogsComparison(results, list(effects), dict(values or {}), notes)


__all__ = ["log_models", "read_log_models", "LogsComparison", "compare_logs"]
