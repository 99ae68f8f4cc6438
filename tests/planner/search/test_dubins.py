"""The Dubins words (``planner/search/dubins.py``): every word reaches its goal pose, the shortest is
OMPL's ``DubinsStateSpace`` distance, and the inner loop's fused form is the least of all
admissible words."""

import math
import random

from ompl import base as ob

from skidsteer.planner.search.dubins import dubins_words, propagate


def test_dubins_words_reach_goal_and_match_ompl():
    rng = random.Random(1)
    for _ in range(300):
        R = rng.choice([0.3, 1.0, 2.5])
        s = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-4, 4))
        g = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-4, 4))
        ws = dubins_words(s, g, R)
        for w in ws:
            p = s
            for k, L in zip(w.curvatures(), w.lengths_m):
                p = propagate(p, k, L)
            assert math.hypot(p[0] - g[0], p[1] - g[1]) < 1e-6
            assert abs(math.remainder(p[2] - g[2], 2 * math.pi)) < 1e-6
        sp = ob.DubinsStateSpace(R)
        a, b = sp.allocState(), sp.allocState()
        a.setX(s[0]); a.setY(s[1]); a.setYaw(s[2])  # noqa: E702
        b.setX(g[0]); b.setY(g[1]); b.setYaw(g[2])  # noqa: E702
        assert abs(sp.distance(a, b) - ws[0].length_m) < 1e-9


def test_shortest_dubins_word_is_the_least_of_all_words():
    # the inner loop's fused form against the list of every admissible word
    from skidsteer.planner.search.dubins import _normalised, _words, shortest

    rng = random.Random(3)
    for _ in range(2000):
        a = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-7, 7))
        b = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-7, 7)) if rng.random() < 0.9 else (a[0], a[1], rng.uniform(-7, 7))
        r = rng.choice((0.3, 1.0, 2.5))
        ref = min(_words(*_normalised(a, b, r)), key=lambda w: w[1] + w[2] + w[3])
        assert shortest(a, b, r) == (ref[0], ref[1] * r, ref[2] * r, ref[3] * r)
