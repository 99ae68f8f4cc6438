"""The log reader (``model.logs``): every broken fixture gives its documented refusal or
repair, nothing is dropped without being counted, and a ``terrain`` column that contradicts
the model is refused. The rules' details are tested beside their modules (test_log_csv,
test_log_rows, test_log_units, test_log_currents)."""

from __future__ import annotations

from pathlib import Path

import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log, require_terrain_column

BAD = Path(__file__).resolve().parents[2] / "data" / "badlogs"
P3AT = P.vehicle("pioneer3at")


def _clean():
    return read_log(BAD / "clean.csv", vehicle=P3AT)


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


def test_real_and_practice_logs_read_without_false_repairs(shared_data):
    files = sorted(shared_data.glob("*/*.csv")) + sorted(shared_data.glob("*/*/*.csv"))
    assert files, f"no logs under {shared_data}"
    for f in files[:6] + files[-3:]:
        log = read_log(f)
        assert [r for r in log.repairs if r.action != "noted"] == [], f


def _with_terrain(src: Path, dst: Path, labels) -> Path:
    text = src.read_text().splitlines()
    k = next(i for i, s in enumerate(text) if not s.startswith("#"))
    rows = text[k + 1:]
    labs = labels(len(rows))
    out = text[:k] + [text[k] + ",terrain"] + [r + "," + lab for r, lab in zip(rows, labs)]
    dst.write_text("\n".join(out) + "\n")
    return dst


@pytest.mark.parametrize(
    "labels,match",
    [
        (lambda n: ["ice"] * n, "says 'ice'"),
        (lambda n: ["lava"] * n, "says 'lava'"),
        (lambda n: ["vinyl"] * (n // 2) + ["asphalt"] * (n - n // 2), "changes along the log"),
        (lambda n: ["vinyl"] * (n - 1) + [""], "empty"),
    ],
)
def test_terrain_column_contradicting_the_model_is_refused(turns_log, tmp_path, labels, match):
    log = read_log(_with_terrain(turns_log, tmp_path / "t.csv", labels))
    with pytest.raises(InputError, match=match):
        require_terrain_column(log, "vinyl")


def test_terrain_column_agreeing_with_the_model_is_accepted(turns_log, tmp_path):
    log = read_log(_with_terrain(turns_log, tmp_path / "t.csv", lambda n: ["vinyl"] * n))
    require_terrain_column(log, "vinyl")
