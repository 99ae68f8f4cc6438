"""Effects of the wheels on the ground the chapter's friction leaves out: a speed-proportional
loss, rolling resistance that grows with speed, and sides that roll unequally. Each adds a
resistance torque per side (the ``torques`` hook)."""

from __future__ import annotations

from typing import Any, Mapping

from .effect_api import EffectBase, StepContext, as_array, param, rolling_torque, smooth_sign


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
        return c * as_array(ctx.omega_l), c * as_array(ctx.omega_r)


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
            w = as_array(w)
            out.append(tr * k * (r * w) ** 2 * smooth_sign(w))
        return out[0], out[1]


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
        return -d * smooth_sign(ctx.omega_l), d * smooth_sign(ctx.omega_r)


__all__ = ["Viscous", "RollingSpeed", "SideAsymmetry"]
