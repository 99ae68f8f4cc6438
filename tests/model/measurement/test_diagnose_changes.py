"""diagnose_changes: a shift of the residual during a run is found where it is, and noise or a
failure spread over the log is not taken for one."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from skidsteer.model.measurement.diagnose_changes import change_periods, change_split


def _problem(t, z):
    d = SimpleNamespace(prep=SimpleNamespace(t=t, mask=np.ones(t.size, bool)), channels=("i_l",),
                        scale={"i_l": np.ones(t.size)}, log=SimpleNamespace(path="run.csv"))
    return SimpleNamespace(data=[d]), [{"i_l": z}]


def test_change_periods_finds_a_shift_and_nothing_in_noise():
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 200.0, 0.1)
    noise = rng.normal(0.0, 1.0, t.size)
    prob, res = _problem(t, noise)
    assert change_periods(prob, res) == []
    shifted = noise - 3.0 * (t >= 130.0)
    prob, res = _problem(t, shifted)
    (p,) = change_periods(prob, res)
    assert p["start_s"] == pytest.approx(130.0, abs=0.5) and p["end_s"] == pytest.approx(t[-1])
    assert p["shift"]["i_l"] == pytest.approx(-3.0, abs=0.2)
    # a failure spread over the whole log is not a change during the run
    prob, res = _problem(t, noise * 3.0)
    assert change_periods(prob, res) == []




def test_change_split_is_at_the_shift_and_none_at_the_middle():
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 200.0, 0.1)
    noise = rng.normal(0.0, 1.0, t.size)
    prob, res = _problem(t, noise + 2.0 * (t >= 40.0))
    (folds,) = change_split(prob, res)
    assert folds is not None and t[int(np.argmax(folds))] == pytest.approx(40.0, abs=0.5)
    assert folds[:400].sum() == 0 and folds[400:].all()
    # a shift at the log's middle is the halves' split already
    prob, res = _problem(t, noise + 2.0 * (t >= 100.0))
    assert change_split(prob, res) == [None]
