"""The units a log's columns are told in (``model.log_units``): time stamps in ns, us or ms
(ROS stamps) and epoch times, wheel speeds in rpm, a heading, pitch or roll in degrees;
converted with a repair note or refused in one line, never a crash."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log

BAD = Path(__file__).resolve().parents[2] / "data" / "badlogs"
P3AT = P.vehicle("pioneer3at")

N = 300


def _write(path, t_cells):
    w = np.sin(np.arange(N) / 30.0).tolist()
    lines = ["t,omega_l,omega_r,i_l,i_r"] + [f"{c},{w[k]!r},{w[k]!r},{w[k]!r},{w[k]!r}" for k, c in enumerate(t_cells)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("unit,div", [("ns", 10**9), ("us", 10**6), ("ms", 10**3)])
def test_epoch_stamps_in_units(tmp_path, unit, div):
    start_ns = 1_700_000_000_020_000_000
    cells = [str((start_ns + k * 10_000_000) // (10**9 // div)) for k in range(N)]
    log = read_log(_write(tmp_path / f"{unit}.csv", cells))
    # exact: 10 ms steps from 0, not the float64 rounding of a 1.7e18 stamp (256 ns)
    np.testing.assert_allclose(log.t, np.arange(N) * 0.01, rtol=0, atol=1e-12)
    assert log.meta["time_offset_s"] == "1700000000.020000000"
    rep = [r for r in log.repairs if r.rule == "time-unit"][0]
    assert f"in {unit}" in rep.detail and "time_offset_s" in rep.detail and rep.action == "converted"


def test_epoch_seconds_shifted_relative_ms_converted(tmp_path):
    log = read_log(_write(tmp_path / "s.csv", [f"{1700000000.02 + k * 0.01:.3f}" for k in range(N)]))
    np.testing.assert_allclose(log.t, np.arange(N) * 0.01, atol=1e-9)
    assert log.meta["time_offset_s"].startswith("1700000000.02")
    log = read_log(_write(tmp_path / "ms.csv", [str(10 * k) for k in range(N)]))  # 10 ms steps from 0
    np.testing.assert_allclose(log.t, np.arange(N) * 0.01, atol=1e-12)
    assert "time_offset_s" not in log.meta


def test_seconds_untouched(tmp_path):
    log = read_log(_write(tmp_path / "ok.csv", [repr(k * 0.01) for k in range(N)]))
    assert not any(r.rule == "time-unit" for r in log.repairs)


def test_implausible_time_is_one_line(tmp_path):
    with pytest.raises(InputError, match=r"column 't' .* not a time in s, ms, us or ns") as e:
        read_log(_write(tmp_path / "bad.csv", [repr(k * 1e12) for k in range(N)]))
    assert "\n" not in str(e.value)


def test_compare_on_ros_stamps_exits_2_or_runs(tmp_path, capsys):
    from skidsteer.cli import main

    start_ns = 1_700_000_000_020_000_000
    p = _write(tmp_path / "ros.csv", [str(start_ns + k * 10_000_000) for k in range(N)])
    assert main(["compare", str(p), "--no-rollout"]) == 0
    assert "time-unit" in capsys.readouterr().out


def _clean():
    return read_log(BAD / "clean.csv", vehicle=P3AT)


def test_heading_in_degrees_converted():
    log = read_log(BAD / "heading_degrees.csv", vehicle=P3AT)
    (deg,) = [r for r in log.repairs if r.rule == "degrees"]
    assert deg.column == "heading" and deg.action == "converted" and deg.count == 200
    clean = _clean()
    np.testing.assert_allclose(log["heading"], clean["heading"] + math.pi / 2, atol=1e-4)


def test_rpm_wheel_speeds_converted():
    log = read_log(BAD / "rpm_wheels.csv", vehicle=P3AT)
    (rpm,) = [r for r in log.repairs if r.rule == "rpm"]
    assert rpm.action == "converted" and rpm.count == 200
    clean = _clean()
    np.testing.assert_allclose(log["omega_l"], clean["omega_l"], rtol=1e-4, atol=1e-6)


def test_rpm_detected_without_pose_from_the_top_speed(tmp_path):
    # drop x, y: the unit is then judged from the vehicle's top wheel speed
    src = (BAD / "rpm_wheels.csv").read_text().splitlines()
    head = src[4].split(",")
    keep = [j for j, h in enumerate(head) if h not in ("x", "y")]
    out = src[:4] + [",".join(line.split(",")[j] for j in keep) for line in src[4:]]
    p = tmp_path / "rpm_nopose.csv"
    p.write_text("\n".join(out) + "\n")
    log = read_log(p, vehicle=P3AT)
    assert [r.rule for r in log.repairs] == ["rpm"]


def test_pitch_in_degrees_converted_when_the_heading_is_unwrapped_radians(tmp_path):
    # a heading beyond 2 pi whose rate matches the wheels' yaw rate is radians over several
    # turns, kept as it is; the pitch column is judged all the same (it used to be skipped)
    from skidsteer.model.measurement.logs import write_log
    from skidsteer.model.programs import Program, Segment
    from skidsteer.model.simulate import log_columns, simulate

    res = simulate(P3AT, P.terrain("vinyl"), Program("turns", (Segment(40.0, 0.5, 1.5),)))
    cols = log_columns(res)
    assert cols["heading"].max() > 2 * math.pi + 0.05
    pitch_deg = 4.0 + 2.0 * np.sin(cols["t"])  # a 2-6 degree slope, logged in degrees
    cols["pitch"] = pitch_deg
    log = read_log(write_log(tmp_path / "turns.csv", cols, {"vehicle": "pioneer3at"}), vehicle=P3AT)
    assert [(r.rule, r.column) for r in log.repairs] == [("degrees", "pitch")]
    np.testing.assert_array_equal(log["heading"], cols["heading"])
    np.testing.assert_allclose(log["pitch"], np.radians(pitch_deg), rtol=1e-12)
