"""The calibrated robot: one model object every stage evaluates.

A :class:`RobotModel` holds the vehicle, the terrains (fitted values applied), the fitted
effects with their values, and the calibration's uncertainty. Its steady operating points
(:func:`steady_wheels`) are the chapter's steady state (eq 48) with the effects' hooks
applied as in prediction (``model.predict.one_step``): ``loads`` change the normal-load
split of the friction, ``torques`` add to the required wheel torque, and ``electrical``
hooks change the motor's current and voltage, so the power is ``P = U i`` of what the
motors really draw and every limit is checked on it. Effects that are a report of the drive
only (``reporting_only``, e.g. ``motoring-only-current``) are left out of what the motors
draw: they change what a log records, not the energy (``reported=True`` applies them).

The same function builds CasADi expressions when the wheel speeds are CasADi scalars (the
velocity profile optimises with the effects): an effect's hooks must use the operations of
``skidsteer.model.backend`` (:func:`require_casadi` refuses one that cannot).

Grade. The map's grade is physics the chapter's dynamics already has (gravity
``r m g sin(pitch)/2`` per side, normal loads times ``cos(pitch)``). A fitted ``grade``
effect says how the robot responds to the logged pitch (``grade_k`` times it); when it is
in the model it supplies those two terms itself (as in prediction, where the base model is
flat), so ``grade_k = 1`` is the chapter's grade and ``grade_k != 1`` scales it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import power as PW
from .backend import is_symbolic
from .dynamics import Contact, EVEN_LOADS, inverse_dynamics, resistance_torques
from .effect_api import STEADY, StepContext, effect_params, has_hook
from .effects import apply_electrical, combined_loads, extra_torques
from .effects_grade import Grade
from .errors import InputError
from .friction import DEFAULT_QUADRATURE, FrictionLaw, Quadrature
from .params import PARAMETER_SPEC, Terrain, Vehicle


def _is_grade(e: Any) -> bool:
    return isinstance(e, Grade)


def effect_values(effects: Sequence[Any], values: Mapping[str, float] | None, vehicle: Vehicle, terrain: Terrain) -> dict[str, float]:
    """Every parameter value the hooks read: the chapter's symbols, then the effects' defaults, then ``values``.

    Parameters
    ----------
    effects : sequence of effects
    values : mapping of str to float, optional
        Effect parameter values (fitted), in their units.
    vehicle, terrain : Vehicle, Terrain

    Returns
    -------
    dict of str to float
    """
    full = {k: float(getattr(vehicle, k)) for k in PARAMETER_SPEC if hasattr(vehicle, k)}
    full.update({k: float(getattr(terrain, k)) for k in PARAMETER_SPEC if hasattr(terrain, k)})
    full.update({k: p.value for k, p in effect_params(effects).items()})
    full.update(dict(values or {}))
    return full


def steady_wheels(
    vehicle: Vehicle,
    terrain: Terrain,
    omega_l: Any,
    omega_r: Any,
    *,
    pitch: Any = 0.0,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
    law: FrictionLaw = "exponential",
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    reported: bool = False,
    resistance: Callable[[Any, Any, Any, Any], tuple[Any, Any]] | None = None,
) -> tuple[PW.MotorState, PW.MotorState]:
    """Each motor's steady state at constant wheel speeds with the effects' hooks applied.

    :func:`wheel_states` at zero wheel acceleration (eq 48 with the effects).

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's parameters (fitted values applied).
    omega_l, omega_r : array_like (N,) or CasADi scalar
        Wheel speeds [rad/s].
    pitch : array_like (N,) or CasADi scalar
        Grade along the heading [rad], nose-up positive.
    effects : sequence of effects
        The model's effects, applied in order.
    values : mapping of str to float, optional
        Their parameter values (defaults: each parameter's ``value``).
    law, quadrature : FrictionLaw, Quadrature
        Friction law and quadrature of the resistance.
    reported : bool
        Also apply reporting-only effects (what a drive's log would record); by default
        only the effects that change what the motors draw.
    resistance : callable, optional
        ``resistance(omega_l, omega_r, pitch, loads) -> (tau_l, tau_r)``: the chapter's
        resistance under a load split (e.g. the planner's tabulated
        ``FastModel.resistance_loads``), used instead of the quadrature.

    Returns
    -------
    left, right : MotorState
        ``tau`` [N m] (required wheel torque), ``omega`` [rad/s], ``i`` [A], ``U`` [V],
        ``P = U i`` [W]; numpy arrays (N,) or CasADi expressions.
    """
    return wheel_states(vehicle, terrain, omega_l, omega_r, 0.0, 0.0, pitch=pitch, effects=effects, values=values, law=law,
                        quadrature=quadrature, reported=reported, resistance=resistance)


def wheel_states(
    vehicle: Vehicle,
    terrain: Terrain,
    omega_l: Any,
    omega_r: Any,
    domega_l: Any = 0.0,
    domega_r: Any = 0.0,
    *,
    pitch: Any = 0.0,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
    law: FrictionLaw = "exponential",
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    reported: bool = False,
    resistance: Callable[[Any, Any, Any, Any], tuple[Any, Any]] | None = None,
) -> tuple[PW.MotorState, PW.MotorState]:
    """Each motor's state at wheel speeds and accelerations with the effects' hooks applied.

    ``loads`` -> resistance (eqs 20-25) -> ``M domega + tau_Res + G(pitch)`` (eq 26) ->
    ``torques`` -> current and voltage (eqs 36, 27) -> ``electrical``; ``P = U i``. The
    points carry no history: a time-dependent effect is at its equilibrium (``STEADY``).

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
    omega_l, omega_r : array_like (N,) or CasADi scalar
        Wheel speeds [rad/s].
    domega_l, domega_r : array_like (N,) or float or CasADi scalar
        Wheel accelerations [rad/s^2].
    pitch, effects, values, law, quadrature, reported, resistance
        As :func:`steady_wheels`.

    Returns
    -------
    left, right : MotorState
    """
    symbolic = any(is_symbolic(a) for a in (omega_l, omega_r, pitch, domega_l, domega_r))
    if symbolic:
        wl, wr, th, al, ar = omega_l, omega_r, pitch, domega_l, domega_r
        zero: Any = 0.0
    else:
        wl, wr, th, al, ar = (a.ravel() for a in np.broadcast_arrays(*(np.asarray(x, float) for x in (omega_l, omega_r, pitch, domega_l, domega_r))))
        zero = np.zeros(wl.shape)
    fx = [e for e in effects if reported or not getattr(e, "reporting_only", False)]
    if not fx:
        res = None if resistance is None else resistance(wl, wr, th, EVEN_LOADS)
        tl, tr = inverse_dynamics(wl, wr, al, ar, vehicle, terrain, contact=Contact(pitch=th, law=law, quadrature=quadrature), resistance=res)
        return PW.motor_state(tl, wl, vehicle), PW.motor_state(tr, wr, vehicle)
    vals = effect_values(fx, values, vehicle, terrain)
    # no history here: a time-dependent effect is at its equilibrium (STEADY)
    ctx = StepContext(zero, wl, wr, al, ar, th, vehicle, terrain, {STEADY: True})
    loads = combined_loads(fx, ctx, vals)
    # a fitted grade effect supplies gravity and the cos(pitch) loads itself (module doc)
    base_pitch: Any = 0.0 if any(_is_grade(e) for e in fx) else th
    if resistance is not None:
        res = resistance(wl, wr, base_pitch, loads)
    else:
        res = resistance_torques(wl, wr, vehicle, terrain, contact=Contact(pitch=base_pitch, law=law, loads=loads, quadrature=quadrature))
    tl, tr = inverse_dynamics(wl, wr, al, ar, vehicle, terrain, contact=Contact(pitch=base_pitch), resistance=res)
    dl, dr = extra_torques(fx, ctx, vals)
    tl, tr = tl + dl, tr + dr
    i_l, i_r = PW.current(tl, vehicle), PW.current(tr, vehicle)
    u_l, u_r = PW.voltage(tl, wl, vehicle), PW.voltage(tr, wr, vehicle)
    i_l, i_r, u_l, u_r = apply_electrical(fx, ctx, vals, i_l, i_r, u_l, u_r)
    if not symbolic:
        n = wl.shape
        tl, tr, i_l, i_r, u_l, u_r = (np.broadcast_to(np.asarray(a, float), n) for a in (tl, tr, i_l, i_r, u_l, u_r))
    return (PW.motor_state(tl, wl, vehicle, i=i_l, U=u_l, P=u_l * i_l), PW.motor_state(tr, wr, vehicle, i=i_r, U=u_r, P=u_r * i_r))


def with_effects(vehicle: Vehicle, terrain: Terrain, omega_l: Any, omega_r: Any, domega_l: Any, domega_r: Any, pitch: Any,
                 tau_l: Any, tau_r: Any, effects: Sequence[Any], values: Mapping[str, float] | None) -> tuple[PW.MotorState, PW.MotorState]:
    """The motors' states from given wheel torques with the effects' torques and electrical hooks.

    numpy or CasADi alike.

    For a caller that has the required torques already (the velocity profile's NLP, the dense
    check of a profile): ``tau + torques`` -> current and voltage -> ``electrical``,
    ``P = U i``. ``loads`` hooks are not applied here (the caller's friction is given):
    :func:`refuse_loads` says so first.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The terrain the hooks see (its ``c_rr`` for side-asymmetry, rolling-speed).
    omega_l, omega_r, domega_l, domega_r, pitch : array_like or CasADi expression
        Wheel speeds [rad/s], accelerations [rad/s^2] and grade [rad].
    tau_l, tau_r : array_like or CasADi expression
        The chapter's required wheel torques [N m].
    effects : sequence of effects
        Reporting-only ones are left out.
    values : mapping of str to float, optional

    Returns
    -------
    left, right : MotorState
    """
    fx = [e for e in effects if not getattr(e, "reporting_only", False)]
    if not fx:
        return PW.motor_state(tau_l, omega_l, vehicle), PW.motor_state(tau_r, omega_r, vehicle)
    vals = effect_values(fx, values, vehicle, terrain)
    ctx = StepContext(0.0 * omega_l, omega_l, omega_r, domega_l, domega_r, pitch, vehicle, terrain, {STEADY: True})
    dl, dr = extra_torques(fx, ctx, vals)
    tl, tr = tau_l + dl, tau_r + dr
    i_l, i_r = PW.current(tl, vehicle), PW.current(tr, vehicle)
    u_l, u_r = PW.voltage(tl, omega_l, vehicle), PW.voltage(tr, omega_r, vehicle)
    i_l, i_r, u_l, u_r = apply_electrical(fx, ctx, vals, i_l, i_r, u_l, u_r)
    return (PW.motor_state(tl, omega_l, vehicle, i=i_l, U=u_l, P=u_l * i_l), PW.motor_state(tr, omega_r, vehicle, i=i_r, U=u_r, P=u_r * i_r))


def refuse_loads(effects: Sequence[Any], where: str) -> None:
    """Refuse effects that change the normal loads (or the grade) where the friction is given.

    Parameters
    ----------
    effects : sequence of effects
    where : str
        The stage (named in the message).

    Raises
    ------
    InputError
    """
    bad = [e.name for e in effects if not getattr(e, "reporting_only", False) and (has_hook(e, "loads") or _is_grade(e))]
    if bad:
        raise InputError(f"effects {', '.join(bad)} change the normal loads or the grade, which {where} takes as data per node; "
                         "plan, check and steady include them: leave them out here", param="effects")


def require_casadi(effects: Sequence[Any], vehicle: Vehicle, terrain: Terrain, values: Mapping[str, float] | None = None,
                   where: str = "profile") -> None:
    """Refuse effects whose hooks cannot build CasADi expressions.

    Each hook is called once with CasADi scalars for the wheel speeds and the pitch; a hook
    that raises (numpy functions on a CasADi symbol) or returns something CasADi cannot use
    is an ``InputError`` naming the effect and the hook, never a silently dropped effect.

    Parameters
    ----------
    effects : sequence of effects
    vehicle, terrain : Vehicle, Terrain
    values : mapping of str to float, optional
        The effects' values.
    where : str
        The stage that needs CasADi (named in the message).

    Raises
    ------
    InputError
    """
    import casadi as ca

    w = ca.SX.sym("w", 3)
    for e in effects:
        try:
            left, right = steady_wheels(vehicle, terrain, w[0], w[1], pitch=w[2], effects=[e], values=values, reported=True)
            ca.Function("check", [w], [left.P, right.P, left.i, right.i])
        except Exception as err:  # numpy on a symbol raises, or turns it into NaN (checked_output)  # a user's hook: say which and why on one line
            hooks = [h for h in ("loads", "torques", "electrical") if has_hook(e, h)]
            raise InputError(
                f"effect {getattr(e, 'name', e)!r}: its {'/'.join(hooks)} hook cannot build CasADi expressions ({type(err).__name__}: "
                f"{str(err).splitlines()[0] if str(err) else ''}); {where} optimises with CasADi: write the hook with arithmetic and "
                "skidsteer.model.backend.backend_of(x) operations (tanh, where, cos) instead of numpy functions, or leave the effect out",
                param="effects") from None


@dataclass(frozen=True)
class DriveModel:
    """One vehicle on one terrain with its effects, the model a comparison or fit evaluates.

    A log comparison, a fit, an experiment design or a simulation takes one of these in
    place of a ``vehicle, terrain, effects, values`` tail of arguments.

    Attributes
    ----------
    vehicle : Vehicle
    terrain : Terrain
    effects : tuple of effects
        Effects in the order their hooks apply.
    values : dict of str to float
        The effects' parameter values (missing ones take each parameter's default).
    law : str
        Friction law (``"exponential"`` shear stress or ``"coulomb"``, eq 24).
    """

    vehicle: Vehicle
    terrain: Terrain
    effects: tuple[Any, ...] = ()
    values: Mapping[str, float] = field(default_factory=dict)
    law: FrictionLaw = "exponential"

    def replace(self, **changes: Any) -> "DriveModel":
        """A copy with some fields changed (``dataclasses.replace``).

        Parameters
        ----------
        **changes
            ``vehicle``, ``terrain``, ``effects``, ``values`` or ``law``.

        Returns
        -------
        DriveModel
        """
        return replace(self, **changes)


@dataclass(frozen=True)
class RobotModel:
    """The robot a calibration describes: vehicle, terrains, effects with values, uncertainty.

    Attributes
    ----------
    vehicle : Vehicle
        The vehicle with the fitted vehicle values.
    terrains : dict of str to Terrain
        Terrains by name with the fitted values applied to the calibrated one(s).
    effects : tuple of effects
        The fitted effects, in the file's order.
    values : dict of str to float
        The effects' parameter values.
    calibrated : tuple of str
        Names of the terrains the calibration was fitted on (others are outside its
        coverage).
    uncertainty : object or None
        The calibration's ``[uncertainty]`` (``model.uncertainty``), when recorded.
    law : str
        Friction law.
    source : str or None
        The parameter file it was read from.
    """

    vehicle: Vehicle
    terrains: Mapping[str, Terrain] = field(default_factory=dict)
    effects: tuple[Any, ...] = ()
    values: Mapping[str, float] = field(default_factory=dict)
    calibrated: tuple[str, ...] = ()
    uncertainty: Any = None
    law: FrictionLaw = "exponential"
    source: str | None = None

    @property
    def drawing_effects(self) -> tuple[Any, ...]:
        """The effects that change what the motors draw (all but the reporting-only ones)."""
        return tuple(e for e in self.effects if not getattr(e, "reporting_only", False))

    @property
    def reporting_effects(self) -> tuple[Any, ...]:
        """The effects that change only what the drive reports (left out of energy)."""
        return tuple(e for e in self.effects if getattr(e, "reporting_only", False))

    def steady_wheels(self, terrain: Terrain, omega_l: Any, omega_r: Any, pitch: Any = 0.0, *, reported: bool = False) -> tuple[PW.MotorState, PW.MotorState]:
        """Each motor's steady state on ``terrain`` with the model's effects (:func:`steady_wheels`).

        Parameters
        ----------
        terrain : Terrain
        omega_l, omega_r : array_like (N,) or CasADi scalar
            Wheel speeds [rad/s].
        pitch : array_like (N,) or CasADi scalar
            Grade along the heading [rad].
        reported : bool
            Also apply the reporting-only effects.

        Returns
        -------
        left, right : MotorState
        """
        return steady_wheels(self.vehicle, terrain, omega_l, omega_r, pitch=pitch, effects=self.effects, values=self.values, law=self.law,
                             reported=reported)

    def describe(self) -> dict[str, Any]:
        """The model as a JSON-ready dict.

        Returns
        -------
        dict
            ``vehicle``, ``terrains``, ``calibrated``, ``effects`` (in energy),
            ``reporting_only`` (left out of energy) and ``values``.
        """
        return {"vehicle": self.vehicle.name, "terrains": list(self.terrains), "calibrated": list(self.calibrated),
                "effects": [e.name for e in self.drawing_effects], "reporting_only": [e.name for e in self.reporting_effects],
                "values": {k: float(v) for k, v in self.values.items()}, "source": self.source}


__all__ = ["DriveModel", "RobotModel", "steady_wheels", "wheel_states", "with_effects", "refuse_loads", "require_casadi", "effect_values"]
