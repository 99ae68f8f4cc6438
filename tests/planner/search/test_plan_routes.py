"""Must-show route tests: energy vs time vs shortest on the outdoor map, judged by the exact
model; limits re-checked independently with steady_state + check_limits."""

import math

import numpy as np
import pytest

from skidsteer.model import vehicle
from skidsteer.model.limits import check_limits
from skidsteer.model.steady import steady_state, turn_in_place
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import solve
from skidsteer.planner.search.arcs_pieces import sample_pieces


@pytest.fixture(scope="module")
def outdoor():
    m = load_map("outdoor")
    v = vehicle(m.vehicle_name)
    res = {o: solve(m, v, o, planner="bitstar", time_s=30, iterations=2500, seed=3) for o in ("energy", "time", "length")}
    return m, v, res


def _recheck(m, v, r, ds=0.03):
    """Independent re-evaluation: exact steady state every ds metres at the planned speed
    (a turn in place: ``turn_in_place`` at its planned yaw rate, every 0.1 rad)."""
    smp = sample_pieces(list(r.pieces), ds=ds)
    chunk_of = np.searchsorted(smp.chunk_starts, np.arange(len(smp.x)), side="right") - 1
    speed = np.asarray(r.speeds)[chunk_of]
    tid = m.terrain_index(smp.x, smp.y)
    pitch = m.pitch(smp.x, smp.y, smp.heading)
    energy, viol = 0.0, []
    tip = smp.dpsi != 0
    for k in np.unique(tid):
        sel = (tid == k) & ~tip
        t = m.terrains[k]
        kc = t.alpha * smp.curvature[sel]
        rc = np.where(kc == 0, math.inf, 1 / np.where(kc == 0, 1, kc))
        st = steady_state(v, t, speed[sel], rc, pitch=pitch[sel])
        viol += check_limits(st.left, st.right, v)
        energy += float(np.sum(st.P_total * smp.ds[sel] / speed[sel]))
        sel = (tid == k) & tip
        if sel.any():
            st = turn_in_place(v, t, np.sign(smp.dpsi[sel]) * speed[sel], pitch=pitch[sel])
            viol += check_limits(st.left, st.right, v)
            energy += float(np.sum(st.P_total * np.abs(smp.dpsi[sel]) / speed[sel]))
    assert np.all(m.is_free(smp.x, smp.y)), "route crosses an obstacle"
    return energy, float(np.sum(np.where(tip, np.abs(smp.dpsi), smp.ds) / speed)), viol


def test_energy_route_beats_time_and_shortest_by_exact_model(outdoor):
    m, v, res = outdoor
    assert all(r.ok for r in res.values())
    E = {o: _recheck(m, v, r)[0] for o, r in res.items()}
    assert E["energy"] < E["time"]
    assert E["energy"] < E["length"]


def test_time_route_is_faster(outdoor):
    m, v, res = outdoor
    T = {o: _recheck(m, v, r)[1] for o, r in res.items()}
    assert T["time"] < T["energy"]


def test_no_route_breaks_a_motor_limit(outdoor):
    m, v, res = outdoor
    for o, r in res.items():
        _, _, viol = _recheck(m, v, r)
        assert viol == [], (o, viol[:3])


def test_unreachable_within_limits_is_a_status_not_an_exception():
    """narrow at a fixed 0.7 m/s: with turns in place it plans (straights at 0.7 m/s, the
    turns in place at their own top yaw rate); without them no radius it lists is drivable
    at 0.7 m/s, a status with the reason, not an exception."""
    from dataclasses import replace

    m = load_map("narrow")
    r = solve(m, vehicle(), "energy", speed_mps=0.7, time_s=30, iterations=600, seed=1)
    assert r.ok and r.exact.feasible
    assert {s.kind for s in r.segments} >= {"turn-in-place", "straight"}
    assert all(s.speed_mps == pytest.approx(0.7) for s in r.segments if s.kind != "turn-in-place")
    r = solve(replace(m, turn_in_place=False), vehicle(), "energy", speed_mps=0.7, time_s=30, iterations=600, seed=1)
    assert r.status == "no feasible route"
    assert "no feasible route" in r.message and "right/outer motor power" in r.message


def test_fixed_seed_gives_same_route():
    m = load_map("lab")
    a = solve(m, vehicle(), "energy", time_s=30, iterations=400, seed=7)
    b = solve(m, vehicle(), "energy", time_s=30, iterations=400, seed=7)
    assert a.stats["stopped_by"] == "iterations"
    assert a.poses == b.poses


@pytest.fixture(scope="module")
def lab_routes():
    m = load_map("lab")
    v = vehicle(m.vehicle_name)
    return m, v, {o: solve(m, v, o, time_s=30, iterations=1200, seed=1) for o in ("energy", "length")}


def test_lab_energy_route_uses_no_more_energy_than_the_shortest_by_exact_model(lab_routes):
    m, v, res = lab_routes
    assert all(r.ok and r.stats["stopped_by"] == "iterations" for r in res.values())
    E = {o: _recheck(m, v, r)[0] for o, r in res.items()}
    assert E["energy"] <= E["length"]


@pytest.mark.parametrize("scenario", ["lab", "outdoor"])
def test_planner_cost_agrees_with_the_exact_model(scenario, lab_routes, outdoor):
    """The energy the planner minimised and the independent exact re-evaluation of the
    route it returned (same reserve on every limit, speeds re-derived by the exact model at
    4x finer samples) agree to 2 %: the planner ranks routes as the exact model does."""
    m, v, res = lab_routes if scenario == "lab" else outdoor
    r = res["energy"]
    e_exact = _recheck(m, v, r)[0]
    assert abs(r.planner_cost - e_exact) <= 0.02 * e_exact, (r.planner_cost, e_exact)


def test_energy_routes_of_different_seeds_agree_and_beat_the_hand_built_routes():
    """The issue's outcome on `outdoor`: seeds agree within 1 % and, re-evaluated
    independently, beat the hand-built routes kept aside (536 J with 0.6 m turns, 523 J
    with 0.4 m turns), within every limit and clear of obstacles (``_recheck``)."""
    m = load_map("outdoor")
    v = vehicle(m.vehicle_name)
    E = []
    for seed in (1, 2):
        r = solve(m, v, "energy", planner="bitstar", time_s=30, iterations=400, seed=seed)
        assert r.ok and r.exact.feasible
        e, _, viol = _recheck(m, v, r)
        assert viol == []
        assert e == pytest.approx(r.exact.energy_j, rel=0.01)
        E.append(e)
    assert max(E) < 523.0
    assert (max(E) - min(E)) / min(E) < 0.01
