"""The local planner's edge tables (``planner/search/local_tables.py``): the radii a map without
``radii_m`` offers are those the exact model can drive."""

import math

import numpy as np

from skidsteer.model import vehicle
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.search.local_tables import FREE_RADII_M, drivable_radii
from skidsteer.planner.world.maps import map_from_dict


def test_free_radii_reach_below_half_the_track_with_the_inner_wheel_backwards():
    """Without radii_m the planner may use radii whose commanded radius is below B/2: the
    inner wheel turns backwards, and the exact model finds it within every limit at the
    speed the planner picks."""
    m = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "vinyl"})
    v = vehicle()
    am = ArcModel(v, m)
    lp = LocalPlanner(am, "energy", turn_in_place=False)
    assert lp.free_radii and lp.radii_m == drivable_radii(am) and set(lp.radii_m) <= set(FREE_RADII_M)
    r = min(lp.radii_m)
    assert r / m.terrains[0].alpha < v.B / 2
    from skidsteer.planner.search.arcs_pieces import Piece

    p = [Piece((10, 10, 0), 1 / r, math.pi * r / 2)]
    sp = am.exact_speeds(p, lp.max_speed_mps)
    ex = am.exact(p, sp)
    assert ex.feasible and np.all(ex.left.omega < 0) and np.all(ex.right.omega > 0)
