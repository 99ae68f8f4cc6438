"""A route with its timing: a planned route's poses are reached at length over speed and end
at the route's time and energy; a profile's poses are its nodes at their times and speeds."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.reporting import jsonable
from skidsteer.planner.profiles import profile as pr
from skidsteer.planner.profiles.profile_problem import ProfileProblem
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.world.maps import map_from_dict
from skidsteer.planner.search.plan import solve
from skidsteer.planner.routes.timed_route import route_from_plan, route_from_profile

VEH = P.vehicle("pioneer3at")

PAD = {"name": "pad", "vehicle": "pioneer3at", "default_terrain": "vinyl", "bounds_m": [0, 0, 6, 5], "radii_m": [0.9],
       "turn_in_place": False, "start": {"x": 1, "y": 1.5, "heading_deg": 0}, "goal": {"x": 4.5, "y": 3, "heading_deg": 0}}


@pytest.fixture(scope="module")
def planned():
    tmap = map_from_dict(PAD)
    res = solve(tmap, VEH, "energy", planner="lattice")
    assert res.ok
    return res, tmap, route_from_plan(res, tmap)


def test_a_planned_route_ends_at_its_time_and_energy(planned):
    res, _, tr = planned
    assert tr.t[0] == 0.0 and np.all(np.diff(tr.t) > 0)
    assert tr.t[-1] == pytest.approx(res.exact.time_s) and tr.energy_j[-1] == pytest.approx(res.exact.energy_j)
    assert (tr.x[0], tr.y[0]) == pytest.approx(res.start[:2]) and (tr.x[-1], tr.y[-1]) == pytest.approx(res.goal[:2])
    assert tr.plan is not None and tr.plan["segments"] == jsonable([s.to_dict() for s in res.segments])


def test_between_poses_at_one_speed_the_time_is_the_distance_over_the_speed(planned):
    _, _, tr = planned
    dt, ds = np.diff(tr.t), np.hypot(np.diff(tr.x), np.diff(tr.y))
    same = (np.abs(np.diff(tr.speed)) < 1e-12) & (np.abs(tr.speed[1:]) > 0) & (ds > 1e-4)
    assert same.sum() > 10
    # chords of arcs are a little shorter than the arc travelled
    assert np.all(ds[same] <= np.abs(tr.speed[1:][same]) * dt[same] * (1 + 1e-9))
    assert np.allclose(ds[same], np.abs(tr.speed[1:][same]) * dt[same], rtol=2e-3)


def test_a_profile_is_timed_at_its_nodes():
    res = pr.solve_profile(ProfileProblem(from_pieces([1.2], [0.0], "vinyl"), VEH, objective="time", nodes=20))
    assert res.success
    tr = route_from_profile(res)
    assert np.array_equal(tr.t, np.asarray(res.t, float)) and np.array_equal(tr.speed, np.asarray(res.v, float))
    assert tr.x[-1] == pytest.approx(1.2) and tr.label == "profile_time"
    assert tr.energy_j[-1] == pytest.approx(res.total_energy_J, rel=1e-9)
