"""diagnose_where: a failure confined to one part of a log stands out in that bin and in that
time window only; noise at its level stands out nowhere."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.measurement.diagnose_data import Problem, prepare_logs
from skidsteer.model.measurement.diagnose_where import describe_bins, where_it_fails, windows, worst_windows
from skidsteer.model.measurement.logs import read_log
from skidsteer.model.robot import DriveModel


@pytest.fixture(scope="module")
def problem(simulated_log, pioneer):
    v, t = pioneer
    path, _, _ = simulated_log("")
    data = prepare_logs([read_log(path, vehicle=v)], DriveModel(v, t))
    return Problem(data, DriveModel(v, t))


def _residuals(problem, bump, seed=0):
    """Scaled residuals of unit white noise plus ``bump`` noise levels on the samples the
    mask (over the used samples) picks, as raw residuals."""
    rng = np.random.default_rng(seed)
    d = problem.data[0]
    return [{c: d.scale[c] * (rng.normal(0.0, 1.0, d.scale[c].size) + bump) for c in d.channels}]


def test_noise_at_its_level_stands_out_nowhere(problem):
    bins = where_it_fails(problem, _residuals(problem, 0.0))
    assert bins and not [b for b in bins if b.stands_out]
    assert describe_bins(bins) == []
    # every variable's bins hold every sample once
    n = problem.data[0].scale["i_l"].size
    for var in {b.variable for b in bins}:
        assert sum(b.n for b in bins if b.variable == var) == n, var


def test_a_failure_in_the_last_sixth_of_the_log_stands_out_there(problem):
    d = problem.data[0]
    tt = d.prep.t[d.prep.mask]
    late = tt >= tt[0] + 5.0 / 6.0 * (tt[-1] - tt[0])
    bins = where_it_fails(problem, _residuals(problem, 4.0 * late))
    time_bins = [b for b in bins if b.variable == "time"]
    out = [b for b in time_bins if b.stands_out]
    assert len(out) == 1 and out[0].n == int(late.sum())
    assert out[0].mean == pytest.approx(4.0, abs=0.3) and out[0].rms == pytest.approx(math.sqrt(17.0), rel=0.1)
    first = describe_bins(bins)[0]  # the worst bin first
    assert first.startswith(f"time {out[0].label}: rms") and "over-predicted on average (+" in first
    worst = worst_windows(problem, _residuals(problem, 4.0 * late), window_s=10.0, top=1)
    assert worst[0]["start_s"] >= tt[late][0] - 10.0


def test_windows_are_consecutive_with_the_rms_of_each():
    t = np.arange(0.0, 30.0, 0.5)
    e2 = np.where(t < 10.0, 1.0, 9.0)
    w = windows(t, e2, 10.0)
    assert [(a, b, n) for a, b, _, n in w] == [(0.0, 9.5, 20), (10.0, 19.5, 20), (20.0, 29.5, 20)]
    assert [r for _, _, r, _ in w] == pytest.approx([1.0, 3.0, 3.0])
