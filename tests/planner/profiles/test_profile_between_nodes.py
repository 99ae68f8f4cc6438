"""Profiles hold between their nodes: an independent dense re-evaluation (steady_state plus
the inertial term M domega/dt through model.dynamics, on the true path with the map's
grade) of the profile as it will be driven (v^2 linear in s between nodes), on a path whose
curvature changes between grid nodes, over a hill's flank, and on the outdoor route.
Each case also shows that the old discretisation (one curvature per node, a segment's mean
grade) breaks the limits there, so these tests would have caught it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import dynamics as D
from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.steady import steady_state
from skidsteer.planner.world import maps as M
from skidsteer.planner.routes.ground_path import GroundPath, from_pieces, with_map
from skidsteer.planner.routes.ground_path_waypoints import from_waypoints
from skidsteer.planner.profiles import profile as pr, profile_problem as pq
from skidsteer.planner.routes.ground_path import PathGrid

VEH = P.vehicle("pioneer3at")
VINYL = P.terrain("vinyl")
TOL = 1.005  # 0.5 %


def independent(path, s_nodes, v_nodes, terrains, tmap=None, ds=0.002, law="exponential"):
    """Peak power, peak |U|, energy and time of the profile on the true path, evaluated every
    ``ds`` metres without the profile module: own pose integration, the map's pitch there,
    steady torques from ``steady_state`` and the inertial torque of the wheel accelerations
    ``domega/dt = (a (1 -+ kc B/2) -+ v^2 dkc/ds B/2) / r``."""
    L = path.length
    # every interval from its start to its end node (a node is seen from both sides: the
    # robot arrives with one acceleration and curvature slope and leaves with another)
    parts = [np.union1d(np.arange(a, b, ds), [a, b]) for a, b in zip(s_nodes[:-1], s_nodes[1:])]
    k = np.concatenate([np.full(p.size, i) for i, p in enumerate(parts)])
    s = np.concatenate(parts)
    u = (s - s_nodes[k]) / np.diff(s_nodes)[k]
    b = (1 - u) * v_nodes[k] ** 2 + u * v_nodes[k + 1] ** 2
    v = np.sqrt(np.maximum(b, 0.0))
    acc = (v_nodes[k + 1] ** 2 - v_nodes[k] ** 2) / (2 * np.diff(s_nodes)[k])
    # curvature and its slope by finite differences of the path's curvature, inside the interval
    h = 1e-6
    inner = np.clip(s, s_nodes[k] + h, s_nodes[k + 1] - h)
    kap = np.interp(np.clip(s, s_nodes[k] + 1e-12, s_nodes[k + 1] - 1e-12), path.s_knots, path.kappa_knots)
    dkap = (np.interp(inner + h, path.s_knots, path.kappa_knots) - np.interp(inner - h, path.s_knots, path.kappa_knots)) / (2 * h)
    if tmap is not None:
        f = np.union1d(np.arange(0.0, L, 2e-4), s)
        kf = np.interp(f, path.s_knots, path.kappa_knots)
        h = path.start[2] + np.concatenate([[0.0], np.cumsum(np.diff(f) * (kf[1:] + kf[:-1]) / 2)])
        hm = (h[1:] + h[:-1]) / 2
        x = path.start[0] + np.concatenate([[0.0], np.cumsum(np.diff(f) * np.cos(hm))])
        y = path.start[1] + np.concatenate([[0.0], np.cumsum(np.diff(f) * np.sin(hm))])
        xs, ys, hs = (np.interp(s, f, q) for q in (x, y, h))
        pitch = tmap.pitch(xs, ys, hs)
        names = np.array([tmap.terrains[t].name for t in tmap.terrain_index(xs, ys)], dtype=object)
    else:
        pitch = np.asarray(path.pitch(inner))
        names = np.array(path.terrain_at(inner), dtype=object)
    Pl, Pr, Ul, Ur = (np.empty(s.size) for _ in range(4))
    for nm in dict.fromkeys(names):
        tr, sel = terrains[nm], names == nm
        kc, dkc = tr.alpha * kap[sel], tr.alpha * dkap[sel]
        rc = np.where(kc == 0, math.inf, 1 / np.where(kc == 0, 1.0, kc))
        st = steady_state(VEH, tr, np.maximum(v[sel], 1e-9), rc, pitch=pitch[sel], law=law)
        half = VEH.B / 2
        dwl = (acc[sel] * (1 - kc * half) - v[sel] ** 2 * dkc * half) / VEH.r
        dwr = (acc[sel] * (1 + kc * half) + v[sel] ** 2 * dkc * half) / VEH.r
        Mm = D.mass_matrix(VEH, tr.alpha)
        left = PW.motor_state(st.left.tau + Mm[0, 0] * dwl + Mm[0, 1] * dwr, v[sel] * (1 - kc * half) / VEH.r, VEH)
        right = PW.motor_state(st.right.tau + Mm[1, 0] * dwl + Mm[1, 1] * dwr, v[sel] * (1 + kc * half) / VEH.r, VEH)
        Pl[sel], Pr[sel], Ul[sel], Ur[sel] = left.P, right.P, left.U, right.U
    drawn = np.maximum(Pl, 0) + np.maximum(Pr, 0)
    vs = v[1:] + v[:-1]
    dt = np.where((vs > 0) & (k[1:] == k[:-1]), 2 * np.diff(s) / np.where(vs > 0, vs, 1.0), 0.0)
    return {"P": float(max(Pl.max(), Pr.max())), "U": float(max(np.abs(Ul).max(), np.abs(Ur).max())), "V": float(v.max()),
            "E": float(np.sum(dt * (drawn[1:] + drawn[:-1]) / 2)), "T": float(dt.sum())}


def assert_holds(res, ind, reaches_limit=True):
    assert ind["P"] <= TOL * VEH.P_max, ind
    assert ind["U"] <= TOL * VEH.U_max, ind
    # the profile really uses the motors up to a limit (the check is not vacuous)
    if reaches_limit:  # a power, voltage or (on a straight) the top-speed limit
        assert max(ind["P"] / VEH.P_max, ind["U"] / VEH.U_max, ind["V"] / VEH.v_max) >= 0.99
    assert res.total_energy_J == pytest.approx(ind["E"], rel=0.02)
    assert res.total_time_s == pytest.approx(ind["T"], rel=1e-3)
    ver = res.to_dict(samples=False)["verified"]
    assert ver["spacing_m"] <= 0.005 and ver["points"] >= (res.s[-1] - res.s[0]) / 0.005  # every 5 mm or finer
    assert all(ver["max_excess_pct"][q] is None or ver["max_excess_pct"][q] <= 0.5 for q in ("power", "voltage", "current"))


def old_grid(path: GroundPath, n: int) -> PathGrid:
    """The old discretisation: equally spaced nodes, one curvature per node, linear between."""
    s = np.linspace(0.0, path.length, n)
    x, y, h = path.poses(s)
    return PathGrid(s, path.curvature(s), path.terrain_at(s), path.pitch(s), x, y, h)


@pytest.mark.parametrize("objective", ["time", "energy"])
def test_curvature_ramps_between_grid_nodes(objective):
    # ramp corners at 0.93, 1.13, 1.93, 2.13 m: between the 0.1 m grid's nodes
    path = from_pieces([1.03, 1.0, 1.05], [0.0, 1 / 0.6, 0.0], transition_m=0.2)
    res = pr.solve_profile(pq.ProfileProblem(path, VEH, objective=objective, nodes=31))
    assert res.success, res.message
    assert set(np.round(path.s_knots, 9)) <= set(np.round(res.s, 9))  # nodes at every knot
    assert_holds(res, independent(path, res.s, res.v, {"vinyl": VINYL}))
    # the old grid, evaluated the same way on the true path, breaks the power limit
    old = pr.solve_profile(pq.ProfileProblem(old_grid(path, 31), VEH, objective=objective))
    assert old.success
    assert independent(path, old.s, old.v, {"vinyl": VINYL})["P"] > TOL * VEH.P_max


def hill_map() -> M.TerrainMap:
    return M.TerrainMap("flank", (0.0, 0.0, 20.0, 10.0), (VINYL,), hills=(M.Hill(10.0, 5.0, 0.5, 2.0),))


def test_path_over_a_hills_flank_uses_the_maps_grade_at_each_node():
    tmap = hill_map()
    flat = from_pieces([12.0], [0.0], start=(4.0, 3.8, 0.0))  # 1.2 m beside the top
    path = with_map(flat, tmap)
    assert np.max(path.pitch_values) > 0.1 and np.min(path.pitch_values) < -0.1
    for objective in ("time", "energy"):
        res = pr.solve_profile(pq.ProfileProblem(path, VEH, objective=objective))
        assert res.success, res.message
        assert_holds(res, independent(path, res.s, res.v, {"vinyl": VINYL}, tmap=tmap))
    # the segment's mean grade instead (what the plan gave before): the limit breaks uphill
    mean = from_pieces([12.0], [0.0], pitches=float(np.mean(path.pitch_values)), start=(4.0, 3.8, 0.0))
    old = pr.solve_profile(pq.ProfileProblem(mean, VEH, objective="time"))
    assert independent(mean, old.s, old.v, {"vinyl": VINYL}, tmap=tmap)["P"] > TOL * VEH.P_max


def test_outdoor_energy_route_profiles_hold_between_nodes():
    from skidsteer.planner.search.plan import solve

    tmap = M.load_map("outdoor")
    # an iteration budget (not the wall clock) stops the search: the same route on any machine
    route = solve(tmap, VEH, "energy", seed=1, iterations=1500, time_s=120.0)
    assert route.ok
    # the robot stops for each turn in place (a heading change at zero length): every run
    # between them is a path of its own, profiled rest to rest and checked on its own
    runs, run = [], []
    for seg in route.to_dict(tmap)["segments"]:
        if seg.get("kind") == "turn-in-place":
            runs, run = runs + [run] if run else runs, []
        else:
            run.append(seg)
    runs += [run] if run else []
    assert runs
    terrains = {t.name: t for t in tmap.terrains}
    longest = max(range(len(runs)), key=lambda i: sum(float(g["length_m"]) for g in runs[i]))
    for i, segs in enumerate(runs):
        path = pq.path_of_plan({"segments": segs}, tmap=tmap)
        if path.length < 0.05:
            continue
        for objective in ("energy", "time"):
            res = pr.solve_profile(pq.ProfileProblem(path, VEH, terrains=terrains, objective=objective))
            assert res.success, res.message
            assert_holds(res, independent(path, res.s, res.v, terrains, tmap=tmap), reaches_limit=i == longest and objective == "time")


def test_refinement_adds_nodes_where_the_dense_check_finds_an_excess():
    # 8 nodes on a slalom (a waypoint spline: its knots are samples of a smooth curve, not
    # nodes): the ends and middles of the long intervals miss the curvature peaks, so the
    # dense check finds the limit broken and nodes are added there until it holds
    x = np.linspace(0.0, 4.0, 17)
    path = from_waypoints(x, 0.3 * np.sin(math.pi * x))
    loose = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="time", nodes=8), verify_refine=False)
    chk = pr.verify(loose)
    assert chk.max_excess_pct["power"] > 5.0
    res = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="time", nodes=8))
    assert res.refinements >= 1 and res.n > loose.n
    ex = res.verification.max_excess_pct
    assert ex["power"] <= 0.5 and ex["voltage"] <= 0.5
    assert_holds(res, independent(path, res.s, res.v, {"vinyl": VINYL}))
