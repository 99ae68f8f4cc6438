"""The step context the effect tests evaluate hooks at (pioneer3at on vinyl, 50 Hz samples)."""

from __future__ import annotations

import numpy as np

from skidsteer.model.effect_api import StepContext


def step_context(pioneer, wl, wr, dwl=0.0, dwr=0.0, pitch=0.0, t=None, extra=None):
    """Samples of wheel speeds [rad/s], accelerations [rad/s^2] and pitch [rad] as a StepContext."""
    v, ter = pioneer
    wl = np.atleast_1d(np.asarray(wl, float))
    wr = np.broadcast_to(np.asarray(wr, float), wl.shape).copy()
    n = wl.size
    b = lambda a: np.broadcast_to(np.asarray(a, float), (n,)).copy()  # noqa: E731
    return StepContext(np.arange(n) * 0.02 if t is None else t, wl, wr, b(dwl), b(dwr), b(pitch), v, ter, extra or {})
