"""The registry of candidate physical effects that the chapter's model leaves out (the
library, a user's effects files, ``--effect`` specs) and how the hooks of several effects
combine; the way a user adds one of their own.

The library's effects live in one module per physical kind: ``effects_grade`` (gravity
along the heading), ``effects_ground`` (resistance at the wheels: viscous, speed-dependent
rolling, unequal sides), ``effects_loads`` (the normal-load split), ``effects_electrical``
(inside the motors: winding heat, regeneration, no-load currents) and ``effects_reporting``
(what a drive reports). A new library effect is a class in one of them (or a new
``effects_<kind>.py``) listed in :data:`LIBRARY_CLASSES` here.

Each effect is an :class:`~skidsteer.model.effect_api.EffectBase` subclass (the contract,
``skidsteer.model.effect_api``): a ``name``, its ``params`` (``Parameter`` with value, unit
and bounds; ``vary=True`` for those a fit frees), a one-line ``explain``, a ``physics``
formula for reports, ``typical`` values (``skidsteer simulate --effect NAME`` uses them when
no value is given), and the hooks it overrides among ``torques(ctx, values)`` (additive
resistance torques [N m] per side), ``loads(ctx, values)`` (the normal-load split),
``electrical(ctx, values, i_l, i_r, u_l, u_r)`` (what the drive reports) and ``advance``
(the state of a time-dependent effect). The hooks it does not override are no-ops and are
not called.

Writing your own effect
-----------------------
Put a class in a Python file and pass the file to ``diagnose``/``simulate`` with
``--effects-from FILE.py``: every ``EffectBase`` subclass (or any object with ``name``,
``params``, ``explain`` and a hook) defined in it becomes a candidate::

    from skidsteer.model.effect_api import EffectBase, param

    class YawDamping(EffectBase):
        name = "yaw-damping"
        explain = "a moment against the yaw rate (a trailing cable, a caster)"
        physics = "M_z = -c yaw_rate, shared as dtau_r = -dtau_l = c yaw_rate r / B"
        params = {"c_yaw": param(0.5, "N m s/rad", 0.0, 50.0, "yaw damping coefficient")}
        typical = {"c_yaw": 5.0}

        def torques(self, ctx, values):
            v, t = ctx.vehicle, ctx.terrain
            yaw = v.r * (ctx.omega_r - ctx.omega_l) / (t.alpha * v.B)
            d = values["c_yaw"] * yaw * v.r / v.B
            return -d, d

Time-dependent (stateful) effects
---------------------------------
An effect whose state evolves over the run (``winding-temperature``) also defines
``advance(memory, dt, values, vehicle, i_l, i_r)`` for the closed-loop simulator, which
calls it once per integration step with the true currents and passes ``memory`` to the
hooks in ``ctx.extra["memory"]``. Over a measured log the same hook computes the state
causally from the logged currents (``ctx.extra["i_l"]``, ``ctx.extra["i_r"]``).
"""

from __future__ import annotations

import importlib.util
import inspect
import math
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence


from .dynamics import EVEN_LOADS, Loads
from .effect_api import EffectBase, StepContext, checked_output, effect_params, has_hook
from .effects_electrical import NoLoadCurrent, RegenEfficiency, SideNoLoadCurrent, WindingTemperature
from .effects_grade import Grade
from .effects_ground import RollingSpeed, SideAsymmetry, Viscous
from .effects_loads import LoadSplit, LoadTransfer
from .effects_reporting import MotoringOnlyCurrent
from .errors import InputError, SkidsteerError
from .parameter import Parameter
from .params import PARAMETER_SPEC



LIBRARY_CLASSES = (Grade, Viscous, RollingSpeed, LoadSplit, LoadTransfer, WindingTemperature, RegenEfficiency, NoLoadCurrent, SideAsymmetry,
                   SideNoLoadCurrent, MotoringOnlyCurrent)


def library() -> dict[str, Any]:
    """Fresh instances of every effect of the library.

    Returns
    -------
    dict of str to EffectBase
        By effect name, in the order of ``LIBRARY_CLASSES``.
    """
    return {c.name: c() for c in LIBRARY_CLASSES}


# ---------------------------------------------------------------------------------------
# User effects


def is_effect(obj: Any) -> bool:
    """Whether an object is an effect.

    Parameters
    ----------
    obj : object
        An ``EffectBase`` instance or a duck-typed object.

    Returns
    -------
    bool
        True when it has ``name``, ``params`` and ``explain`` and implements at least one of
        the hooks ``torques``, ``loads``, ``electrical`` (:func:`has_hook`).
    """
    return all(hasattr(obj, a) for a in ("name", "params", "explain")) and any(has_hook(obj, h) for h in ("torques", "loads", "electrical"))


def load_effects_file(path: str | Path) -> list[Any]:
    """Every effect a user's Python file defines.

    Parameters
    ----------
    path : str or Path
        A Python file (``--effects-from``): ``EffectBase`` subclasses (instantiated), effect
        instances, or a module-level list ``EFFECTS``.

    Returns
    -------
    list of effects
        In the file's order.

    Raises
    ------
    InputError
        A missing file, an import error, no effect, an effect without a name, a parameter
        that is not a ``Parameter`` or outside its bounds, or named like a chapter symbol.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"effects_from {path}: no such file", param="effects_from")
    mod_name = f"skidsteer_user_effects_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"effects_from {path}: not a Python file", param="effects_from")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = mod
    try:
        spec.loader.exec_module(mod)
    except Exception as e:  # a user's file: report its error on one line
        raise InputError(f"effects_from {path}: cannot import: {type(e).__name__}: {e}", param="effects_from") from None
    found: list[Any] = []
    cands = list(getattr(mod, "EFFECTS", [])) or list(vars(mod).values())
    for obj in cands:
        if inspect.isclass(obj):
            if obj is EffectBase or obj.__module__ != mod_name:
                continue
            if issubclass(obj, EffectBase) or is_effect(obj):
                try:
                    obj = obj()
                except Exception as e:
                    raise InputError(f"effects_from {path}: cannot create {obj.__name__}(): {e}", param="effects_from") from None
            else:
                continue
        if is_effect(obj) and obj not in found:
            found.append(obj)
    if not found:
        raise InputError(f"effects_from {path}: defines no effect (a class with name, params, explain and a torques/loads/electrical hook)", param="effects_from")
    for e in found:
        _validate_effect(e, str(path))
    return found


def _validate_effect(e: Any, where: str) -> None:
    if not isinstance(e.name, str) or not e.name:
        raise InputError(f"{where}: an effect has no name")
    for k, p in dict(e.params).items():
        if not isinstance(p, Parameter):
            raise InputError(f"{where}: effect {e.name!r} parameter {k!r} is not a Parameter (use skidsteer.model.effect_api.param)")
        if not (p.min <= p.value <= p.max):
            raise InputError(f"{where}: effect {e.name!r} parameter {k!r} = {p.value} is outside its bounds [{p.min}, {p.max}]")

    clash = set(e.params) & set(PARAMETER_SPEC)
    if clash:
        raise InputError(f"{where}: effect {e.name!r} parameter(s) {', '.join(sorted(clash))} collide with the chapter's symbols")


#: the effects of users' files made known to the running command (:func:`user_effects`)
_IN_SCOPE: list[Any] = []


@contextmanager
def user_effects(files: Sequence[str | Path] = ()) -> Iterator[list[Any]]:
    """Make the effects of users' files known to every effect look-up while a command runs.

    A parameter file names its effects; one fitted with a user's effect
    (``fit --effects-from FILE.py``) needs that effect wherever the file is read (the plan's
    robot, the profile's optimiser, the check, the assessment). Inside this context
    :func:`candidates` knows them; the files are imported once, at entry.

    Parameters
    ----------
    files : sequence of str or Path
        Python files of effects (``--effects-from``).

    Yields
    ------
    list of effects
        The effects the files define.
    """
    loaded = [e for f in files or () for e in load_effects_file(f)]
    old = list(_IN_SCOPE)
    _IN_SCOPE[:] = old + loaded
    try:
        yield loaded
    finally:
        _IN_SCOPE[:] = old


def candidates(extra_files: Sequence[str | Path] = ()) -> dict[str, Any]:
    """The effects library plus the effects of users' files.

    Parameters
    ----------
    extra_files : sequence of str or Path
        Python files of effects (``--effects-from``); the effects made known by
        :func:`user_effects` are included too.

    Returns
    -------
    dict of str to effect
        By name; a name defined twice, or a parameter name used by two effects, is an
        ``InputError``.
    """
    out = library()
    for e in _IN_SCOPE:
        if e.name in out:
            raise InputError(f"--effects-from: effect name {e.name!r} is already defined", param="effects_from")
        out[e.name] = e
    scoped = {e.name for e in _IN_SCOPE}
    for f in extra_files or ():
        for e in load_effects_file(f):
            if e.name in scoped:  # the same file as the command's own --effects-from
                continue
            if e.name in out:
                raise InputError(f"effects_from {f}: effect name {e.name!r} is already defined", param="effects_from")
            out[e.name] = e
    try:
        effect_params(out.values())  # parameter names must be unique across effects
    except SkidsteerError as e:
        raise InputError(f"--effects-from {', '.join(map(str, extra_files))}: {e}") from None
    return out


def parse_effect_specs(specs: Iterable[str], known: Mapping[str, Any]) -> tuple[list[Any], dict[str, float]]:
    """Effects and their values from ``--effect`` specifications.

    Parameters
    ----------
    specs : iterable of str
        Each ``NAME[=VALUE][,NAME...]``: VALUE sets the effect's first parameter;
        ``NAME.PARAM=VALUE`` any parameter. Without a value an effect uses its ``typical``.
    known : mapping of str to effect
        The effects by name (:func:`candidates`).

    Returns
    -------
    effects : list of effects
        In the order named.
    values : dict of str to float
        Every parameter of those effects, in its unit.
    """
    effects: list[Any] = []
    values: dict[str, float] = {}
    for spec in specs or ():
        for tok in str(spec).split(","):
            tok = tok.strip()
            if not tok:
                continue
            key, _, val = tok.partition("=")
            name, _, pname = key.strip().partition(".")
            if name not in known:
                raise InputError(f"specs {tok!r}: unknown effect {name!r}; known: {', '.join(known)}", param="specs")
            e = known[name]
            if e not in effects:
                effects.append(e)
                for k, p in e.params.items():
                    values.setdefault(k, float(getattr(e, "typical", {}).get(k, p.value)))
            if val:
                pname = pname or next(iter(e.params))
                if pname not in e.params:
                    raise InputError(f"specs {tok!r}: effect {name!r} has no parameter {pname!r}; it has {', '.join(e.params)}", param="specs")
                try:
                    x = float(val)
                except ValueError:
                    raise InputError(f"specs {tok!r}: {val!r} is not a number", param="specs") from None
                p = e.params[pname]
                if not (math.isfinite(x) and p.min <= x <= p.max):
                    raise InputError(f"specs {tok!r}: {pname} = {val} is outside [{p.min:g}, {p.max:g}] {p.unit}", param="specs")
                values[pname] = x
    return effects, values


# ---------------------------------------------------------------------------------------
# Applying a set of effects (shared by the one-step predictor and the simulator)


def combined_loads(effects: Sequence[Any], ctx: StepContext, values: Mapping[str, float]) -> Loads:
    """The normal-load split with every ``loads`` hook applied.

    Each effect's deviation from the even split (1/4 per patch) is added, so a CG offset and
    a load transfer combine: ``F = F_even + sum_e (F_e - F_even)``.

    Parameters
    ----------
    effects : sequence of effects
        Those without a ``loads`` hook are skipped.
    ctx : StepContext
        The samples.
    values : mapping of str to float
        Every parameter value in use.

    Returns
    -------
    Loads
        Fractions of the weight on the four patches, scalars or arrays (N,);
        ``EVEN_LOADS`` when no effect changes them.
    """
    out = None
    for e in effects:
        if not has_hook(e, "loads"):
            continue
        f = e.loads
        ld = checked_output(e, "loads", f(ctx, values))
        if out is None:
            out = ld
        else:
            out = Loads(*(getattr(out, k) + getattr(ld, k) - getattr(EVEN_LOADS, k) for k in ("front_left", "rear_left", "front_right", "rear_right")))
    return EVEN_LOADS if out is None else out


def extra_torques(effects: Sequence[Any], ctx: StepContext, values: Mapping[str, float]) -> tuple[Any, Any]:
    """The sum of every ``torques`` hook: the effects' additive resistance torques.

    Parameters
    ----------
    effects : sequence of effects
        Those without a ``torques`` hook are skipped.
    ctx : StepContext
        The samples.
    values : mapping of str to float
        Every parameter value in use.

    Returns
    -------
    dtau_l, dtau_r : float or ndarray (N,)
        Torque [N m at the wheel] added to each side's resistance.
    """
    tl: Any = 0.0
    tr: Any = 0.0
    for e in effects:
        if has_hook(e, "torques"):
            f = e.torques
            a, b = checked_output(e, "torques", f(ctx, values))
            tl = tl + a
            tr = tr + b
    return tl, tr


def apply_electrical(effects: Sequence[Any], ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any, u_l: Any,
                     u_r: Any) -> tuple[Any, Any, Any, Any]:
    """Every ``electrical`` hook applied in turn to the motor model's currents and voltages.

    Parameters
    ----------
    effects : sequence of effects
        Applied in this order; those without an ``electrical`` hook are skipped.
    ctx : StepContext
        The samples.
    values : mapping of str to float
        Every parameter value in use.
    i_l, i_r : float or ndarray (N,)
        Currents [A] of the motor model (eq 36).
    u_l, u_r : float or ndarray (N,)
        Voltages [V] of the motor model (eq 45).

    Returns
    -------
    i_l, i_r, u_l, u_r : float or ndarray (N,)
        What the drive reports.
    """
    for e in effects:
        if has_hook(e, "electrical"):
            f = e.electrical
            i_l, i_r, u_l, u_r = checked_output(e, "electrical", f(ctx, values, i_l, i_r, u_l, u_r))
    return i_l, i_r, u_l, u_r


__all__ = [
    "library",
    "user_effects",
    "LIBRARY_CLASSES",
    "candidates",
    "load_effects_file",
    "parse_effect_specs",
    "combined_loads",
    "extra_torques",
    "apply_electrical",
    "is_effect",
]
