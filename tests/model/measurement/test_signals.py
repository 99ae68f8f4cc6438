"""The derivative filter (``model.signals``): a local polynomial fit on the sample times,
exact for polynomials up to its degree on jittered stamps, never across a segment boundary;
the grid step of a quantised signal and the white-noise level of a residual."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log
from skidsteer.model.measurement.signals import DerivativeFilter, noise_level, quantum, require_window_fits, smooth_derivative


def test_a_quadratic_is_differentiated_exactly_on_jittered_stamps():
    rng = np.random.default_rng(0)
    t = np.cumsum(0.02 + rng.uniform(-0.005, 0.005, 400))
    y = 1.5 - 0.7 * t + 0.25 * t**2
    s = smooth_derivative(t, y, [(0, t.size)])
    assert s.valid.all() and s.window == 5  # 0.1 s at about 50 Hz
    np.testing.assert_allclose(s.y, y, atol=1e-9)
    np.testing.assert_allclose(s.dy, -0.7 + 0.5 * t, atol=1e-8)


def test_a_sine_is_differentiated_within_the_savitzky_golay_bias():
    """A quadratic fit over a window of half-width h differentiates sin(w t) with a relative
    bias of about (w h)^2 * 3/14 ... well under 1 % for w h = 0.1."""
    t = np.arange(0.0, 10.0, 0.01)
    w = 2.0
    s = smooth_derivative(t, np.sin(w * t), [(0, t.size)], DerivativeFilter(window_s=0.1))
    inner = slice(10, -10)
    np.testing.assert_allclose(s.dy[inner], w * np.cos(w * t[inner]), atol=0.01 * w)


def test_windows_never_cross_a_segment_and_a_short_segment_is_excluded():
    t = np.arange(60) * 0.02
    y = np.r_[np.zeros(30), np.full(27, 5.0), np.full(3, -1.0)]  # a jump between segments
    s = smooth_derivative(t, y, [(0, 30), (30, 57), (57, 60)])
    assert s.valid[:57].all() and not s.valid[57:].any()  # 3 samples < the 5-sample window
    np.testing.assert_allclose(s.dy[:57], 0.0, atol=1e-9)  # each side flat: no jump seen
    assert np.isnan(s.dy[57:]).all()


@pytest.mark.parametrize("dt, n", [(0.02, 5), (0.001, 101), (0.154, 5), (0.0125, 9)])
def test_the_window_is_odd_and_at_least_the_minimum(dt, n):
    assert DerivativeFilter().points(dt) == n


def test_a_window_longer_than_every_segment_is_refused():
    t = np.arange(20) * 0.1
    with pytest.raises(InputError, match=r"x\.csv: the derivative filter window .* longer than the longest contiguous stretch"):
        require_window_fits(DerivativeFilter(window_s=1.0), t, [(0, 8), (8, 18), (18, 20)], "x.csv")
    assert require_window_fits(DerivativeFilter(window_s=1.0), t, [(0, 20)]) == 11


def test_the_grid_step_of_a_quantised_signal():
    rng = np.random.default_rng(1)
    q = 1.0 / 127.0
    speeds = np.round(np.cumsum(rng.normal(0, 0.01, 2000)) / q) * q
    assert quantum(speeds) == pytest.approx(q, rel=1e-9)
    assert math.isnan(quantum(rng.normal(0, 1, 2000)))  # continuous: no grid


def test_the_noise_level_sees_white_noise_through_a_slow_drift():
    rng = np.random.default_rng(2)
    t = np.arange(5000) * 0.02
    r = 3.0 * np.sin(0.2 * t) + rng.normal(0, 0.3, t.size)
    assert noise_level(r) == pytest.approx(0.3, rel=0.05)
    assert noise_level(np.zeros(100)) == 1.0  # no noise at all: the documented fallback


@pytest.mark.parametrize("window", [30.0, 1e5, 1e9])
def test_window_longer_than_the_log_is_refused_at_once(turns_log, window):
    log = read_log(turns_log)
    with pytest.raises(InputError, match="longer than the longest contiguous stretch"):
        require_window_fits(DerivativeFilter(window_s=window), log.t, log.segments, log.path)
    with pytest.raises(InputError):
        smooth_derivative(log.t, log["omega_l"], log.segments, DerivativeFilter(window_s=window))


def test_wide_window_that_fits_is_exact_and_chunked():
    """A window almost as long as the log (chunked local fits) still differentiates a
    quadratic exactly."""
    t = np.linspace(0.0, 10.0, 1001)
    y = 0.3 * t**2 - t + 2.0
    s = smooth_derivative(t, y, [(0, t.size)], DerivativeFilter(window_s=9.0))
    assert s.valid.all() and s.window == 901
    np.testing.assert_allclose(s.dy, 0.6 * t - 1.0, atol=1e-8)
