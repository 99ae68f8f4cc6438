"""Pieces and their samples against plane geometry: arc samples on the piece's circle with
the tangent heading, lengths and angles conserved by the weights, chunks no longer than
asked, end-point sampling that reaches the piece's end, and reversing as driving the same
curve facing backwards (planner/search/arcs_pieces.py)."""

import math

import numpy as np
import pytest

from skidsteer.planner.search.arcs_pieces import Piece, sample_pieces


def test_arc_samples_lie_on_the_circle_with_tangent_headings():
    x0, y0, h0, k, L = 2.0, -1.0, 0.7, 1 / 1.5, 4.0
    smp = sample_pieces([Piece((x0, y0, h0), k, L)], ds=0.1, chunk_m=1.0)
    cx, cy = x0 - math.sin(h0) / k, y0 + math.cos(h0) / k  # centre of a left turn
    assert np.allclose(np.hypot(smp.x - cx, smp.y - cy), 1 / k, atol=1e-12)
    # the heading turns by kappa per metre of travel from the start's
    assert np.allclose(smp.heading, h0 + k * smp.s, atol=1e-12)
    assert smp.ds.sum() == pytest.approx(L) and np.all(smp.ds <= 0.1 + 1e-12)
    assert np.all(np.diff(smp.s) > 0) and np.all(smp.curvature == k)
    # chunks: consecutive, each at most chunk_m long
    bounds = np.append(smp.chunk_starts, len(smp.x))
    assert len(smp.chunk_starts) == math.ceil(L / 1.0)
    assert all(np.sum(smp.ds[a:b]) <= 1.0 + 1e-9 for a, b in zip(bounds, bounds[1:]))


def test_end_points_reach_the_piece_end_and_weights_are_trapezoids():
    p = Piece((0.0, 0.0, -0.4), -0.5, 3.0)
    smp = sample_pieces([p], ds=0.25, endpoints=True)
    ex, ey, eh = p.end()
    assert (smp.x[0], smp.y[0]) == pytest.approx((0.0, 0.0))
    assert (smp.x[-1], smp.y[-1], smp.heading[-1]) == pytest.approx((ex, ey, eh), abs=1e-12)
    assert smp.ds.sum() == pytest.approx(3.0) and smp.ds[0] == pytest.approx(smp.ds[1] / 2)
    # the end matches the closed form of a right turn of radius 2 through 1.5 rad
    r, a = 2.0, 1.5
    cx, cy = 0.0 + r * math.sin(-0.4), 0.0 - r * math.cos(-0.4)
    assert (ex, ey) == pytest.approx((cx - r * math.sin(-0.4 - a), cy + r * math.cos(-0.4 - a)), abs=1e-12)


def test_the_outer_wheel_spacing_sets_the_sample_count():
    p = Piece((0.0, 0.0, 0.0), 2.0, 1.0)  # r = 0.5 m
    centre = sample_pieces([p], ds=0.05)
    wheel = sample_pieces([p], ds=0.05, wheel_offset_m=0.25)  # the outer wheel travels 1.5 m
    assert len(centre.x) == 20 and len(wheel.x) == 30


def test_turn_in_place_keeps_its_position_and_turns_its_angle():
    p = Piece((1.0, 2.0, 0.3), 0.0, 0.0, angle_rad=-2.05)
    assert p.turn_in_place and p.kind == "turn-in-place" and p.radius_m == 0.0
    smp = sample_pieces([p], dpsi=0.1)
    assert len(smp.x) == 21 and np.all(smp.x == 1.0) and np.all(smp.y == 2.0)
    assert smp.dpsi.sum() == pytest.approx(-2.05) and len(smp.chunk_starts) == 1
    assert p.end() == pytest.approx((1.0, 2.0, 0.3 - 2.05))


def test_reversing_drives_the_curve_facing_backwards():
    fwd = Piece((0.0, 0.0, math.pi), 0.4, 2.0)  # the curve as driven forwards
    rev = Piece((0.0, 0.0, 0.0), 0.4, 2.0, reverse=True)  # the same curve, vehicle facing the other way
    a, b = sample_pieces([fwd]), sample_pieces([rev])
    assert np.allclose(a.x, b.x) and np.allclose(a.y, b.y) and np.all(b.reverse)
    assert np.allclose(np.angle(np.exp(1j * (a.heading - b.heading - math.pi))), 0.0, atol=1e-12)
    x, y, h = rev.end()
    assert (x, y) == pytest.approx(fwd.end()[:2]) and math.cos(h - fwd.end()[2]) == pytest.approx(-1.0)


def test_several_pieces_chain_their_arc_length_and_kinds():
    ps = [Piece((0.0, 0.0, 0.0), 0.0, 1.5), Piece((1.5, 0.0, 0.0), 0.0, 0.0, angle_rad=0.5), Piece((1.5, 0.0, 0.5), -1.0, 0.7)]
    assert [p.kind for p in ps] == ["straight", "turn-in-place", "arc"] and ps[0].radius_m == math.inf and ps[2].radius_m == -1.0
    smp = sample_pieces(ps, ds=0.1)
    assert list(np.unique(smp.piece)) == [0, 1, 2] and list(smp.chunk_piece) == [0, 0, 1, 2]
    assert smp.s.max() < 1.5 + 0.7 and np.all(smp.s[smp.piece == 2] > 1.5)
    assert (smp.end_x[0], smp.end_y[0]) == pytest.approx((1.5, 0.0))
