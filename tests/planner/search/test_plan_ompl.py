"""The OMPL half of a plan (``planner/search/plan_ompl.py``): a search stopped by its iteration
budget is reproducible, its route joins the query's exact poses by feasible connections, and
the cost it reports is the local planner's of that route."""

import pytest

from skidsteer.model import vehicle
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import arc_model
from skidsteer.planner.search.plan_ompl import run_ompl
from skidsteer.planner.search.plan_refine import route_cost


@pytest.fixture(scope="module")
def lab():
    m = load_map("lab")
    lp = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy")
    return m, lp, (m.start.x, m.start.y, m.start.heading), (m.goal.x, m.goal.y, m.goal.heading)


@pytest.mark.parametrize("key, iterations", [("bitstar", 300), ("prmstar", 40)])
def test_a_search_stopped_by_its_iterations_is_reproducible_and_feasible(lab, key, iterations):
    m, lp, s0, g0 = lab
    runs = [run_ompl(m, lp, key, s0, g0, 60.0, iterations, seed=2) for _ in range(2)]
    (poses, st), (poses2, st2) = runs
    assert st["stopped_by"] == "iterations" and st["iterations"] == st2["iterations"]
    assert poses is not None and poses == poses2
    assert poses[0] == s0 and poses[-1] == g0
    assert all(lp.connect(a, b).feasible for a, b in zip(poses[:-1], poses[1:]))
    if key != "prmstar":  # PRM*'s route is this package's roadmap query; OMPL's cost is for the others
        assert st["ompl_solved"] and st["ompl_cost"] == pytest.approx(route_cost(lp, poses), rel=1e-9)
    # no route is cheaper than the admissible bound of the whole query
    assert route_cost(lp, poses) >= lp.heuristic(s0, g0)
