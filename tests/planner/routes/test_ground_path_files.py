"""A ground path from a file: waypoint tables, a plan's JSON, a profile's path, and bad files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.planner.routes import ground_path as gp
from skidsteer.planner.routes import ground_path_files as gpf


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
        gpf.load_path(f)


def test_bad_plan_json(tmp_path):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps({"segments": []}))
    with pytest.raises(InputError, match="no segments"):
        gpf.load_path(f)
    f.write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        gpf.load_path(f)
    f.write_text(json.dumps({"segments": [{"length_m": "x"}]}))
    with pytest.raises(InputError, match="segment 0"):
        gpf.load_path(f)


def test_a_profiles_path_reads_back_as_the_same_path():
    p = gp.from_pieces([1.0, math.pi / 2, 1.0], [0.0, 1.0, 0.0], ["vinyl", "asphalt", "asphalt"], [0.0, 0.02, 0.02], start=(1.0, 2.0, 0.5))
    d = json.loads(json.dumps(p.to_dict(), default=lambda a: np.asarray(a).tolist()))
    q = gpf.path_from_dict(d, "profile.json")
    s = np.linspace(0.0, p.length, 41)
    assert q.zone_terrain == p.zone_terrain and q.start == pytest.approx(p.start)
    assert np.allclose(q.curvature(s), p.curvature(s)) and np.allclose(q.poses(s), p.poses(s))


def test_a_field_that_is_no_list_of_numbers_is_named():
    with pytest.raises(InputError, match="field 's_m' must be a list of numbers, got str"):
        gpf.number_list({"s_m": "0,1"}, "s_m", "p.json")
    with pytest.raises(InputError, match="field 'v' is missing"):
        gpf.number_list({}, "v", "p.json")
    assert gpf.number_list({"v": [0, 1.5]}, "v", "p.json").tolist() == [0.0, 1.5]
