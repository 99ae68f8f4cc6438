"""The parameter file: reading and writing the TOML file that carries a calibration.

``skidsteer fit --out FILE`` writes it (:func:`write_params_file`); ``--params FILE`` of the
other commands reads it (:func:`load_params_file`, :func:`apply_params_file` for the
chapter's symbols, :func:`read_params_effects` for effects, :func:`params_file_table` for
the ``[uncertainty]`` and ``[coverage]`` tables). A hand-written file needs only
``[parameters]``. The layout::

    # comments: what was fitted on which logs, and the held-out score
    [fit]
    vehicle = "husky-a200"
    terrain = "ice"

    [parameters]
    mu = { value = 0.52, unit = "1", source = "fit: ...", stderr = 0.003 }

    [effects]
    names = ["no-load-current"]

    [effects.values]
    i_0 = { value = 1.3, unit = "A", source = "fit: ...", stderr = 0.01 }

    [uncertainty]   # skidsteer.model.measurement.uncertainty
    [coverage]      # skidsteer.model.measurement.coverage

Every string and number is written by ``tomli_w`` (escaping of quotes, backslashes, control
characters; ``nan``/``inf``); a parameter stays one inline table on one line, so the file
reads as a table of values. Comment lines are made safe by escaping control characters (a
file name with a newline cannot start a TOML line of its own).
"""

from __future__ import annotations

import datetime as _dt
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import tomli_w

from .effect_api import effect_params
from .effects import candidates, is_effect
from .errors import InputError
from .fileio import write_text_atomic
from .parameter import Parameter
from .params import PARAMETER_SPEC, Terrain, Vehicle, entry_value, read_toml, with_values
from .validate import known_keys, nearest, number
from .measurement.uncertainty_file import read_uncertainty

#: the tables a parameter file may have (a misspelt one would be ignored)
TABLES = ("fit", "parameters", "effects", "uncertainty", "coverage", "correlations")


# ---------------------------------------------------------------------------------------
# reading


def params_file_table(path: str | Path | None, name: str) -> tuple[Path, Any] | None:
    """The table ``[name]`` of a parameter file.

    Parameters
    ----------
    path : str or Path or None
        The parameter file (None: no file).
    name : str
        Top-level table name (``"uncertainty"``, ``"coverage"``, ...).

    Returns
    -------
    tuple of (Path, object) or None
        ``(path, table)``, or None when ``path`` is None or the file has no such table.
    """
    if path is None:
        return None
    p = Path(path)
    table = read_toml(p).get(name)
    return None if table is None else (p, table)


def load_params_file(path: str | Path) -> dict[str, Parameter]:
    """The chapter's symbols of a parameter file (its ``[parameters]`` table).

    Parameters
    ----------
    path : str or Path
        A file written by ``skidsteer fit`` or by hand: ``[parameters]`` with one entry per
        symbol, a number (SI) or ``{ value = ..., unit = ..., source = ..., stderr = ... }``.

    Returns
    -------
    dict of str to Parameter
        The parameters by symbol (``source`` defaults to the file's path).

    Raises
    ------
    InputError
        No ``[parameters]`` table, an unknown symbol, a unit other than the symbol's SI unit,
        a value that is not a number.
    """
    path = Path(path)
    data = read_toml(path)
    known_keys(data, TABLES, str(path))
    table = data.get("parameters")
    if not isinstance(table, Mapping):
        raise InputError(f"{path}: missing table [parameters]")
    out: dict[str, Parameter] = {}
    for key, entry in table.items():
        if key not in PARAMETER_SPEC:
            near = nearest(key, PARAMETER_SPEC)
            raise InputError(f"{path}: unknown parameter {key!r} in [parameters]" + (f"; did you mean {near!r}?" if near else ""))
        unit = PARAMETER_SPEC[key][0]
        val, src = entry_value(path, key, entry, unit)
        stderr = _stderr(path, f"[parameters] {key}", entry)
        out[key] = Parameter(key, val, unit, source=src or str(path), stderr=stderr)
    # the other tables are checked here too, so a bad one is refused before any work
    read_correlations(path, out)

    read_uncertainty(path)
    return out


def _stderr(path: Path, where: str, entry: Any) -> float | None:
    """An entry's ``stderr``: a number >= 0 (``inf``: not identified), None when absent."""
    stderr = entry.get("stderr") if isinstance(entry, Mapping) else None
    if stderr is None:
        return None
    if isinstance(stderr, bool) or not isinstance(stderr, (int, float)):
        raise InputError(f"{path}: {where} has stderr {stderr!r}, not a number")
    x = float(stderr)
    if math.isnan(x):
        raise InputError(f"{path}: {where} has stderr NaN (a standard error is a number >= 0, inf when not identified)")
    if x < 0:
        raise InputError(f"{path}: {where} has stderr {x:g}, negative (a standard error is >= 0)")
    return x


def read_correlations(path: str | Path, params: Mapping[str, Parameter] | None = None) -> dict[tuple[str, str], float]:
    """The ``[correlations]`` of a parameter file (``a.b = rho``), checked.

    Parameters
    ----------
    path : str or Path
        The parameter file.
    params : mapping of str to Parameter, optional
        Its ``[parameters]`` (read when not given).

    Returns
    -------
    dict of (str, str) to float
        Each pair once (names sorted), its correlation.

    Raises
    ------
    InputError
        A name that is not one of the file's parameters (the nearest named), a correlation
        that is not a number or outside [-1, 1], a pair given twice with different values
        (asymmetric), a self-correlation other than 1, or a set of correlations that no
        joint distribution has (not positive semi-definite).
    """
    import numpy as np

    p = Path(path)
    table = read_toml(p).get("correlations")
    if table is None:
        return {}
    if not isinstance(table, Mapping):
        raise InputError(f"{p}: [correlations] must be a table of dotted keys (mu.K = 0.3)")
    names = list(params) if params is not None else list(load_params_file(p))
    out: dict[tuple[str, str], float] = {}
    for a, row in table.items():
        if not isinstance(row, Mapping):
            raise InputError(f"{p}: [correlations] {a} = {row!r}: give a pair as {a}.OTHER = rho")
        for b, rho in row.items():
            where = f"{p}: [correlations] {a}.{b}"
            for n in (a, b):
                if n not in names:
                    near = nearest(n, names)
                    raise InputError(f"{where}: {n!r} is not a parameter of the file" + (f"; did you mean {near!r}?" if near else "")
                                     + f" (its parameters: {', '.join(names)})")
            r = number(rho, where)
            if not -1.0 <= r <= 1.0:
                raise InputError(f"{where} = {r:g} is outside [-1, 1]: not a correlation")
            if a == b and r != 1.0:
                raise InputError(f"{where} = {r:g}: a parameter's correlation with itself is 1")
            key = (min(a, b), max(a, b))
            if key in out and out[key] != r:
                raise InputError(f"{where} = {r:g} but {b}.{a} = {out[key]:g}: a correlation matrix is symmetric")
            out[key] = r
    used = sorted({n for k in out for n in k})
    R = np.eye(len(used))
    for (a, b), r in out.items():
        i, j = used.index(a), used.index(b)
        R[i, j] = R[j, i] = r
    lam = float(np.min(np.linalg.eigvalsh(R))) if used else 1.0
    if lam < -1e-9:
        raise InputError(f"{p}: [correlations] are not a valid correlation matrix: not positive semi-definite "
                         f"(smallest eigenvalue {lam:.3g}); no joint distribution has these correlations")
    return out


def _fit_field(path: str | Path, key: str) -> str | None:
    fit = read_toml(Path(path)).get("fit")
    name = fit.get(key) if isinstance(fit, Mapping) else None
    return str(name) if name else None


def params_file_terrain(path: str | Path) -> str | None:
    """The terrain a parameter file was fitted on (its ``[fit] terrain``), or None.

    Parameters
    ----------
    path : str or Path
        The parameter file.

    Returns
    -------
    str or None
    """
    return _fit_field(path, "terrain")


def params_file_vehicle(path: str | Path) -> str | None:
    """The vehicle a parameter file was fitted on (its ``[fit] vehicle``), or None.

    Parameters
    ----------
    path : str or Path
        The parameter file.

    Returns
    -------
    str or None
    """
    return _fit_field(path, "vehicle")


def require_params_vehicle(path: str | Path, vehicle: Vehicle) -> None:
    """Refuse a parameter file fitted on another vehicle (``[fit] vehicle`` differs).

    Its friction and motor values describe that vehicle's wheels and drives; mixed with this
    vehicle's mass and limits they give a model of neither (e.g. a Husky fit with the
    Pioneer's 51 W limits).

    Parameters
    ----------
    path : str or Path
        The parameter file.
    vehicle : Vehicle
        The vehicle the values would be applied to.

    Raises
    ------
    InputError
        When the file names another vehicle.
    """
    fitted_on = params_file_vehicle(path)
    if fitted_on is not None and fitted_on != vehicle.name:
        raise InputError(
            f"{path}: fitted on vehicle {fitted_on!r}, not on {vehicle.name!r}: its values do not describe this vehicle "
            f"(pass `vehicle` {fitted_on}, or fit this vehicle's own logs)", param="vehicle"
        )


def apply_params_file(vehicle: Vehicle, terrain: Terrain, path: str | Path | None) -> tuple[Vehicle, Terrain]:
    """Vehicle and terrain with the values of a parameter file replaced.

    A file fitted on another vehicle is refused (:func:`require_params_vehicle`).

    Parameters
    ----------
    vehicle : Vehicle
    terrain : Terrain
        The models the file's values replace fields of.
    path : str or Path or None
        The parameter file; None returns the models unchanged.

    Returns
    -------
    tuple of (Vehicle, Terrain)
    """
    if path is None:
        return vehicle, terrain
    params = load_params_file(path)
    require_params_vehicle(path, vehicle)
    try:
        return with_values(vehicle, terrain, {k: p.value for k, p in params.items()})
    except InputError as e:
        raise InputError(f"{path}: {e}") from None


def read_params_effects(path: str | Path | None, effects_from: Sequence[Any] = ()) -> tuple[list[str], dict[str, float]]:
    """The ``[effects]`` of a parameter file, checked against the effect library.

    Parameters
    ----------
    path : str or Path or None
        The parameter file (None: no file).
    effects_from : sequence of str, Path or effect
        Users' effect files (``--effects-from``) or effect objects: their effects are known
        names too.

    Returns
    -------
    names : list of str
        Effect names, in the file's order (empty when the file has no ``[effects]``).
    values : dict of str to float
        The effects' parameter values (``[effects.values]``), in their units.

    Raises
    ------
    InputError
        An unknown effect, or a value that is not a parameter of the named effects (the
        nearest name given), a unit other than the parameter's, a bad stderr.
    """
    if path is None:
        return [], {}
    p = Path(path)
    eff = read_toml(p).get("effects")
    if eff is None:
        return [], {}
    if not isinstance(eff, Mapping):
        raise InputError(f"{p}: [effects] must be a table")
    names = eff.get("names", [])
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InputError(f"{p}: [effects] names must be a list of effect names")
    known_keys(eff, ("names", "values"), f"{p}: [effects]")
    table = eff.get("values", {})
    if not isinstance(table, Mapping):
        raise InputError(f"{p}: [effects.values] must be a table")
    params = _check_effect_names(p, names, effects_from)
    vals: dict[str, float] = {}
    for k, v in table.items():
        if k not in params:
            near = nearest(k, params)
            raise InputError(f"{p}: [effects.values] {k!r} is not a parameter of the effects {', '.join(names) or '(none named)'}"
                             + (f"; did you mean {near!r}?" if near else "") + f" (their parameters: {', '.join(params) or 'none'})")
        x = v.get("value") if isinstance(v, Mapping) else v
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise InputError(f"{p}: [effects.values] {k!r} must be a number or {{ value = ... }}")
        unit = v.get("unit") if isinstance(v, Mapping) else None
        if unit is not None and unit != params[k].unit:
            raise InputError(f"{p}: [effects.values] {k!r} has unit {unit!r}; {k} is in {params[k].unit}")
        _stderr(p, f"[effects.values] {k}", v)
        vals[k] = number(x, f"{p}: [effects.values] {k}", finite=False)
    return names, vals


def _check_effect_names(p: Path, names: Sequence[str], effects_from: Sequence[Any]) -> dict[str, Parameter]:
    """Refuse an effect name the library (and ``--effects-from`` files, or effect objects)
    do not define, naming the nearest; the named effects' parameters by name."""

    objects = [e for e in effects_from if is_effect(e)]
    known = candidates([f for f in effects_from if not is_effect(f)])
    known.update({e.name: e for e in objects})
    for n in names:
        if n not in known:
            near = nearest(n, known)
            hint = "" if effects_from else " (an effect of your own is known with --effects-from FILE.py)"
            raise InputError(f"{p}: [effects] names: unknown effect {n!r}" + (f"; did you mean {near!r}?" if near else "")
                             + f" known: {', '.join(known)}{hint}")
    return effect_params([known[n] for n in dict.fromkeys(names)])


# ---------------------------------------------------------------------------------------
# writing


def _value(x: Any) -> str:
    """One TOML value, rendered by tomli_w (a list as a one-line array)."""
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in x) + "]"
    return tomli_w.dumps({"v": x})[len("v = "):-1]


def _key(k: str) -> str:
    return tomli_w.dumps({k: 0})[: -len(" = 0\n")]


def _entry(key: str, fields: Mapping[str, Any]) -> str:
    """``key = { a = 1.0, b = "x" }`` on one line."""
    return f"{_key(key)} = {{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in fields.items()) + " }"


def _comment(text: str) -> str:
    """``# text`` with control characters escaped (TOML comments end at a newline)."""
    return "# " + "".join(c if c == "\t" or (ord(c) >= 32 and ord(c) != 127) else f"\\x{ord(c):02x}" for c in str(text))


def _number(x: float | None) -> float:
    return math.nan if x is None else float(x)


def _log_rate_hz(result: Any) -> float | None:
    """The training logs' median sample rate [Hz], or None when it cannot be told."""
    import numpy as np

    dts = []
    for c in getattr(result, "train", ()) or ():
        try:
            t = np.asarray(c.log.t, float)
        except (AttributeError, KeyError, TypeError, ValueError):
            continue
        if t.size > 1:
            dts.append(np.diff(t))
    if not dts:
        return None
    dt = float(np.median(np.concatenate(dts)))
    return round(1.0 / dt, 6) if dt > 0 and math.isfinite(dt) else None


def params_file_rate_hz(path: str | Path) -> float | None:
    """The sample rate [Hz] of the logs a parameter file was fitted on (``[fit] rate_hz``), or None.

    Parameters
    ----------
    path : str or Path
        The parameter file.

    Returns
    -------
    float or None
    """
    fit = read_toml(Path(path)).get("fit")
    x = fit.get("rate_hz") if isinstance(fit, Mapping) else None
    if x is None:
        return None
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not (math.isfinite(float(x)) and float(x) > 0):
        raise InputError(f"{path}: [fit] rate_hz must be a positive number of Hz, got {x!r}")
    return float(x)


def params_file_text(result: Any, *, train_files: Sequence[str], held_out_files: Sequence[str] = ()) -> str:
    """The TOML text of a parameter file for a calibration (see the module docstring).

    Parameters
    ----------
    result : LogFitResult
        The calibration (``skidsteer.model.measurement.logfit.fit_logs``).
    train_files : sequence of str
        The training logs' paths, recorded in the comments and each parameter's ``source``.
    held_out_files : sequence of str
        The held-out logs' paths, recorded in the comments.

    Returns
    -------
    str
        The file's text (parsed by ``tomllib`` to the tables the readers above expect).
    """
    f = result.fit
    s = result.summary()
    when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    src = "fit: skidsteer fit on " + ", ".join(Path(p).name if len(train_files) > 3 else str(p) for p in train_files)
    lines = [
        _comment(f"Calibrated by `skidsteer fit` on {when}: vehicle {result.vehicle.name}, terrain {result.terrain.name}."),
        _comment(f"Training logs: {', '.join(map(str, train_files))}"),
    ]
    if held_out_files:
        ho = s["held_out_current_fit_pct"]
        tail = f" (one-step current fit {ho:.1f} %)" if ho is not None else ""
        lines.append(_comment(f"Held-out logs: {', '.join(map(str, held_out_files))}{tail}"))
    tr = s["train_current_fit_pct"]
    if tr is not None:
        lines.append(_comment(f"Training one-step current fit {tr:.1f} %; status {f.status}"))
    lines += [_comment(f"warning: {w}") for w in f.warnings]
    if getattr(f, "not_identified", None):  # (a FitResult; stand-ins without it have nothing to say)
        lines.append(_comment(f"identification: {f.identification_advice()}"))
    # machine-readable provenance: `plan --params` applies terrain values to this terrain
    lines += ["", "[fit]", f"vehicle = {_value(result.vehicle.name)}", f"terrain = {_value(result.terrain.name)}"]
    rate = _log_rate_hz(result)
    if rate is not None:  # the logs' own rate: `experiment --params` designs for it
        lines.append(f"rate_hz = {_value(rate)}")
    lines += ["", "[parameters]"]
    eff_lines = []
    for k in result.free:
        p = f.params[k]
        fields: dict[str, Any] = {"value": _number(p.value), "unit": p.unit, "source": src}
        if p.stderr is not None:
            fields["stderr"] = _number(p.stderr)
        (lines if k in PARAMETER_SPEC else eff_lines).append(_entry(k, fields))
    if result.effects:
        lines += ["", "[effects]", f"names = {_value([getattr(e, 'name', '') for e in result.effects])}", "", "[effects.values]"]
        lines += eff_lines
        # effect parameters that were not fitted: record the values used
        fitted = set(result.free)
        for k, p in effect_params(result.effects).items():
            if k not in fitted:
                lines.append(_entry(k, {"value": _number(result.values.get(k, p.value)), "unit": p.unit, "source": "fixed"}))
    # the operating region the training covered and the fit's uncertainty (compare --params)
    if result.uncertainty is not None:
        lines += ["", "# parameter covariance and the charge residual's noise model (skidsteer.model.measurement.uncertainty)", result.uncertainty.to_toml().rstrip("\n")]
    if result.region is not None:
        lines += ["", "# time [s] the training samples spent in each operating label (skidsteer.model.measurement.coverage)", result.region.to_toml().rstrip("\n")]
    return "\n".join(lines) + "\n"


def write_params_file(path: str | Path, result: Any, *, train_files: Sequence[str], held_out_files: Sequence[str] = ()) -> str:
    """Write the parameter file of a calibration, atomically (``model.fileio``).

    Parameters
    ----------
    path : str or Path
        The file to write (its folder is created).
    result : LogFitResult
        The calibration.
    train_files, held_out_files : sequence of str
        As in :func:`params_file_text`.

    Returns
    -------
    str
        The path written.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"path {path}: cannot write: {e.strerror}", param="path") from None

    return write_text_atomic(path, params_file_text(result, train_files=train_files, held_out_files=held_out_files))


__all__ = [
    "params_file_table", "load_params_file", "params_file_terrain", "params_file_vehicle", "params_file_rate_hz", "require_params_vehicle",
    "apply_params_file", "read_params_effects", "read_correlations", "params_file_text", "write_params_file", "TABLES",
]
