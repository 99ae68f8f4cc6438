"""A route's exact re-evaluation and its dense verification against the chapter's steady
state computed independently: energy = drawn power x time on a steady arc, per-chunk sums
that add up, peaks that are the motors' largest powers, and limits met at the speeds the
verification's own points allow and broken just above them (planner/search/arcs_exact.py, the
records of ``ArcModel.exact`` and ``ArcModel.verify``)."""

import math

import numpy as np
import pytest

from skidsteer.model import terrain, vehicle
from skidsteer.model.power import total_power
from skidsteer.model.steady import steady_state
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.arcs_exact import VERIFY_DPSI_RAD, VERIFY_DS_M
from skidsteer.planner.search.arcs_pieces import Piece
from skidsteer.planner.world.maps import map_from_dict


@pytest.fixture(scope="module")
def model():
    return ArcModel(vehicle(), map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "vinyl"}), margin=0.0)


def test_energy_on_a_steady_arc_is_drawn_power_times_time(model):
    v, R, L = 0.4, 2.0, 3.0  # geometric radius 2 m: commanded R / alpha on vinyl
    ev = model.exact([Piece((5.0, 5.0, 0.0), 1 / R, L)], [v] * 3, ds=0.05)
    st = steady_state(vehicle(), terrain("vinyl"), v, R / terrain("vinyl").alpha)
    P = float(total_power(st.left.P, st.right.P, vehicle())[0])
    assert ev.time_s == pytest.approx(L / v) and ev.length_m == pytest.approx(L)
    assert ev.energy_j == pytest.approx(P * L / v, rel=1e-9)
    assert ev.chunk_energy_j.sum() == pytest.approx(ev.energy_j) and ev.chunk_time_s.sum() == pytest.approx(ev.time_s)
    assert ev.peak_power_w == pytest.approx({"left": float(st.left.P[0]), "right": float(st.right.P[0])})
    assert ev.feasible and np.all(ev.speed == v)


def test_a_turn_in_place_costs_its_angle_at_its_yaw_rate(model):
    ev = model.exact([Piece((5.0, 5.0, 0.0), 0.0, 0.0, angle_rad=math.pi / 2)], [0.8])
    assert ev.time_s == pytest.approx((math.pi / 2) / 0.8) and ev.length_m == 0.0
    assert np.all(ev.yaw_rate == pytest.approx(0.8)) and np.all(ev.speed == 0.0)
    assert ev.energy_j > 0


def test_verification_at_the_dense_speeds_meets_every_limit_and_faster_breaks_one(model):
    pieces = [Piece((2.0, 2.0, 0.0), 0.0, 1.0), Piece((3.0, 2.0, 0.0), 1 / 0.8, 1.2), Piece((3.0, 2.0, 1.5), 0.0, 0.0, angle_rad=-1.0)]
    sp = model.dense_speeds(pieces, 5.0)
    ok = model.verify(pieces, sp)
    assert ok.worst_excess_pct <= 1e-6 and ok.worst_excess_pct > -1.0  # the limit binds at its own points
    fast = model.verify(pieces, sp * 1.02)
    assert fast.worst_excess_pct > 0.5
    assert ok.spacing_m <= VERIFY_DS_M + 1e-12 and ok.turn_spacing_rad <= VERIFY_DPSI_RAD + 1e-12
    assert len(ok.chunk_excess_pct) == len(sp) and ok.chunk_excess_pct.max() == pytest.approx(ok.worst_excess_pct)
    assert ok.points == len(ok.x) and set(ok.to_dict()) == {"points", "spacing_m", "turn_spacing_rad", "max_excess_pct"}
    assert ok.peak_power_w["left"] == pytest.approx(max(ok.chunk_peak_power_w[0]))


def test_a_speed_per_chunk_is_required(model):
    from skidsteer.model.errors import InputError

    with pytest.raises(InputError, match="speeds"):
        model.exact([Piece((5.0, 5.0, 0.0), 0.0, 2.5)], [0.3])  # three chunks of at most 1 m
