"""An effect for the Husky analysis of docs/measurements.md, written as a user's effect file
(``--effects-from docs/measurements_effects.py``): each side's motor has its own no-load
current.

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
