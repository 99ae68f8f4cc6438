"""Effects inside the motors (the ``electrical`` hook, and ``advance`` for a state): winding
resistance rising with heat, a generating motor's efficiency, and no-load currents."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from .backend import backend_of, is_symbolic
from .effect_api import STEADY, EffectBase, StepContext, as_array, param, smooth_sign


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
    from scipy.signal import lfilter  # scipy only when a log is filtered (start-up)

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
            i, w = as_array(i), as_array(w)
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
        dl, dr = i0 * smooth_sign(ctx.omega_l), i0 * smooth_sign(ctx.omega_r)
        return i_l + dl, i_r + dr, u_l + R * dl, u_r + R * dr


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
        dl, dr = values["i_0l"] * smooth_sign(ctx.omega_l), values["i_0r"] * smooth_sign(ctx.omega_r)
        return i_l + dl, i_r + dr, u_l + R * dl, u_r + R * dr


__all__ = ["WindingTemperature", "causal_lowpass", "RegenEfficiency", "NoLoadCurrent", "SideNoLoadCurrent"]
