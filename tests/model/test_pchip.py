"""PCHIP pieces in NumPy: the same polynomials as scipy's ``PchipInterpolator`` (to the bit,
so the fast-path tables do not move), through the data and monotone where the data are."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from skidsteer.model.pchip import pchip_pieces


def _cases():
    rng = np.random.default_rng(7)
    u = (1 - np.cos(np.linspace(0.0, math.pi, 384))) / 2  # the fast path's cosine-graded nodes
    x = -math.pi / 4 + (math.pi / 2) * u
    x[0] += 1e-9
    x[-1] -= 1e-9
    yield x, np.tanh(8 * x) + 0.1 * x ** 2
    xs = np.sort(rng.uniform(-3, 3, 50))
    yield xs, rng.normal(size=50)  # sign changes everywhere
    yield np.arange(8.0), np.array([0, 0, 1, 1, 1, 3, 2, 2], float)  # flat runs, a peak
    yield np.array([0.0, 1.0]), np.array([2.0, -1.0])  # two points
    yield np.array([0.0, 1.0, 1.5]), np.array([0.0, 1.0, -5.0])  # steep end slope clipped
    yield np.array([0.0, 0.1, 3.0]), np.array([0.0, 5.0, 5.1])


@pytest.mark.parametrize("x,y", list(_cases()))
def test_pieces_are_scipys_to_the_bit(x, y):
    ref = PchipInterpolator(x, y)
    bx, c = pchip_pieces(x, y)
    assert np.array_equal(bx, ref.x)
    assert np.array_equal(c, ref.c)


def test_the_interpolant_passes_through_the_data_and_keeps_it_monotone():
    x = np.array([0.0, 0.5, 2.0, 2.2, 4.0, 5.0])
    y = np.array([0.0, 0.1, 3.0, 3.0, 3.5, 10.0])  # non-decreasing, with a flat step
    bx, c = pchip_pieces(x, y)
    assert np.allclose(c[3], y[:-1])
    h = np.diff(bx)
    assert np.allclose(c[0] * h ** 3 + c[1] * h ** 2 + c[2] * h + c[3], y[1:])
    for i in range(len(h)):  # no overshoot: every piece non-decreasing between its nodes
        t = np.linspace(0, h[i], 200)
        v = ((c[0, i] * t + c[1, i]) * t + c[2, i]) * t + c[3, i]
        assert np.all(np.diff(v) >= -1e-12)
    assert np.allclose(c[2, 2], 0.0)  # the flat step's nodes get zero slope


@pytest.mark.parametrize("x,y", [([0.0], [1.0]), ([0.0, 1.0], [1.0]), ([0.0, 0.0, 1.0], [1.0, 2.0, 3.0]), ([1.0, 0.0], [0.0, 1.0])])
def test_bad_nodes_are_refused(x, y):
    with pytest.raises(ValueError, match="pchip_pieces"):
        pchip_pieces(np.array(x), np.array(y))
