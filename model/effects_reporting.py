"""Effects of what a drive reports rather than what its motors draw (``reporting_only``):
they change a log's recorded currents, not the energy."""

from __future__ import annotations

from typing import Any, Mapping

from .backend import backend_of
from .effect_api import EffectBase, StepContext, as_array, param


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
            i, w = as_array(i), as_array(w)
            xp = backend_of(i, w)
            gen = i * w < 0
            out.append(xp.where(gen, values["i_gen"] * xp.sign(i), i))
        return out[0], out[1], u_l, u_r


__all__ = ["MotoringOnlyCurrent"]
