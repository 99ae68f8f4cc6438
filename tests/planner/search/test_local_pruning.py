"""Branch and bound over candidate words (``planner/search/local_pruning.py``): the pruned
batch gives what costing every word gives (same word, speeds, reason; costs to the last
digit) on flat, graded, reversing and turn-in-place-only maps and for each objective; each
word's bound is below its own cost; the bound prunes where the physics allows one."""

import math
import random
from pathlib import Path

import pytest

from skidsteer.model import params as P
from skidsteer.model import vehicle
from skidsteer.model.effects import library
from skidsteer.model.robot import RobotModel
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.search.local_pruning import WordBound, evaluate_pruned, word_bound
from skidsteer.planner.search.plan import arc_model
from skidsteer.planner.world.maps import load_map, map_from_dict

OPT = Path(__file__).resolve().parents[2] / "data" / "optimum_maps"


@pytest.fixture(scope="module")
def models():
    out = {}
    for name in ("lab", "outdoor"):
        m = load_map(name)
        out[name] = (m, arc_model(vehicle(m.vehicle_name), m))
    for name in ("reverse", "hill"):
        m = load_map(str(OPT / f"{name}.toml"))
        out[name] = (m, arc_model(vehicle(m.vehicle_name), m))
    m = map_from_dict({"bounds_m": [0, 0, 12, 12], "default_terrain": "asphalt", "vehicle": "husky-a200", "radii_m": [0],
                       "obstacles": [{"rect": [5, 4, 6, 8]}]})
    out["turns only"] = (m, arc_model(vehicle(m.vehicle_name), m))
    return out


def _motions(m, n, seed):
    """Random motions: ends up to 6 m away at any heading, a few pure turns on the spot."""
    rng = random.Random(seed)
    x0, y0, x1, y1 = m.bounds
    for k in range(n):
        a = (rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
        d = 0.0 if k % 20 == 0 else rng.uniform(0.05, 6.0)
        th = rng.uniform(-math.pi, math.pi)
        yield a, (a[0] + d * math.cos(th), a[1] + d * math.sin(th), rng.uniform(-math.pi, math.pi))


CASES = [("lab", "energy", {}), ("lab", "time", {}), ("lab", "weighted", {"reverse": True}), ("lab", "energy", {"speed_mps": 0.5}),
         ("reverse", "energy", {}), ("turns only", "energy", {}), ("turns only", "time", {}), ("outdoor", "time", {}), ("hill", "time", {})]


@pytest.mark.parametrize("name, objective, kw", CASES)
def test_pruned_batch_equals_every_word_costed(models, name, objective, kw):
    m, am = models[name]
    lp = LocalPlanner(am, objective, **kw)
    assert lp._word_bound is not None
    moving = [(a, b) for a, b in _motions(m, 80, 3) if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-6]
    queries = [(a, b, lp.words(a, b)) for a, b in moving]
    ref = lp.costing.evaluate(queries)
    got = lp.connect_many([(a, b, None) for a, b in moving])
    single = [lp._connect(a, b) for a, b in moving]
    feasible = 0
    for g, r, s in zip(got, ref, single):
        assert g == r == s  # the same word, speeds, reason and floats, to the last digit
        feasible += r.feasible
    assert feasible >= 10


@pytest.mark.parametrize("name, objective", [("lab", "energy"), ("lab", "time"), ("outdoor", "time"), ("turns only", "energy")])
def test_each_word_costs_at_least_its_bound(models, name, objective):
    # the bound from the word's geometry against the word costed alone on the tables
    m, am = models[name]
    lp = LocalPlanner(am, objective)
    checked = 0
    for a, b in _motions(m, 60, 8):
        if math.hypot(b[0] - a[0], b[1] - a[1]) <= 1e-6:
            continue
        for w in lp.words(a, b):
            c = lp.costing.evaluate([(a, b, [w])])[0]
            if c.feasible:
                checked += 1
                assert lp._word_bound.of(w) <= c.cost * (1 + 1e-12)
    assert checked > 20


def test_flat_energy_prunes_most_words(models):
    # on flat vinyl the energy bound is near each word's cost: most words are never costed
    m, am = models["lab"]
    lp = LocalPlanner(am, "energy")
    costed = []
    real = lp.costing.evaluate

    class Counting:
        tables = lp.costing.tables

        @staticmethod
        def evaluate(qs):
            costed.append(sum(len(ws) for _, _, ws in qs))
            return real(qs)

    queries = [(a, b, lp.words(a, b)) for a, b in _motions(m, 60, 4) if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-6]
    assert evaluate_pruned(Counting, queries, lp._word_bound) == real(queries)
    assert sum(costed) < 0.5 * sum(len(ws) for _, _, ws in queries)


def test_ties_go_to_the_first_word_as_without_pruning(models):
    # the same word twice, and the cheapest word repeated after dearer ones: the first wins
    m, am = models["lab"]
    lp = LocalPlanner(am, "energy")
    for a, b in list(_motions(m, 30, 6))[1:]:
        ws = lp.words(a, b)
        for words in (ws + ws, ws[::-1] + ws, [ws[-1]] + ws + [ws[0]]):
            assert evaluate_pruned(lp.costing, [(a, b, words)], lp._word_bound) == lp.costing.evaluate([(a, b, words)])


def test_no_bound_where_the_physics_gives_none(models):
    # graded energy (its lines bound a route's height gain, not a word's samples), the
    # path length, the robot's effects: every word is costed
    assert LocalPlanner(models["hill"][1], "energy")._word_bound is None
    assert LocalPlanner(models["outdoor"][1], "weighted")._word_bound is None
    assert LocalPlanner(models["lab"][1], "length")._word_bound is None
    m = map_from_dict({"bounds_m": [0, 0, 12, 12], "default_terrain": "asphalt", "vehicle": "husky-a200", "radii_m": [0.6, 1.5]})
    veh = P.vehicle(m.vehicle_name)
    lib = library()
    fx = RobotModel(veh, {}, tuple(lib[n] for n in ("viscous", "no-load-current")), {"visc_c": 0.3, "i_0": 1.0})
    assert LocalPlanner(ArcModel(veh, m, robot=fx), "time")._word_bound is None
    assert word_bound("energy", energy_line=(0.0, 0.0), weight_w=20.0, speed_ub_mps=1.0, yaw_rate_ub=1.0) is None


def test_word_bound_prices_metres_arcs_and_turns():
    wb = WordBound(2.0, 3.0, 5.0)
    # 1 m of arc at r = 0.5 (2 rad), 2 m straight, a quarter turn in place, 0.5 m backwards straight
    assert wb.of(("TLSs", (-math.pi / 2, 1.0, 2.0, 0.5), 0.5)) == pytest.approx(2.0 * 3.5 + 3.0 * 2.0 + 5.0 * math.pi / 2)
    t = word_bound("time", energy_line=None, weight_w=0.0, speed_ub_mps=0.5, yaw_rate_ub=math.inf)
    assert t == WordBound(2.0, 0.0, 0.0)
