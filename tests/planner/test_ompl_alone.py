"""OMPL's own answer (``plan --no-lattice --no-refine``): the route is the planner's, costed
by the objective OMPL minimised, verified densely like any plan; the statistics say whether
OMPL itself found a route whatever the later stages did; BIT* is set up as the plug-in
recommends (planner/search/ompl_adapter.py, planner/search/plan.py, skidsteer/commands/plan.py)."""

import json
import math

import pytest

from skidsteer.model import vehicle
from skidsteer.planner.search import ompl_adapter as oa
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import solve


@pytest.fixture(scope="module")
def lab():
    m = load_map("lab")
    return m, vehicle(m.vehicle_name)


def test_ompl_alone_is_the_planners_route_verified(lab):
    m, v = lab
    r = solve(m, v, "energy", planner="bitstar", iterations=400, time_s=60, seed=2, lattice_check=False, shortcut=False)
    st = r.stats
    assert r.ok and st["ompl_solved"] and st["route_from"] == "bitstar"
    assert "lattice_check" not in st and "refine" not in st
    # the route's cost is exactly what OMPL's path costs under the plug-in's objective
    assert r.planner_cost == pytest.approx(st["ompl_cost"], rel=1e-12)
    assert r.verified["points"] > 100 and r.exact.feasible and math.isfinite(r.exact.energy_j)
    assert st["solve_cpu_s"] > 0


def test_ompl_stats_kept_when_the_lattice_check_wins(lab):
    m, v = lab
    r = solve(m, v, "energy", planner="bitstar", iterations=1, time_s=60, seed=1)  # one iteration: no route of its own
    st = r.stats
    assert st["ompl_solved"] is False and st["ompl_cost"] is None
    assert r.ok and st["route_from"] == "lattice"  # the check's route, not OMPL's


def test_bitstar_is_made_as_recommended():
    from ompl import base as ob

    space = ob.DubinsStateSpace(0.5)
    b = ob.RealVectorBounds(2)
    b.setLow(0.0)
    b.setHigh(5.0)
    space.setBounds(b)
    si = ob.SpaceInformation(space)
    p = oa.make_planner("BIT*", si)
    assert p.getSamplesPerBatch() == oa.BITSTAR_SAMPLES_PER_BATCH
    assert oa.make_planner("rrtstar", si).getName() == "RRTstar"
    del p, si, space


def test_cli_no_lattice_reports_ompls_route(capsys):
    from skidsteer import cli

    code = cli.main(["plan", "lab", "--no-lattice", "--no-refine", "--iterations", "300", "--seed", "2", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["status"] == "ok" and d["stats"]["route_from"] == "bitstar" and d["stats"]["ompl_solved"] is True
    assert "lattice_check" not in d["stats"] and "refine" not in d["stats"]
    assert d["planner_estimate"]["cost"] == pytest.approx(d["stats"]["ompl_cost"], rel=1e-9) and d["verified"]["points"] > 100
