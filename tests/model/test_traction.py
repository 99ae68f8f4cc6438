"""Traction on grades (``model.traction``): the steepest holdable grade is ``tan p = mu + c_rr``,
the same uphill and downhill, reported once per terrain at its steepest sample."""

import math

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.traction import traction_grade, traction_violations


def test_the_holdable_grade_is_friction_plus_rolling_resistance():
    for name in ("vinyl", "asphalt", "ice"):
        t = P.terrain(name, vehicle="husky-a200") if name != "vinyl" else P.terrain(name)
        assert traction_grade(t) == t.mu + t.c_rr


def test_a_grade_beyond_traction_is_one_violation_per_terrain_at_its_steepest_sample():
    ice, vinyl = P.terrain("ice", vehicle="husky-a200"), P.terrain("vinyl")
    g = math.atan(traction_grade(ice))
    pitch = np.array([0.0, 0.5 * g, -1.2 * g, 1.1 * g, 1.3 * g])
    terrains = [ice, ice, ice, ice, vinyl]  # vinyl holds 1.3x ice's steepest grade
    out = traction_violations(pitch, terrains, at=np.arange(5.0))
    assert traction_grade(vinyl) > math.tan(1.3 * g)
    assert len(out) == 1 and out[0].quantity == "grade" and out[0].motor == "both"
    assert out[0].at == 2.0  # downhill counts as uphill: |tan p|
    assert math.isclose(out[0].required, abs(math.tan(1.2 * g))) and math.isclose(out[0].limit, traction_grade(ice))
    assert traction_violations(0.99 * pitch[:4] / 1.2, ice) == []
