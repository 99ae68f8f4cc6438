"""Dubins words vs OMPL, the affine speed interval vs the exact model, the energy-optimal
speed, the validator's two kinds of infeasible arcs, and heuristic admissibility."""

import math
import random

import numpy as np

from skidsteer.model import terrain, vehicle
from skidsteer.model.params import Terrain
from skidsteer.model.power import total_power
from skidsteer.model.steady import steady_state
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.arcs_pieces import Piece, sample_pieces
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map, map_from_dict


def _flat(t="vinyl"):
    return map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": t})


def test_speed_interval_matches_exact_steady_state_at_its_ends():
    v = vehicle()
    am = ArcModel(v, _flat(), margin=0.0)
    for rc in (0.2, 0.5, 1.2, 3.0):
        R = 1.5 * rc
        ln = am.lines(sample_pieces([Piece((10, 10, 0), 1 / R, 0.2)]))
        hi = float(ln.hi[0])
        inside = steady_state(v, terrain(), hi * 0.999, rc)
        outside = steady_state(v, terrain(), hi * 1.01, rc)
        assert inside.violations() == []
        assert outside.violations() != []


def test_chapter_example_infeasible_at_0p7_but_feasible_slower():
    v = vehicle()
    am = ArcModel(v, _flat(), margin=0.0)
    R = 1.5 * 1.2  # commanded 1.2 m on vinyl
    ln = am.lines(sample_pieces([Piece((10, 10, 0), 1 / R, 0.2)]))
    assert ln.hi[0] < 0.7 and ln.hi[0] > 0.3
    st = steady_state(v, terrain(), 0.7, 1.2)
    assert st.right.P[0] > v.P_max and st.P_total[0] < v.total_power_limit


def test_tight_arc_on_high_friction_is_infeasible_at_any_speed():
    v = vehicle()
    grass = {"mu": 0.9, "K": 0.01, "c_rr": 0.12, "alpha": 2.0}
    m = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "g", "terrains": {"g": grass}})
    am = ArcModel(v, m, margin=0.0)
    ln = am.lines(sample_pieces([Piece((10, 10, 0), 1 / 0.3, 0.2)]))
    assert ln.hi[0] < max(ln.lo[0], 1e-3)
    # exact model: even crawling breaks a limit
    st = steady_state(v, Terrain("g", **grass), 0.01, 0.15)
    assert st.violations() != []


def test_energy_optimal_speed_is_the_fastest_feasible():
    """Brute force with the exact model: energy per metre over feasible speeds."""
    v = vehicle()
    for rc, pitch in ((0.4, 0.0), (2.0, 0.05), (math.inf, -0.05), (0.8, 0.1)):
        speeds = np.linspace(0.05, 0.93, 60)
        st = steady_state(v, terrain(), speeds, rc, pitch=pitch)
        ok = np.array([not st.violations(k) for k in range(len(speeds))])
        e = total_power(st.left.P, st.right.P, v) / speeds
        best = speeds[ok][np.argmin(e[ok])]
        assert best == speeds[ok].max()


def test_heuristic_is_admissible():
    m = load_map("outdoor")
    v = vehicle()
    am = ArcModel(v, m)
    rng = random.Random(2)
    for obj in ("energy", "time", "weighted"):
        lp = LocalPlanner(am, obj)
        n = 0
        while n < 60:
            a = (rng.uniform(1, 29), rng.uniform(1, 19), rng.uniform(-3, 3))
            b = (a[0] + rng.uniform(-4, 4), a[1] + rng.uniform(-4, 4), rng.uniform(-3, 3))
            c = lp.connect(a, b)
            if not c.feasible:
                continue
            n += 1
            assert lp.heuristic(a, b) <= c.cost + 1e-9


def test_larger_radius_is_used_where_the_minimum_is_infeasible():
    """At 0.7 m/s on vinyl the 0.45 m radius breaks the outer motor's 51 W: the local
    planner must turn wider (arcs only: no turn in place)."""
    m = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "vinyl", "radii_m": [0.45, 1.0, 2.0, 3.5]})
    am = ArcModel(vehicle(), m)
    lp = LocalPlanner(am, "energy", speed_mps=0.7, turn_in_place=False)
    c = lp.connect((5.0, 5.0, 0.0), (10.0, 10.0, math.pi / 2))
    assert c.feasible and c.word.radius_m > min(m.radii_m)


def test_energy_heuristic_is_below_the_exact_energy_across_the_hill():
    """The climb-aware bound (lines A d + B dz from the edge tables) against the exact model:
    random connections over the outdoor hill, re-evaluated with steady_state at the exact
    model's own fastest feasible speeds."""
    m = load_map("outdoor")
    am = ArcModel(vehicle(), m)
    lp = LocalPlanner(am, "energy")
    rng = random.Random(5)
    n = tight = 0
    while n < 25:
        a = (rng.uniform(9, 21), rng.uniform(3, 15), rng.uniform(-3, 3))
        b = (a[0] + rng.uniform(-5, 5), a[1] + rng.uniform(-5, 5), rng.uniform(-3, 3))
        c = lp.connect(a, b)
        if not c.feasible:
            continue
        pieces = c.pieces(a)
        sp = am.exact_speeds(pieces, lp.max_speed_mps)
        if np.isnan(sp).any():
            continue
        n += 1
        e = am.exact(pieces, sp).energy_j
        h = lp.heuristic(a, b)
        assert h <= e + 1e-9, (a, b, h, e)
        tight += h > lp.energy_per_m_lb * math.hypot(b[0] - a[0], b[1] - a[1]) + 1.0
    assert tight > 10  # the climb-aware bound is really tighter than rolling + gravity alone
