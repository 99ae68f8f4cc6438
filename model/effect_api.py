"""The contract between the model and its *effects*: :class:`EffectBase` and its hooks.

An *effect* is a named, physically meaningful addition to the chapter's model (a CG offset,
a speed-dependent loss, a drive's current limit, ...). ``skidsteer.model.effects`` holds the
library of effects (one module per physical kind, ``effects_*``) and their registry; an effect's
parameters are made with :func:`param`; ``skidsteer.model.measurement.predict.one_step`` (measured logs: ``compare``,
``fit``, ``diagnose``) and the closed-loop simulation consume them through the hooks below.

An effect subclasses :class:`EffectBase` and sets

``name : str``
    Short identifier (``"cg_offset"``), used in ``--effects`` lists, parameter files and
    reports.
``params : dict[str, Parameter]``
    The effect's own parameters (start value, unit, bounds, ``vary``), with names that do
    not collide with the chapter's symbols (prefix them, e.g. ``cg_dx``). ``fit`` frees
    them together with the chosen chapter parameters.
``explain : str``, ``physics : str``, ``typical : dict[str, float]``
    One line for reports, the formula, and the values ``simulate --effect NAME`` uses.

Hooks are methods of :class:`EffectBase`, each a no-op there; an effect overrides the ones
it needs, and the model calls only those (:func:`has_hook` tells whether a class overrides a
hook; :func:`with_hook` filters a sequence). A method named like a misspelt hook
(``torque``, ``electric``) is refused when the class is defined. ``values`` is a mapping
``{name: float}`` holding *every* parameter value in use (the chapter's symbols and all
effects' parameters), so an effect reads its own parameters by name; ``ctx`` is a
:class:`StepContext`. All arrays have shape (N,).

``loads(ctx, values) -> Loads``
    A replacement for the normal-load split (``skidsteer.model.dynamics.Loads``; fractions
    of the weight on the four patches; scalars or arrays (N,)), used when computing
    ``tau_Res``. When several effects return loads, their deviations from the even split
    add (``skidsteer.model.effects.combined_loads``).
``torques(ctx, values) -> (dtau_l, dtau_r)``
    Additive resistance torque [N m at the wheel] on each side, added to the chapter's
    ``M domega + tau_Res + G`` (e.g. viscous or speed-dependent losses).
``electrical(ctx, values, i_l, i_r, u_l, u_r) -> (i_l, i_r, u_l, u_r)``
    Maps the motor model's currents [A] and voltages [V] to what the drive reports
    (e.g. a no-load current, a controller's quiescent draw, a current limit). Applied in
    the order given, after the torques are converted to currents.
``advance(memory, dt, values, vehicle, i_l, i_r)``
    The state update of a time-dependent effect over one simulator step (see
    ``skidsteer.model.effects``).

Steady operating points and CasADi
----------------------------------
The planner, ``steady``, ``check`` and the velocity profile evaluate the same hooks at
steady operating points: ``ctx.domega_* = 0``, ``ctx.t = 0``, and ``ctx.extra[STEADY]`` is
True (a time-dependent effect then uses its equilibrium, e.g. the winding's heat at a held
current). The profile builds CasADi expressions: there ``ctx.omega_l`` etc. are CasADi
scalars, and a hook must use only arithmetic and the operations of
``skidsteer.model.backend.backend_of(x)`` (``tanh``, ``where``, ``cos``, ...), not numpy
functions. ``skidsteer.model.robot.require_casadi`` refuses an effect whose hooks cannot.

Hooks are applied in this order for one-step prediction: ``loads`` -> resistance torque ->
``torques`` -> motor currents/voltages (eqs 36, 45) -> ``electrical``. Every value a hook
returns must be finite (:func:`checked_output`). An object that is not an ``EffectBase``
but has ``name``, ``params``, ``explain`` and callables named like hooks is accepted too
(duck typing, :class:`Effect`).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np

from .backend import backend_of, is_symbolic
from .dynamics import rolling_resistance
from .errors import InputError, SkidsteerError
from .parameter import Parameter
from .params import Terrain, Vehicle


#: key of ``StepContext.extra`` set at steady operating points (planning, profiles)
STEADY = "steady"


@dataclass(frozen=True)
class StepContext:
    """The measured state at the samples of one log where a prediction is made.

    Attributes
    ----------
    t : ndarray (N,)
        Time [s].
    omega_l, omega_r : ndarray (N,)
        Wheel speeds [rad/s] (smoothed by the derivative filter).
    domega_l, domega_r : ndarray (N,)
        Wheel accelerations [rad/s^2] from the derivative filter.
    pitch : ndarray (N,)
        Grade along the heading [rad], nose-up positive (zeros when not logged).
    vehicle : Vehicle
    terrain : Terrain
        The chapter's parameters in use (already including any fitted values).
    extra : mapping
        Other logged columns by name (``cmd_v``, ``roll``, ...), arrays (N,), for effects that
        need them; empty when not logged.
    """

    t: np.ndarray
    omega_l: np.ndarray
    omega_r: np.ndarray
    domega_l: np.ndarray
    domega_r: np.ndarray
    pitch: np.ndarray
    vehicle: Vehicle
    terrain: Terrain
    extra: Mapping[str, np.ndarray] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.extra is None:
            object.__setattr__(self, "extra", {})


@runtime_checkable
class Effect(Protocol):
    """Structural type of an effect (see the module docstring for the optional hooks)."""

    name: str
    params: dict[str, Parameter]
    explain: str


#: the hooks an effect may implement, in the order the predictor applies them
HOOKS = ("loads", "torques", "electrical", "advance")


class EffectBase:
    """Base class of effects: the contract's hooks as no-ops, and the bookkeeping.

    A subclass sets ``name``, ``explain``, ``physics``, ``params`` (``{name: Parameter}``)
    and ``typical``, and overrides the hooks it needs; the others stay no-ops and are not
    called (:func:`has_hook`). Each instance gets its own copy of ``params`` with the names
    filled in from the keys. A method whose name is a near miss of a hook (``torque``,
    ``electric``) is refused when the class is defined, so a misspelt hook is never skipped
    without a word.

    Attributes
    ----------
    name : str
        Identifier used in ``--effects`` lists, parameter files and reports.
    explain : str
        One line for reports: what the effect models and why.
    physics : str
        The formula, for reports.
    params : dict of str to Parameter
        The effect's own parameters (value, unit, bounds, ``vary``).
    typical : dict of str to float
        Values ``simulate --effect NAME`` uses when none is given.
    reporting_only : bool
        True for an effect of the drive's *measurement* (what it reports, not what it
        draws): the energy of a planned route leaves it out.
    smooth : bool
        Whether its hooks are differentiable in the speeds (False for a hard switch, such
        as motoring/generating): the velocity profile's optimiser uses only smooth effects
        and says which it leaves out.
    """

    name: str = ""
    explain: str = ""
    physics: str = ""
    params: dict[str, Parameter] = {}
    typical: dict[str, float] = {}
    reporting_only: bool = False
    smooth: bool = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for attr, val in vars(cls).items():
            if attr.startswith("_") or attr in HOOKS or not callable(val):
                continue
            near = difflib.get_close_matches(attr, HOOKS, n=1, cutoff=0.75)
            if near:
                raise TypeError(f"effect class {cls.__name__}: method {attr!r} looks like a misspelt hook {near[0]!r} "
                                f"(hooks: {', '.join(HOOKS)}); rename it or prefix it with _")

    def __init__(self) -> None:
        self.params = {k: replace(p, name=k) if not p.name else p for k, p in type(self).params.items()}
        self.typical = dict(type(self).typical)

    def __repr__(self) -> str:
        return f"<effect {self.name}>"

    def describe(self) -> dict[str, Any]:
        """The effect as a JSON-ready dict.

        Returns
        -------
        dict
            ``effect`` (name), ``explain``, ``physics`` and ``params`` (each with value,
            unit, bounds, ``vary`` and description).
        """
        return {
            "effect": self.name,
            "explain": self.explain,
            "physics": self.physics,
            "params": {k: p.to_dict() | {"vary": p.vary, "description": p.description} for k, p in self.params.items()},
        }

    # -- the hooks: no-ops, never called unless overridden (see has_hook) ---------------

    def loads(self, ctx: StepContext, values: Mapping[str, float]) -> Any:
        """Normal-load split replacing the even one (``EffectBase``'s own: ``None``, no change).

        Parameters
        ----------
        ctx : StepContext
            The samples where the model is evaluated.
        values : mapping of str to float
            Every parameter value in use, by name.

        Returns
        -------
        Loads or None
            Fractions of the weight on the four patches (``dynamics.Loads``), scalars or
            arrays (N,).
        """
        return None

    def torques(self, ctx: StepContext, values: Mapping[str, float]) -> tuple[Any, Any]:
        """Additive resistance torques of the two sides (``EffectBase``'s own: zeros).

        Parameters
        ----------
        ctx : StepContext
            The samples where the model is evaluated.
        values : mapping of str to float
            Every parameter value in use, by name.

        Returns
        -------
        dtau_l, dtau_r : float or ndarray (N,)
            Torque [N m at the wheel] added to each side's resistance.
        """
        return 0.0, 0.0

    def electrical(self, ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any, u_l: Any, u_r: Any) -> tuple[Any, Any, Any, Any]:
        """What the drive reports, from the model's currents and voltages (``EffectBase``'s own: unchanged).

        Parameters
        ----------
        ctx : StepContext
            The samples where the model is evaluated.
        values : mapping of str to float
            Every parameter value in use, by name.
        i_l, i_r : float or ndarray (N,)
            Currents [A] so far (the motor model's, or the previous effect's output).
        u_l, u_r : float or ndarray (N,)
            Voltages [V] so far.

        Returns
        -------
        i_l, i_r, u_l, u_r : float or ndarray (N,)
            Currents [A] and voltages [V] as the drive reports them.
        """
        return i_l, i_r, u_l, u_r

    def advance(self, memory: Any, dt: float, values: Mapping[str, float], vehicle: Vehicle, i_l: float, i_r: float) -> Any:
        """State update of a time-dependent effect over one simulator step (``EffectBase``'s own: none).

        Parameters
        ----------
        memory : dict
            The effect's state, updated in place (shared with the hooks as
            ``ctx.extra["memory"]``).
        dt : float
            The step [s].
        values : mapping of str to float
            Every parameter value in use, by name.
        vehicle : Vehicle
            The vehicle simulated.
        i_l, i_r : float
            The true motor currents [A] over the step.

        Returns
        -------
        object
            Ignored by the simulator (the state lives in ``memory``).
        """
        return memory


def has_hook(effect: Any, hook: str) -> bool:
    """Whether an effect implements a hook.

    Parameters
    ----------
    effect : EffectBase or object
        For an :class:`EffectBase` subclass, whether the class overrides the no-op; for any
        other object (a duck-typed effect), whether it has a callable of that name.
    hook : str
        One of :data:`HOOKS`; another name is an ``InputError``.

    Returns
    -------
    bool
    """
    if hook not in HOOKS:
        raise InputError(f"unknown effect hook {hook!r}; hooks are {', '.join(HOOKS)}", param="hook")
    fn = getattr(type(effect), hook, None)
    if isinstance(effect, EffectBase):
        return fn is not getattr(EffectBase, hook)
    return callable(getattr(effect, hook, None))


def with_hook(effects: Any, hook: str) -> list[Any]:
    """The effects of a sequence that implement a hook.

    Parameters
    ----------
    effects : sequence of effects or None
        The effects.
    hook : str
        One of :data:`HOOKS`.

    Returns
    -------
    list of effects
        Those that implement ``hook`` (:func:`has_hook`), in order.
    """
    return [e for e in effects or () if has_hook(e, hook)]


def effect_params(effects: Any) -> dict[str, Parameter]:
    """All parameters of a sequence of effects.

    Parameters
    ----------
    effects : sequence of effects or None
        The effects.

    Returns
    -------
    dict of str to Parameter
        By name; a name defined by two effects is a ``SkidsteerError``.
    """
    out: dict[str, Parameter] = {}
    for e in effects or ():
        for k, p in dict(getattr(e, "params", {}) or {}).items():
            if k in out:
                # not an InputError: diagnose meets it for a candidate that repeats an included
                # effect and skips that candidate; candidates() turns it into the user's error
                raise SkidsteerError(f"effect parameter {k!r} is defined by two effects")
            out[k] = p
    return out


def checked_output(effect: Any, hook: str, out: Any) -> Any:
    """Return a hook's output after checking that every value in it is finite.

    A NaN or infinity from an effect (typically a user's ``--effects-from`` file) would
    otherwise drop those samples from every metric without a word, or make a fit "converge"
    on NaN residuals: it is refused, naming the effect, the hook and how many values.
    Cheap on the simulator's per-step scalars (one subtraction each).

    Parameters
    ----------
    effect : effect
        The effect whose hook returned ``out`` (named in the error).
    hook : str
        The hook's name.
    out : object
        What the hook returned: a tuple of numbers or arrays, or a ``Loads``.

    Returns
    -------
    object
        ``out`` unchanged.

    Raises
    ------
    InputError
        A value that is NaN, infinite, or not a number.
    """
    parts = out if isinstance(out, tuple) else (out,)
    if len(parts) == 1 and hasattr(parts[0], "front_left"):  # a Loads split
        parts = tuple(getattr(parts[0], k) for k in ("front_left", "rear_left", "front_right", "rear_right"))
    for p in parts:
        if type(p).__module__.startswith("casadi"):  # an expression: checked where evaluated
            continue
        if isinstance(p, float):
            if p - p == 0.0:  # NaN for NaN and +-inf
                continue
            bad, n = 1, 1
        else:
            try:
                a = np.asarray(p, float)
            except (TypeError, ValueError):
                raise InputError(f"effect {getattr(effect, 'name', effect)!r}: its {hook} hook returned {type(p).__name__}, not numbers") from None
            ok = np.isfinite(a)
            if ok.all():
                continue
            bad, n = int(ok.size - ok.sum()), int(ok.size)
        raise InputError(
            f"effect {getattr(effect, 'name', effect)!r}: its {hook} hook returned NaN or infinity at {bad} of {n} "
            "samples; an effect must give a finite value wherever it is evaluated"
        )
    return out


#: smoothing speed [rad/s] of sign(omega) in effects that act against the rotation
SIGN_SPEED = 0.05


def param(value: float, unit: str, min: float = -math.inf, max: float = math.inf, description: str = "", vary: bool = True) -> Parameter:
    """A parameter of an effect, for its ``params`` (the name is filled in by ``EffectBase``).

    Parameters
    ----------
    value : float
        Starting (default) value, in ``unit``.
    unit : str
        The unit (``"N m s/rad"``, ``"A"``, ``"1"`` for dimensionless).
    min, max : float
        Bounds of the value (a fit searches inside them; ``--effect`` values outside are
        refused).
    description : str
        One line for reports.
    vary : bool
        Whether a fit that names the effect frees this parameter.

    Returns
    -------
    Parameter
        With ``source = "effect"``.
    """
    return Parameter("", float(value), unit, float(min), float(max), vary, "effect", None, description)


def as_array(x: Any) -> Any:
    """``x`` as a float array, or unchanged when it is a CasADi expression.

    The hooks build CasADi expressions through the model's back end
    (``skidsteer.model.backend``) when the profile optimises with them.

    Parameters
    ----------
    x : array_like or CasADi expression

    Returns
    -------
    ndarray or CasADi expression
    """
    return x if is_symbolic(x) else np.asarray(x, float)


def smooth_sign(x: Any) -> Any:
    """``sign(x)`` smoothed over ``SIGN_SPEED`` rad/s: ``tanh(x / SIGN_SPEED)``, numpy or CasADi.

    Parameters
    ----------
    x : array_like or CasADi expression
        A wheel speed [rad/s].

    Returns
    -------
    ndarray or CasADi expression
        In [-1, 1].
    """
    x = as_array(x)
    return backend_of(x).tanh(x / SIGN_SPEED)


def rolling_torque(ctx: StepContext) -> float:
    """The chapter's rolling-resistance torque ``r c_rr m g / 2`` [N m] of one side on flat ground.

    Parameters
    ----------
    ctx : StepContext
        Supplies the vehicle (``r``, ``m``) and terrain (``c_rr``).

    Returns
    -------
    float
    """
    v, t = ctx.vehicle, ctx.terrain
    return v.r * float(rolling_resistance(1.0, v, t.c_rr))


__all__ = ["STEADY", "StepContext", "Effect", "EffectBase", "HOOKS", "has_hook", "with_hook", "effect_params", "checked_output",
           "param", "SIGN_SPEED", "as_array", "smooth_sign", "rolling_torque"]
