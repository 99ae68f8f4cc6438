"""The route a scenario's name stands for (``plan_scenario_route``): planned with ``plan``'s
defaults on the map and vehicle as the caller has them, a failure to plan a clear error."""

from __future__ import annotations

import types

import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.planner.search import plan as PL
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.profiles.profile_scenario import plan_scenario_route


def test_an_unknown_scenario_is_an_input_error():
    with pytest.raises(InputError):
        plan_scenario_route("no-such-map")


def test_the_map_and_vehicle_given_are_planned_and_a_failure_names_the_scenario(monkeypatch):
    tmap, veh = load_map("lab"), P.vehicle("husky-a200")
    seen = {}

    def solve(m, v, objective, *, seed, progress, robot=None):
        seen.update(map=m, vehicle=v, objective=objective, seed=seed)
        return types.SimpleNamespace(ok=False, message="the goal is walled in")

    monkeypatch.setattr(PL, "solve", solve)
    with pytest.raises(InputError, match="scenario lab: .*the goal is walled in"):
        plan_scenario_route("lab", veh, tmap=tmap, seed=3)
    assert seen == {"map": tmap, "vehicle": veh, "objective": "energy", "seed": 3}
