"""Effects for the Husky analysis of docs/measurements.md, written as a user's effect file
(``--effects-from docs/measurements_effects.py``): each side's motor has its own no-load
current (``side-no-load-current``), and the drive reports the current only while the motor
drives (``motoring-only-current``).

Why: on straight runs the Husky's right motor draws about 1 A more than the left at every
speed on every terrain (asphalt run_03: 1.5 A left, 2.5 A right at 0.79 m/s), which
neither the chapter's symmetric model nor one shared no-load current can produce. Two
motors with different brush/bearing friction do exactly that. The BorealTC README quotes a
no-load current of about 1.35 A for the Husky's motors.
"""

import numpy as np

from skidsteer.model.effects import SIGN_SPEED, EffectBase, param


class SideNoLoadCurrent(EffectBase):
    name = "side-no-load-current"
    explain = "each side's motor draws its own constant current when running (unequal internal friction of the two motors)"
    physics = "i_s = i_model,s + i_0s sign(omega_s), U_s = U_model,s + R_e i_0s sign(omega_s), s = l, r"
    params = {
        "i_0l": param(1.0, "A", 0.0, 5.0, "no-load current of the left motor"),
        "i_0r": param(1.0, "A", 0.0, 5.0, "no-load current of the right motor"),
    }
    typical = {"i_0l": 1.35, "i_0r": 1.35}

    def electrical(self, ctx, values, i_l, i_r, u_l, u_r):
        R = ctx.vehicle.R_e
        dl = values["i_0l"] * np.tanh(np.asarray(ctx.omega_l, float) / SIGN_SPEED)
        dr = values["i_0r"] * np.tanh(np.asarray(ctx.omega_r, float) / SIGN_SPEED)
        return i_l + dl, i_r + dr, u_l + R * dl, u_r + R * dr


class MotoringOnlyCurrent(EffectBase):
    """The Husky's drive reports the armature current only while its motor drives.

    Evidence (docs/measurements.md): over all 18 BorealTC runs, where the chapter's model
    predicts that a motor generates (the inner side braking in a turn), the reported current
    is 0.00 A or 0.59 A in 85-90 % of the samples (median 0.59 A) whatever the predicted
    braking current (-1 to -6 A); where it predicts motoring the report follows the model.
    A drive whose current sense sees only the motoring direction behaves so: a property of
    the drive's measurement, not a free-form correction. The voltage is the motor's and is
    not changed.
    """

    name = "motoring-only-current"
    explain = "the drive reports the motor current only while the motor drives; while it brakes (generates) the report is a small constant"
    physics = "reported i_s = i_s when i_s omega_s >= 0, else i_gen sign(i_s) (|i| = i_gen)"
    params = {"i_gen": param(0.3, "A", 0.0, 3.0, "current the drive reports while its motor generates")}
    typical = {"i_gen": 0.3}

    def electrical(self, ctx, values, i_l, i_r, u_l, u_r):
        out = []
        for w, i in ((ctx.omega_l, i_l), (ctx.omega_r, i_r)):
            i = np.asarray(i, float)
            gen = i * np.asarray(w, float) < 0
            out.append(np.where(gen, values["i_gen"] * np.sign(i), i))
        return out[0], out[1], u_l, u_r
