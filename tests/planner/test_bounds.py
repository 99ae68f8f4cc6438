"""The objectives' admissible bounds for OMPL (``LocalPlanner.bound``, the plug-in's
``motionCostHeuristic``): never above the true cost of a motion or of a route, at least the
lattice's consistent ``heuristic``, and the least turning a route needs is geometry that
every real connection respects (planner/search/local.py, planner/search/ompl_adapter.py)."""

import math
import random

import pytest

from skidsteer.model import vehicle
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import arc_model, solve


@pytest.fixture(scope="module")
def models():
    out = {}
    for name in ("outdoor", "narrow", "lab"):
        m = load_map(name)
        out[name] = (m, arc_model(vehicle(m.vehicle_name), m))
    return out


def _pairs(m, n, seed):
    rng = random.Random(seed)
    x0, y0, x1, y1 = m.bounds
    for _ in range(n):
        a = (rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
        d, th = rng.uniform(0.0, 6.0), rng.uniform(-math.pi, math.pi)
        yield a, (a[0] + d * math.cos(th), a[1] + d * math.sin(th), rng.uniform(-math.pi, math.pi))


def _turning(c):
    """A connection's total turning [rad]: |curvature| x length of its arcs plus its turns in place."""
    w = c.word
    return sum(abs(x) if t == "T" else (x / w.radius_m if t.upper() in "LR" else 0.0) for t, x in zip(w.types, w.amounts))


@pytest.mark.parametrize("name, objective, reverse", [("outdoor", "energy", False), ("outdoor", "energy", True), ("outdoor", "weighted", False),
                                                      ("outdoor", "time", False), ("narrow", "energy", False)])
def test_bound_is_admissible_on_random_motions(models, name, objective, reverse):
    m, am = models[name]
    lp = LocalPlanner(am, objective, reverse=reverse)
    n = tighter = 0
    for a, b in _pairs(m, 300, 11):
        c = lp.connect(a, b)
        if not c.feasible:
            continue
        n += 1
        h, bd = lp.heuristic(a, b), lp.bound(a, b)
        assert h <= bd + 1e-12 and bd <= c.cost + 1e-9, (a, b, h, bd, c.cost)
        tighter += bd > h * 1.05
    assert n > 50
    if objective != "time":  # the turning price only tightens the energy bounds
        assert tighter > n / 4


def test_least_turning_holds_for_every_real_connection(models):
    m, am = models["outdoor"]
    lp = LocalPlanner(am, "energy")
    n = 0
    for a, b in _pairs(m, 300, 4):
        c = lp.connect(a, b)
        if c.feasible:
            n += 1
            assert lp.min_turn(a, b) <= _turning(c) + 1e-9
    assert n > 80


def test_goal_behind_costs_a_half_turn_each_way(models):
    _, am = models["lab"]
    fwd, rev = LocalPlanner(am, "energy"), LocalPlanner(am, "energy", reverse=True)
    a, b = (7.0, 3.0, 0.0), (5.0, 3.0, 0.0)  # goal 2 m behind, same heading
    # forwards the heading must come within pi/2 of the bearing (pi) and go back: pi in all
    assert fwd.min_turn(a, b) == pytest.approx(math.pi)
    assert rev.min_turn(a, b) == 0.0  # backing straight up needs no turn
    tau = max(t for _, _, t in fwd._lines)
    assert fwd.bound(a, b) >= fwd.heuristic(a, b) + tau * math.pi - 1e-9
    c = fwd.connect(a, b)
    assert c.feasible and fwd.bound(a, b) <= c.cost


def test_bound_is_below_a_whole_route(models):
    m, _ = models["lab"]
    r = solve(m, vehicle(m.vehicle_name), "energy", planner="bitstar", iterations=300, time_s=60, seed=1, lattice_check=False, shortcut=False)
    assert r.ok and len(r.poses) >= 3
    lp = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy")
    assert lp.bound(r.poses[0], r.poses[-1]) <= r.planner_cost + 1e-9
    for i in range(len(r.poses) - 1):  # every cost-to-go along the route
        rest = sum(lp.connect(p, q).cost for p, q in zip(r.poses[i:-1], r.poses[i + 1:]))
        assert lp.bound(r.poses[i], r.poses[-1]) <= rest + 1e-9
