"""Closed-loop simulation: the chapter's Fig. 18 case, tracking, mirror symmetry, energy
bookkeeping, static friction, and the log it writes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.effects import library
from skidsteer.model.errors import InputError
from skidsteer.model.programs import Program, Segment, program
from skidsteer.model.simulate import Ground, Noise, simulate, write_simulated_log
from skidsteer.model.steady import steady_state, steady_state_wheels


@pytest.fixture(scope="module")
def fig18(pioneer):
    v, t = pioneer
    return simulate(v, t, program("fig18"))


@pytest.fixture(scope="module")
def fig18_cw(pioneer):
    v, t = pioneer
    return simulate(v, t, program("fig18-cw"))


def _late(res, t0=9.0, t1=12.0):
    return (res.t >= t0) & (res.t <= t1)


def test_fig18_outer_wheel_saturates_at_51_w_and_falls_short(fig18, pioneer):
    v, t = pioneer
    # the physics says the arc needs more than the outer drive can give (independent check)
    need = steady_state(v, t, 0.7, 1.2).right.P[0]
    assert need > v.P_max
    late = _late(fig18)
    # CCW turn: the right wheel is the outer one; its drive sits at its power limit ...
    assert fig18.sat_power_r[late].all()
    np.testing.assert_allclose(fig18.P_r[late], v.P_max, rtol=1e-9)
    # ... and settles measurably below its commanded speed, while the inner one tracks
    short = 1 - fig18.omega_r[late] / fig18.cmd_omega_r[late]
    assert short.min() > 0.02
    assert np.ptp(fig18.omega_r[late]) < 1e-3 * fig18.omega_r[late].mean()  # settled
    np.testing.assert_allclose(fig18.omega_l[late], fig18.cmd_omega_l[late], rtol=1e-3)
    assert not fig18.sat_l[late].any()
    # the settled outer speed is where the steady-state power equals the limit
    ss = steady_state_wheels(v, t, fig18.omega_l[late][-1], fig18.omega_r[late][-1])
    assert ss.right.P[0] == pytest.approx(v.P_max, rel=5e-3)


def test_straight_run_tracks_within_one_percent(pioneer):
    v, t = pioneer
    res = simulate(v, t, program("straight"))
    late = _late(res, 4.0, 10.0)
    speed = v.r * (res.omega_l + res.omega_r) / 2
    np.testing.assert_allclose(speed[late], 0.5, rtol=0.01)
    assert not (res.sat_l | res.sat_r)[late].any()
    # straight: no yaw, and the distance is the integral of the speed
    assert np.abs(res.heading).max() < 1e-12
    dist = np.sum(np.diff(res.x))
    assert dist == pytest.approx(np.trapezoid(speed, res.t), rel=2e-3)


def test_cw_mirrors_ccw(fig18, fig18_cw):
    a, b = fig18, fig18_cw
    for x, y in (("omega_l", "omega_r"), ("i_l", "i_r"), ("u_l", "u_r"), ("P_l", "P_r"), ("sat_power_l", "sat_power_r")):
        np.testing.assert_allclose(getattr(a, x), getattr(b, y), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    np.testing.assert_allclose(a.y, -b.y, atol=1e-9)
    np.testing.assert_allclose(a.heading, -b.heading, atol=1e-9)


def test_sides_are_the_motor_model_of_power(fig18, pioneer):
    """Without electrical effects the drive's current and voltage are the chapter's motor
    model (eqs 27, 35-37) at the simulated torque and speed, as ``power.motor_state``
    computes it independently; ``left``/``right`` give each side in that shape."""
    from skidsteer.model.power import MotorState, motor_state

    v, _ = pioneer
    for side, ms in (("l", fig18.left), ("r", fig18.right)):
        assert isinstance(ms, MotorState)
        assert ms.omega is getattr(fig18, f"omega_{side}") and ms.i is getattr(fig18, f"i_{side}")
        ref = motor_state(getattr(fig18, f"tau_{side}"), getattr(fig18, f"omega_{side}"), v)
        for k in ("i", "U", "E", "P", "P_m", "P_e"):
            np.testing.assert_allclose(getattr(ms, k), getattr(ref, k), rtol=1e-9, atol=1e-9, err_msg=k)
    # the outer (right) drive at its power limit supplies P_max: U i, split as P_m + P_e
    late = _late(fig18)
    np.testing.assert_allclose(fig18.right.P_m[late] + fig18.right.P_e[late], v.P_max, rtol=1e-9)


def test_status_and_the_writer_names(fig18):
    from skidsteer.model import simulate as S
    from skidsteer.model.status import SimStatus

    assert fig18.status is SimStatus.OK and fig18.status == "ok" and fig18.summary()["status"] == "ok"
    # the simulated-log writer has one name (the old ``write_log`` is gone, no shim)
    assert callable(S.write_simulated_log) and not hasattr(S, "write_log")


def test_rest_on_a_gentle_grade_holds_by_static_friction(pioneer):
    """Gravity below the breakaway (rolling) torque: a parked vehicle stays exactly at rest;
    above it, it rolls back until the speed loops catch it."""
    v, t = pioneer
    lib = library()
    hold = Program("park", (Segment(3.0, 0.0, math.inf),))
    slope_ok = 0.5 * t.c_rr  # tan(pitch) well below c_rr
    res = simulate(v, t, hold, effects=[lib["grade"]], values={"grade_k": 1.0}, ground=Ground(ramp_x=slope_ok))
    assert np.all(res.omega_l == 0.0) and np.all(res.omega_r == 0.0)
    assert np.all(res.x == 0.0)
    steep = 2.0 * t.c_rr
    res2 = simulate(v, t, hold, effects=[lib["grade"]], values={"grade_k": 1.0}, ground=Ground(ramp_x=steep))
    assert res2.x.min() < -1e-4  # rolled back downhill (heading 0 faces uphill)
    assert abs(res2.x[-1] - res2.x[-10]) < 1e-3  # and is held by the integral action


def test_written_log_hides_effects(tmp_path, pioneer):
    v, t = pioneer
    lib = library()
    res = simulate(v, t, program("straight"), effects=[lib["viscous"]], values={"visc_c": 0.3}, duration=2.0)
    p = tmp_path / "run.csv"
    write_simulated_log(p, res, Noise.realistic(), seed=1)
    text = p.read_text()
    assert "viscous" not in text and "visc" not in text and "noise" not in text
    header = [ln for ln in text.splitlines() if ln.startswith("#")]
    assert any(ln.startswith("# vehicle: pioneer3at") for ln in header)
    assert any(ln.startswith("# rate_hz: 50") for ln in header)
    from skidsteer.model.measurement.logs import read_log

    log = read_log(p, vehicle=v)
    assert len(log) == res.t.size
    # the noise is what was asked for
    assert np.std(log["i_l"] - res.i_l) == pytest.approx(0.05, rel=0.3)


def test_program_ramps_and_errors(tmp_path):
    p = program("straight")
    v, r = p.commands(np.array([0.0, 0.25, 0.5, 5.0, 10.4, 11.0]))
    np.testing.assert_allclose(v, [0.0, 0.25, 0.5, 0.5, 0.1, 0.0], atol=1e-12)
    assert np.all(np.isinf(r))
    bad = tmp_path / "bad.toml"
    bad.write_text('segments = [{ duration = 1.0, speed = 0.5, radius = 0 }]\n')
    with pytest.raises(InputError, match="point turn"):
        program(bad)
    with pytest.raises(InputError, match="unknown program"):
        program("no-such-program")
    with pytest.raises(InputError, match="whole number"):
        simulate(*_pv(), p, rate_hz=33.0)


def _pv():
    from skidsteer.model import params as P

    return P.vehicle("pioneer3at"), P.terrain("vinyl")


def test_a_pitch_series_drives_gravity_through_the_grade_effect(pioneer):
    # the rollout of a log with an IMU pitch: gravity acts in time, and only with `grade`
    v, t = pioneer
    prog = Program("climb", (Segment(6.0, 0.4, math.inf),), accel=1.0)
    tt = np.array([0.0, 3.0, 6.0])
    series = (tt, np.array([0.0, 0.1, 0.1]))
    grade = [library()["grade"]]
    flat = simulate(v, t, prog)
    no_effect = simulate(v, t, prog, pitch_series=series)
    climb = simulate(v, t, prog, effects=grade, pitch_series=series)
    late = climb.t > 4.5
    assert np.allclose(no_effect.i_l, flat.i_l)  # flat-ground base model: no gravity
    assert np.allclose(climb.pitch[late], 0.1)
    # steady climb: the extra current is r m g sin(pitch)/2 per side over K_T gear eta
    from skidsteer.model.dynamics import gravity_torques
    from skidsteer.model.power import current

    extra = float(current(gravity_torques(v, 0.1)[0], v))
    assert np.mean(climb.i_l[late] - flat.i_l[late]) == pytest.approx(extra, rel=0.02)
