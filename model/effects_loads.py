"""Effects on the normal-load split over the four contact patches (the ``loads`` hook): a
centre of gravity off the centre, and load transfer under acceleration and in turns."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .backend import is_symbolic
from .dynamics import Loads
from .effect_api import EffectBase, StepContext, as_array, param
from .kinematics import body_velocity
from .params import G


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
        wl, wr = as_array(ctx.omega_l), as_array(ctx.omega_r)
        a_x, _ = body_velocity(as_array(ctx.domega_l), as_array(ctx.domega_r), v.r, v.B, t.alpha)
        speed, yaw = body_velocity(wl, wr, v.r, v.B, t.alpha)  # eq (3)
        front = 0.5 - h * a_x / (G * 2.0 * _patch_arm(ctx))
        right = 0.5 + h * speed * yaw / (G * v.B)
        left = 1.0 - right
        return Loads(front_left=left * front, rear_left=left * (1 - front), front_right=right * front, rear_right=right * (1 - front))


__all__ = ["LoadSplit", "LoadTransfer"]
