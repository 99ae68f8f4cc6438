"""What ``profile`` drives: a plan's JSON read as its route with the model of the map it names,
None for a file that is a path and not a plan, and the one path of a path file."""

from __future__ import annotations

import json
import math

import pytest

from skidsteer.model.errors import InputError
from skidsteer.planner.routes.route import Route
from skidsteer.planner.routes.route_input import load_profile_path, load_route_input

# a hand-written plan on the lab map: a straight, a quarter turn in place, a straight
PLAN = {"scenario": "lab", "objective": "energy", "segments": [
    {"kind": "straight", "start": {"x": 1.0, "y": 1.0, "heading": 0.0}, "length_m": 1.0, "radius_m": "inf", "speed_mps": 0.4, "terrain": "vinyl"},
    {"kind": "turn-in-place", "length_m": 0.0, "angle_rad": math.pi / 2, "yaw_rate_rps": 0.5, "terrain": "vinyl"},
    {"kind": "straight", "length_m": 1.5, "radius_m": "inf", "speed_mps": 0.4, "terrain": "vinyl"},
]}


def test_a_plans_json_is_its_route_on_the_map_it_names(tmp_path):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(PLAN))
    inp = load_route_input(str(f), None, None)
    assert inp.route == Route.from_dict(PLAN, source=str(f))
    assert inp.tmap.name == "lab" and inp.vehicle.name == inp.tmap.vehicle_name  # no vehicle given: the map's
    assert set(inp.terrains) == {t.name for t in inp.tmap.terrains} and inp.robot is None
    assert [type(leg).__name__ for leg in inp.route.legs()] == ["RouteRun", "Segment", "RouteRun"]


def test_a_file_that_is_no_plan_is_a_path(tmp_path):
    wp = tmp_path / "wp.csv"
    wp.write_text("x,y\n0,0\n1,0\n2,1\n")
    assert load_route_input(str(wp), None, None) is None
    prof = tmp_path / "profile.json"
    prof.write_text(json.dumps({"profile": {}}))
    assert load_route_input(str(prof), None, None) is None
    path = load_profile_path(str(wp), "asphalt")
    assert path.zone_terrain == ("asphalt",) and path.length > math.hypot(1.0, 1.0) + 1.0 - 1e-9  # a spline is no shorter than its chords


def test_one_path_cannot_hold_a_turn_in_place_and_an_unknown_argument_is_named(tmp_path):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(PLAN))
    with pytest.raises(InputError, match="segment 1: a turn in place"):
        load_profile_path(str(f), "vinyl")
    with pytest.raises(InputError, match="no such path file, and not a map scenario"):
        load_profile_path(str(tmp_path / "nothing.csv"), "vinyl")
    with pytest.raises(InputError, match="is a directory"):
        load_profile_path(str(tmp_path), "vinyl")
