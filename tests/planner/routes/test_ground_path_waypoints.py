"""The ground path through waypoints: a cubic spline in chord length, or a Hermite spline along
given headings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.planner.routes import ground_path_waypoints as gpw


def test_waypoints_on_a_circle_give_its_curvature_and_length():
    th = np.linspace(0.0, math.pi, 25)
    R = 2.0
    p = gpw.from_waypoints(R * np.cos(th), R * np.sin(th))
    assert p.length == pytest.approx(math.pi * R, rel=1e-3)
    g = p.grid(101)
    mid = g.curvature[20:81]
    assert np.allclose(mid, 1 / R, rtol=0.02)  # CCW circle: positive curvature


def test_waypoints_with_headings_follow_them():
    p = gpw.from_waypoints([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], heading=[0.0, 0.0, 0.0])
    g = p.grid(20)
    assert np.allclose(g.curvature, 0.0, atol=1e-12) and p.length == pytest.approx(2.0)


def test_a_smoothing_spline_through_noisy_points_on_a_line_is_nearly_straight():
    rng = np.random.default_rng(3)
    x = np.linspace(0.0, 4.0, 30)
    y = 0.002 * rng.standard_normal(x.size)  # 2 mm of noise on a straight line
    rough = gpw.from_waypoints(x, y)
    smooth = gpw.from_waypoints(x, y, smoothing=x.size * 0.002**2)
    assert np.max(np.abs(smooth.grid(200).curvature)) < 0.2 * np.max(np.abs(rough.grid(200).curvature))
    assert smooth.length == pytest.approx(4.0, rel=1e-3)


def test_a_cusp_and_a_bad_waypoint_are_refused():
    with pytest.raises(InputError, match="waypoint 1: y is not a finite number"):
        gpw.from_waypoints([0.0, 1.0, 2.0], [0.0, math.nan, 0.0])
    with pytest.raises(InputError, match="cusp"):  # forward then straight back: it stops and turns on the spot
        gpw.from_waypoints([0.0, 1.0, 0.0], [0.0, 0.0, 0.0])
