"""The outcome of a plan and its JSON (``planner/search/plan_result.py``): the metres on each terrain
are the route's geometry, the segments add up to the route, and a plan without a route says
so with empty figures."""

import math

import pytest

from skidsteer.model import vehicle
from skidsteer.model.status import PlanStatus
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import map_from_dict
from skidsteer.planner.search.plan import arc_model
from skidsteer.planner.search.plan_result import PlanResult
from skidsteer.planner.routes.route import Segment
from skidsteer.planner.search.plan_verify import route_result

GRASS = {"mu": 0.5, "K": 0.015, "c_rr": 0.12, "alpha": 2.0, "source": "assumed: short grass"}


@pytest.fixture(scope="module")
def across_the_band():
    """A straight of 12 m across a 2 m band of grass at right angles."""
    m = map_from_dict({"bounds_m": [0, 0, 20, 10], "default_terrain": "asphalt", "vehicle": "pioneer3at", "robot_radius_m": 0.3,
                       "terrains": {"grass": GRASS}, "regions": [{"terrain": "grass", "polygon": [[8, 0], [10, 0], [10, 10], [8, 10]]}]})
    lp = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy")
    a, b = (3.0, 5.0, 0.0), (15.0, 5.0, 0.0)
    return m, route_result(lp, [a, b], {"objective": "energy", "planner": "test", "map_name": m.name, "start": a, "goal": b})


def test_the_metres_on_each_terrain_are_the_routes_geometry(across_the_band):
    m, res = across_the_band
    assert res.ok, res.message
    tm = res.terrains_crossed(m)
    assert set(tm) == {"asphalt", "grass"}
    assert tm["grass"] == pytest.approx(2.0, abs=0.1) and sum(tm.values()) == pytest.approx(12.0, rel=1e-9)


def test_the_json_carries_the_route_and_its_segments_add_up(across_the_band):
    m, res = across_the_band
    d = res.to_dict(m)
    assert d["status"] == PlanStatus.OK and d["energy_j"] == res.exact.energy_j and d["length_m"] == pytest.approx(12.0)
    assert sum(s["energy_j"] for s in d["segments"]) == pytest.approx(d["energy_j"], rel=1e-9)
    assert sum(s["length_m"] for s in d["segments"]) == pytest.approx(d["length_m"], rel=1e-9)
    # the grass is dearer per metre than the asphalt at the same speed rule
    per_m = {t: sum(s["energy_j"] for s in d["segments"] if s["terrain"] == t) / sum(s["length_m"] for s in d["segments"] if s["terrain"] == t) for t in ("asphalt", "grass")}
    assert per_m["grass"] > per_m["asphalt"]
    assert d["grade"]["elevation_range_m"] == 0.0 and d["poses"] == [list(res.start), list(res.goal)]


def test_a_plan_without_a_route_has_empty_figures():
    r = PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, "energy", "lattice", "m", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), message="blocked")
    d = r.to_dict()
    assert not r.ok and d["status"] == PlanStatus.NO_FEASIBLE_ROUTE and d["message"] == "blocked"
    assert d["energy_j"] is None and d["segments"] == [] and r.terrains_crossed(None) == {}


def test_a_turn_in_place_segment_says_its_angle_and_yaw_rate():
    common = dict(start=(1.0, 2.0, 0.5), length_m=0.0, radius_m=0.0, commanded_radius_m=0.0, speed_mps=0.0, terrain="asphalt", pitch_rad=0.0,
                  energy_j=3.0, time_s=1.5, peak_power_w={"left": 5.0, "right": 5.0})
    tip = Segment(**common, kind="turn-in-place", angle_rad=-math.pi / 2, yaw_rate_rps=-math.pi / 3).to_dict()
    assert list(tip)[:3] == ["kind", "angle_rad", "yaw_rate_rps"] and tip["angle_rad"] == -math.pi / 2
    straight = Segment(**common).to_dict()
    assert straight["kind"] == "straight" and "angle_rad" not in straight and straight["start"] == {"x": 1.0, "y": 2.0, "heading": 0.5}
