"""plan.PlanOptions: every option checked once, errors naming the parameter; PlanStatus."""

import json
import math

import pytest
from skidsteer.model.errors import InputError
from skidsteer.model.params import vehicle
from skidsteer.model.status import PlanStatus
from skidsteer.planner.search import plan as PL
from skidsteer.planner.world.maps import load_map, map_from_dict


@pytest.mark.parametrize(
    "kw,param,text",
    [
        ({"objective": "fastest"}, "objective", "objective 'fastest'"),
        ({"planner": "dijkstra"}, "planner", "unknown planner 'dijkstra'"),
        ({"planner": "aorrtc", "objective": "energy"}, "planner", "`planner` aorrtc cannot optimise `objective` energy"),
        ({"speed_mps": 0.0}, "speed_mps", "speed_mps 0.0: must be a positive speed"),
        ({"speed_mps": math.nan}, "speed_mps", "speed_mps nan"),
        ({"time_s": -1.0}, "time_s", "time_s -1.0"),
        ({"time_s": math.inf}, "time_s", "time_s inf"),
    ],
)
def test_bad_options_are_refused_naming_the_parameter(kw, param, text):
    with pytest.raises(InputError) as e:
        PL.PlanOptions(**kw)
    assert e.value.param == param and text in str(e.value)
    assert "--" not in str(e.value), "a library message names the parameter, the CLI the flag"
    # solve refuses them the same way, before any planning
    with pytest.raises(InputError) as e2:
        PL.solve(load_map("lab"), vehicle(), **({"objective": kw.pop("objective")} if "objective" in kw else {}), **kw)
    assert e2.value.param == param


def test_planner_names_normalise_and_a_speed_above_v_max_is_refused():
    assert PL.PlanOptions(planner="RRT*").key == "rrtstar"
    assert PL.PlanOptions(planner=" Lattice ").key == "lattice"
    veh = vehicle()
    opts = PL.PlanOptions(speed_mps=veh.v_max * 2)
    with pytest.raises(InputError) as e:
        opts.check_vehicle(veh)
    assert e.value.param == "speed_mps" and "v_max" in str(e.value)


def test_blocked_or_equal_start_and_goal_name_the_pose():
    m = map_from_dict({"bounds_m": [0, 0, 10, 10], "default_terrain": "vinyl", "obstacles": [{"rect": [4, 4, 6, 6]}]})
    with pytest.raises(InputError) as e:
        PL.solve(m, vehicle(), planner="lattice", start=(5.0, 5.0, 0.0), goal=(8.0, 8.0, 0.0))
    assert e.value.param == "start"
    with pytest.raises(InputError) as e:
        PL.solve(m, vehicle(), planner="lattice", start=(2.0, 2.0, 0.0), goal=(2.0, 2.0, 0.0))
    assert e.value.param == "goal"


def test_plan_status_is_the_enum_and_prints_its_old_string():
    m = map_from_dict({"bounds_m": [0, 0, 10, 10], "default_terrain": "vinyl"})
    r = PL.solve(m, vehicle(), planner="lattice", start=(2.0, 2.0, 0.0), goal=(6.0, 3.0, 0.5))
    assert r.status is PlanStatus.OK and r.ok
    assert json.loads(json.dumps(r.to_dict(m), default=float))["status"] == "ok"
    # a wall across the whole map: no route, with the old JSON value
    walled = map_from_dict({"bounds_m": [0, 0, 10, 10], "default_terrain": "vinyl", "obstacles": [{"rect": [4, 0, 5, 10]}]})
    r = PL.solve(walled, vehicle(), planner="lattice", start=(2.0, 5.0, 0.0), goal=(8.0, 5.0, 0.0))
    assert r.status is PlanStatus.NO_FEASIBLE_ROUTE and not r.ok
    assert json.loads(json.dumps(r.to_dict(walled), default=float))["status"] == "no feasible route"
