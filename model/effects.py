"""A library of candidate physical effects that the chapter's model leaves out, and the way a
user adds one of their own.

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

    from skidsteer.model.effects import EffectBase, param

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

import numpy as np

from .backend import backend_of, is_symbolic
from .dynamics import EVEN_LOADS, Loads, gravity_torques, rolling_resistance
from .kinematics import body_velocity
from .effect_api import STEADY, EffectBase, StepContext, checked_output, effect_params, has_hook
from .errors import InputError, SkidsteerError
from .params import G, Parameter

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


def _arr(x: Any) -> Any:
    """``x`` as a float array, or unchanged when it is a CasADi expression (the hooks build
    CasADi expressions through the model's back end: ``skidsteer.model.backend``)."""
    return x if is_symbolic(x) else np.asarray(x, float)


def _sgn(x: Any) -> Any:
    x = _arr(x)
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


# ---------------------------------------------------------------------------------------
# The library


class Grade(EffectBase):
    """Gravity along the heading from the logged pitch: the ground is not flat.

    The chapter's model (and the one-step predictor's base model) is flat; this effect adds
    the grade as ``model.dynamics`` does: with the grade ``theta = k pitch``, each side gets
    the gravity torque ``dtau = r m g sin(theta) / 2`` [N m] (``torques``), and every normal
    load, hence the sliding friction and the rolling resistance, is scaled by ``cos(theta)``
    (``loads``).

    Attributes
    ----------
    params : dict of str to Parameter
        ``grade_k`` [1], in [0, 3] (typical 1): scale of the logged pitch ``pitch`` [rad]
        (1: the IMU's pitch is the grade).
    """

    name = "grade"
    explain = "the ground is not flat: gravity along the heading from the logged pitch"
    physics = (
        "the grade is k times the logged pitch: dtau = r m g sin(k pitch) / 2 per side, and every "
        "normal load (sliding friction, rolling resistance) times cos(k pitch), as in model.dynamics"
    )
    params = {"grade_k": param(1.0, "1", 0.0, 3.0, "scale of the logged pitch (1: the IMU's pitch is the grade)")}
    typical = {"grade_k": 1.0}

    def torques(self, ctx: StepContext, values: Mapping[str, float]) -> tuple[Any, Any]:
        # the base model is flat (predict.one_step): this is the only place the pitch acts
        g, _ = gravity_torques(ctx.vehicle, values["grade_k"] * _arr(ctx.pitch))
        return g, g

    def loads(self, ctx: StepContext, values: Mapping[str, float]) -> Loads:
        th = values["grade_k"] * _arr(ctx.pitch)
        c = backend_of(th).cos(th)
        return Loads(*(getattr(EVEN_LOADS, k) * c for k in ("front_left", "rear_left", "front_right", "rear_right")))


class Viscous(EffectBase):
    """A speed-proportional loss at each side's wheels (bearings, gearbox oil, tyre damping).

    Adds ``dtau_s = c omega_s`` [N m] to the resistance torque of side ``s`` (``torques``),
    ``omega_s`` the wheel speed [rad/s].

    Attributes
    ----------
    params : dict of str to Parameter
        ``visc_c`` [N m s/rad], in [0, 5] (typical 0.25): the viscous coefficient ``c`` at
        the wheel.
    """

    name = "viscous"
    explain = "a speed-proportional loss at each side's wheels (bearings, gearbox oil, tyre damping)"
    physics = "dtau = c omega per side"
    params = {"visc_c": param(0.02, "N m s/rad", 0.0, 5.0, "viscous coefficient at the wheel")}
    typical = {"visc_c": 0.25}

    def torques(self, ctx: StepContext, values: Mapping[str, float]) -> tuple[Any, Any]:
        c = values["visc_c"]
        return c * _arr(ctx.omega_l), c * _arr(ctx.omega_r)


class RollingSpeed(EffectBase):
    """Rolling resistance growing with the square of the wheel's ground speed (tyre hysteresis).

    The chapter's rolling resistance ``f_r = c_rr m g / 2`` per side becomes
    ``f_r (1 + k (r omega)^2)``: the effect adds ``dtau = r f_r k (r omega)^2 sign(omega)``
    [N m] per side (``torques``; ``sign`` smoothed over ``SIGN_SPEED`` rad/s).

    Attributes
    ----------
    params : dict of str to Parameter
        ``crr_v2`` [s^2/m^2], in [0, 50] (typical 2): ``k``, the relative growth of the
        rolling resistance per (m/s)^2 of wheel ground speed ``r omega``.
    """

    name = "rolling-speed"
    explain = "rolling resistance growing with the square of the wheel's ground speed (tyre hysteresis)"
    physics = "f_r = c_rr m g/2 (1 + k (r omega)^2) sign(omega) per side"
    params = {"crr_v2": param(0.1, "s^2/m^2", 0.0, 50.0, "relative growth of rolling resistance per (m/s)^2")}
    typical = {"crr_v2": 2.0}

    def torques(self, ctx: StepContext, values: Mapping[str, float]) -> tuple[Any, Any]:
        k, r, tr = values["crr_v2"], ctx.vehicle.r, rolling_torque(ctx)
        out = []
        for w in (ctx.omega_l, ctx.omega_r):
            w = _arr(w)
            out.append(tr * k * (r * w) ** 2 * _sgn(w))
        return out[0], out[1]


def _patch_arm(ctx: StepContext) -> float:
    """Distance [m] from the centre to the centroid of a front (or rear) patch: (L + C)/4."""
    return (ctx.vehicle.L + ctx.vehicle.C) / 4.0


class LoadSplit(EffectBase):
    """Unequal front and rear normal loads: the centre of gravity is ahead of (or behind) the centre.

    With the patch centroids at ``+-(L + C)/4`` from the centre, a CG ``dy`` forward puts
    the share ``1/2 + 2 dy / (L + C)`` of the weight on the front patches and the rest on
    the rear ones, equal left and right (``loads``).

    Attributes
    ----------
    params : dict of str to Parameter
        ``cg_dy`` [m], in [-0.1, 0.1] (typical 0.05): the CG's offset ``dy`` forward of the
        centre.
    """

    name = "load-split"
    explain = "front and rear normal loads are not equal: the centre of gravity is ahead of (or behind) the centre"
    physics = "front share of the weight = 1/2 + 2 dy / (L + C) (patch centroids at +-(L + C)/4), rear the rest"
    params = {"cg_dy": param(0.0, "m", -0.1, 0.1, "CG offset forward of the centre")}
    typical = {"cg_dy": 0.05}

    def loads(self, ctx: StepContext, values: Mapping[str, float]) -> Loads:
        front = 0.5 + values["cg_dy"] / (2.0 * _patch_arm(ctx))
        if is_symbolic(ctx.omega_l):  # one CasADi operating point: the shares are numbers
            f, r = front / 2.0, (1.0 - front) / 2.0
            return Loads(front_left=f, rear_left=r, front_right=f, rear_right=r)
        n = np.shape(ctx.omega_l)
        f = np.full(n, front / 2.0)
        r = np.full(n, (1.0 - front) / 2.0)
        return Loads(front_left=f, rear_left=r, front_right=f, rear_right=r)


class LoadTransfer(EffectBase):
    """Normal load shifting with acceleration: rearward when speeding up, outward in a turn.

    With the CG at height ``h``, the body's acceleration ``a_x`` [m/s^2] and the centripetal
    acceleration ``v yaw_rate`` (eq 3, from the wheel speeds and accelerations) shift the
    loads: front share ``1/2 - h a_x / (g (L + C)/2)``, right share
    ``1/2 + h v yaw_rate / (g B)``; each patch gets the product of its two shares
    (``loads``).

    Attributes
    ----------
    params : dict of str to Parameter
        ``cg_h`` [m], in [0, 0.6] (typical 0.25): the height ``h`` of the centre of gravity
        above the ground.
    """

    name = "load-transfer"
    explain = "normal load shifts with acceleration: rearward when speeding up, outward in a turn (CG height)"
    physics = "front share = 1/2 - h a_x / (g (L+C)/2); right share = 1/2 + h v yaw_rate / (g B)"
    params = {"cg_h": param(0.05, "m", 0.0, 0.6, "height of the centre of gravity above the ground")}
    typical = {"cg_h": 0.25}

    def loads(self, ctx: StepContext, values: Mapping[str, float]) -> Loads:
        v, t = ctx.vehicle, ctx.terrain
        h = values["cg_h"]
        wl, wr = _arr(ctx.omega_l), _arr(ctx.omega_r)
        a_x, _ = body_velocity(_arr(ctx.domega_l), _arr(ctx.domega_r), v.r, v.B, t.alpha)
        speed, yaw = body_velocity(wl, wr, v.r, v.B, t.alpha)  # eq (3)
        front = 0.5 - h * a_x / (G * 2.0 * _patch_arm(ctx))
        right = 0.5 + h * speed * yaw / (G * v.B)
        left = 1.0 - right
        return Loads(front_left=left * front, rear_left=left * (1 - front), front_right=right * front, rear_right=right * (1 - front))


class WindingTemperature(EffectBase):
    """Armature resistance rising as the windings heat up (first-order thermal lag).

    The heat state ``T`` [W] of each side is the copper loss ``R_e i^2`` through a
    first-order low-pass of time constant ``tau_th`` (``dT/dt = (R_e i^2 - T) / tau_th``),
    and the resistance is ``R = R_e (1 + k T)``: the terminal voltage grows by
    ``R_e k T i`` [V] (``electrical``). Over a log ``T`` is computed causally from the
    logged currents (:func:`causal_lowpass`); in the simulator it is a state advanced each
    step (``advance``).

    Attributes
    ----------
    params : dict of str to Parameter
        ``wt_k`` [1/W], in [0, 0.5] (typical 0.03): ``k``, the relative rise of ``R_e`` per
        watt of steady copper loss; ``wt_tau`` [s], in [1, 3600] (typical 20, fixed in a
        fit unless freed): the thermal time constant ``tau_th``.
    """

    name = "winding-temperature"
    explain = "the armature resistance rises as the windings heat up with I^2 t (first-order thermal lag)"
    physics = "R = R_e (1 + k T), dT/dt = (R_e i^2 - T) / tau_th (T in watts of copper loss, filtered)"
    params = {
        "wt_k": param(0.002, "1/W", 0.0, 0.5, "relative rise of R_e per watt of steady copper loss"),
        "wt_tau": param(20.0, "s", 1.0, 3600.0, "thermal time constant of the winding", vary=False),
    }
    typical = {"wt_k": 0.03, "wt_tau": 20.0}

    def advance(self, memory: dict, dt: float, values: Mapping[str, float], vehicle: Any, i_l: float, i_r: float) -> None:
        a = 1.0 - math.exp(-dt / values["wt_tau"])
        for side, i in (("l", i_l), ("r", i_r)):
            key = "wt_heat_" + side
            x = memory.get(key, 0.0)
            memory[key] = x + a * (vehicle.R_e * i * i - x)

    def heat(self, ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any) -> tuple[Any, Any]:
        """Filtered copper loss [W] of each side, causal over the log.

        Parameters
        ----------
        ctx : StepContext
            The samples; ``ctx.extra["memory"]`` (the simulator's state) is used when
            present; at steady operating points (``ctx.extra[STEADY]``, or CasADi currents)
            the equilibrium ``R_e i^2`` of the held current; else the logged currents
            ``ctx.extra["i_l"]``, ``ctx.extra["i_r"]``.
        values : mapping of str to float
            Parameter values (``wt_tau`` [s] is read).
        i_l, i_r : ndarray (N,)
            Model currents [A], used when the log has no currents.

        Returns
        -------
        heat_l, heat_r : ndarray (N,) or float
            The heat state ``T`` [W] of each side.
        """
        mem = ctx.extra.get("memory") if ctx.extra else None
        if mem is not None:
            return mem.get("wt_heat_l", 0.0), mem.get("wt_heat_r", 0.0)
        if (ctx.extra and ctx.extra.get(STEADY)) or is_symbolic(i_l) or is_symbolic(i_r):
            # steady operating points (planning, profiles): the low-pass's equilibrium at a
            # held current, T = R_e i^2 (a route long against tau_th, and the conservative end)
            R = ctx.vehicle.R_e
            return R * i_l * i_l, R * i_r * i_r
        t = np.asarray(ctx.t, float)
        il = np.asarray(ctx.extra.get("i_l", i_l), float)
        ir = np.asarray(ctx.extra.get("i_r", i_r), float)
        if il.shape != t.shape:
            il, ir = np.asarray(i_l, float), np.asarray(i_r, float)
        R, tau = ctx.vehicle.R_e, values["wt_tau"]
        # a fit varies wt_k, not the heating history: keep the last few histories
        key = (tau, R, t.size, float(t[0]) if t.size else 0.0, float(t[-1]) if t.size else 0.0, float(il @ il), float(ir @ ir))
        cache = self.__dict__.setdefault("_heat_cache", {})
        if key not in cache:
            if len(cache) > 16:
                cache.clear()
            cache[key] = (causal_lowpass(t, R * il * il, tau), causal_lowpass(t, R * ir * ir, tau))
        return cache[key]

    def electrical(self, ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any, u_l: Any, u_r: Any) -> tuple[Any, Any, Any, Any]:
        hl, hr = self.heat(ctx, values, i_l, i_r)
        dR = ctx.vehicle.R_e * values["wt_k"]
        return i_l, i_r, u_l + dR * hl * i_l, u_r + dR * hr * i_r


def causal_lowpass(t: np.ndarray, x: np.ndarray, tau: float) -> np.ndarray:
    """First-order low-pass ``tau dy/dt = x - y`` of a sampled signal, started at zero.

    Exact for ``x`` linear between samples (a first-order hold, also across gaps where
    samples were dropped); ``y[k]`` depends on ``x[0..k]`` only (causal).

    Parameters
    ----------
    t : ndarray (N,)
        Sample times [s], increasing.
    x : ndarray (N,)
        The signal (any unit).
    tau : float
        Time constant [s], positive.

    Returns
    -------
    ndarray (N,)
        The filtered signal, in the unit of ``x``.
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    out = np.zeros_like(x)
    if x.size < 2:
        return out
    dt = np.diff(t)
    dt_typ = float(np.median(dt))
    # logged times carry a few digits only: steps within 0.1 % of the typical one are equal
    dt = np.where(np.abs(dt - dt_typ) <= 1e-3 * dt_typ, dt_typ, dt)
    # y[k+1] = e y[k] + (1 - e - beta) x[k] + beta x[k+1], e = exp(-dt/tau),
    # beta = 1 - tau/dt (1 - e): the exact response to a ramp from x[k] to x[k+1]
    e = np.exp(-dt / tau)
    beta = 1.0 - tau / dt * (1.0 - e)
    breaks = np.flatnonzero(dt != dt_typ)
    from scipy.signal import lfilter

    e0 = math.exp(-dt_typ / tau)
    b0 = 1.0 - tau / dt_typ * (1.0 - e0)
    y = 0.0
    start = 0
    # runs of typical steps are filtered in one call; the loop is over the other steps only
    for k in list(breaks) + [dt.size]:
        if k > start:
            zi = [(1.0 - e0 - b0) * x[start] + e0 * y]
            seg, _ = lfilter([b0, 1.0 - e0 - b0], [1.0, -e0], x[start + 1 : k + 1], zi=zi)
            out[start + 1 : k + 1] = seg
            y = seg[-1]
        if k < dt.size:
            y = e[k] * y + (1.0 - e[k] - beta[k]) * x[k] + beta[k] * x[k + 1]
            out[k + 1] = y
            start = k + 1
    return out


class RegenEfficiency(EffectBase):
    """A generating motor's efficiency multiplies the mechanical power instead of dividing it.

    The chapter's current ``i = tau / (K_T gear eta)`` holds for either sign of the power;
    while a motor generates (``tau omega < 0``) this effect reports
    ``i = tau eta_g / (K_T gear)`` instead, i.e. the model's current times ``eta eta_g``,
    and the voltage changes by ``R_e`` times the current's change (``electrical``).

    Attributes
    ----------
    params : dict of str to Parameter
        ``eta_gen`` [1], in [0.05, 2] (typical 0.6): ``eta_g``, the efficiency of a
        generating motor; ``1/eta`` reproduces the chapter (the bound above 1 keeps the
        chapter's model nested for model selection).
    """

    name = "regen-efficiency"
    smooth = False  # a hard switch at i omega = 0
    explain = "when a motor generates, its efficiency multiplies the mechanical power instead of dividing it"
    physics = "i = tau eta_g / (K_T gear) when tau omega < 0 (the chapter: i = tau / (K_T gear eta))"
    # the upper bound 2 > 1/eta lets the fit reproduce the chapter's model (nested models
    # for the model selection); a physical generating efficiency is below 1
    params = {"eta_gen": param(0.76, "1", 0.05, 2.0, "efficiency of a generating motor (1/eta reproduces the chapter)")}
    typical = {"eta_gen": 0.6}

    def electrical(self, ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any, u_l: Any, u_r: Any) -> tuple[Any, Any, Any, Any]:
        eta, R = ctx.vehicle.eta, ctx.vehicle.R_e
        k = eta * values["eta_gen"]
        out = []
        for w, i, u in ((ctx.omega_l, i_l, u_l), (ctx.omega_r, i_r, u_r)):
            i, w = _arr(i), _arr(w)
            gen = i * w < 0
            i2 = backend_of(i, w).where(gen, i * k, i)
            out += [i2, u + R * (i2 - i)]
        return out[0], out[2], out[1], out[3]


class NoLoadCurrent(EffectBase):
    """A running motor draws a constant current even unloaded (brush and bearing friction).

    Adds ``i_0 sign(omega)`` [A] to each side's current and ``R_e i_0 sign(omega)`` [V] to
    its voltage (``electrical``; ``sign`` smoothed over ``SIGN_SPEED`` rad/s).

    Attributes
    ----------
    params : dict of str to Parameter
        ``i_0`` [A], in [0, 5] (typical 0.4): the no-load current of a running motor.
    """

    name = "no-load-current"
    explain = "a running motor draws a constant current even unloaded (brush and bearing friction inside the motor)"
    physics = "i = i_model + i_0 sign(omega), U = U_model + R_e i_0 sign(omega)"
    params = {"i_0": param(0.05, "A", 0.0, 5.0, "no-load current of a running motor")}
    typical = {"i_0": 0.4}

    def electrical(self, ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any, u_l: Any, u_r: Any) -> tuple[Any, Any, Any, Any]:
        i0, R = values["i_0"], ctx.vehicle.R_e
        dl, dr = i0 * _sgn(ctx.omega_l), i0 * _sgn(ctx.omega_r)
        return i_l + dl, i_r + dr, u_l + R * dl, u_r + R * dr


class SideAsymmetry(EffectBase):
    """Left and right roll unequally: (1 - k) and (1 + k) times the chapter's rolling resistance.

    With the flat-ground rolling torque ``tau_rr = r c_rr m g / 2`` [N m] of one side, adds
    ``-k tau_rr sign(omega_l)`` on the left and ``+k tau_rr sign(omega_r)`` on the right
    (``torques``): tyres of unequal pressure, a dragging brake.

    Attributes
    ----------
    params : dict of str to Parameter
        ``asym_k`` [1], in [-0.9, 0.9] (typical 0.3): ``k``, the relative difference of the
        rolling resistance, right minus left.
    """

    name = "side-asymmetry"
    explain = "left and right differ: the right side rolls (1 + k) times and the left (1 - k) times as hard (tyres, a dragging brake)"
    physics = "dtau_l = -k r c_rr m g/2 sign(omega_l), dtau_r = +k r c_rr m g/2 sign(omega_r)"
    params = {"asym_k": param(0.0, "1", -0.9, 0.9, "relative difference of the rolling resistance, right minus left")}
    typical = {"asym_k": 0.3}

    def torques(self, ctx: StepContext, values: Mapping[str, float]) -> tuple[Any, Any]:
        d = values["asym_k"] * rolling_torque(ctx)
        return -d * _sgn(ctx.omega_l), d * _sgn(ctx.omega_r)


class SideNoLoadCurrent(EffectBase):
    """Each side's motor has its own no-load current.

    Adds ``i_0s sign(omega_s)`` [A] to side ``s``'s current and ``R_e i_0s sign(omega_s)``
    [V] to its voltage, ``s = l, r`` (``electrical``). Why: on straight BorealTC runs the
    Husky's right motor draws about 1 A more than the left at every speed on every terrain
    (docs/measurements.md), which neither the chapter's symmetric model nor one shared
    no-load current (``no-load-current``) can produce; two motors with unequal
    brush/bearing friction do exactly that.

    Attributes
    ----------
    params : dict of str to Parameter
        ``i_0l``, ``i_0r`` [A], in [0, 5] (typical 0.3, 0.7): the no-load currents of the
        left and right motors.
    """

    name = "side-no-load-current"
    explain = "each side's motor draws its own constant current when running (unequal internal friction of the two motors)"
    physics = "i_s = i_model,s + i_0s sign(omega_s), U_s = U_model,s + R_e i_0s sign(omega_s), s = l, r"
    params = {
        "i_0l": param(1.0, "A", 0.0, 5.0, "no-load current of the left motor"),
        "i_0r": param(1.0, "A", 0.0, 5.0, "no-load current of the right motor"),
    }
    typical = {"i_0l": 0.3, "i_0r": 0.7}

    def electrical(self, ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any, u_l: Any, u_r: Any) -> tuple[Any, Any, Any, Any]:
        R = ctx.vehicle.R_e
        dl, dr = values["i_0l"] * _sgn(ctx.omega_l), values["i_0r"] * _sgn(ctx.omega_r)
        return i_l + dl, i_r + dr, u_l + R * dl, u_r + R * dr


class MotoringOnlyCurrent(EffectBase):
    """The drive reports the armature current only while its motor drives.

    Evidence (docs/measurements.md): over all 18 BorealTC runs, where the chapter's model
    predicts that a motor generates (the inner side braking in a turn), the reported
    current is 0.00 A or 0.59 A in 85-90 % of the samples whatever the predicted braking
    current; where it predicts motoring the report follows the model. A property of the
    drive's current sense, not a free-form correction. The reported current is
    ``i_s`` where ``i_s omega_s >= 0`` and ``i_gen sign(i_s)`` elsewhere; the voltage is the
    motor's and is not changed (``electrical``).

    Attributes
    ----------
    params : dict of str to Parameter
        ``i_gen`` [A], in [0, 3] (typical 0.3): the current the drive reports while its
        motor generates.
    """

    name = "motoring-only-current"
    reporting_only = True  # what the drive reports, not what the motor draws
    smooth = False
    explain = "the drive reports the motor current only while the motor drives; while it brakes (generates) the report is a small constant"
    physics = "reported i_s = i_s when i_s omega_s >= 0, else i_gen sign(i_s) (|i| = i_gen)"
    params = {"i_gen": param(0.3, "A", 0.0, 3.0, "current the drive reports while its motor generates")}
    typical = {"i_gen": 0.3}

    def electrical(self, ctx: StepContext, values: Mapping[str, float], i_l: Any, i_r: Any, u_l: Any, u_r: Any) -> tuple[Any, Any, Any, Any]:
        out = []
        for w, i in ((ctx.omega_l, i_l), (ctx.omega_r, i_r)):
            i, w = _arr(i), _arr(w)
            xp = backend_of(i, w)
            gen = i * w < 0
            out.append(xp.where(gen, values["i_gen"] * xp.sign(i), i))
        return out[0], out[1], u_l, u_r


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
            raise InputError(f"{where}: effect {e.name!r} parameter {k!r} is not a Parameter (use skidsteer.model.effects.param)")
        if not (p.min <= p.value <= p.max):
            raise InputError(f"{where}: effect {e.name!r} parameter {k!r} = {p.value} is outside its bounds [{p.min}, {p.max}]")
    from .params import PARAMETER_SPEC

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
    "EffectBase",
    "param",
    "library",
    "user_effects",
    "LIBRARY_CLASSES",
    "candidates",
    "load_effects_file",
    "parse_effect_specs",
    "combined_loads",
    "extra_torques",
    "apply_electrical",
    "causal_lowpass",
    "is_effect",
    "rolling_torque",
    "SIGN_SPEED",
    "Grade", "Viscous", "RollingSpeed", "LoadSplit", "LoadTransfer", "WindingTemperature", "RegenEfficiency", "NoLoadCurrent",
    "SideAsymmetry", "SideNoLoadCurrent", "MotoringOnlyCurrent",
]
