"""What a drive reports: the current of a braking motor."""

from __future__ import annotations

import numpy as np
from effect_ctx import step_context as _ctx

from skidsteer.model.effects import library


def test_motoring_only_current_reports_i_gen_while_braking(pioneer):
    """A generating motor (current against its rotation) reports i_gen with the current's
    sign; a motoring one reports its current; the voltage is untouched; mirror symmetric."""
    e = library()["motoring-only-current"]
    w = np.array([5.0, 5.0, -5.0, -5.0])
    i = np.array([2.0, -3.0, -2.0, 3.0])  # motoring, generating, motoring, generating
    u = np.array([1.0, 2.0, 3.0, 4.0])
    ctx = _ctx(pioneer, w, w)
    il, ir, ul, ur = e.electrical(ctx, {"i_gen": 0.6}, i, -i, u, u)
    np.testing.assert_allclose(il, [2.0, -0.6, -2.0, 0.6])
    np.testing.assert_array_equal(ul, u)
    # the mirrored motion (speeds and currents negated) gives the negated report
    ctx_m = _ctx(pioneer, -w, -w)
    il_m, _, _, _ = e.electrical(ctx_m, {"i_gen": 0.6}, -i, i, u, u)
    np.testing.assert_allclose(il_m, -il)
