"""Degenerate fits are refused or flagged where they are shown (issue 24): a fit whose
parameters the data do not identify says so (fit text/JSON, parameter file), and `compare`
and `plan`'s assessment never report its interval as "ok" or a run as "inside"; an
interval wider than +-100 % is not reported either; `diagnose --free` refits within the
parameters' physical bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.parameter import Parameter
from skidsteer.model import params_file as PF
from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.measurement.diagnose import diagnose
from skidsteer.model.effects import library
from skidsteer.model.measurement.fitting import fit
from skidsteer.model.measurement.logfit import FIT_BOUNDS, fit_logs
from skidsteer.model.params_file import write_params_file
from skidsteer.model.measurement.logs import read_log
from skidsteer.model.measurement.uncertainty import MAX_HALF_WIDTH_PCT, NoiseModel, interval_from_parts
from skidsteer.model.measurement.uncertainty_file import read_uncertainty
from skidsteer.planner.checks.assessment import Trajectory, assess_trajectory


def test_a_sum_the_data_fix_leaves_both_terms_not_identified():
    x = np.linspace(0.0, 1.0, 50)
    y = 3.0 + 0.01 * np.sin(40 * x)
    both = {"a": Parameter("a", 1.0, min=-10, max=10, vary=True), "b": Parameter("b", 1.0, min=-10, max=10, vary=True)}
    f = fit(lambda v: v["a"] + v["b"] - y, both)
    assert f.identification == "not identified" and set(f.not_identified) == {"a", "b"}
    assert "skidsteer experiment" in f.identification_advice() and "identification: not identified" in f.report()
    assert f.to_dict()["identification"]["status"] == "not identified"
    # a slope and an offset: both identified, nothing said
    line = {"a": Parameter("a", 1.0, vary=True), "b": Parameter("b", 1.0, vary=True)}
    g = fit(lambda v: v["a"] + v["b"] * x - (2.0 + 0.5 * x + 0.01 * np.sin(40 * x)), line)
    assert g.identification == "identified" and g.not_identified == {} and g.identification_advice() == ""


@pytest.fixture(scope="module")
def straight_fit(simulated_log, pioneer, tmp_path_factory):
    """One speed, straight: c_rr and each motor's no-load current are one constant current
    each, so the data fix a combination only (rho = -1.00)."""
    v, t = pioneer
    path, _, _ = simulated_log("", prog="straight")
    other, _, _ = simulated_log("", seed=4, prog="straight")
    log = read_log(path, vehicle=v)
    lib = library()
    res = fit_logs([log], v, t, ["c_rr", "i_0l", "i_0r"], [lib["side-no-load-current"]])
    out = tmp_path_factory.mktemp("ident") / "deg.toml"
    write_params_file(out, res, train_files=[str(path)])
    return res, out, read_log(other, vehicle=v)


def test_an_unidentified_calibration_reports_no_interval_and_says_what_to_do(straight_fit, pioneer):
    res, path, other = straight_fit
    assert res.fit.identification == "not identified"
    assert set(res.fit.not_identified) == {"c_rr", "i_0l", "i_0r"}
    d = res.to_dict()
    assert d["identification"]["status"] == "not identified"
    # the values are this fit's: the source names it, not the shipped calibration
    assert all(p["source"].startswith("fit: skidsteer fit on ") for p in d["params"].values())
    text = path.read_text()
    assert "identification: not identified" in text
    unc = read_uncertainty(path)
    assert set(unc.not_identified) == {"c_rr", "i_0l", "i_0r"}
    lib = library()
    veh, ter = PF.apply_params_file(*pioneer, str(path))
    c = compare_log(other, veh, ter, [lib["side-no-load-current"]], {k: res.values[k] for k in ("i_0l", "i_0r")}, rollout=False,
                    uncertainty=unc)
    ci = c.charge_interval
    assert ci.status == "not identified" and ci.interval_pct is None
    assert "skidsteer experiment" in ci.note and "c_rr" in ci.note
    assert c.charge_inside is None and c.to_dict()["charge_error_interval_pct"] is None
    # the planner's assessment of a route says the same
    w = np.full(401, 0.5 / veh.r)
    a = assess_trajectory(str(path), Trajectory(np.linspace(0, 20, 401), w, w.copy(), np.zeros(401), [ter] * 401), veh)
    assert a.interval_status == "not identified" and a.interval_j is None
    assert any("skidsteer experiment" in n for n in a.interval_notes)


def test_an_interval_wider_than_100_percent_is_not_reported():
    noise = NoiseModel(0.1, 0.0, 0.01, 0.05, 5)
    ok = interval_from_parts(100.0, {"parameters": 25.0, "noise": 1.0, "run": 25.0}, noise)
    assert ok.status == "ok" and ok.interval_pct[1] < MAX_HALF_WIDTH_PCT
    wide = interval_from_parts(100.0, {"parameters": 9e4, "noise": 1.0, "run": 25.0}, noise)
    assert wide.status == "too wide" and wide.interval_pct is None
    assert "parameters" in wide.note and "skidsteer experiment" in wide.note


def test_diagnose_free_refits_within_the_physical_bounds(simulated_log, pioneer):
    # one speed, straight: mu and K are barely seen; unbounded they ran off (mu = 47412)
    v, t = pioneer
    path, _, _ = simulated_log("", prog="straight")
    r = diagnose([read_log(path, vehicle=v)], v, t, library(), free=("mu", "K", "c_rr"), max_effects=0)
    for k in ("mu", "K", "c_rr"):
        lo, hi = FIT_BOUNDS[k]
        assert lo <= r.base_params[k].value <= hi, (k, r.base_params[k])
    assert all(math.isfinite(r.base_params[k].value) for k in ("mu", "K", "c_rr"))


def test_a_parameter_pushed_beyond_its_bound_is_held_there_and_its_partners_stay_identified():
    """c_rr = 0 beside no-load currents: the data push c_rr below its bound 0, and along
    c_rr the fit trades it against the constant currents (rho = -1). Held at the bound (an
    active constraint), the covariance is that of the others given it: the currents are
    identified, each to its own side's noise, and nothing is called unidentified."""
    rng = np.random.default_rng(0)
    n = 400
    on = (rng.uniform(size=n) > 0.2).astype(float)  # moving (1) or standing (0)
    turn = on * (rng.uniform(size=n) > 0.5)  # turning, where rolling resistance draws twice
    # the robot draws a constant current while moving, a little less in turns: a rolling
    # resistance would draw more there, so the data push c_rr below 0
    i_l = 1.5 * on - 0.1 * turn + 0.05 * rng.normal(size=n)
    i_r = 2.5 * on - 0.1 * turn + 0.05 * rng.normal(size=n)
    ps = {"c_rr": Parameter("c_rr", 0.05, min=0.0, max=0.5, vary=True),
          "i_0l": Parameter("i_0l", 1.0, min=0.0, max=5.0, vary=True), "i_0r": Parameter("i_0r", 1.0, min=0.0, max=5.0, vary=True)}
    per_crr = 20.0  # [A] per unit c_rr while moving, twice that turning

    def residual(v):
        crr = per_crr * v["c_rr"] * (on + turn)
        return np.r_[on * v["i_0l"] + crr - i_l, on * v["i_0r"] + crr - i_r]

    f = fit(residual, ps)
    assert f.held == ("c_rr",) and f.held_at == {"c_rr": 0.0} and f.params["c_rr"].stderr is None
    assert f.identification == "identified" and f.not_identified == {}
    # given c_rr = 0, each current is the mean of its side's moving samples, with that
    # mean's standard error (the residual's sd over sqrt(samples moving))
    for k, y in (("i_0l", i_l), ("i_0r", i_r)):
        moving = y[on > 0]
        assert f.params[k].value == pytest.approx(moving.mean(), abs=1e-6)
        sd = math.sqrt(np.sum(f.residuals**2) / (f.n_data - 2))
        assert f.params[k].stderr == pytest.approx(sd / math.sqrt(moving.size), rel=0.01)
    assert "held at its bound" in f.report() and f.to_dict()["identification"]["held_at_bound"] == ["c_rr"]
    assert np.all(f.covariance[0] == 0) and np.all(f.covariance[:, 0] == 0)
    # the interval of a calibration that holds a parameter says it is given it
    from skidsteer.model.measurement.uncertainty import Uncertainty

    u = Uncertainty(("c_rr", "i_0l"), np.diag([0.0, 1e-4]), NoiseModel(0.1, 0.0, 0.01, 0.05, 3), held=f.held_at)
    assert "given c_rr = 0 (held at its bound" in u.held_note()
