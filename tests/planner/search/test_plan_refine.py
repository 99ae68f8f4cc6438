"""Route refinement (``plan_refine``). The continuous vertex polish (``polish_vertices``): a route is not bound to the
lattice's 16 headings. Across a band of dear terrain the cheapest route refracts (it
crosses the band more steeply than the straight line, Snell-like) at headings that no
grid vector has; the polished route takes them and is cheaper by the exact model, within
every limit."""

import math

import pytest

from skidsteer.model import vehicle
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import arc_model
from skidsteer.planner.search.plan_refine import polish_vertices, refine_route
from skidsteer.planner.search.plan_verify import VERIFY_TOL_PCT, route_result
from skidsteer.planner.search.lattice import HEADINGS, LatticeSpec, lattice_search
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import map_from_dict

GRASS = {"mu": 0.5, "K": 0.015, "c_rr": 0.12, "alpha": 2.0, "source": "assumed: short grass (scenarios/maps/outdoor.toml)"}
BAND_DIR_DEG = math.degrees(math.atan2(2.1, 15.0))  # the band's direction, ~8 deg


def band_map():
    """Asphalt 15 m x 10 m with a 2.6 m grass band at 8 deg; the straight line start -> goal
    meets it at 29 deg (half the scale of tests/data/optimum_maps/band.toml); turns in place
    only, so the lattice is quick."""
    return map_from_dict({
        "name": "band", "bounds_m": [0, 0, 15, 10], "robot_radius_m": 0.3, "default_terrain": "asphalt", "vehicle": "pioneer3at", "radii_m": [0],
        "start": {"x": 1.0, "y": 7.5, "heading_deg": 0}, "goal": {"x": 14.0, "y": 2.5, "heading_deg": 0},
        "terrains": {"grass": GRASS}, "regions": [{"terrain": "grass", "polygon": [[0, 3.0], [15, 5.1], [15, 7.7], [0, 5.6]]}],
    })


@pytest.fixture(scope="module")
def band_routes():
    m = band_map()
    v = vehicle(m.vehicle_name)
    lp = LocalPlanner(arc_model(v, m), "energy")
    s0, g0 = (m.start.x, m.start.y, m.start.heading), (m.goal.x, m.goal.y, m.goal.heading)
    lat = lattice_search(lp, s0, g0, LatticeSpec(res_m=1.0))
    assert lat.poses is not None
    pol = polish_vertices(lp, lat.poses)
    return m, v, lp, lat.poses, pol


def _legs(lp, poses):
    """(heading [deg], length [m], midpoint) of every straight of the route."""
    out = []
    for a, b in zip(poses[:-1], poses[1:]):
        for p in lp.connect(a, b).pieces(a):
            if p.kind == "straight" and p.length_m > 1e-6:
                e = p.end()
                out.append((math.degrees(p.travel_start[2]), p.length_m, ((p.start[0] + e[0]) / 2, (p.start[1] + e[1]) / 2)))
    return out


def test_the_band_crossing_takes_an_oblique_heading_no_lattice_direction_has(band_routes):
    m, _, lp, lat, pol = band_routes
    lattice_deg = [math.degrees(h) for h in HEADINGS]
    legs = _legs(lp, pol)
    off = [h for h, L, _ in legs if L > 1.0 and min(abs(math.remainder(h - d, 360.0)) for d in lattice_deg) > 2.0]
    assert off, f"every straight of the polished route is on a lattice heading: {legs}"
    # refraction: on the grass the route crosses more steeply than the straight line does
    names = m.terrain_names()
    grass = [h for h, L, (x, y) in legs if names[int(m.terrain_index([x], [y])[0])] == "grass"]
    assert grass
    line = math.degrees(math.atan2(m.goal.y - m.start.y, m.goal.x - m.start.x))
    assert abs(grass[0] - BAND_DIR_DEG) > abs(line - BAND_DIR_DEG) + 3.0


def test_the_polished_route_beats_the_16_heading_route_by_the_exact_model(band_routes):
    m, v, lp, lat, pol = band_routes
    common = dict(objective="energy", planner="lattice", map_name=m.name, start=lat[0], goal=lat[-1], stats={}, limits={"P_max": v.P_max})
    r16, rp = route_result(lp, lat, common), route_result(lp, pol, common)
    assert r16.ok and rp.ok and r16.exact.feasible and rp.exact.feasible
    assert rp.exact.energy_j < 0.99 * r16.exact.energy_j
    assert max(rp.verified["max_excess_pct"].values()) <= VERIFY_TOL_PCT
    assert pol[0] == lat[0] and pol[-1] == lat[-1]


def test_the_polish_is_deterministic_and_never_dearer(band_routes):
    m, v, lp, lat, pol = band_routes
    again = polish_vertices(LocalPlanner(arc_model(v, m), "energy"), lat)
    assert again == pol
    cost = lambda ps: sum(lp.connect(a, b).cost for a, b in zip(ps[:-1], ps[1:]))  # noqa: E731
    assert cost(pol) < cost(lat)
    # a route that is already a straight line stays one
    line = [lat[0], ((lat[0][0] + lat[-1][0]) / 2, (lat[0][1] + lat[-1][1]) / 2, 0.0), lat[-1]]
    assert cost(polish_vertices(lp, line)) <= cost(line)


def test_refinement_never_returns_a_dearer_route_and_keeps_it_feasible():
    m = load_map("lab")
    lp = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), "energy")
    # a deliberately poor (feasible) route: wiggles north of the bench, south of the cabinet
    poses = [(m.start.x, m.start.y, m.start.heading), (1.6, 3.2, 1.2), (3.8, 3.3, -0.3), (6.0, 2.8, 0.4), (m.goal.x, m.goal.y, m.goal.heading)]
    before = sum(lp.connect(a, b).cost for a, b in zip(poses[:-1], poses[1:]))
    assert math.isfinite(before)
    out, st = refine_route(lp, poses, max_trials=400)
    after = sum(lp.connect(a, b).cost for a, b in zip(out[:-1], out[1:]))
    assert all(lp.connect(a, b).feasible for a, b in zip(out[:-1], out[1:]))
    assert out[0] == poses[0] and out[-1] == poses[-1]
    assert after <= before and after < 0.95 * before
    assert st.cost_after == pytest.approx(after)
