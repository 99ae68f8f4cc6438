"""The CSV text of a log (``model.log_csv``): encoding, metadata and header, rows and cells;
each break of the format refused in one line naming the file, the line and the column."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.measurement.log_csv import current_is_magnitude, parse_columns, read_rows, split_header
from skidsteer.model.measurement.logs import read_log

BAD = Path(__file__).resolve().parents[2] / "data" / "badlogs"


def test_header_metadata_and_rows_are_split_at_their_lines():
    text = "# Vehicle: husky-a200\n\n# note without a colon\nt,omega_l,omega_r,i_l,i_r,terrain\n0,1,2,3,4,ice\n\n0.1,1,2,3,4,ice\n"
    meta, header, line, reader = split_header("x.csv", text)
    assert meta == {"vehicle": "husky-a200"} and line == 4  # keys lower-cased; the header's file line
    assert header == ["t", "omega_l", "omega_r", "i_l", "i_r", "terrain"]
    cols, lines = read_rows("x.csv", reader, header, line)
    assert lines.tolist() == [5, 7]  # the blank line 6 is skipped but counted
    data, labels = parse_columns("x.csv", header, cols, lines)
    assert labels == {"terrain": ("ice", "ice")}
    np.testing.assert_array_equal(data["i_r"], [4.0, 4.0])


def test_missing_cells_are_nan_and_an_infinite_required_value_is_refused():
    header = ["t", "omega_l", "omega_r", "i_l", "i_r", "cmd_radius"]
    cols = {"t": ["0", "1"], "omega_l": ["1", " NA "], "omega_r": ["1", "null"], "i_l": ["1", ""], "i_r": ["1", "nan"], "cmd_radius": ["2", ""]}
    data, _ = parse_columns("x.csv", header, cols, np.array([2, 3]))
    assert all(math.isnan(data[c][1]) for c in ("omega_l", "omega_r", "i_l", "i_r"))
    assert data["cmd_radius"].tolist() == [2.0, math.inf]  # empty radius: straight
    cols["i_l"] = ["1", "-inf"]
    with pytest.raises(InputError, match=r"x\.csv: line 3: column 'i_l' is infinite"):
        parse_columns("x.csv", header, cols, np.array([2, 3]))


@pytest.mark.parametrize("word, magnitude", [("signed", False), ("Magnitude (unsigned)", True), ("", False)])
def test_the_current_convention_is_a_word_of_two(word, magnitude):
    assert current_is_magnitude("x.csv", {"current": word} if word else {}) is magnitude


def test_any_other_current_convention_is_refused():
    with pytest.raises(InputError, match="must be 'signed' or 'magnitude'"):
        current_is_magnitude("x.csv", {"current": "absolute"})


def test_a_duplicate_column_and_a_non_utf8_file_are_refused(tmp_path):
    with pytest.raises(InputError, match=r"line 1: column 'i_l' appears twice"):
        split_header("x.csv", "t,omega_l,omega_r,i_l,i_l,i_r\n0,1,1,1,1,1\n")
    p = tmp_path / "latin.csv"
    p.write_bytes("t,omega_l,omega_r,i_l,i_r\n0,1,1,1,1 \xb0\n".encode("latin-1"))
    with pytest.raises(InputError, match="not UTF-8 text"):
        read_log(p)


def test_text_line_is_the_file_line_of_the_bad_cell():
    # the fixture put 'fast' into data row 50 -> file line 4 metadata + 1 header + 50
    lines = (BAD / "text_in_number.csv").read_text().splitlines()
    assert "fast" in lines[55 - 1]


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


def test_bom_header_and_reverse_time_order(tmp_path):
    rows = "".join(f"{0.1 * k},1,1.2,1,1.1\n" for k in range(10))
    p = tmp_path / "bom.csv"
    p.write_bytes("\ufefft,omega_l,omega_r,i_l,i_r\n".encode() + rows.encode())
    assert len(read_log(p)) == 10
    q = tmp_path / "rev.csv"
    q.write_text("t,omega_l,omega_r,i_l,i_r\n" + "".join(reversed(rows.splitlines(True))))
    with pytest.raises(InputError, match="not in time order"):
        read_log(q)
