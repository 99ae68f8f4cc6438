"""Prediction intervals and calibration coverage.

The intervals are tested as intervals: on simulated logs with known parameters and
time-correlated (AR(1)) current noise, the 95 % interval of a held-out log's measured
charge, from a fit on another log, must contain it in about 95 % of seeded repetitions;
ignoring the correlation (white-noise variance) must not. Coverage: a calibration on
straight driving does not cover turns in place.
"""

from __future__ import annotations

import math
from pathlib import Path
from dataclasses import replace

import numpy as np
import pytest

from skidsteer.model.measurement.predict import one_step, prepare
from skidsteer.model.robot import DriveModel
from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.measurement.compare_interval import log_coverage
from skidsteer.model.measurement.coverage import Region, coverage, features, read_region, region_of, route_coverage
from skidsteer.model.measurement.logfit import fit_logs
from skidsteer.model.params_file import params_file_text
from skidsteer.model.measurement.logs import read_log
from skidsteer.model.measurement.uncertainty import energy_interval, long_run_variance
from skidsteer.model.measurement.uncertainty_file import read_uncertainty

RHO, SIGMA = 0.9, 0.3  # AR(1) current noise: lag-1 correlation, std [A]


def _ar1(rng, n, rho=RHO, sigma=SIGMA):
    e = rng.normal(0.0, sigma * math.sqrt(1 - rho * rho), n)
    e[0] = rng.normal(0.0, sigma)
    return _ar1_loop(e, rho)


def _ar1_loop(e, rho):
    from scipy.signal import lfilter

    x, _ = lfilter([1.0], [1.0, -rho], e[1:], zi=[rho * e[0]])
    return np.r_[e[0], x]


@pytest.fixture(scope="module")
def clean_pair(simulated_log, pioneer):
    """A training and a test log (two halves of a closed-loop run, speeds with logger
    noise) whose currents are the true one-step currents: noise is added per repetition."""
    v, t = pioneer
    path, _, _ = simulated_log("", seed=5)
    log = read_log(path, vehicle=v)
    true = one_step(log, DriveModel(v, t))
    halves = []
    n = len(log)
    for sl in (slice(0, n // 2), slice(n // 2, n)):
        data = {k: np.asarray(a)[sl].copy() for k, a in log.data.items()}
        for s in ("l", "r"):
            data[f"i_{s}"] = np.nan_to_num(true.channel(f"i_{s}")[sl])
        halves.append(replace(log, data=data, segments=((0, sl.stop - sl.start),), lines=log.lines[sl]))
    return halves


def _repetition(pair, pioneer, seed):
    v, t = pioneer
    rng = np.random.default_rng(seed)
    logs = []
    for L in pair:
        data = dict(L.data)
        for s in ("l", "r"):
            data[f"i_{s}"] = L[f"i_{s}"] + _ar1(rng, len(L))
        logs.append(replace(L, data=data))
    # start away from the truth; K fixed (its quadrature would dominate the test's time)
    res = fit_logs([logs[0]], v, t, ["mu", "c_rr"], values={"mu": t.mu * 1.1, "c_rr": t.c_rr * 0.9})
    c = compare_log(logs[1], res.vehicle, res.terrain, rollout=False, uncertainty=res.uncertainty)
    return c.measured_vs_predicted_pct, c.charge_interval, res.uncertainty


def test_charge_intervals_cover_the_measured_charge_95_percent(clean_pair, pioneer):
    """50 seeded repetitions (benchmarks/bench_fit.py runs 200): the share inside must be
    within 3 binomial sd of 95 % (sd = sqrt(.95 .05 / 50) = 3.1 %), i.e. 43 to 50 of 50; the
    same intervals with the correlation ignored (white noise, q = sigma^2 dt) cover far less."""
    n = 50
    inside = naive_inside = 0
    for seed in range(n):
        meas, ci, unc = _repetition(clean_pair, pioneer, seed)
        lo, hi = ci.interval_pct
        inside += lo <= meas <= hi
        nz = unc.noise
        white = nz.sigma_a**2 * (1 / 50.0)
        shrink = math.sqrt(white / nz.q_a2s)  # the noise part dominates here
        naive_inside += lo * shrink <= meas <= hi * shrink
    assert 43 <= inside <= 50, inside
    assert naive_inside < 40, naive_inside
    # one training run: the interval says what it cannot claim (another day's run)
    assert unc.noise.n_runs == 1 and "not estimated" in ci.note and "another day's run" in ci.note


def test_noise_model_sees_the_correlation():
    rng = np.random.default_rng(0)
    n = 20000
    s = _ar1(rng, n)
    w = np.full(n, 0.02)
    t = np.arange(n) * 0.02
    q, sig, rho = long_run_variance(s, w, t)
    assert rho == pytest.approx(RHO, abs=0.01)
    assert sig == pytest.approx(SIGMA, rel=0.05)
    # var(sum w s) = q T: the AR(1) long-run variance sigma^2 dt (1 + rho)/(1 - rho), never
    # below it; the batch-means check over 20 blocks of 20 s may raise it (its own sd ~ 30 %)
    q_ar = SIGMA**2 * 0.02 * (1 + RHO) / (1 - RHO)
    assert q_ar * 0.9 <= q <= q_ar * 1.6
    # and the variance of the sum over many independent series is q T
    sums = [float(np.sum(0.02 * _ar1(np.random.default_rng(k), 2000))) for k in range(300)]
    assert np.var(sums) == pytest.approx(q_ar * 40.0, rel=0.25)


def test_parameter_file_carries_region_and_uncertainty(clean_pair, pioneer, tmp_path):
    meas, ci, unc = _repetition(clean_pair, pioneer, 99)
    v, t = pioneer
    res = fit_logs([clean_pair[0]], v, t, ["mu", "c_rr"])
    p = tmp_path / "p.toml"
    p.write_text(params_file_text(res, train_files=["a.csv"]))
    u = read_uncertainty(p)
    assert u.names == ("mu", "c_rr")
    np.testing.assert_allclose(u.cov, res.uncertainty.cov, rtol=1e-12)
    assert u.noise == res.uncertainty.noise
    r = read_region(p)
    assert r.time_s.keys() == res.region.time_s.keys()
    for var in r.time_s:
        assert r.time_s[var] == pytest.approx(res.region.time_s[var])
    # the training's time adds up per variable
    total = sum(r.time_s["maneuver"].values())
    for var in ("speed", "acceleration", "braking", "joint"):
        assert sum(r.time_s[var].values()) == pytest.approx(total)


def test_compare_widens_the_interval_outside_the_coverage(clean_pair, pioneer):
    """The same log compared against a region that covers it and one that does not: the
    interval is wider where the calibration never drove, and says why."""
    v, t = pioneer
    res = fit_logs([clean_pair[0]], v, t, ["mu", "c_rr"])
    L = clean_pair[1]
    inside = compare_log(L, res.vehicle, res.terrain, rollout=False, region=res.region, uncertainty=res.uncertainty)
    prep = prepare(L, res.vehicle)
    f = features(np.full(10, 3.0), np.full(10, 3.0), np.zeros(10), np.zeros(10), v)
    narrow = region_of([f], [np.full(10, 1.0)], "vinyl")
    out = compare_log(L, res.vehicle, res.terrain, rollout=False, region=narrow, uncertainty=res.uncertainty)
    assert out.coverage.outside_pct > inside.coverage.outside_pct
    assert out.charge_interval.interval_pct[1] > inside.charge_interval.interval_pct[1]
    assert "outside the calibration's coverage" in out.charge_interval.note
    d = out.to_dict()
    assert set(d["coverage"]) >= {"outside_pct", "by"} and len(d["charge_interval_pct"]) == 2
    assert log_coverage(prep, one_step(prep, DriveModel(res.vehicle, res.terrain)), v, narrow).outside_pct == pytest.approx(out.coverage.outside_pct)


def test_energy_interval_of_a_route(clean_pair, pioneer):
    v, t = pioneer
    res = fit_logs([clean_pair[0]], v, t, ["mu", "c_rr"])
    lo, hi = energy_interval(1000.0, 60.0, res.uncertainty, charge_c=100.0)
    assert lo < 1000.0 < hi and hi - 1000.0 == pytest.approx(1000.0 - lo)
    lo2, hi2 = energy_interval(1000.0, 60.0, res.uncertainty, charge_c=100.0, outside_share=0.5)
    assert hi2 > hi  # outside the coverage it widens


HUSKY = Path(__file__).resolve().parents[3].parent / "shared" / "data" / "borealtc" / "asphalt"


@pytest.mark.skipif(not (HUSKY / "run_01.csv").exists(), reason="the shared BorealTC Husky logs are not here")
def test_point_turn_heavy_husky_run_is_flagged_outside_and_widened():
    """The real case of issue 14. A route turning in place 38 % of the time (the unseen
    +45 % run's mix) is outside a calibration on the four shared asphalt runs (about 1 %
    turns in place). Calibrated on asphalt run_00, 02, 03, the stretches of run_01 with
    |r_c| < 1 m (2 s around each) are outside the calibration's coverage, and their charge
    interval is wider with the region than without it (it never pretends the calibration
    saw them)."""
    from skidsteer.model import params as P
    from skidsteer.model import params_file as PF
    from skidsteer.model.kinematics import commanded_radius
    from skidsteer.model.measurement.logfit import effects_from_names
    from skidsteer.model.params_file import read_params_effects
    from skidsteer.model.measurement.uncertainty import NoiseModel, Uncertainty

    pf = Path(__file__).resolve().parents[3] / "docs" / "measurements" / "husky_asphalt.toml"
    v0 = P.vehicle("husky-a200")
    vals = {k: p.value for k, p in PF.load_params_file(pf).items()}
    names, ev = read_params_effects(pf)
    eff = effects_from_names(names)
    v, t = P.with_values(v0, P.terrain("asphalt", vehicle=v0), {k: x for k, x in vals.items() if k in P.PARAMETER_SPEC})
    from skidsteer.model.measurement.compare_interval import log_features

    feats, wts = {}, {}
    for run in ("run_00", "run_01", "run_02", "run_03"):
        prep = prepare(read_log(HUSKY / f"{run}.csv", vehicle=v0), v)
        feats[run] = log_features(prep, one_step(prep, DriveModel(v, t, eff, ev)), v)
        wts[run] = prep.weights[prep.mask]
    # all four shared runs: the unseen run turned in place in 38 % of its samples, the
    # calibration in about 1 %: a mix like that one is outside (driven >= 3x more)
    region4 = region_of(list(feats.values()), list(wts.values()), "asphalt")
    assert 100 * region4.share("maneuver", "turn in place") < 5.0
    n = 1000
    wl = np.r_[np.full(380, -1.0), np.full(620, 3.0)]
    wr = np.r_[np.full(380, 1.0), np.full(620, 3.0)]
    mix = coverage(region4, features(wl, wr, np.zeros(n), np.zeros(n), v), np.full(n, 0.154))
    assert mix.status == "outside"
    assert any(d["label"] == "turn in place" for d in mix.never_seen + mix.rarely_seen)
    # the calibration turned in place for a few seconds only: those 38 % count as outside
    # (the charge interval widens for them), not merely flagged
    assert mix.by["maneuver"] >= 38.0 - 0.5 and mix.outside[:380].all()
    region = region_of([feats[r] for r in ("run_00", "run_02", "run_03")], [wts[r] for r in ("run_00", "run_02", "run_03")], "asphalt")
    L = read_log(HUSKY / "run_01.csv", vehicle=v0)
    rc = np.abs(commanded_radius(L["omega_l"], L["omega_r"], v.B))
    hit = (rc < 1.0) & ((np.abs(L["omega_l"]) + np.abs(L["omega_r"])) > 0.1)
    keep = np.zeros(len(L), bool)
    for k in np.flatnonzero(hit):
        keep |= np.abs(L.t - L.t[k]) <= 2.0
    idx = np.flatnonzero(keep)
    cut = np.flatnonzero(np.diff(idx) > 1) + 1
    segs = tuple((int(a), int(b)) for a, b in zip(np.r_[0, cut], np.r_[cut, idx.size]))
    heavy = replace(L, data={k: np.asarray(a)[keep] for k, a in L.data.items()}, segments=segs, lines=L.lines[keep])
    unc = Uncertainty((), np.zeros((0, 0)), NoiseModel(2.0, 0.5, 10.0, 0.05, 4))
    c = compare_log(heavy, v, t, eff, ev, rollout=False, region=region, uncertainty=unc)
    assert c.coverage.status == "outside" and c.coverage.outside_pct > 20.0
    # the calibration never turned in place, and braked the right motor far less often
    assert "turn in place" in {d["label"] for d in c.coverage.never_seen if d["variable"] == "maneuver"}
    assert any(d["variable"] == "braking" and d["pct"] >= 3 * d["train_pct"] for d in c.coverage.rarely_seen)
    assert "turn in place" in c.coverage.text()
    bare = compare_log(heavy, v, t, eff, ev, rollout=False, uncertainty=unc)
    assert c.charge_interval.interval_pct[1] > bare.charge_interval.interval_pct[1] * 1.2
    assert "outside the calibration's coverage" in c.charge_interval.note


def test_run_variance_recovers_a_known_between_run_spread():
    """Runs whose relative charge errors are tau-distributed around their own noise
    (heterogeneous v_i, as short and long runs are): the moment estimate of tau^2 is
    unbiased (averaged over 4000 sets of 20 runs, within 3 % of the truth), zero-ish when
    the noise alone explains the errors, and the in-sample version counts n - 1."""
    from skidsteer.model.measurement.uncertainty import run_variance

    rng = np.random.default_rng(3)
    v = np.geomspace(1e-5, 4e-4, 20)
    for tau in (0.1, 0.05):
        est = [run_variance(rng.normal(0.0, np.sqrt(tau**2 + v)), v) for _ in range(4000)]
        assert np.mean(est) == pytest.approx(tau**2, rel=0.03)
    est0 = [run_variance(rng.normal(0.0, np.sqrt(v)), v) for _ in range(2000)]
    assert np.median(est0) < 1e-4 and np.mean(est0) < 0.1 * 0.05**2
    e = rng.normal(0.0, 0.05, 8)
    w = np.full(8, 1e-4)
    assert run_variance(e, w, cross_validated=False) == pytest.approx(np.mean(e**2) - 1e-4 * 7 / 8)
    assert run_variance([math.nan, 0.1], [1e-4, 1e-4]) == pytest.approx(0.01 - 1e-4)


def test_quantile_is_the_exact_point_of_a_student_run_part_plus_known_parts():
    """The interval's multiplier: Student t alone and normal alone at the limits; for a run
    part t(nu) plus a normal part, 95 % of simulated sums inside (1e6 draws, within 0.1 %);
    and adding a known part never narrows the half-width (the Welch-Satterthwaite
    approximation did: 3.26 run sd for an equal known part on 2 degrees of freedom against
    4.30 for the run part alone)."""
    from scipy.stats import t as student

    from skidsteer.model.measurement.uncertainty import NoiseModel, quantile

    nz = lambda n: NoiseModel(1.0, 0.0, 1.0, 0.1, n)  # noqa: E731
    assert quantile(nz(3), 1.0, 1.0) == pytest.approx(student.ppf(0.975, 2), rel=1e-6)
    assert quantile(nz(3), 0.0, 1.0) == pytest.approx(1.959964, rel=1e-6)
    assert quantile(nz(1), 1.0, 2.0) == pytest.approx(1.959964, rel=1e-6)
    rng = np.random.default_rng(0)
    for n, vr, vk in ((3, 1.0, 1.0), (5, 1.0, 0.3), (8, 0.2, 1.0)):
        k = quantile(nz(n), vr, vr + vk)
        s = math.sqrt(vr) * rng.standard_t(n - 1, 1_000_000) + math.sqrt(vk) * rng.standard_normal(1_000_000)
        assert np.mean(np.abs(s) <= k * math.sqrt(vr + vk)) == pytest.approx(0.95, abs=0.001)
    hw = [quantile(nz(3), 1.0, 1.0 + vk) * math.sqrt(1.0 + vk) for vk in (0.0, 0.1, 0.5, 1.0, 2.0, 5.0)]
    assert all(b > a for a, b in zip(hw, hw[1:]))
    assert hw[3] == pytest.approx(4.633, abs=0.005)


def test_the_calibration_record_takes_its_run_variance_from_the_one_estimator(monkeypatch, simulated_log, pioneer):
    """logfit.calibration_record has no copy of the moment estimator: it calls
    uncertainty.run_variance (a spy sees the call and its value is the one recorded)."""
    import skidsteer.model.measurement.uncertainty as U
    from skidsteer.model.measurement.logfit import fit_logs
    from skidsteer.model.measurement.logs import read_log

    calls = []
    real = U.run_variance

    def spy(errors, noise_var, *, cross_validated=True):
        calls.append((list(errors), list(noise_var), cross_validated))
        return 0.0004  # a (2 %)^2 run-to-run spread, recognisable in the result

    monkeypatch.setattr(U, "run_variance", spy)
    vehicle, terrain = pioneer
    logs = [read_log(simulated_log("", seed=s)[0], vehicle=vehicle) for s in (3, 4)]
    res = fit_logs(logs, vehicle, terrain, ["mu", "c_rr"], [])
    assert calls, "calibration_record did not call uncertainty.run_variance"
    assert res.uncertainty.noise.run_rel_sd == pytest.approx(0.02)
    errors, noise_var, _ = calls[-1]
    assert len(errors) == len(noise_var) == 2 and all(v > 0 for v in noise_var)
    assert real is not spy


def test_held_out_runs_join_the_file_spread_but_not_their_own_interval(simulated_log, pioneer):
    """The held-out runs' errors are out of sample: the parameter file's run-to-run spread
    counts them (one run more, with the held-out run's own error among the errors), while
    the interval each held-out run is judged by is the training runs' alone (the same as
    a fit without held-out runs gives it)."""
    from skidsteer.model.measurement.compare import compare_log
    from skidsteer.model.measurement.logs import read_log

    v, t = pioneer
    logs = [read_log(simulated_log("", seed=s)[0], vehicle=v) for s in (3, 4, 5, 6)]
    with_held = fit_logs(logs[:3], v, t, ["mu", "c_rr"], [], held_out=[logs[3]])
    alone = fit_logs(logs[:3], v, t, ["mu", "c_rr"], [])
    assert alone.uncertainty.noise.n_runs == 3 and with_held.uncertainty.noise.n_runs == 4
    # same training, same fit: the held-out run is judged by the training-only interval
    assert with_held.values == alone.values
    ref = compare_log(logs[3], alone.vehicle, alone.terrain, (), {}, rollout=False, region=alone.region, uncertainty=alone.uncertainty)
    assert with_held.held_out[0].charge_interval.interval_pct == pytest.approx(ref.charge_interval.interval_pct)
