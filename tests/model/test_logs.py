"""The log reader's bad-data rules: every broken fixture gives its documented refusal or
repair, and nothing is dropped without being counted."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.logs import read_log

BAD = Path(__file__).resolve().parents[1] / "data" / "badlogs"
P3AT = P.vehicle("pioneer3at")


def _clean():
    return read_log(BAD / "clean.csv", vehicle=P3AT)


def _accounted(log):
    """Rows in the file = rows kept + rows every 'dropped' repair counted."""
    dropped = sum(r.count for r in log.repairs if r.action == "dropped")
    return len(log) + dropped == log.n_rows_file


def test_clean_fixture_needs_no_repair():
    log = _clean()
    assert log.repairs == ()
    assert len(log) == log.n_rows_file == 200
    assert log.segments == ((0, 200),)
    assert abs(log.rate_hz - 50.0) < 1e-6
    assert not log.current_magnitude


@pytest.mark.parametrize(
    "name, words",
    [
        ("empty.csv", ["empty.csv", "empty file"]),
        ("header_only.csv", ["header_only.csv", "no data rows", "line 5"]),
        ("missing_column.csv", ["missing_column.csv", "missing required column", "i_r"]),
        ("text_in_number.csv", ["text_in_number.csv", "line 55", "'omega_l'", "'fast'"]),
        ("unsorted_time.csv", ["unsorted_time.csv", "line 87", "'t' decreases", "sort"]),
        ("magnitude_negative.csv", ["magnitude_negative.csv", "line 77", "'i_r'", "magnitude"]),
    ],
)
def test_refusals_name_file_column_and_line(name, words):
    with pytest.raises(InputError) as ei:
        read_log(BAD / name, vehicle=P3AT)
    msg = str(ei.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_text_line_is_the_file_line_of_the_bad_cell():
    # the fixture put 'fast' into data row 50 -> file line 4 metadata + 1 header + 50
    lines = (BAD / "text_in_number.csv").read_text().splitlines()
    assert "fast" in lines[55 - 1]


def test_repeated_time_rows_dropped_and_counted():
    log = read_log(BAD / "repeated_time.csv", vehicle=P3AT)
    (rep,) = [r for r in log.repairs if r.rule == "repeated-time"]
    assert rep.count == 3 and rep.action == "dropped"
    assert "2 identical" in rep.detail and "1 with different values" in rep.detail
    assert np.all(np.diff(log.t) > 0)
    assert _accounted(log)
    # the first row of each repeated time is the one kept: equal to the clean log
    clean = _clean()
    np.testing.assert_array_equal(log["i_l"], clean["i_l"])


def test_nan_runs_dropped_with_time_ranges_and_segments():
    log = read_log(BAD / "nan_runs.csv", vehicle=P3AT)
    (nan,) = [r for r in log.repairs if r.rule == "nan-rows"]
    assert nan.count == 8 and nan.action == "dropped"
    assert nan.ranges == ((0.8, 0.88), (3.0, 3.04))
    assert _accounted(log)
    # the holes split the log: the derivative filter must not bridge them
    assert len(log.segments) == 3
    # an empty optional cell keeps the row but is counted
    (cells,) = [r for r in log.repairs if r.rule == "nan-cells"]
    assert cells.column == "u_l" and cells.count == 1 and cells.action == "excluded"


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


def test_metadata_magnitude_key_and_unknown_keys(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("# current: magnitude (unsigned drive)\n# weather: snow\nt,omega_l,omega_r,i_l,i_r,extra\n"
                 + "".join(f"{0.1 * k},{1.0},{1.0},{2.0},{2.0},abc\n" for k in range(10)))
    log = read_log(p)
    assert log.current_magnitude
    assert log.meta["weather"] == "snow"
    assert log.text["extra"][0] == "abc"  # an unknown text column is kept, ignored


def test_empty_cmd_radius_means_straight(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("t,omega_l,omega_r,i_l,i_r,cmd_v,cmd_radius\n" + "".join(f"{0.1 * k},1,1,1,1,0.2,\n" for k in range(10)))
    log = read_log(p)
    assert np.all(np.isinf(log["cmd_radius"]))
    assert log.repairs == ()


def test_wrong_field_count_refused(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text("t,omega_l,omega_r,i_l,i_r\n0,1,1,1,1\n0.1,1,1,1\n")
    with pytest.raises(InputError, match=r"line 3: 4 fields, the header has 5"):
        read_log(p)


def test_real_and_practice_logs_read_without_false_repairs(shared_data):
    files = sorted(shared_data.glob("*/*.csv")) + sorted(shared_data.glob("*/*/*.csv"))
    assert files, f"no logs under {shared_data}"
    for f in files[:6] + files[-3:]:
        log = read_log(f)
        assert [r for r in log.repairs if r.action != "noted"] == [], f


def test_pitch_in_degrees_converted_when_the_heading_is_unwrapped_radians(tmp_path):
    # a heading beyond 2 pi whose rate matches the wheels' yaw rate is radians over several
    # turns, kept as it is; the pitch column is judged all the same (it used to be skipped)
    from skidsteer.model.logs import write_log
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


@pytest.mark.parametrize("dead, words", [
    ("i_l", r"i_l are 0 in every row \(current\)"),
    ("omega_r", r"omega_r are 0 in every row \(wheel speed\)"),
])
def test_an_all_zero_required_channel_is_refused(tmp_path, dead, words):
    """Silence is not a measurement: a fit or diagnosis would explain it with an effect."""
    cols = {"omega_l": 2.0, "omega_r": 2.5, "i_l": 1.5, "i_r": 1.7, dead: 0.0}
    p = tmp_path / "z.csv"
    p.write_text("t,omega_l,omega_r,i_l,i_r\n" + "".join(
        f"{0.1 * k},{cols['omega_l']},{cols['omega_r']},{cols['i_l']},{cols['i_r']}\n" for k in range(30)))
    with pytest.raises(InputError, match=r"z\.csv: column\(s\) " + words):
        read_log(p)


def test_an_all_nan_required_column_is_named(tmp_path):
    p = tmp_path / "n.csv"
    p.write_text("t,omega_l,omega_r,i_l,i_r\n" + "".join(f"{0.1 * k},1,1,nan,1\n" for k in range(10)))
    with pytest.raises(InputError, match=r"n\.csv: column\(s\) i_l empty or NaN in every row"):
        read_log(p)


def test_bom_header_and_reverse_time_order(tmp_path):
    rows = "".join(f"{0.1 * k},1,1.2,1,1.1\n" for k in range(10))
    p = tmp_path / "bom.csv"
    p.write_bytes("\ufefft,omega_l,omega_r,i_l,i_r\n".encode() + rows.encode())
    assert len(read_log(p)) == 10
    q = tmp_path / "rev.csv"
    q.write_text("t,omega_l,omega_r,i_l,i_r\n" + "".join(reversed(rows.splitlines(True))))
    with pytest.raises(InputError, match="not in time order"):
        read_log(q)
