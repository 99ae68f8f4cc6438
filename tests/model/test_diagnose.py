"""diagnose: every effect of the library hidden in simulated data is found, with its
parameter, and the final fit matches the true model's; nothing is added on a log without a
hidden effect; two hidden effects are both found; the practice logs (another simulator)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skidsteer.model.compare import channel_metrics, one_step
from skidsteer.model.diagnose import diagnose, noise_level, prepare_logs
from skidsteer.model.effects import library
from skidsteer.model.logs import read_log

EFFECTS = ["grade", "viscous", "rolling-speed", "load-split", "load-transfer", "winding-temperature", "regen-efficiency", "no-load-current", "side-asymmetry"]
PRACTICE = Path(__file__).resolve().parents[3] / "shared" / "data" / "synthetic"


def _run(path, pioneer, **kw):
    v, t = pioneer
    log = read_log(path, vehicle=v)
    return diagnose([log], v, t, library(), **kw)


def _true_fit(res, pioneer, effects, values):
    """fit % of the true model, by compare.one_step (not diagnose's own evaluator)."""
    v, t = pioneer
    out = {}
    data = res.residual_series["data"]
    for c in res.final:
        ys, yh = [], []
        for d in data:
            p = one_step(d.prep, v, t, effects, values)
            ys.append(d.measured[c])
            yh.append(np.asarray(p.channel(c))[d.prep.mask])
        out[c] = channel_metrics(np.concatenate(ys), np.concatenate(yh)).fit_pct
    return out


@pytest.mark.parametrize("name", EFFECTS)
def test_hidden_effect_is_found(name, simulated_log, pioneer):
    path, effects, truth = simulated_log(name)
    res = _run(path, pioneer)
    true_fit = _true_fit(res, pioneer, effects, truth)
    # the baseline shows the failure: well above the true model's error, somewhere in particular
    assert res.status == "explained"
    assert res.rms_baseline > 1.2 and res.rms_baseline > 1.15 * res.rms_final
    assert any(b.stands_out for b in res.where_baseline)
    # (a heating winding changes the voltages only: some channel, not every one, fails)
    assert any(res.baseline[c] < true_fit[c] - 0.3 for c in res.baseline)
    # ranked first, and the only one added
    assert res.ranking[0].effect == name
    assert res.added == [name]
    for k, p in effects[0].params.items():
        if p.vary:
            assert res.added_params[k].value == pytest.approx(truth[k], rel=0.10), k
            assert res.added_params[k].stderr < 0.05 * abs(truth[k])
    for c, f in res.final.items():
        assert abs(f - true_fit[c]) <= 1.0, (c, f, true_fit[c])
    assert res.unexplained is None


def test_nothing_added_without_a_hidden_effect(simulated_log, pioneer):
    path, _, _ = simulated_log("")
    res = _run(path, pioneer)
    assert res.added == []
    assert res.status == "explained" and res.unexplained is None
    assert res.rms_baseline < 1.1
    assert all(not c.pays for c in res.ranking)


def test_two_hidden_effects_are_both_found(simulated_log, pioneer):
    path, effects, truth = simulated_log("viscous=0.2,side-asymmetry=0.25")
    res = _run(path, pioneer)
    assert set(res.added) == {"viscous", "side-asymmetry"}
    assert res.added_params["visc_c"].value == pytest.approx(0.2, rel=0.1)
    assert res.added_params["asym_k"].value == pytest.approx(0.25, rel=0.1)
    true_fit = _true_fit(res, pioneer, effects, truth)
    for c, f in res.final.items():
        assert abs(f - true_fit[c]) <= 1.0


def test_unexplained_failure_says_where(simulated_log, pioneer):
    """A hidden effect that is not a candidate: the report names the failure and its place."""
    path, _, _ = simulated_log("regen-efficiency")
    lib = library()
    v, t = pioneer
    res = diagnose([read_log(path, vehicle=v)], v, t, {"viscous": lib["viscous"], "grade": lib["grade"]})
    assert res.status == "unexplained"
    assert res.unexplained["rms_over_noise"] > 1.2
    # the inner (generating) motors are where it fails
    assert any("generating" in s for s in res.unexplained["text"])
    assert res.unexplained["windows"]


def test_fast_evaluator_equals_compare_one_step(simulated_log, pioneer):
    path, _, _ = simulated_log("load-split")
    v, t = pioneer
    d = prepare_logs([read_log(path, vehicle=v)], v, t)[0]
    for name, e in library().items():
        vals = {k: p.value * 1.3 + 0.01 for k, p in e.params.items()}
        a = one_step(d.prep, v, t, [e], vals)
        b = d.engine.predict(v, t, [e], vals)
        for c in ("i_l", "i_r", "u_l", "u_r"):
            # compare.one_step tabulates the even-load friction (error ~1e-5 N m)
            np.testing.assert_allclose(np.asarray(a.channel(c))[d.prep.mask], b[c], atol=1e-4, err_msg=name)


def test_noise_level_of_white_noise_on_a_smooth_signal():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 60, 3000)
    x = np.sin(0.3 * t) + 0.05 * rng.normal(size=t.size)
    x[1000] += 5.0  # an outlier does not move the robust estimate
    assert noise_level(x) == pytest.approx(0.05, rel=0.1)


@pytest.mark.skipif(not PRACTICE.is_dir(), reason="shared practice logs not present")
@pytest.mark.parametrize("name, effect, param, truth", [("grade", "grade", "grade_k", 1.0), ("viscous", "viscous", "visc_c", 0.25)])
def test_practice_logs_right_effect_first(name, effect, param, truth, pioneer):
    res = _run(PRACTICE / f"practice_{name}.csv", pioneer)
    assert res.ranking[0].effect == effect and res.added[0] == effect
    assert res.added_params[param].value == pytest.approx(truth, rel=0.05)
    # the other simulator's friction differs from ours by what a small CG offset absorbs
    # (found on practice_none too); with it in the baseline, only the hidden effect remains
    lib = library()
    res2 = _run(PRACTICE / f"practice_{name}.csv", pioneer, include=[lib["load-split"]])
    assert res2.added == [effect]
    assert res2.status == "explained"


def test_several_logs_and_refitted_chapter_symbols(simulated_log, pioneer):
    """Two logs of one vehicle diagnosed together, with mu and c_rr refitted in every model:
    the viscous loss is still told apart from rolling resistance (constant vs proportional
    to speed), and the refitted symbols come back to their true values."""
    v, t = pioneer
    a, _, _ = simulated_log("viscous")
    b, _, _ = simulated_log("viscous", seed=4, prog="mixed")
    res = diagnose([read_log(a, vehicle=v), read_log(b, vehicle=v)], v, t, library(), free=["mu", "c_rr"])
    assert res.added == ["viscous"]
    assert res.added_params["visc_c"].value == pytest.approx(0.25, rel=0.05)
    assert res.base_params["c_rr"].value == pytest.approx(t.c_rr, rel=0.05)
    assert res.base_params["mu"].value == pytest.approx(t.mu, rel=0.05)
    assert len(res.residual_series["t"]) == 2
