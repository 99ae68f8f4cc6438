"""The single connection (``LocalPlanner._connect``: the end pose checked first, then every
candidate word costed) is what one pass over every candidate word (``WordCosting.evaluate``)
gives: same feasibility, reason, word and speeds, cost to 1e-9 relative."""

import math
import random

import pytest

from skidsteer.model import params as P
from skidsteer.model import vehicle
from skidsteer.model.effects import library
from skidsteer.model.robot import RobotModel
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map, map_from_dict
from skidsteer.planner.search.plan import arc_model


@pytest.fixture(scope="module")
def models():
    out = {}
    for name in ("outdoor", "lab", "narrow"):
        m = load_map(name)
        out[name] = (m, arc_model(vehicle(m.vehicle_name), m))
    # the robot's effects (rate tables) on a small hill
    m = map_from_dict({"bounds_m": [0, 0, 12, 12], "default_terrain": "asphalt", "vehicle": "husky-a200", "radii_m": [0.6, 1.5],
                       "elevation": {"hills": [{"x": 6, "y": 6, "height_m": 1.0, "sigma_m": 2.0}]}})
    veh = P.vehicle(m.vehicle_name)
    lib = library()
    fx = RobotModel(veh, {}, tuple(lib[n] for n in ("viscous", "no-load-current")), {"visc_c": 0.3, "i_0": 1.0})
    out["hill+effects"] = (m, ArcModel(veh, m, robot=fx))
    return out


def _motions(m, n, seed):
    rng = random.Random(seed)
    x0, y0, x1, y1 = m.bounds
    for k in range(n):
        a = (rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
        if k % 25 == 0:  # a turn on the spot, and no motion at all
            yield a, (a[0], a[1], a[2] if k % 50 == 0 else rng.uniform(-math.pi, math.pi))
            continue
        d, th = rng.uniform(0.0, 8.0), rng.uniform(-math.pi, math.pi)
        yield a, (a[0] + d * math.cos(th), a[1] + d * math.sin(th), rng.uniform(-math.pi, math.pi))


@pytest.mark.parametrize("name, objective, reverse", [("outdoor", "energy", False), ("outdoor", "weighted", True), ("lab", "time", False),
                                                      ("narrow", "energy", True), ("hill+effects", "energy", False)])
def test_fast_connection_equals_every_word_costed(models, name, objective, reverse):
    m, am = models[name]
    lp = LocalPlanner(am, objective, reverse=reverse)
    feasible = end_blocked = 0
    for a, b in _motions(m, 120, 5):
        fast = lp._connect(a, b)
        words = lp.words(a, b)
        full = lp.costing.evaluate([(a, b, words)])[0]
        end_blocked += math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-6 and not lp._tables.free_at(b[0], b[1])
        assert fast.feasible == full.feasible and fast.reason == full.reason, (a, b, fast, full)
        if not full.feasible:
            continue
        feasible += 1
        assert fast.word == full.word and fast.speeds == full.speeds, (a, b, fast.word, full.word)
        for f, g in ((fast.cost, full.cost), (fast.energy_j, full.energy_j), (fast.time_s, full.time_s), (fast.length_m, full.length_m)):
            assert abs(f - g) <= 1e-9 * abs(g) + 1e-12, (a, b, f, g)
    assert feasible > 10 and end_blocked > 0  # both ways through _connect were taken


