"""The ground path: constant-curvature pieces joined by curvature ramps, and the map's
grade and terrain under the path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.planner.routes import ground_path as gp
from skidsteer.planner.world.maps import map_from_dict


def test_ramps_keep_the_total_turning_and_the_end_pose():
    # quarter circle of radius 1 between two straights: heading +pi/2, end at (2+1, 1+2)... exactly
    p = gp.from_pieces([2.0, math.pi / 2, 2.0], [0.0, 1.0, 0.0], transition_m=0.2)
    g = p.grid(801)
    assert g.heading[-1] == pytest.approx(math.pi / 2, abs=1e-9)  # moving average preserves the integral
    # the ramps shift the arc slightly; the end point moves by O(ell^2) only
    assert g.x[-1] == pytest.approx(3.0, abs=5e-3) and g.y[-1] == pytest.approx(3.0, abs=5e-3)
    assert np.max(np.abs(np.diff(g.curvature))) <= (1.0 / 0.2) * (g.s[1] - g.s[0]) * (1 + 1e-9)  # slope of a 0.2 m ramp


def test_the_map_puts_its_terrain_boundary_and_grade_under_the_path():
    # a straight from x = 1 along +x over a gravel band starting at x = 3.25 on a plane
    # rising 0.05 m per m in x: the zone ends where the path crosses the band's edge, the
    # grade along the heading is atan(0.05)
    m = map_from_dict({"bounds_m": [0, 0, 8, 4], "default_terrain": "vinyl",
                       "regions": [{"terrain": "asphalt", "rect": [3.25, 0.0, 8.0, 4.0]}],
                       "elevation": {"grid": {"origin_m": [0, 0], "spacing_m": 1.0, "z_m": [[0.05 * x for x in range(9)] for _ in range(5)]}}})
    p = gp.with_map(gp.from_pieces([4.0], [0.0], start=(1.0, 2.0, 0.0)), m)
    assert p.zone_terrain == ("vinyl", "asphalt")
    assert p.zone_ends[0] == pytest.approx(2.25, abs=2e-5) and p.zone_ends[-1] == pytest.approx(4.0)
    assert np.allclose(p.pitch(np.linspace(0.1, 3.9, 9)), math.atan(0.05), atol=1e-6)
    back = gp.with_map(gp.from_pieces([4.0], [0.0], start=(5.0, 2.0, math.pi)), m)  # downhill the other way
    assert np.allclose(back.pitch(np.linspace(0.1, 3.9, 9)), -math.atan(0.05), atol=1e-6)


def test_pieces_that_cannot_be_a_path_are_refused():
    from skidsteer.model.errors import InputError

    with pytest.raises(InputError, match="piece 1: curvature inf"):
        gp.from_pieces([1.0, 1.0], [0.0, math.inf])
    with pytest.raises(InputError, match="2 lengths but 1 curvatures"):
        gp.from_pieces([1.0, 1.0], [0.0])
