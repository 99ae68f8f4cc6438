"""Normal-load effects: a CG offset and load transfer satisfy the moment balances they state."""

from __future__ import annotations

import numpy as np
from effect_ctx import step_context as _ctx

from skidsteer.model.effects import library
from skidsteer.model.params import G


def test_load_split_moment_balance(pioneer):
    v, _ = pioneer
    e = library()["load-split"]
    ld = e.loads(_ctx(pioneer, [1.0], [1.0]), {"cg_dy": 0.04})
    total = ld.front_left + ld.rear_left + ld.front_right + ld.rear_right
    np.testing.assert_allclose(total, 1.0)
    # moment about the centre: patch centroids at +-(L + C)/4 carry the CG at dy
    arm = (v.L + v.C) / 4
    moment = arm * (ld.front_left + ld.front_right) - arm * (ld.rear_left + ld.rear_right)
    np.testing.assert_allclose(moment, 0.04)


def test_load_transfer_moment_balance(pioneer):
    v, ter = pioneer
    e = library()["load-transfer"]
    h = 0.3
    wl, wr, dw = 4.0, 6.0, 2.0
    ld = e.loads(_ctx(pioneer, [wl], [wr], dwl=dw, dwr=dw), {"cg_h": h})
    arm = (v.L + v.C) / 4
    a_x = v.r * dw
    # pitch moment of the normal loads balances the inertial force at height h
    m_pitch = arm * (ld.front_left + ld.front_right - ld.rear_left - ld.rear_right) * G
    np.testing.assert_allclose(m_pitch, -h * a_x, rtol=1e-12)
    # roll moment: centripetal acceleration v * yaw rate towards the turn's centre (left)
    speed = v.r * (wl + wr) / 2
    yaw = v.r * (wr - wl) / (ter.alpha * v.B)
    m_roll = v.B / 2 * (ld.front_right + ld.rear_right - ld.front_left - ld.rear_left) * G
    np.testing.assert_allclose(m_roll, h * speed * yaw, rtol=1e-12)
    np.testing.assert_allclose(ld.front_left + ld.rear_left + ld.front_right + ld.rear_right, 1.0)
