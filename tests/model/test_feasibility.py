"""Feasibility of constant arcs (``model.feasibility``) against the steady model evaluated
on its own: the highest feasible speed sits on the limit that the interval names, the
smallest feasible radius is the edge between feasible and infeasible radii, and a mirrored
arc is the same arc with the motors swapped."""

from __future__ import annotations

import math

import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility import arc_speed_interval, check_arc, min_feasible_radius
from skidsteer.model.steady import steady_state

VEH = P.vehicle("pioneer3at")
VINYL = P.terrain("vinyl")


def _feasible(speed, radius, pitch=0.0):
    return not steady_state(VEH, VINYL, speed, radius, pitch=pitch).violations(0)


@pytest.mark.parametrize("radius,pitch", [(0.6, 0.0), (-0.6, 0.0), (2.0, 0.1), (math.inf, 0.15)])
def test_the_highest_feasible_speed_is_where_the_named_limit_is_met(radius, pitch):
    iv = arc_speed_interval(VEH, VINYL, radius, pitch=pitch)
    assert iv.lo == 0.0 and math.isfinite(iv.hi) and iv.hi_limit
    assert _feasible(iv.hi * (1 - 1e-6), radius, pitch)
    over = steady_state(VEH, VINYL, iv.hi * (1 + 1e-4), radius, pitch=pitch).violations(0)
    motor, quantity = iv.hi_limit.split(" ", 1)
    assert (motor, quantity) in {(v.motor, v.quantity) for v in over}


def test_a_mirrored_arc_swaps_the_motors():
    left, right = check_arc(VEH, VINYL, 0.5, 0.5), check_arc(VEH, VINYL, 0.5, -0.5)
    assert left.max_feasible_speed_mps == pytest.approx(right.max_feasible_speed_mps, rel=1e-12)
    swap = {"left": "right", "right": "left", "both": "both"}
    a, b = left.speed_interval.hi_limit.split(" ", 1), right.speed_interval.hi_limit.split(" ", 1)
    assert (swap[a[0]], a[1]) == (b[0], b[1])
    assert left.feasible == right.feasible


def test_the_smallest_feasible_radius_is_the_edge_of_the_feasible_radii():
    r, note = min_feasible_radius(VEH, VINYL, 0.6)
    assert r is not None and math.isfinite(r) and not note
    assert _feasible(0.6, r * (1 + 1e-4)) and not _feasible(0.6, r * (1 - 1e-3))
    # slower, tighter: the power of a turn grows with its speed
    assert min_feasible_radius(VEH, VINYL, 0.3)[0] < r


def test_bad_arcs_are_input_errors():
    for kw in ({"speed": -0.1, "radius": 1.0}, {"speed": 0.5, "radius": 0.0}, {"speed": 0.5, "radius": 1.0, "pitch": 1.2}):
        with pytest.raises(InputError):
            check_arc(VEH, VINYL, **kw)
