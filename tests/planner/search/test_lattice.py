"""The state lattice (``--planner lattice``): deterministic, its cost is the sum of the
local planner's connections it is made of, the exact model agrees with it, and free radii
below B/2 drive the inner wheel backwards within the limits."""

import math

import numpy as np
import pytest

from skidsteer.model import vehicle
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.lattice import HEADINGS, DIRECTIONS, LatticeSpec, lattice_search
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map, map_from_dict
from skidsteer.planner.search.plan import solve


def test_lattice_headings_are_the_grid_directions():
    assert len(HEADINGS) == 16
    for (dx, dy), h in zip(DIRECTIONS, HEADINGS):
        assert math.atan2(dy, dx) == h
    assert all(b > a for a, b in zip(HEADINGS[:8], HEADINGS[1:9]))


def test_lattice_route_is_deterministic_and_its_cost_is_its_connections():
    m = load_map("lab")
    v = vehicle(m.vehicle_name)
    lp = LocalPlanner(ArcModel(v, m), "energy")
    s0 = (m.start.x, m.start.y, m.start.heading)
    g0 = (m.goal.x, m.goal.y, m.goal.heading)
    r1 = lattice_search(lp, s0, g0, LatticeSpec(res_m=1.0))
    r2 = lattice_search(LocalPlanner(ArcModel(v, m), "energy"), s0, g0, LatticeSpec(res_m=1.0))
    assert r1.poses is not None and r1.poses == r2.poses and r1.cost == r2.cost
    assert r1.poses[0] == s0 and r1.poses[-1] == g0
    total = sum(lp.connect(a, b).cost for a, b in zip(r1.poses[:-1], r1.poses[1:]))
    assert total == pytest.approx(r1.cost, rel=1e-9)
    # a known route bounds the search: asking for something cheaper than the optimum finds nothing
    r3 = lattice_search(lp, s0, g0, LatticeSpec(res_m=1.0), upper_bound=r1.cost * 0.999)
    assert r3.poses is None


def test_plan_with_the_lattice_is_reproducible_and_agrees_with_the_exact_model():
    m = load_map("lab")
    v = vehicle(m.vehicle_name)
    a = solve(m, v, "energy", planner="lattice", seed=1)
    b = solve(m, v, "energy", planner="lattice", seed=7)
    assert a.ok and a.exact.feasible and a.planner == "lattice"
    assert a.poses == b.poses and a.exact.energy_j == b.exact.energy_j
    assert a.exact.energy_j == pytest.approx(a.planner_cost, rel=0.02)
    assert np.all(m.is_free(a.exact.x, a.exact.y))


def test_tiny_radii_are_refused_not_vanished():
    """radii_m = [1e-9] used to give status ok with straights at wrong headings."""
    from skidsteer.model.errors import InputError

    with pytest.raises(InputError, match="radii_m"):
        map_from_dict({"bounds_m": [0, 0, 5, 5], "default_terrain": "vinyl", "radii_m": [1e-9]})
    # 0 is a turn in place; only turns in place is a valid vocabulary
    m = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "vinyl", "radii_m": [0]})
    lp = LocalPlanner(ArcModel(vehicle(), m), "energy")
    assert lp.radii_m == () and lp.turn_in_place
    c = lp.connect((5, 5, 0), (10, 10, math.pi / 2))
    assert c.feasible and c.word.types == "TST"
    end = c.pieces((5, 5, 0))[-1].end()
    assert end[:2] == pytest.approx((10, 10)) and math.remainder(end[2] - math.pi / 2, 2 * math.pi) == pytest.approx(0, abs=1e-9)
