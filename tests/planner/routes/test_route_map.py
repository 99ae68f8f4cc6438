"""The map a plan, profile or path names, read once for every stage, and the terrains a route
may cross."""

from __future__ import annotations

import json

import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.planner.routes import route_map as RM
from skidsteer.planner.world.maps import load_map


def test_a_map_file_is_preferred_to_the_scenario_name():
    assert RM.map_reference({"map_file": "/data/site.toml", "scenario": "site"}) == "/data/site.toml"
    assert RM.map_reference({"scenario": {"name": "lab"}}) == "lab"
    assert RM.map_reference({"scenario": 3}) is None and RM.map_reference(["lab"]) is None


def test_the_scenario_of_a_path_argument(tmp_path):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"scenario": "outdoor", "segments": []}))
    assert RM.path_scenario(str(plan)) == "outdoor"
    assert RM.path_scenario("lab") == "lab"  # a map name is its own scenario
    (tmp_path / "bad.json").write_text("{nope")
    assert RM.path_scenario(str(tmp_path / "bad.json")) is None
    assert RM.path_scenario(str(tmp_path / "waypoints.csv")) is None


def test_a_scenario_that_names_no_readable_map_gives_none():
    assert RM.scenario_map(None) is None
    assert RM.scenario_map("no-such-map") is None
    m = RM.scenario_map({"name": "lab"})
    assert m is not None and m.name == "lab"


def test_a_routes_terrains_are_the_maps_then_the_extra_then_any_by_name():
    tmap = load_map("outdoor")
    own = RM.map_terrains(tmap)
    assert set(own) == {t.name for t in tmap.terrains} and RM.map_terrains(None) == {}
    icy = P.terrain("ice")
    mine = {"grass": icy}  # an extra terrain under a map terrain's name: the map's wins
    out = RM.route_terrains(tmap, mine, ["vinyl"])
    assert out["grass"] is own["grass"] and out["vinyl"].name == "vinyl"
    assert RM.route_terrains(None, mine)["grass"] is icy
    with pytest.raises(InputError, match="unknown terrain 'no-such-terrain'"):
        RM.route_terrains(None, None, ["no-such-terrain"])
