"""The row rules of the log reader (``model.log_rows``): rows with an empty required cell
dropped with their time ranges, repeated stamps dropped, gaps splitting the log, a required
channel that logged nothing refused; nothing dropped without being counted."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.log_format import GAP_FACTOR
from skidsteer.model.measurement.logs import read_log

BAD = Path(__file__).resolve().parents[2] / "data" / "badlogs"
P3AT = P.vehicle("pioneer3at")


def _clean():
    return read_log(BAD / "clean.csv", vehicle=P3AT)


def _accounted(log):
    """Rows in the file = rows kept + rows every 'dropped' repair counted."""
    dropped = sum(r.count for r in log.repairs if r.action == "dropped")
    return len(log) + dropped == log.n_rows_file


def test_a_long_step_splits_the_log_and_a_short_one_does_not(tmp_path):
    """A step longer than GAP_FACTOR median steps is a gap (two segments, reported); one
    just under it is not."""
    t = np.r_[np.arange(20) * 0.02, 0.38 + 0.02 * (GAP_FACTOR + 0.1) + np.arange(20) * 0.02]
    short = np.r_[np.arange(20) * 0.02, 0.38 + 0.02 * (GAP_FACTOR - 0.1) + np.arange(20) * 0.02]
    for name, tt, n_seg in (("gap.csv", t, 2), ("nogap.csv", short, 1)):
        p = tmp_path / name
        p.write_text("t,omega_l,omega_r,i_l,i_r\n" + "".join(f"{float(x)!r},1,1.1,1,1.2\n" for x in tt))
        log = read_log(p)
        assert len(log.segments) == n_seg, name
        assert [r.rule for r in log.repairs] == (["gap"] if n_seg == 2 else [])
    assert log.segments == ((0, 40),)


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
