"""`skidsteer plan` as one library call: the route of one objective with its report, and the
difference of the energy- and the time-optimal routes."""

from __future__ import annotations

import pytest

from skidsteer.model import params as P
from skidsteer.model.status import PlanStatus
from skidsteer.planner.world.maps import map_from_dict
from skidsteer.planner.routes.route_plans import _difference, plan_routes

PAD = {"name": "pad", "vehicle": "pioneer3at", "default_terrain": "vinyl", "bounds_m": [0, 0, 6, 5], "radii_m": [0.9],
       "turn_in_place": False, "start": {"x": 1, "y": 1.5, "heading_deg": 0}, "goal": {"x": 4.5, "y": 3, "heading_deg": 0}}


def test_one_objective_is_one_route_and_its_report():
    plans = plan_routes(map_from_dict(PAD), P.vehicle("pioneer3at"), "time", planner="lattice")
    (res,) = plans.results
    assert plans.status == PlanStatus.OK and not plans.compare and not plans.assessments
    assert plans.to_dict()["objective"] == "time" and plans.route_reports() == [plans.to_dict()]
    assert plans.to_dict()["energy_j"] == pytest.approx(res.exact.energy_j)


def test_the_difference_is_what_the_energy_route_saves_and_what_it_costs_in_time():
    d = _difference({"energy_j": 80.0, "time_s": 30.0}, {"energy_j": 100.0, "time_s": 20.0})
    assert d == {"energy_saved_j": 20.0, "energy_saved_pct": 20.0, "time_saved_s": 10.0}
