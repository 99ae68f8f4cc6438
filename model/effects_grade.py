"""The grade as an effect: gravity along the heading from the logged pitch (the base model of
prediction is flat; ``model.robot`` lets a fitted grade supply the grade terms itself)."""

from __future__ import annotations

from typing import Any, Mapping

from .backend import backend_of
from .dynamics import EVEN_LOADS, Loads, gravity_torques
from .effect_api import EffectBase, StepContext, as_array, param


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
        g, _ = gravity_torques(ctx.vehicle, values["grade_k"] * as_array(ctx.pitch))
        return g, g

    def loads(self, ctx: StepContext, values: Mapping[str, float]) -> Loads:
        th = values["grade_k"] * as_array(ctx.pitch)
        c = backend_of(th).cos(th)
        return Loads(*(getattr(EVEN_LOADS, k) * c for k in ("front_left", "rear_left", "front_right", "rear_right")))


__all__ = ["Grade"]
