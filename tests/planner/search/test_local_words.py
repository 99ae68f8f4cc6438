"""A connection's words (``planner/search/local_words.py``): each word the local planner offers
drives from its start to exactly its goal pose, and a turn in place takes the shorter way
round."""

import math
import random

import pytest

from skidsteer.model import vehicle
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.search.local_words import Word, wrap_angle
from skidsteer.planner.world.maps import map_from_dict


def _flat(t="vinyl"):
    return map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": t})


def test_words_reach_their_goal_pose():
    m = _flat()
    lp = LocalPlanner(ArcModel(vehicle(), m), "energy")
    rng = random.Random(3)
    kinds = set()
    for _ in range(200):
        a = (rng.uniform(3, 17), rng.uniform(3, 17), rng.uniform(-3, 3))
        b = (rng.uniform(3, 17), rng.uniform(3, 17), rng.uniform(-3, 3))
        for types, amts, rad in lp.words(a, b):
            ps = Word(types, amts, rad).pieces(a)
            end = ps[-1].end() if ps else a
            assert math.hypot(end[0] - b[0], end[1] - b[1]) < 1e-6, types
            assert abs(math.remainder(end[2] - b[2], 2 * math.pi)) < 1e-6, types
            kinds.add(types)
    assert "TST" in kinds and any(k.startswith("T") and len(k) == 4 for k in kinds) and any(k.endswith("T") and len(k) == 4 for k in kinds)


def test_a_turn_in_place_takes_the_shorter_way_round():
    rng = random.Random(7)
    for _ in range(500):
        a = rng.uniform(-20.0, 20.0)
        w = wrap_angle(a)
        assert -math.pi <= w < math.pi
        assert math.remainder(w - a, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    # a quarter turn either way, and exactly half a turn, the CW way (the interval's left end)
    assert wrap_angle(1.5 * math.pi) == pytest.approx(-0.5 * math.pi) and wrap_angle(-1.5 * math.pi) == pytest.approx(0.5 * math.pi)
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)


def test_a_words_length_is_what_its_pieces_drive():
    """``Word.length_m`` (the distance driven; turns in place drive none) is the sum of its
    pieces' lengths, and a connection's pieces are its word's."""
    lp = LocalPlanner(ArcModel(vehicle(), _flat()), "energy", reverse=True)
    rng = random.Random(5)
    for _ in range(100):
        a = (rng.uniform(3, 17), rng.uniform(3, 17), rng.uniform(-3, 3))
        b = (rng.uniform(3, 17), rng.uniform(3, 17), rng.uniform(-3, 3))
        for types, amts, rad in lp.words(a, b):
            w = Word(types, amts, rad)
            driven = sum(p.length_m for p in w.pieces(a) if not p.turn_in_place)
            assert w.length_m == pytest.approx(driven, abs=1e-9)
            assert sum(w.lengths_m) == pytest.approx(w.length_m)
        c = lp.connect(a, b)
        assert c.feasible and c.pieces(a) == c.word.pieces(a) and c.length_m == pytest.approx(c.word.length_m, abs=1e-9)
