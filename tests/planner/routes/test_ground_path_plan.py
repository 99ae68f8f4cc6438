"""The ground path of a plan's JSON: segments as constant-curvature pieces, read the ways a
hand-written plan spells them."""

from __future__ import annotations

import math

import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.planner.routes import ground_path_plan as gpp


def test_plan_segments_become_pieces_and_a_turn_in_place_is_refused():
    # one path over arc length cannot hold a heading change at no length: read through, it
    # would run on in the old heading (the route the plan drew is another)
    plan = {"segments": [
        {"start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5},
        {"length_m": math.pi / 2, "radius_m": -1.0, "terrain": "vinyl", "speed_mps": 0.4},
    ]}
    p = gpp.from_plan(plan)
    assert p.length == pytest.approx(1.0 + math.pi / 2)
    assert p.curvature(1.0 + math.pi / 4) == pytest.approx(-1.0)
    turn = {"kind": "turn-in-place", "length_m": 0.0, "angle_rad": 1.0, "terrain": "vinyl"}
    with pytest.raises(InputError, match="segment 1: a turn in place"):
        gpp.from_plan({"segments": [plan["segments"][0], turn, plan["segments"][1]]})
    back = dict(plan["segments"][1], speed_mps=-0.4)
    with pytest.raises(InputError, match="segment 1: the direction of travel changes"):
        gpp.from_plan({"segments": [plan["segments"][0], back]})


@pytest.mark.parametrize("radius, curvature", [(None, 0.0), ("inf", 0.0), ("straight", 0.0), (math.inf, 0.0), (2.0, 0.5), ("-4", -0.25),
                                               (0.0, math.inf)])
def test_a_radius_is_read_as_its_curvature(radius, curvature):
    assert gpp.radius_to_curvature(radius, "seg") == curvature


def test_a_radius_that_is_no_number_is_named():
    for bad in ("wide", math.nan, True):
        with pytest.raises(InputError, match="seg: radius"):
            gpp.radius_to_curvature(bad, "seg")


def test_a_commanded_radius_alone_is_divided_by_the_terrains_alpha():
    # eq (3): the commanded (differential-drive) radius is the geometric one over alpha
    alpha = P.terrain("vinyl").alpha
    p = gpp.from_plan({"segments": [{"length_m": 1.0, "commanded_radius_m": 2.0, "terrain": "vinyl"}]}, transition_m=0.0)
    assert p.curvature(0.5) == pytest.approx(1.0 / (2.0 * alpha))


def test_a_reversed_plan_is_its_ground_track_driven_forward():
    seg = {"start": {"x": 1.0, "y": 2.0, "heading": 0.3}, "length_m": 2.0, "radius_m": "inf", "pitch_rad": 0.05, "direction": "reverse"}
    p = gpp.from_plan({"segments": [seg]})
    assert p.start == pytest.approx((1.0, 2.0, 0.3 + math.pi))
    assert p.pitch(1.0) == pytest.approx(-0.05)  # uphill backwards is downhill in the direction of travel
    assert gpp.is_reverse(seg) and gpp.is_reverse({"speed_mps": -0.2}) and not gpp.is_reverse({"speed_mps": 0.2})
    assert gpp.is_turn_in_place({"length_m": 0, "angle_rad": 1.0}) and not gpp.is_turn_in_place({"length_m": 0.5})


def test_hand_written_numbers_and_spellings_are_accepted():
    assert gpp.json_number("0.25", "x") == 0.25
    assert gpp.first_field({"length": 2.0, "arc_length_m": 3.0}, ("length_m", "length", "arc_length_m")) == 2.0
    assert gpp.first_field({}, ("a",), default=7) == 7
