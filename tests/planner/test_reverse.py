"""Driving backwards (negative speed): the physics of a backwards piece against the model
at negative speed, forward/backward symmetry on flat ground, words that reach their goal,
and the dead-end corridor that only reversing gets out of."""

import json
import math
import random

import numpy as np
import pytest
from cli_inprocess import run_in_process

from skidsteer.model import terrain, vehicle
from skidsteer.model.steady import steady_state
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.arcs_pieces import Piece
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.search.local_words import Word
from skidsteer.planner.world.maps import map_from_dict


def _flat(**kw):
    return map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "vinyl", "radii_m": [0.45, 0.9, 1.8], **kw})


def test_backwards_arc_is_the_model_at_negative_speed_and_mirrors_the_forward_arc():
    """A backwards piece of travel curvature kappa is the vehicle's command speed -v,
    radius -1/(alpha kappa); on flat ground it costs what the forward arc of the same travel
    curvature costs, with the motors swapped (mirror)."""
    v, t = vehicle(), terrain("vinyl")
    am = ArcModel(v, _flat())
    R = 0.9
    back = [Piece((10, 10, 0.0), 1 / R, 1.0, reverse=True)]
    fwd = [Piece((10, 10, 0.0), 1 / R, 1.0)]
    sb, sf = am.exact_speeds(back, 0.5), am.exact_speeds(fwd, 0.5)
    assert sb == pytest.approx(sf, rel=1e-12)
    eb, ef = am.exact(back, sb), am.exact(fwd, sf)
    assert eb.energy_j == pytest.approx(ef.energy_j, rel=1e-12) and eb.time_s == pytest.approx(ef.time_s, rel=1e-12)
    assert eb.peak_power_w["left"] == pytest.approx(ef.peak_power_w["right"]) and eb.peak_power_w["right"] == pytest.approx(ef.peak_power_w["left"])
    assert np.all(eb.speed < 0) and np.all(eb.left.omega < 0) and np.all(eb.right.omega < 0)
    st = steady_state(v, t, -sb[0], -R / t.alpha)
    assert eb.left.P[0] == pytest.approx(st.left.P[0], rel=1e-12) and eb.right.P[0] == pytest.approx(st.right.P[0], rel=1e-12)
    # the centre follows the travel curve: a quarter circle backwards ends a quarter turn on
    x, y, h = Piece((0, 0, 0.0), 1 / R, math.pi * R / 2, reverse=True).end()
    assert (x, y) == pytest.approx((-R, -R)) and math.remainder(h - math.pi / 2, 2 * math.pi) == pytest.approx(0, abs=1e-12)


def test_backwards_words_reach_their_goal_and_are_used_only_when_allowed():
    m = _flat(reverse=True, turn_in_place=False)
    lp = LocalPlanner(ArcModel(vehicle(), m), "energy")
    rng = random.Random(2)
    seen = False
    for _ in range(100):
        a = (rng.uniform(3, 17), rng.uniform(3, 17), rng.uniform(-3, 3))
        b = (rng.uniform(3, 17), rng.uniform(3, 17), rng.uniform(-3, 3))
        for types, amts, r in lp.words(a, b):
            end = Word(types, amts, r).pieces(a)[-1].end()
            assert end[:2] == pytest.approx(b[:2], abs=1e-6) and abs(math.remainder(end[2] - b[2], 2 * math.pi)) < 1e-6
            seen |= types.islower()
    assert seen
    # straight backwards is the cheapest way to a pose right behind
    c = lp.connect((10, 10, 0.0), (7, 10, 0.0))
    assert c.word.types.islower() and c.length_m == pytest.approx(3.0)
    fwd = LocalPlanner(ArcModel(vehicle(), _flat(turn_in_place=False)), "energy").connect((10, 10, 0.0), (7, 10, 0.0))
    assert not fwd.word.types.islower() and fwd.energy_j > c.energy_j


def _run(*args):
    return run_in_process("plan", "dead_end", *args)


def test_dead_end_needs_reversing():
    r = _run("--json", "--time", "1")
    assert r.returncode == 1, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == "no feasible route" and "reversing is off (reverse = false; plan --reverse allows it)" in d["message"]
    r = _run("--json", "--time", "1", "--reverse")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["feasible"] and d["segments"][0]["speed_mps"] < 0
    assert d["segments"][0]["commanded_radius_m"] * d["segments"][0]["radius_m"] <= 0 or d["segments"][0]["kind"] == "straight"
