"""A route rebuilt and re-evaluated with the exact model (``planner/search/plan_verify.py``): on flat
ground a straight's energy is the steady state's power over its time, driven at the speed
the dense verification allows; an edge into an obstacle is refused, not returned."""

import math

import numpy as np
import pytest

from skidsteer.model import vehicle
from skidsteer.model.status import PlanStatus
from skidsteer.model.steady import steady_state
from skidsteer.planner.search.arcs_pieces import Piece
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import map_from_dict
from skidsteer.planner.search.plan import arc_model
from skidsteer.planner.search.plan_verify import CLEAR_DS_M, min_clearance_m, path_points, route_result


def _flat(**extra):
    return map_from_dict({"bounds_m": [0, 0, 20, 10], "default_terrain": "asphalt", "vehicle": "pioneer3at", "robot_radius_m": 0.3, **extra})


def _common(m, a, b):
    return {"objective": "energy", "planner": "test", "map_name": m.name, "start": a, "goal": b}


@pytest.fixture(scope="module")
def straight():
    m = _flat()
    lp = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy")
    a, b = (3.0, 5.0, 0.0), (15.0, 5.0, 0.0)
    return m, lp, route_result(lp, [a, b], _common(m, a, b))


def test_a_straights_energy_is_the_steady_power_over_its_time(straight):
    m, lp, res = straight
    assert res.ok and res.exact.feasible, res.message
    v = np.asarray(res.speeds)
    assert np.allclose(v, v[0])  # one terrain, no grade: one speed, the fastest feasible
    veh = vehicle(m.vehicle_name)
    st = steady_state(veh, m.terrains[0], float(v[0]), math.inf)
    assert res.exact.length_m == pytest.approx(12.0, rel=1e-9)
    assert res.exact.time_s == pytest.approx(12.0 / v[0], rel=1e-9)
    assert res.exact.energy_j == pytest.approx(float(st.P_total[0]) * 12.0 / v[0], rel=1e-6)
    # the segments carry the route: their energies and times add up to it
    assert sum(s.energy_j for s in res.segments) == pytest.approx(res.exact.energy_j, rel=1e-9)
    assert sum(s.time_s for s in res.segments) == pytest.approx(res.exact.time_s, rel=1e-9)


def test_the_verification_reports_the_least_clearance_and_keeps_every_limit(straight):
    m, lp, res = straight
    ver = res.verified
    # the nearest bound is the map's edge x = 0, 3 m behind the start, less the robot's radius
    assert ver["min_clearance_m"] == pytest.approx(3.0 - 0.3, abs=1e-9) and ver["clearance_spacing_m"] == CLEAR_DS_M
    assert max(ver["max_excess_pct"].values()) <= 0.5 and ver["repaired_chunks"] == 0


def test_path_points_are_dense_and_lie_on_the_piece():
    # a quarter circle of radius 2 about (0, 2): every point 2 m from the centre, none far apart
    x, y = path_points([Piece((0.0, 0.0, 0.0), 0.5, math.pi)], ds_m=0.01)
    assert np.allclose(np.hypot(x, y - 2.0), 2.0, atol=1e-9)
    assert np.max(np.hypot(np.diff(x), np.diff(y))) <= 0.01 + 1e-12
    assert (x[0], y[0]) == pytest.approx((0.0, 0.0)) and (x[-1], y[-1]) == pytest.approx((2.0, 2.0), abs=1e-9)


def test_an_edge_through_an_obstacle_is_refused_not_returned():
    m = _flat(obstacles=[{"polygon": [[8, 3], [10, 3], [10, 7], [8, 7]]}])
    lp = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy", turn_in_place=False)
    a, b = (3.0, 5.0, 0.0), (15.0, 5.0, 0.0)
    straight = [Piece(a, 0.0, 12.0)]
    assert min_clearance_m(m, straight) < 0.0  # the straight line crosses the box
    res = route_result(lp, [a, b], _common(m, a, b))
    # the local planner's connection goes round the box or is infeasible: never through it
    if res.ok:
        assert res.verified["min_clearance_m"] > 0.0 and min_clearance_m(m, res.pieces) > 0.0
    else:
        assert res.status == PlanStatus.NO_FEASIBLE_ROUTE and not res.pieces and res.message
