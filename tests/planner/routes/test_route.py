"""One route from plan to robot (issue 20): the route a plan draws is the route profile and
check evaluate, it reads back from its JSON as the same route, and every route the planner
returns holds the limits on its continuous geometry.

The limits are checked by an independent re-evaluation: the route's segments integrated
here in closed form (circle arcs), every 5 mm of the outer wheel's travel with both ends of
every piece, every 0.01 rad through a turn in place, the map's grade along the heading and
terrain (and its alpha) at every point, ``steady_state`` / ``turn_in_place`` of the model
at the planned speed or yaw rate. None of the planner's sampling is used."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.reporting import jsonable
from skidsteer.model.steady import steady_state, turn_in_place
from skidsteer.planner.world import maps as M
from skidsteer.planner.profiles import profile_drive as prt
from skidsteer.planner.world.maps_model import Hill
from skidsteer.planner.search.plan import solve
from skidsteer.planner.routes.route import Route, segment_end

TOL = 1.005  # 0.5 %
DETERMINISTIC = dict(planner="lattice")  # the deterministic state lattice: the same route every run (bitstar seed 1 finds it too)


def independent_peaks(route: dict, tmap, veh, ds=0.005, dpsi=0.01):
    """Largest per-motor power [W] and |voltage| [V] along a plan's segments (see the module)."""
    terr = {t.name: t for t in tmap.terrains}
    alpha = {k: t.alpha for k, t in enumerate(tmap.terrains)}
    pk, uk = -math.inf, -math.inf
    for seg in route["segments"]:
        x0, y0, h0 = seg["start"]["x"], seg["start"]["y"], seg["start"]["heading"]
        if seg["kind"] == "turn-in-place":
            n = max(1, math.ceil(abs(seg["angle_rad"]) / dpsi))
            h = h0 + seg["angle_rad"] * np.arange(n + 1) / n
            x, y = np.full(n + 1, x0), np.full(n + 1, y0)
            k = int(np.asarray(tmap.terrain_index(x[:1], y[:1])).ravel()[0])
            st = turn_in_place(veh, tmap.terrains[k], np.full(n + 1, seg["yaw_rate_rps"]), pitch=np.asarray(tmap.pitch(x, y, h), float))
        else:
            L, v = seg["length_m"], seg["speed_mps"]
            R = float(seg["radius_m"]) if seg["radius_m"] != "inf" else math.inf
            kap = 0.0 if math.isinf(R) else 1.0 / R
            wheel = L * (1 + abs(kap) * max(alpha.values()) * veh.B / 2)
            n = max(1, math.ceil(wheel / ds))
            u = L * np.arange(n + 1) / n
            th = h0 + (math.pi if v < 0 else 0.0)  # direction of travel
            if kap == 0:
                x, y, ht = x0 + u * math.cos(th), y0 + u * math.sin(th), np.full(n + 1, th)
            else:
                x = x0 + (np.sin(th + kap * u) - math.sin(th)) / kap
                y = y0 - (np.cos(th + kap * u) - math.cos(th)) / kap
                ht = th + kap * u
            h = ht - (math.pi if v < 0 else 0.0)  # the vehicle's heading
            kid = np.asarray(tmap.terrain_index(x, y)).ravel()
            pitch = np.asarray(tmap.pitch(x, y, h), float)
            P_l, P_r, U = [], [], []
            for k in np.unique(kid):
                sel = kid == k
                a = alpha[int(k)]
                kc = kap * (-1.0 if v < 0 else 1.0)  # the command in the vehicle's frame
                rc = math.inf if kc == 0 else 1.0 / (a * kc)
                s = steady_state(veh, tmap.terrains[int(k)], v, np.full(int(sel.sum()), rc), pitch=pitch[sel])
                P_l.append(s.left.P), P_r.append(s.right.P), U.append(np.maximum(np.abs(s.left.U), np.abs(s.right.U)))
            st = None
            pk = max(pk, float(np.max(np.concatenate(P_l))), float(np.max(np.concatenate(P_r))))
            uk = max(uk, float(np.max(np.concatenate(U))))
            continue
        pk = max(pk, float(np.max(st.left.P)), float(np.max(st.right.P)))
        uk = max(uk, float(np.max(np.abs(st.left.U))), float(np.max(np.abs(st.right.U))))
    assert terr
    return pk, uk


def broad_hill_map():
    """The outdoor yard with a broad 2 m hill and no radii list (the planner picks each radius)."""
    base = M.load_map("outdoor")
    return replace(base, name="broad-hill", hills=(Hill(15.0, 9.0, 2.0, 4.0),), radii_m=())


@pytest.mark.parametrize("case", ["outdoor-no-radii", "broad-hill"])
def test_every_route_holds_the_limits_on_its_continuous_geometry(case):
    # the arcs and turns in place of these routes lie on hills' flanks, where the grade
    # along the heading changes along them: the route must hold everywhere, not at samples
    tmap = replace(M.load_map("outdoor"), radii_m=()) if case == "outdoor-no-radii" else broad_hill_map()
    veh = P.vehicle(tmap.vehicle_name)
    r = solve(tmap, veh, "energy", seed=1, **DETERMINISTIC)
    assert r.ok, r.message
    d = r.to_dict(tmap)
    pk, uk = independent_peaks(d, tmap, veh)
    assert pk <= TOL * veh.P_max, f"{case}: {pk:.2f} W > {veh.P_max} W"
    assert uk <= TOL * veh.U_max
    ver = d["verified"]
    assert ver["points"] > 1000 and ver["spacing_m"] <= 0.005 and ver["turn_spacing_rad"] <= 0.01
    assert max(ver["max_excess_pct"].values()) <= 0.5
    assert max(d["peak_power_w"].values()) == pytest.approx(ver["peak_power_w"]["left"] if d["peak_power_w"]["left"] >= d["peak_power_w"]["right"] else ver["peak_power_w"]["right"])


def test_a_fixed_speed_over_a_limit_is_slowed_where_the_dense_check_finds_it():
    # the fixed speed is feasible on the flat but not up the hill's flank: the dense check
    # slows that stretch (no route leaves the planner over a limit)
    tmap = broad_hill_map()
    veh = P.vehicle(tmap.vehicle_name)
    r = solve(tmap, veh, "energy", seed=1, speed_mps=0.9, **DETERMINISTIC)
    assert r.ok, r.message
    d = r.to_dict(tmap)
    assert d["verified"]["repaired_chunks"] >= 1
    pk, uk = independent_peaks(d, tmap, veh)
    assert pk <= TOL * veh.P_max and uk <= TOL * veh.U_max


@pytest.fixture(scope="module")
def outdoor_plan():
    """The outdoor energy route (it turns in place 8 times) and its JSON as read back from a file."""
    tmap = M.load_map("outdoor")
    veh = P.vehicle(tmap.vehicle_name)
    r = solve(tmap, veh, "energy", seed=1, **DETERMINISTIC)
    assert r.ok, r.message
    return tmap, veh, r, _plan_json(tmap, r)


def _plan_json(tmap, r):
    return json.loads(json.dumps(jsonable(r.to_dict(tmap)), allow_nan=False))


@pytest.mark.parametrize("name", M.available())
def test_a_plan_read_back_from_its_json_is_the_identical_route(name):
    tmap = M.load_map(name)
    veh = P.vehicle(tmap.vehicle_name)
    # dead_end's only way out is backwards: its route has reversing pieces
    r = solve(tmap, veh, "energy", planner="lattice", reverse=True if name == "dead_end" else None)
    assert r.ok, r.message
    back = Route.from_dict(_plan_json(tmap, r), source=f"{name}.json")
    assert back == Route.from_result(r)
    assert back.segments and back.verified is not None
    # consecutive segments join: each starts where the previous ended
    for a, b in zip(back.segments[:-1], back.segments[1:]):
        e = segment_end(a)
        assert math.hypot(e[0] - b.start[0], e[1] - b.start[1]) < 1e-6
        assert abs(math.remainder(e[2] - b.start[2], 2 * math.pi)) < 1e-6


def test_route_json_errors_name_the_segment_and_field():
    seg = {"kind": "straight", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "speed_mps": 0.5, "terrain": "vinyl"}
    turn = {"kind": "turn-in-place", "length_m": 0.0, "angle_rad": 1.0, "terrain": "vinyl"}
    with pytest.raises(InputError, match=r"p.json: segment 1: no 'yaw_rate_rps'"):
        Route.from_dict({"segments": [seg, turn]}, source="p.json")
    with pytest.raises(InputError, match=r"segment 0: speed_mps 0"):
        Route.from_dict({"segments": [dict(seg, speed_mps=0.0)]}, source="p.json")
    with pytest.raises(InputError, match=r"segment 0: kind 'spiral'"):
        Route.from_dict({"segments": [dict(seg, kind="spiral")]}, source="p.json")


def test_runs_between_turns_in_place_follow_the_route_the_plan_drew(outdoor_plan):
    # the old profile dropped the heading change of each turn in place: its path ran on
    # due east, through the hill, on grass where the route is asphalt all the way
    tmap, veh, r, plan = outdoor_plan
    route = Route.from_dict(plan)
    assert route.turns, "the outdoor energy route turns in place"
    assert len(route.runs()) >= 2
    for run in route.runs():
        path = run.path(tmap)
        s = 0.0
        for seg in run.segments:
            x, y, _ = path.poses(np.array([s]))
            # a 0.2 m curvature ramp between pieces: the track stays within millimetres
            assert math.hypot(float(x[0]) - seg.start[0], float(y[0]) - seg.start[1]) < 0.01
            s += seg.length_m
        e = segment_end(run.segments[-1])
        x, y, _ = path.poses(np.array([path.length]))
        assert math.hypot(float(x[0]) - e[0], float(y[0]) - e[1]) < 0.01
        # the terrain under the run is the plan's
        assert set(path.zone_terrain) <= {seg.terrain for seg in run.segments}


def test_profile_of_a_plan_drives_the_plan_and_equals_plan_compare(tmp_path, capsys, outdoor_plan):
    from skidsteer.cli import main

    tmap, veh, r, plan = outdoor_plan
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(plan))
    # plan --compare profiles its energy route so (profile_routes)
    report = {"routes": {"energy": dict(plan)}}
    prt.profile_routes(report, veh, tmap)
    cmp_ = report["routes"]["energy"]["profiled"]
    assert cmp_["status"] == "ok"
    assert main(["profile", str(f), "--objective", "energy", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["kind"] == "route-profile" and out["turns_in_place"] == len(Route.from_dict(plan).turns)
    assert out["energy_j"] == pytest.approx(cmp_["energy_j"], rel=0.005)
    assert out["time_s"] == pytest.approx(cmp_["time_s"], rel=0.005)
    # the totals are the whole route's: its runs plus its turns in place
    legs = out["legs"]
    assert sum(leg["energy_j"] for leg in legs) == pytest.approx(out["energy_j"], rel=1e-9)
    assert max(leg["max_excess_pct"]["power"] if leg["kind"] != "run" else leg["profile"]["verified"]["max_excess_pct"]["power"] for leg in legs) <= 0.5
    # every run's profile is on asphalt, as the route is (no grass through the hill)
    for leg in legs:
        if leg["kind"] == "run":
            assert set(leg["profile"]["profile"]["terrain"]) == {"asphalt"}
    # and `check` of that profile, leg by leg on the plan's own geometry, holds
    g = tmp_path / "prof.json"
    g.write_text(json.dumps(out))
    assert main(["check", str(g), "--json"]) == 0
    chk = json.loads(capsys.readouterr().out)
    assert chk["kind"] == "route-profile" and chk["feasible"]
    assert chk["energy_j"] == pytest.approx(out["energy_j"], rel=0.005)


def test_profile_of_a_minimum_time_plan_reaches_the_power_limit_and_no_further(tmp_path, capsys, outdoor_plan):
    from skidsteer.cli import main

    tmap, veh, r, plan = outdoor_plan
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(plan))
    assert main(["profile", str(f), "--objective", "time", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    peak = max(v for v in out["peak_power_w"].values() if v is not None)
    assert peak <= TOL * veh.P_max and peak >= 0.98 * veh.P_max
    assert out["verified"]["max_excess_pct"]["voltage"] <= 0.5


def test_a_routes_front_runs_from_its_minimum_time_to_its_minimum_energy():
    from skidsteer.planner.profiles.profile_pareto import route_pareto_front

    veh, vinyl = P.vehicle("pioneer3at"), P.terrain("vinyl")
    a = {"kind": "straight", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.5, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5}
    turn = {"kind": "turn-in-place", "start": {"x": 1.5, "y": 0, "heading": 0}, "length_m": 0.0, "angle_rad": 1.2, "yaw_rate_rps": 0.6, "terrain": "vinyl"}
    b = {"kind": "arc", "start": {"x": 1.5, "y": 0, "heading": 1.2}, "length_m": 1.0, "radius_m": -1.0, "terrain": "vinyl", "speed_mps": 0.4}
    route = Route.from_dict({"segments": [a, turn, b]})
    front = route_pareto_front(route, veh, terrains={"vinyl": vinyl}, points=4)
    assert front.status == "ok" and len(front.fronts) == 2
    fast = prt.profile_route(route, veh, terrains={"vinyl": vinyl}, objective="time")
    slow = prt.profile_route(route, veh, terrains={"vinyl": vinyl}, objective="energy")
    assert front.min_time.total_time_s == pytest.approx(fast.time_s, rel=0.005)
    assert front.min_energy.total_energy_J == pytest.approx(slow.energy_j, rel=0.005)
    T = [p.total_time_s for p in front.points]
    E = [p.total_energy_J for p in front.points]
    assert T == sorted(T) and E == sorted(E, reverse=True)
    for p in front.points:  # each point is a set of solved profiles within its time limit
        assert p.total_time_s <= p.time_limit_s * (1 + 1e-9) and all(r.success for r in p.runs)
    d = front.to_dict()
    assert d["runs"] == 2 and d["turns_in_place_time_s"] == pytest.approx(2.0)


def test_a_turn_too_fast_for_the_model_is_driven_at_the_fastest_rate_that_holds():
    # a plan's yaw rate over the limit of the model profiling it (another vehicle, a fit):
    # the profile turns at the fastest rate that keeps every limit, not the planned one
    veh, vinyl = P.vehicle("pioneer3at"), P.terrain("vinyl")
    a = {"kind": "straight", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5}
    turn = {"kind": "turn-in-place", "start": {"x": 1.0, "y": 0, "heading": 0}, "length_m": 0.0, "angle_rad": -1.0, "yaw_rate_rps": -3.0, "terrain": "vinyl"}
    out = prt.profile_route(Route.from_dict({"segments": [a, turn]}), veh, terrains={"vinyl": vinyl}, objective="energy")
    assert out.success
    ev = out.turns[0]
    assert -3.0 < ev.yaw_rate_rps < 0
    # independently: at that rate the worse motor sits on 51 W, and 1 % faster breaks it
    for f, holds in ((1.0, True), (1.01, False)):
        st = turn_in_place(veh, vinyl, ev.yaw_rate_rps * f)
        peak = float(max(np.max(st.left.P), np.max(st.right.P)))
        assert (peak <= veh.P_max * (1 + 1e-9)) == holds
    assert ev.time_s == pytest.approx(1.0 / abs(ev.yaw_rate_rps))


def small_hill_map():
    """A 2 m hill (sigma 1.8 m) on the straight line across 12 m x 8 m of asphalt, turns in
    place and two radii: the lattice and the vertex polish put turns and arcs on its flanks
    (the kind of map tests/data/optimum_maps/hill.toml is; smaller, so the test is quick)."""
    return M.map_from_dict({
        "name": "small-hill", "bounds_m": [0, 0, 12, 8], "robot_radius_m": 0.3, "default_terrain": "asphalt", "vehicle": "pioneer3at",
        "radii_m": [0, 0.6, 1.5], "start": {"x": 1.0, "y": 4.0, "heading_deg": 0}, "goal": {"x": 11.0, "y": 4.4, "heading_deg": 0},
        "elevation": {"hills": [{"x": 6.0, "y": 4.1, "height_m": 2.0, "sigma_m": 1.8}]},
    })


@pytest.mark.parametrize("objective", ["energy", "time"])
def test_every_route_on_the_hill_passes_the_dense_limit_check(objective):
    # issue 23: a 2 m hill on the straight line gave an energy route at 59.4 W (limit 51 W);
    # the polished vertices move turns and arcs onto the flanks: every route returned holds
    # every limit by the independent 5 mm / 0.01 rad re-evaluation
    tmap = small_hill_map()
    veh = P.vehicle(tmap.vehicle_name)
    r = solve(tmap, veh, objective, **DETERMINISTIC)
    assert r.ok, r.message
    d = r.to_dict(tmap)
    pk, uk = independent_peaks(d, tmap, veh)
    assert pk <= TOL * veh.P_max, f"{objective}: {pk:.2f} W > {veh.P_max} W"
    assert uk <= TOL * veh.U_max
    assert max(d["verified"]["max_excess_pct"].values()) <= 0.5
    assert d["grade"]["max_uphill_rad"] > 0.05 or d["grade"]["max_downhill_rad"] > 0.05  # the route is on the hill's flanks
