"""Paths: curvature pieces with ramps, waypoint splines, plan JSON, and bad files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.planner import paths as pp


def test_ramps_keep_the_total_turning_and_the_end_pose():
    # quarter circle of radius 1 between two straights: heading +pi/2, end at (2+1, 1+2)... exactly
    p = pp.from_pieces([2.0, math.pi / 2, 2.0], [0.0, 1.0, 0.0], transition_m=0.2)
    g = p.grid(801)
    assert g.heading[-1] == pytest.approx(math.pi / 2, abs=1e-9)  # moving average preserves the integral
    # the ramps shift the arc slightly; the end point moves by O(ell^2) only
    assert g.x[-1] == pytest.approx(3.0, abs=5e-3) and g.y[-1] == pytest.approx(3.0, abs=5e-3)
    assert np.max(np.abs(np.diff(g.curvature))) <= (1.0 / 0.2) * (g.s[1] - g.s[0]) * (1 + 1e-9)  # slope of a 0.2 m ramp


def test_waypoints_on_a_circle_give_its_curvature_and_length():
    th = np.linspace(0.0, math.pi, 25)
    R = 2.0
    p = pp.from_waypoints(R * np.cos(th), R * np.sin(th))
    assert p.length == pytest.approx(math.pi * R, rel=1e-3)
    g = p.grid(101)
    mid = g.curvature[20:81]
    assert np.allclose(mid, 1 / R, rtol=0.02)  # CCW circle: positive curvature


def test_waypoints_with_headings_follow_them():
    p = pp.from_waypoints([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], heading=[0.0, 0.0, 0.0])
    g = p.grid(20)
    assert np.allclose(g.curvature, 0.0, atol=1e-12) and p.length == pytest.approx(2.0)


def test_plan_segments_become_pieces_and_a_turn_in_place_is_refused():
    # one path over arc length cannot hold a heading change at no length: read through, it
    # would run on in the old heading (the route the plan drew is another)
    plan = {"segments": [
        {"start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5},
        {"length_m": math.pi / 2, "radius_m": -1.0, "terrain": "vinyl", "speed_mps": 0.4},
    ]}
    p = pp.from_plan(plan)
    assert p.length == pytest.approx(1.0 + math.pi / 2)
    assert p.curvature(1.0 + math.pi / 4) == pytest.approx(-1.0)
    turn = {"kind": "turn-in-place", "length_m": 0.0, "angle_rad": 1.0, "terrain": "vinyl"}
    with pytest.raises(InputError, match="segment 1: a turn in place"):
        pp.from_plan({"segments": [plan["segments"][0], turn, plan["segments"][1]]})
    back = dict(plan["segments"][1], speed_mps=-0.4)
    with pytest.raises(InputError, match="segment 1: the direction of travel changes"):
        pp.from_plan({"segments": [plan["segments"][0], back]})


@pytest.mark.parametrize(
    "content,match",
    [
        ("", "empty"),
        ("x,y\n", "no waypoints"),
        ("x,y\n1,2\n", "only one waypoint"),
        ("x,y\n0,0\n1,nan\n2,0\n", r"line 3: column 'y' is NaN"),
        ("x,y\n0,0\n1,abc\n", r"line 3: column 'y'"),
        ("x,y\n0,0\n0,0\n1,0\n", "coincide"),
        ("a,b\n0,0\n", "missing column"),
    ],
)
def test_bad_waypoint_files_name_the_problem(tmp_path, content, match):
    f = tmp_path / "path.csv"
    f.write_text(content)
    with pytest.raises(InputError, match=match):
        pp.load_path(f)


def test_bad_plan_json(tmp_path):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps({"segments": []}))
    with pytest.raises(InputError, match="no segments"):
        pp.load_path(f)
    f.write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        pp.load_path(f)
    f.write_text(json.dumps({"segments": [{"length_m": "x"}]}))
    with pytest.raises(InputError, match="segment 0"):
        pp.load_path(f)
