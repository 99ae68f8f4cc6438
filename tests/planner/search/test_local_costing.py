"""The vectorised costing of candidate words (``planner/search/local_costing.py``): its pieces start
where each word takes the robot, and a lattice primitive prepared at the origin costs, from
any start, what the same words cost there."""

import math
import random

import pytest

from skidsteer.model import vehicle
from skidsteer.planner.search.lattice import HEADINGS, _primitive_set
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.search.local_words import Word
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import arc_model


@pytest.fixture(scope="module")
def outdoor():
    m = load_map("outdoor")
    return m, arc_model(vehicle(m.vehicle_name), m)


def _motions(m, n, seed):
    """Random motions on the map: random starts, ends up to 8 m away at any heading."""
    rng = random.Random(seed)
    x0, y0, x1, y1 = m.bounds
    for _ in range(n):
        a = (rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
        d, th = rng.uniform(0.0, 8.0), rng.uniform(-math.pi, math.pi)
        yield a, (a[0] + d * math.cos(th), a[1] + d * math.sin(th), rng.uniform(-math.pi, math.pi))


def test_pieces_start_where_the_word_takes_the_robot(outdoor):
    # the pieces' start poses of the vectorised pass against Word.pieces (arc_pose)
    m, am = outdoor
    lp = LocalPlanner(am, "energy", reverse=True)
    for a, b in _motions(m, 60, 9):
        words = lp.words(a, b)
        pc = lp.costing._word_pieces([(a, b, words)], words, [0] * len(words))
        ref = [p for types, amts, r in words for p in Word(types, amts, r).pieces(a)]
        assert len(ref) == len(pc.x)
        for k, p in enumerate(ref):
            h = p.start[2] + (math.pi if p.reverse else 0.0)
            assert abs(pc.x[k] - p.start[0]) < 1e-12 and abs(pc.y[k] - p.start[1]) < 1e-12 and abs(math.remainder(pc.heading[k] - h, 2 * math.pi)) < 1e-12


@pytest.mark.parametrize("objective", ["energy", "time"])
def test_a_primitive_costs_from_any_start_what_its_words_cost_there(outdoor, objective):
    """A word's geometry does not depend on where it starts: the lattice's successors of a
    heading, prepared once at the origin, cost from each start what the same words cost
    when their pieces are built there (feasibility, word, speeds; costs to rounding)."""
    m, am = outdoor
    lp = LocalPlanner(am, objective)
    rng = random.Random(4)
    x0, y0, x1, y1 = m.bounds
    compared = feasible = 0
    for k in (0, 3, 6):
        offs, prim = _primitive_set(lp, 1.0, k)
        first = [sum(prim.counts[:q]) for q in range(len(prim.counts))]
        for _ in range(15):
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
            a = (x, y, HEADINGS[k])
            got = lp.connect_primitives(prim, x, y)
            queries = [(a, (x + di * 1.0, y + dj * 1.0, HEADINGS[k2]), prim.words[f:f + n]) for (di, dj, k2), f, n in zip(offs, first, prim.counts)]
            ref = lp.connect_many(queries)
            for g, r in zip(got, ref):
                compared += 1
                assert g.feasible == r.feasible and g.reason == r.reason
                if r.feasible:
                    feasible += 1
                    assert g.word == r.word and g.speeds == pytest.approx(r.speeds, rel=1e-9)
                    assert g.cost == pytest.approx(r.cost, rel=1e-9) and g.energy_j == pytest.approx(r.energy_j, rel=1e-9)
    assert compared > 100 and feasible > 30
