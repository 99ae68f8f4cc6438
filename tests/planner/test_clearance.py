"""A route is clear continuously, not only at the search's samples.

The search checks the robot disc at samples ``ds`` apart along a piece; between two of
them a corner of an obstacle can come up to ``r - sqrt(r^2 - (ds/2)^2)`` closer than at
either (1.7 cm for r = 0.3 m, ds = 0.2 m). The samples clear the inflated radius
``maps_raster.sample_radius_m`` instead, and the route's dense verification checks every 1 cm on
the exact map and refuses a route that touches anything."""

import dataclasses
import math

import numpy as np
import pytest

from skidsteer.model import vehicle
from skidsteer.model.kinematics import arc_pose
from skidsteer.model.status import PlanStatus
from skidsteer.planner.search.plan import arc_model
from skidsteer.planner.search.plan_verify import min_clearance_m, route_result
from skidsteer.planner.search.local_tables import FREE_RADII_M
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import map_from_dict
from skidsteer.planner.world.maps_raster import sample_radius_m

R_ROBOT = 0.3
DS = 0.2
#: a triangle and a rotated square: corners at several angles
POLYS = ([[3.0, 3.0], [4.5, 3.2], [3.4, 4.6]], [[6.5, 2.0], [7.5, 3.0], [6.5, 4.0], [5.5, 3.0]])


def corner_map(radii=(0,)):
    return map_from_dict({
        "name": "corners", "bounds_m": [0, 0, 10, 7], "robot_radius_m": R_ROBOT, "default_terrain": "asphalt", "vehicle": "pioneer3at", "radii_m": list(radii),
        "start": {"x": 1.0, "y": 1.0, "heading_deg": 0}, "goal": {"x": 9.0, "y": 6.0, "heading_deg": 0},
        "obstacles": [{"polygon": p} for p in POLYS],
    })


def _path(x0, y0, h0, parts, step):
    """Points of consecutive tangent pieces ``(length, curvature)``: every piece's midpoint
    samples of spacing <= ``step`` (as the search samples) or, with ``step`` None, points
    every 1 mm; and the path's two ends."""
    mids, dense = [], []
    for L, k in parts:
        if step is None:
            s = np.linspace(0.0, L, math.ceil(L / 0.001) + 1)
        else:
            n = max(1, math.ceil(L / step - 1e-9))
            s = (np.arange(n) + 0.5) * L / n
        x, y, _ = arc_pose(np.full(s.shape, x0), np.full(s.shape, y0), np.full(s.shape, h0), s, k * s)
        (dense if step is None else mids).append(np.stack([x, y]))
        x0, y0, h0 = arc_pose(x0, y0, h0, L, k * L)
    return np.hstack(dense or mids)


def test_samples_clear_of_the_inflated_radius_make_the_continuous_piece_clear():
    m = corner_map()
    rng = np.random.default_rng(7)
    corners = np.vstack([np.asarray(p, float) for p in POLYS])
    passed = clipped_plain = 0
    for _ in range(1200):
        c = corners[rng.integers(len(corners))]
        # the path starts about a robot radius from a corner and passes it
        a = rng.uniform(0, 2 * math.pi)
        d = rng.uniform(0.3, 1.2)
        x0, y0 = c[0] + d * math.cos(a), c[1] + d * math.sin(a)
        # half of them aimed to pass the corner at about the robot's radius
        off = math.asin(min(1.0, rng.uniform(0.29, 0.33) / d)) * rng.choice([-1.0, 1.0]) if rng.random() < 0.5 else rng.uniform(-1.2, 1.2)
        h0 = math.atan2(c[1] - y0, c[0] - x0) + off
        radius = float(rng.choice([math.inf, *FREE_RADII_M]))
        k = 0.0 if math.isinf(radius) else float(rng.choice([-1.0, 1.0])) / radius
        parts = [(rng.uniform(0.05, 1.5), k)] + ([(rng.uniform(0.05, 1.5), 0.0)] if rng.random() < 0.5 else [])
        # each sample's radius: its piece's; next to the other piece, the larger (as the search)
        mids = [_path(x0, y0, h0, parts, DS)]
        n1 = _path(x0, y0, h0, parts[:1], DS).shape[1]
        rr = np.full(mids[0].shape[1], sample_radius_m(R_ROBOT, DS, radius))
        if len(parts) == 2:
            rr[n1 + 1:] = sample_radius_m(R_ROBOT, DS, math.inf)
        mid = mids[0]
        ends = np.array([[x0], [y0]]), _path(x0, y0, h0, parts, None)[:, -1:]
        if not all(bool(np.all(m.clearance_m(*e) > R_ROBOT)) for e in ends):
            continue
        dense = float(np.min(m.clearance_m(*_path(x0, y0, h0, parts, None))))
        mid_c = m.clearance_m(*mid)
        if np.all(mid_c > R_ROBOT) and dense <= R_ROBOT:
            clipped_plain += 1  # the defect: samples at the plain radius pass, the piece clips
        if np.all(mid_c > rr):
            passed += 1
            assert dense > R_ROBOT, f"samples clear {rr.max():.4f} m, the piece comes within {dense:.4f} m (radius {radius} m, parts {parts})"
    assert passed > 200  # enough pieces near the corners passed their samples
    assert clipped_plain > 2  # and without the inflation some would clip a corner


@pytest.fixture(scope="module")
def corner_planner():
    m = corner_map(radii=(0, 0.4, 1.0))
    return m, LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy")


def _corner_edges(m, n, seed):
    rng = np.random.default_rng(seed)
    c = np.asarray(POLYS[0][1], float)  # the triangle's sharpest corner
    for _ in range(n):
        a = rng.uniform(-0.6, 1.2)
        d = rng.uniform(0.6, 2.0)
        p = (c[0] + d * math.cos(a - 1.5), c[1] + d * math.sin(a - 1.5), rng.uniform(-math.pi, math.pi))
        q = (c[0] + d * math.cos(a + 1.2), c[1] + d * math.sin(a + 1.2), rng.uniform(-math.pi, math.pi))
        if m.is_free(p[0], p[1]) and m.is_free(q[0], q[1]):
            yield p, q


def test_the_search_edges_near_a_corner_are_clear_every_millimetre(corner_planner):
    m, lp = corner_planner
    feasible = 0
    for p, q in _corner_edges(m, 150, 3):
        c = lp.connect(p, q)
        if c.feasible:
            feasible += 1
            assert min_clearance_m(m, c.pieces(p), 0.001) > 0.0, (p, q, c.word)
    assert feasible > 20


def test_a_route_that_clips_an_obstacle_is_refused_not_returned(corner_planner, monkeypatch):
    m, lp = corner_planner
    # a search that checked no sample along its pieces: its straight through the triangle
    monkeypatch.setattr(lp, "costing", dataclasses.replace(lp.costing, clear=np.full_like(lp.costing.clear, np.inf)))
    lp._cache.clear()
    p, q = (2.4, 3.6, 0.0), (5.2, 3.6, 0.0)
    assert m.is_free(p[0], p[1]) and m.is_free(q[0], q[1])
    assert lp.connect(p, q).feasible and min_clearance_m(m, lp.connect(p, q).pieces(p)) < 0.0
    res = route_result(lp, [p, q], _common(m, p, q))
    assert res.status == PlanStatus.NO_FEASIBLE_ROUTE and "obstacle" in res.message and not res.pieces
    lp._cache.clear()


def _common(m, a, b):
    return {"objective": "energy", "planner": "test", "map_name": m.name, "start": a, "goal": b}


def test_verified_reports_the_routes_least_clearance(corner_planner):
    m, lp = corner_planner
    h = math.atan2(0.5, 1.0)
    p, q = (1.0, 1.0, h), (2.0, 1.5, h)  # one straight; the nearest thing is the map's edge y = 0 (and x = 0) at the start
    res = route_result(lp, [p, q], _common(m, p, q))
    assert res.status == PlanStatus.OK, res.message
    assert res.verified["min_clearance_m"] == pytest.approx(1.0 - R_ROBOT, abs=1e-9)
    assert res.verified["clearance_spacing_m"] == pytest.approx(0.01)
