"""Flags and setup shared by the commands that read measurement logs (`compare`, `fit`,
`diagnose`): the model a log names, the effects, the derivative filter."""

from __future__ import annotations

import argparse
from typing import Any

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logfit import effects_from_names
from skidsteer.model.params_file import read_params_effects
from skidsteer.model.measurement.log_models import log_models, read_log_models
from skidsteer.model.measurement.logs import MeasurementLog
from skidsteer.model.measurement.predict import V_STILL
from skidsteer.model.measurement.signals import DerivativeFilter

from ._common import add_mapping_argument, finite_arg

#: library parameters named by the flags of the log commands (``cli.flag_message``)
LOG_FLAGS = {"specs": "--effects", "window_s": "--filter-window", "charge_window_s": "--window", "terrain_name": "--terrain"}

__all__ = ["LOG_FLAGS", "add_log_model_arguments", "models_for", "effects_and_values", "filter_from", "read_with_models"]


def add_log_model_arguments(p: argparse.ArgumentParser) -> None:
    """Add the model flags of the log commands (the log's metadata names the vehicle and
    terrain unless these flags override it).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    p.add_argument("--vehicle", default=None, help=f"vehicle name or TOML file (default: the log's '# vehicle:' line, else pioneer3at); known: {', '.join(P.available('vehicles'))}")
    p.add_argument("--terrain", default=None, help=f"terrain name or TOML file (default: the log's '# terrain:' line, else vinyl); known: {', '.join(P.available('terrains'))}")
    p.add_argument("--params", default=None, help="parameter file written by `skidsteer fit` (chapter values and effects)")
    p.add_argument("--effects", default=None, help="effects to include, comma-separated (see `skidsteer diagnose`); NAME=VALUE sets a value")
    p.add_argument("--effects-from", action="append", default=[], metavar="FILE.py", help="Python file defining more effects")
    p.add_argument("--filter-window", default="0.1", help="derivative filter window [s] (at least 5 samples are used; default 0.1)")
    p.add_argument("--v-still", default=str(V_STILL), help=f"standstill threshold on the wheel surface speed [m/s] (default {V_STILL})")
    add_mapping_argument(p)


def models_for(args: argparse.Namespace, log_meta: dict[str, str], where: str) -> tuple[P.Vehicle, P.Terrain]:
    """The vehicle and terrain of a log (``model.log_models.log_models`` with the flags).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.
    log_meta : dict of str to str
        The log's metadata (``model.bags.any_log_meta``).
    where : str
        The log, named in errors.

    Returns
    -------
    tuple of Vehicle, Terrain
    """
    return log_models(log_meta, vehicle=args.vehicle, terrain=args.terrain, params=args.params, where=where)


def effects_and_values(args: argparse.Namespace) -> tuple[list[Any], dict[str, float]]:
    """The effects of ``--params`` (its ``[effects]``) and ``--effects``, with their values.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    tuple of (list of effects, dict of str to float)
    """
    names, vals = read_params_effects(args.params, args.effects_from)
    effects = effects_from_names(names, args.effects_from)
    if args.effects:
        from skidsteer.model.effects import candidates, parse_effect_specs

        more, mv = parse_effect_specs([args.effects], candidates(args.effects_from))
        for e in more:
            if e not in effects:
                effects.append(e)
        for k, v in mv.items():
            vals.setdefault(k, v) if "=" not in args.effects else vals.__setitem__(k, v)
    return effects, vals


def filter_from(args: argparse.Namespace) -> tuple[DerivativeFilter, float]:
    """The derivative filter (``--filter-window``) and the standstill threshold (``--v-still``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    tuple of (DerivativeFilter, float)
        The filter and the threshold [m/s].
    """
    w = finite_arg(args.filter_window, "--filter-window")
    if w <= 0:
        raise InputError(f"--filter-window {w}: must be positive")
    vs = finite_arg(args.v_still, "--v-still")
    if vs < 0:
        raise InputError(f"--v-still {vs}: must be >= 0")
    return DerivativeFilter(window_s=w), vs


def read_with_models(args: argparse.Namespace, path: str) -> tuple[MeasurementLog, P.Vehicle, P.Terrain]:
    """A log and its model, checked (``model.log_models.read_log_models`` with the flags).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.
    path : str
        The log (CSV or bag).

    Returns
    -------
    tuple of MeasurementLog, Vehicle, Terrain
    """
    return read_log_models(path, mapping=args.mapping, vehicle=args.vehicle, terrain=args.terrain, params=args.params, filt=filter_from(args)[0])
