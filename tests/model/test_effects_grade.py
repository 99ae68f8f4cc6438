"""The grade effect against the chapter's gravity and cos(pitch) normal loads."""

from __future__ import annotations

import numpy as np
from effect_ctx import step_context as _ctx

from skidsteer.model import dynamics as D
from skidsteer.model.effects import library


def test_grade_is_gravity_along_the_heading(pioneer):
    v, _ = pioneer
    e = library()["grade"]
    pitch = np.array([-0.1, 0.0, 0.05, 0.2])
    ctx = _ctx(pioneer, np.ones(4), np.ones(4), pitch=pitch)
    dl, dr = e.torques(ctx, {"grade_k": 1.0})
    gl, gr = D.gravity_torques(v, pitch)
    np.testing.assert_allclose(dl, gl, rtol=1e-12)
    np.testing.assert_allclose(dr, gr, rtol=1e-12)
    # grade_k scales the logged pitch (the grade is k times it)
    np.testing.assert_allclose(e.torques(ctx, {"grade_k": 0.5})[0], D.gravity_torques(v, 0.5 * pitch)[0], rtol=1e-12)
    # and every normal load is reduced by cos(grade), as in model.dynamics
    ld = e.loads(ctx, {"grade_k": 1.0})
    for k in ("front_left", "rear_left", "front_right", "rear_right"):
        np.testing.assert_allclose(getattr(ld, k), 0.25 * np.cos(pitch), rtol=1e-12)
