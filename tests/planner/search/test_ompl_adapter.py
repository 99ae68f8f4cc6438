"""The OMPL plug-in: weighted objective, admissible heuristics (against the exact model),
callback exceptions, every planner name, OMPL's messages and leak-free exit."""

import math
import random
import subprocess
import sys

import numpy as np
import pytest
from ompl import base as ob

from skidsteer.model import vehicle
from skidsteer.model.errors import InputError
from skidsteer.model.power import total_power
from skidsteer.model.steady import steady_state
from skidsteer.planner.search import ompl_adapter as oa
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import arc_model, solve
from skidsteer.planner.search.plan_ompl import ompl_setup


@pytest.fixture(scope="module")
def outdoor():
    m = load_map("outdoor")
    return m, vehicle(m.vehicle_name), arc_model(vehicle(m.vehicle_name), m)


def _pairs(n, seed, spread=4.0):
    rng = random.Random(seed)
    for _ in range(n):
        a = (rng.uniform(1, 29), rng.uniform(1, 19), rng.uniform(-3, 3))
        yield a, (a[0] + rng.uniform(-spread, spread), a[1] + rng.uniform(-spread, spread), rng.uniform(-3, 3))


def test_weighted_connection_lies_between_energy_and_time(outdoor):
    """Over the same candidate words, the minimiser of E + W T has E_energy <= E_w <= E_time
    and T_time <= T_w <= T_energy (an identity of minimisers, not a tolerance)."""
    _, _, am = outdoor
    W = 20.0
    lp = {o: LocalPlanner(am, o, weight_w=W) for o in ("energy", "time", "weighted")}
    n = 0
    for a, b in _pairs(300, 5):
        c = {o: p.connect(a, b) for o, p in lp.items()}
        if not all(x.feasible for x in c.values()):
            continue
        n += 1
        e, t, w = c["energy"], c["time"], c["weighted"]
        assert e.energy_j <= w.energy_j + 1e-9 <= t.energy_j + 2e-9
        assert t.time_s <= w.time_s + 1e-9 <= e.time_s + 2e-9
        assert w.cost == pytest.approx(w.energy_j + W * w.time_s)
    assert n > 100


def test_weighted_route_cost_is_weighted_sum_of_reevaluated_energy_and_time():
    m = load_map("lab")
    W = 20.0
    r = solve(m, vehicle(), "weighted", weight_w=W, time_s=30, iterations=1500, seed=2)
    assert r.ok and r.exact.feasible
    # the planner's cost (fast path) against the exact model's E + W T of the same route
    # (speeds re-derived by the exact model with a 2 % instead of 5 % reserve)
    exact = r.exact.energy_j + W * r.exact.time_s
    assert r.planner_cost == pytest.approx(r.fast["energy_j"] + W * r.fast["time_s"], rel=1e-9)
    assert abs(exact - r.planner_cost) / exact < 0.08


@pytest.mark.parametrize("objective", ["energy", "time", "weighted"])
def test_heuristic_admissible_on_random_pairs_through_ompl(outdoor, objective):
    """motionCostHeuristic < motionCost for random OMPL states (via the adapter), strictly:
    BIT* crashed (segfault) when a bound equal to the cost (a pure turn in place) came out a
    few ulps above it by rounding."""
    m, _, am = outdoor
    local = LocalPlanner(am, objective)
    guard = oa.CallbackGuard()
    with ompl_setup(m, local, (2, 9, 0), (28, 9, 0), guard) as ss:
        si = ss.getSpaceInformation()
        obj = ss.getOptimizationObjective()
        sp = si.getStateSpace()
        s1, s2 = sp.allocState(), sp.allocState()
        n = 0
        turns = [((x, 9.0, h0), (x, 9.0, h0 + dh)) for x in (2.0, 5.0, 11.0) for h0 in (0.0, 1.0, -2.5) for dh in (0.3, 1.7, -2.9, math.pi)]
        for a, b in list(_pairs(400, 7)) + turns:
            for s, p in ((s1, a), (s2, b)):
                s.setX(p[0]); s.setY(p[1]); s.setYaw(p[2])  # noqa: E702
            c = obj.motionCost(s1, s2).value()
            if not math.isfinite(c):
                continue
            n += 1
            assert obj.motionCostHeuristic(s1, s2).value() < c, (a, b)
        del s1, s2, sp, obj, si
    guard.reraise()
    assert n > 100


def test_heuristic_strictly_below_a_turn_in_place_on_lab():
    """A pure turn in place: the bound prices it exactly (its energy per radian), so only the
    adapter's slack keeps OMPL's heuristic below the motion's cost (without it, on lab, some
    come out 1e-13 J above: BIT* crashed on such a heuristic)."""
    m = load_map("lab")
    local = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy")
    guard = oa.CallbackGuard()
    rng = np.random.default_rng(3)
    x0, y0, x1, y1 = m.bounds
    with ompl_setup(m, local, (1.0, 1.0, 0.0), (x1 - 1.0, y1 - 1.0, 0.0), guard) as ss:
        si, obj = ss.getSpaceInformation(), ss.getOptimizationObjective()
        sp = si.getStateSpace()
        s1, s2 = sp.allocState(), sp.allocState()
        n = 0
        for _ in range(600):
            a = (rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
            b = (a[0], a[1], a[2] + rng.uniform(-math.pi, math.pi))
            for s, p in ((s1, a), (s2, b)):
                s.setX(p[0]); s.setY(p[1]); s.setYaw(p[2])  # noqa: E702
            c = obj.motionCost(s1, s2).value()
            if not math.isfinite(c):
                continue
            n += 1
            assert obj.motionCostHeuristic(s1, s2).value() < c, (a, b)
        del s1, s2, sp, obj, si
    guard.reraise()
    assert n > 100


def test_energy_lower_bound_below_exact_model_everywhere(outdoor):
    """The per-metre energy bound of the heuristic against the exact steady state at random
    feasible arcs, speeds, grades and terrains of the map."""
    m, v, am = outdoor
    lb = LocalPlanner(am, "energy").energy_per_m_lb
    rng = np.random.default_rng(3)
    for terr in m.terrains:
        rc = rng.choice([0.3, 0.8, 2.0, 5.0, math.inf], 300)
        speed = rng.uniform(0.05, v.v_max, 300)
        pitch = rng.uniform(-m.max_slope, m.max_slope, 300)
        st = steady_state(v, terr, speed, rc, pitch=pitch)
        ok = np.array([not st.violations(k) for k in range(300)])
        per_m = total_power(st.left.P, st.right.P, v) / speed
        assert ok.sum() > 50
        assert np.all(per_m[ok] >= lb - 1e-9)


class Boom(RuntimeError):
    pass


def test_exception_in_callback_is_a_clear_error_and_setup_is_released():
    m = load_map("lab")
    import skidsteer.planner.search.local as L

    orig = L.LocalPlanner._connect
    calls = [0]

    def bad(self, a, b):
        calls[0] += 1
        if calls[0] > 20:
            raise Boom("model failed")
        return orig(self, a, b)

    L.LocalPlanner._connect = bad
    try:
        with pytest.raises(oa.CallbackError, match="raised Boom: model failed") as ei:
            solve(m, vehicle(), "energy", time_s=5, iterations=500, seed=1)
        assert isinstance(ei.value.__cause__, Boom)
    finally:
        L.LocalPlanner._connect = orig
    # OMPL is left usable
    assert solve(m, vehicle(), "energy", time_s=5, iterations=300, seed=1).stats["iterations"] > 0


def test_exception_in_callback_exits_cleanly_in_a_fresh_interpreter():
    code = (
        "import skidsteer.planner.search.local as L\n"
        "from skidsteer.model import vehicle\nfrom skidsteer.planner.world.maps import load_map\nfrom skidsteer.planner.search.plan import solve\n"
        "def bad(self, a, b):\n    raise ZeroDivisionError('x')\n"
        "L.LocalPlanner._connect = bad\n"
        "solve(load_map('lab'), vehicle(), 'energy', iterations=50)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1, r.stderr[-800:]  # a Python exception, not an abort or segfault
    assert "CallbackError" in r.stderr and "ZeroDivisionError" in r.stderr
    assert "leaked" not in r.stderr


@pytest.mark.parametrize("name", ["rrtstar", "RRT*", "BIT*", "prmstar"])
def test_every_planner_plans_energy_on_the_lab(name):
    r = solve(load_map("lab"), vehicle(), "energy", planner=name, time_s=20, iterations=1500 if "bit" in name.lower() else 400, seed=1)
    assert r.ok and r.exact.feasible, (name, r.message)
    assert r.stats["ompl_messages"]["other"] == []


def test_aorrtc_plans_length_and_refuses_other_objectives():
    m = load_map("lab")
    r = solve(m, vehicle(), "length", planner="aorrtc", time_s=20, iterations=1500, seed=1)
    assert r.ok
    for o in ("energy", "time", "weighted"):
        with pytest.raises(InputError, match="aorrtc.*ignores the optimisation objective"):
            solve(m, vehicle(), o, planner="aorrtc")
    with pytest.raises(InputError, match="unknown planner"):
        solve(m, vehicle(), "energy", planner="sst")


def test_cost_trace_is_anytime_non_increasing():
    r = solve(load_map("lab"), vehicle(), "energy", planner="bitstar", time_s=0.6, iterations=10**9, seed=1, trace_dt=0.1)
    costs = [c for _, _, c in r.stats["cost_trace"]]
    assert len(costs) >= 3
    assert all(b <= a + 1e-9 for a, b in zip(costs, costs[1:]))
    its = [i for _, i, _ in r.stats["cost_trace"]]
    assert its == sorted(its)


def test_no_nanobind_leak_report_at_exit():
    code = (
        "from skidsteer.model import vehicle\nfrom skidsteer.planner.world.maps import load_map\nfrom skidsteer.planner.search.plan import solve\n"
        "m = load_map('lab')\n"
        "for p in ('bitstar', 'rrtstar', 'prmstar'):\n    solve(m, vehicle(), 'energy', planner=p, iterations=150)\n"
        "solve(m, vehicle(), 'length', planner='aorrtc', iterations=150)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-800:]
    assert "leaked" not in r.stderr
