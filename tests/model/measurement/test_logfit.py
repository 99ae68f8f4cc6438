"""Calibration over logs: recovery of known parameters from closed-loop simulated runs,
identifiability warnings, held-out scoring and the parameter file round trip."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from skidsteer.model.parameter import Parameter
from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logfit import fit_logs, fit_parameters, split_holdout
from skidsteer.model.robot import DriveModel
from skidsteer.model.params_file import params_file_text, read_params_effects, write_params_file
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.programs import random_program
from skidsteer.model.simulate import simulate

V = P.vehicle("pioneer3at")
T = P.terrain("vinyl")


@pytest.fixture(scope="module")
def sim_logs(tmp_path_factory):
    """Two closed-loop runs (different random commands) of the truth model, with noise on
    the measured channels as a real logger would have."""
    d = tmp_path_factory.mktemp("simlogs")
    out = []
    for seed in (3, 4):
        s = simulate(V, T, random_program(duration=20.0, seed=seed), rate_hz=50.0)
        rng = np.random.default_rng(seed)
        cols = {
            "t": s.t,
            "omega_l": s.omega_l + rng.normal(0, 0.01, s.t.size),
            "omega_r": s.omega_r + rng.normal(0, 0.01, s.t.size),
            "i_l": s.i_l + rng.normal(0, 0.05, s.t.size),
            "i_r": s.i_r + rng.normal(0, 0.05, s.t.size),
            "cmd_v": s.cmd_v,
            "cmd_radius": s.cmd_radius,
        }
        out.append(read_log(write_log(d / f"run{seed}.csv", cols, {"vehicle": "pioneer3at", "terrain": "vinyl"})))
    return out


def test_fit_recovers_known_terrain_parameters(sim_logs):
    start = replace(T, mu=0.3, K=0.01, c_rr=0.03)
    res = fit_logs(sim_logs[:1], V, start, ["mu", "K", "c_rr"], held_out=sim_logs[1:])
    assert res.status == "converged"
    got = res.fit.values
    assert got["mu"] == pytest.approx(T.mu, rel=0.03)
    assert got["c_rr"] == pytest.approx(T.c_rr, rel=0.05)
    assert got["K"] == pytest.approx(T.K, rel=0.25)  # K shapes only the turn-in transients
    s = res.summary()
    assert s["initial_train_current_fit_pct"] < s["train_current_fit_pct"]
    # the held-out run (other commands) is predicted as well as the training run
    assert s["held_out_current_fit_pct"] > 85.0
    assert all(abs(c.charge_error_pct) < 5.0 for c in res.held_out)
    for k in ("mu", "K", "c_rr"):
        p = res.fit.params[k]
        assert p.stderr is not None and 0 < p.stderr < abs(p.value)


def test_unidentified_combination_is_warned(sim_logs):
    # currents see the motor only through K_T gear eta (eq 37): K_T and eta are not
    # separately identified by currents, only their product is
    start = replace(V, K_T=0.02, eta=0.9)
    res = fit_logs(sim_logs[:1], start, T, ["K_T", "eta"], max_nfev=40)
    text = " ".join(res.fit.warnings)
    assert ("correlated" in text) or ("not identified" in text)
    got = res.fit.values
    assert got["K_T"] * got["eta"] == pytest.approx(V.K_T * V.eta, rel=0.03)


def test_free_names_are_checked():
    with pytest.raises(InputError, match="'muu' is not a parameter"):
        fit_parameters(DriveModel(V, T), ["muu"])
    with pytest.raises(InputError, match="P_max is a limit"):
        fit_parameters(DriveModel(V, T), ["P_max"])
    ps = fit_parameters(DriveModel(V, T), ["L"])
    assert ps["L"].vary and ps["L"].min > V.C  # the search keeps the patches ordered (L > C)


def test_split_holdout_rules(sim_logs):
    a, b = sim_logs
    assert split_holdout([a], None) == ([a], [])
    assert split_holdout([a, b], None) == ([a], [b])
    assert split_holdout([a, b], 0) == ([a, b], [])
    with pytest.raises(InputError):
        split_holdout([a, b], 2)


class _Offset:
    name = "offset"
    explain = "test: a constant current on both sides"
    params = {"off_i": Parameter("off_i", 0.0, "A", -5.0, 5.0, True)}

    def electrical(self, ctx, values, i_l, i_r, u_l, u_r):
        return i_l + values["off_i"], i_r + values["off_i"], u_l, u_r


def test_params_file_round_trip_through_load_params_file(sim_logs, tmp_path):
    start = replace(T, mu=0.35)
    res = fit_logs(sim_logs[:1], V, start, ["mu", "off_i"], [_Offset()], max_nfev=40)
    path = write_params_file(tmp_path / "cal.toml", res, train_files=[sim_logs[0].path])
    loaded = PF.load_params_file(path)
    assert set(loaded) == {"mu"}
    assert loaded["mu"].value == pytest.approx(res.fit.values["mu"], rel=1e-15)
    assert loaded["mu"].stderr == pytest.approx(res.fit.params["mu"].stderr, rel=1e-15)
    assert loaded["mu"].unit == "1"
    with pytest.raises(InputError, match="unknown effect 'offset'"):
        read_params_effects(path)  # the library does not know the test's own effect
    names, vals = read_params_effects(path, [_Offset()])
    assert names == ["offset"] and vals["off_i"] == pytest.approx(res.fit.values["off_i"], rel=1e-15)
    # the calibrated model, applied through the file, gives the fit's own score back
    v2, t2 = PF.apply_params_file(V, T, path)
    c = compare_log(sim_logs[0], v2, t2, [_Offset()], vals, rollout=False)
    assert c.channels["i_l"].fit_pct == pytest.approx(res.train[0].channels["i_l"].fit_pct, abs=1e-9)
    assert "# Training logs:" in params_file_text(res, train_files=["x.csv"])
