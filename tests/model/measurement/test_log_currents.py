"""The currents judged by physics (``model.log_currents``): a signed current that opposes
its wheel where that side must be motoring is the opposite convention, flipped on exactly
those sides; the inner side's braking is not mistaken for it; a current no drive carries is
refused. The rule's premise (``motoring_samples``) is checked on the model's own torques."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.log_currents import motoring_samples
from skidsteer.model.measurement.logs import read_log, write_log

BAD = Path(__file__).resolve().parents[2] / "data" / "badlogs"
P3AT = P.vehicle("pioneer3at")


def _clean():
    return read_log(BAD / "clean.csv", vehicle=P3AT)


def _rewrite(src: Path, dst: Path, change) -> Path:
    log = read_log(src)
    cols = {c: np.array(log[c], float) for c in log.columns if c in log.data}
    meta = dict(log.meta)
    change(cols, meta)
    write_log(dst, cols, meta)
    return dst


def test_wrong_current_sign_flipped_on_both_sides():
    log = read_log(BAD / "wrong_current_sign.csv", vehicle=P3AT)
    flipped = sorted(r.column for r in log.repairs if r.rule == "current-sign")
    assert flipped == ["i_l", "i_r"]
    clean = _clean()
    np.testing.assert_allclose(log["i_l"], clean["i_l"], atol=1e-9)


def test_inner_wheel_braking_is_not_mistaken_for_a_wrong_sign():
    # in the clean fixture's arc the inner (left) current is negative while it rolls forward
    clean = _clean()
    arc = clean.t > 2.5
    assert np.mean(clean["i_l"][arc] < 0) > 0.5
    assert not [r for r in clean.repairs if r.rule == "current-sign"]


@pytest.mark.parametrize("sides", [("l",), ("r",), ("l", "r")])
def test_negated_currents_are_flipped_on_exactly_those_sides(turns_log, tmp_path, sides):
    def neg(c, m):
        for s in sides:
            c[f"i_{s}"] = -c[f"i_{s}"]

    orig = read_log(turns_log)
    log = read_log(_rewrite(turns_log, tmp_path / "neg.csv", neg))
    flipped = sorted(r.column for r in log.repairs if r.rule == "current-sign")
    assert flipped == sorted(f"i_{s}" for s in sides)
    for s in ("l", "r"):  # repaired exactly back to the original signs
        np.testing.assert_allclose(log[f"i_{s}"], orig[f"i_{s}"], atol=1e-6)


def test_unmodified_signed_log_is_left_alone(turns_log):
    log = read_log(turns_log)
    assert not [r for r in log.repairs if r.rule == "current-sign" or (r.rule == "note" and r.column in ("i_l", "i_r"))]


def test_motoring_samples_are_motoring_in_the_noise_free_physics(turns_sim):
    """The rule's premise, checked on the model itself: where ``motoring_samples`` says a
    side must push, the simulated (noise-free) torque of that side is in its direction of
    motion, on both sides, in left and right turns."""
    res = turns_sim
    data = {"omega_l": res.omega_l, "omega_r": res.omega_r}
    for side, w, tau in (("l", res.omega_l, res.tau_l), ("r", res.omega_r, res.tau_r)):
        m = motoring_samples(data, res.t, side)
        assert m.sum() > 50  # each side is outer in one of the turns
        assert np.mean(np.sign(tau[m]) == np.sign(w[m])) > 0.97
    # and the inner side of a turn does brake (why plain turning samples cannot be used)
    inner_l = (np.abs(res.omega_l) < 0.9 * np.abs(res.omega_r)) & (np.abs(res.omega_r) > 1)
    assert np.mean(np.sign(res.tau_l[inner_l]) != np.sign(res.omega_l[inner_l])) > 0.5


@pytest.mark.parametrize("sides", [(), ("l",), ("r",), ("l", "r")])
def test_practice_log_made_outside_the_project(tmp_path, sides, shared_data):
    src = shared_data / "synthetic" / "practice_none.csv"

    def neg(c, m):
        for s in sides:
            c[f"i_{s}"] = -c[f"i_{s}"]

    log = read_log(_rewrite(src, tmp_path / "p.csv", neg))
    assert sorted(r.column for r in log.repairs if r.rule == "current-sign") == sorted(f"i_{s}" for s in sides)


def test_magnitude_logs_are_never_sign_repaired(shared_data):
    files = sorted((shared_data / "borealtc").glob("*/*.csv"))[:6]
    assert files
    for f in files:
        log = read_log(f, vehicle=P.vehicle("husky-a200"))
        assert log.current_magnitude and not [r for r in log.repairs if r.rule == "current-sign"]


@pytest.mark.parametrize("col,value,match", [("i_l", 1e308, "implausible"), ("i_r", -1e6, "implausible"), ("omega_l", 1e6, "implausible")])
def test_absurd_magnitudes_are_refused(turns_log, tmp_path, col, value, match):
    def big(c, m):
        c[col][len(c[col]) // 2] = value

    f = _rewrite(turns_log, tmp_path / "big.csv", big)
    assert "x" in read_log(turns_log).data  # a pose is logged: the wheel-speed check must still run
    with pytest.raises(InputError, match=match):
        read_log(f, vehicle=P.vehicle("pioneer3at"))


@pytest.mark.parametrize("run", ["asphalt/run_00.csv", "flooring/run_05.csv", "ice/run_02.csv"])
def test_motoring_rule_on_real_wheel_speeds(tmp_path, run, shared_data):
    """On the Husky's real wheel speeds, where ``motoring_samples`` says a side pushes, the
    model's torque (eq 26 from the measured speeds) is in its direction of motion; a signed
    copy of the log (its real magnitudes with the model's torque sign) negated on one side
    is repaired on exactly that side."""
    from skidsteer.model.measurement.predict import one_step
    from skidsteer.model.robot import DriveModel

    veh, ter = P.vehicle("husky-a200"), P.terrain(run.split("/")[0], vehicle="husky-a200")
    log = read_log(shared_data / "borealtc" / run, vehicle=veh)
    pred = one_step(log, DriveModel(veh, ter))
    for s in ("l", "r"):
        m = motoring_samples(log.data, log.t, s) & pred.mask
        assert m.sum() >= 20
        tau, w = getattr(pred, {"l": "left", "r": "right"}[s]).tau, log[f"omega_{s}"]
        assert np.mean(np.sign(tau[m]) == np.sign(w[m])) > 0.97

    def signed(side_negated):
        cols = {c: np.array(log[c], float) for c in ("t", "omega_l", "omega_r")}
        for s in ("l", "r"):
            sign = np.sign(np.nan_to_num(getattr(pred, {"l": "left", "r": "right"}[s]).tau, nan=1.0))
            cols[f"i_{s}"] = np.abs(log[f"i_{s}"]) * np.where(sign == 0, 1.0, sign) * (-1.0 if s == side_negated else 1.0)
        return read_log(write_log(tmp_path / f"signed_{side_negated}.csv", cols, {"vehicle": "husky-a200"}), vehicle=veh)

    assert not [r for r in signed("").repairs if r.rule == "current-sign"]
    for s in ("l", "r"):
        assert [r.column for r in signed(s).repairs if r.rule == "current-sign"] == [f"i_{s}"]
