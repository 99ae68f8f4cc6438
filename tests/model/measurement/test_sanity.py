"""Sanity checks before any fit (model.sanity): an aliased speed logger and wheel speeds in
the wrong unit are refused with a note saying why, by compare, fit and diagnose alike; a
clean simulated log passes every check it has the channels for, and what could not be
checked for lack of a channel is listed."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.measurement.diagnose import diagnose
from skidsteer.model.effects import library
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logfit import fit_logs
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.measurement.sanity import alias_share, check_log, implied_alpha


def _rewrite(src, dst, vehicle, change):
    log = read_log(src, vehicle=vehicle)
    cols = {k: np.array(v, float) for k, v in log.data.items()}
    change(cols)
    write_log(dst, cols, dict(log.meta))
    return read_log(dst, vehicle=vehicle)


def test_a_clean_log_passes_and_says_what_it_could_not_check(simulated_log, pioneer, tmp_path):
    v, t = pioneer
    path, _, _ = simulated_log("")
    rep = check_log(read_log(path, vehicle=v), v, t)
    assert rep.status == "ok", rep.to_dict()
    a = implied_alpha(read_log(path, vehicle=v), v)
    # the simulator's kinematics (eq 3): the yaw rate is r (w_r - w_l) / (alpha B)
    assert a is not None and a[0] == pytest.approx(t.alpha, rel=0.05)
    # a log without heading, pose or voltages: those checks are listed as not checked
    bare = _rewrite(path, tmp_path / "bare.csv", v, lambda c: [c.pop(k) for k in ("heading", "x", "y", "u_l", "u_r") if k in c])
    rep = check_log(bare, v, t)
    assert set(rep.to_dict()["not_checked"]) == {"wheel speeds vs yaw rate", "wheel speeds vs pose", "voltages vs U_max"}
    assert any("not checked for lack of a channel" in x for x in rep.lines())


def _alias(c):
    # the logger reads its counter out of phase: every 3rd or 4th sample (alternately) reads
    # half of the true speed; the currents are untouched
    idx, k, step = [], 2, 3
    while k < c["t"].size:
        idx.append(k)
        k += step
        step = 7 - step
    for s in ("omega_l", "omega_r"):
        c[s][idx] *= 0.5


def test_an_aliased_log_is_refused_with_its_note(simulated_log, pioneer, tmp_path):
    v, t = pioneer
    path, _, _ = simulated_log("")
    log = _rewrite(path, tmp_path / "aliased.csv", v, _alias)
    share, n, spacing = alias_share(log["omega_l"], log["i_l"], log.segments)
    assert share > 0.2 and spacing in (3, 4)
    note = next(x for x in check_log(log, v, t).notes if x.check == "aliasing")
    assert note.status == "refused" and "half of their neighbours" in note.text and "current stays flat" in note.text
    for run in (lambda: compare_log(log, v, t, rollout=False), lambda: fit_logs([log], v, t, ["c_rr"]),
                lambda: diagnose([log], v, t, library())):
        with pytest.raises(InputError, match="aliasing"):
            run()
    # the clean log's own speed changes never look like it
    assert alias_share(read_log(path, vehicle=v)["omega_l"], read_log(path, vehicle=v)["i_l"])[1] == 0


def test_wheel_speeds_in_the_wrong_unit_are_refused_by_the_yaw_rate_and_the_pose(simulated_log, pioneer, tmp_path):
    v, t = pioneer
    path, _, _ = simulated_log("")

    def to_ms(c):  # surface speeds [m/s] where rad/s are expected: r times too small
        for s in ("omega_l", "omega_r"):
            c[s] = c[s] * v.r

    log = _rewrite(path, tmp_path / "ms.csv", v, to_ms)
    rep = check_log(log, v, t)
    yaw = next(x for x in rep.notes if x.check == "wheel speeds vs yaw rate")
    pose = next(x for x in rep.notes if x.check == "wheel speeds vs pose")
    assert yaw.status == "refused" and "alpha = " in yaw.text and "alpha >= 1" in yaw.text
    a, _ = implied_alpha(log, v)
    assert a == pytest.approx(t.alpha * v.r, rel=0.05)
    assert pose.status == "refused" and "too slow" in pose.text
    with pytest.raises(InputError, match="implies alpha"):
        compare_log(log, v, t, rollout=False)
    # a gyro's yaw_rate column is used as well as the heading
    gyro = _rewrite(path, tmp_path / "gyro.csv", v, lambda c: (to_ms(c), c.update(yaw_rate=np.gradient(np.unwrap(c.pop("heading")), c["t"])),
                                                              c.pop("x"), c.pop("y")))
    note = next(x for x in check_log(gyro, v, t).notes if x.check == "wheel speeds vs yaw rate")
    assert note.status == "refused"


def test_currents_beyond_the_stall_current_are_flagged(simulated_log, pioneer, tmp_path):
    v, t = pioneer
    path, _, _ = simulated_log("")
    stall = v.U_max / v.R_e

    def scale(c):  # a per-side current logged in a unit 20 times smaller (e.g. 50 mA steps as A)
        for s in ("i_l", "i_r"):
            c[s] = c[s] * stall / np.max(np.abs(c[s])) * 2.0

    note = next(x for x in check_log(_rewrite(path, tmp_path / "big.csv", v, scale), v, t).notes if x.check == "currents vs stall current")
    assert note.status == "flagged" and "stall current" in note.text
