"""diagnose: every effect of the library hidden in simulated data is found, with its
parameter, and the final fit matches the true model's; nothing is added on a log without a
hidden effect; two hidden effects are both found; the practice logs (another simulator)."""

from __future__ import annotations


import numpy as np
import pytest

from skidsteer.model.measurement.predict import one_step
from skidsteer.model.robot import DriveModel
from skidsteer.model.measurement.compare_metrics import channel_metrics
from skidsteer.model.measurement.diagnose import diagnose
from skidsteer.model.measurement.signals import noise_level
from skidsteer.model.effects import library
from skidsteer.model.measurement.logs import read_log

EFFECTS = ["grade", "viscous", "rolling-speed", "load-split", "load-transfer", "winding-temperature", "regen-efficiency", "no-load-current", "side-asymmetry", "side-no-load-current", "motoring-only-current"]


def _run(path, pioneer, **kw):
    v, t = pioneer
    log = read_log(path, vehicle=v)
    return diagnose([log], v, t, library(), **kw)


def _true_fit(res, pioneer, effects, values):
    """fit % of the true model, by predict.one_step (not diagnose's own evaluator)."""
    v, t = pioneer
    out = {}
    data = res.residual_series["data"]
    for c in res.final:
        ys, yh = [], []
        for d in data:
            p = one_step(d.prep, DriveModel(v, t, effects, values))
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


def test_noise_level_of_white_noise_on_a_smooth_signal():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 60, 3000)
    x = np.sin(0.3 * t) + 0.05 * rng.normal(size=t.size)
    x[1000] += 5.0  # an outlier does not move the robust estimate
    assert noise_level(x) == pytest.approx(0.05, rel=0.1)


@pytest.mark.parametrize("name, effect, param, truth", [("none", None, None, None), ("grade", "grade", "grade_k", 1.0), ("viscous", "viscous", "visc_c", 0.25)])
def test_practice_logs_right_effect_only(name, effect, param, truth, pioneer, shared_data):
    """The other simulator's logs, with its stated terrain (mu 0.44, K 0.0032 m, c_rr 0.066;
    the project's vinyl has K 3 % smaller, which a spurious load split absorbs): exactly the
    hidden effect is added, nothing on the reference log."""
    from skidsteer.model import params as P

    v, t = pioneer
    t = P.with_values(v, t, {"mu": 0.44, "K": 0.0032, "c_rr": 0.066})[1]
    res = diagnose([read_log(shared_data / "synthetic" / f"practice_{name}.csv", vehicle=v)], v, t, library())
    assert res.status == "explained"
    if effect is None:
        assert res.added == [] and res.rms_baseline < 1.1
        return
    assert res.ranking[0].effect == effect and res.added == [effect]
    assert res.added_params[param].value == pytest.approx(truth, rel=0.05)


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


def test_unsigned_current_logs_are_compared_as_magnitudes(simulated_log, pioneer, tmp_path):
    """A log of |i| (``# current: magnitude``, like the Husky's) of a model without a hidden
    effect: diagnose compares |predicted| and finds nothing, as on the signed log."""
    from skidsteer.model.measurement.logs import write_log

    v, t = pioneer
    path, _, _ = simulated_log("")
    log = read_log(path, vehicle=v)
    cols = {c: log[c] for c in ("t", "omega_l", "omega_r")} | {"i_l": np.abs(log["i_l"]), "i_r": np.abs(log["i_r"])}
    assert (log["i_l"] * log["omega_l"] < 0).any()  # the inner side brakes somewhere
    mag = read_log(write_log(tmp_path / "mag.csv", cols, {"current": "magnitude"}), vehicle=v)
    res = diagnose([mag], v, t, {k: e for k, e in library().items() if k in ("viscous", "regen-efficiency")})
    assert res.added == [] and res.rms_baseline < 1.1


@pytest.mark.parametrize("name", ["side-no-load-current", "motoring-only-current"])
def test_drive_effects_parameters_within_one_percent(name, simulated_log, pioneer):
    """The Husky's two drive effects, hidden in a simulated log: found first and alone, and
    every parameter within 1 % of its true value."""
    path, effects, truth = simulated_log(name)
    res = _run(path, pioneer)
    assert res.ranking[0].effect == name and res.added == [name]
    for k in effects[0].params:
        assert res.added_params[k].value == pytest.approx(truth[k], rel=0.01), k


def test_verdict_is_inconclusive_when_the_noise_estimate_is_not_reliable(simulated_log, pioneer, tmp_path):
    """Currents scattered from sample to sample by far more than the model's signal: the
    'noise level' is then most of the spread, and diagnose does not call the log explained."""
    from skidsteer.model.measurement.logs import write_log

    v, t = pioneer
    path, _, _ = simulated_log("")
    log = read_log(path, vehicle=v)
    rng = np.random.default_rng(1)
    cols = {c: log[c] for c in ("t", "omega_l", "omega_r")}
    for s in ("l", "r"):
        cols[f"i_{s}"] = log[f"i_{s}"] + rng.normal(0.0, 3.0 * np.std(log[f"i_{s}"]), len(log))
    noisy = read_log(write_log(tmp_path / "scatter.csv", cols, {}), vehicle=v)
    lib = library()
    res = diagnose([noisy], v, t, {k: lib[k] for k in ("viscous", "no-load-current")})
    from skidsteer.model.status import Verdict

    assert res.status is Verdict.INCONCLUSIVE and res.to_dict()["status"] == "inconclusive"
    assert any("not reliable" in m for m in res.messages)
    from skidsteer.model.measurement.diagnose_report import report_text

    assert "explains the log(s) to their noise level" not in report_text(res, [str(noisy.path)])
