"""input_files: the generic trajectory table reader (not the log format), table headers and JSON files."""

import numpy as np
import pytest
from skidsteer.model.errors import InputError
from skidsteer.planner.routes.input_files import read_columns


def test_comma_and_blank_separated_tables_read_alike(tmp_path):
    csv_f = tmp_path / "a.csv"
    csv_f.write_text("# vehicle: pioneer3at\n# a comment\nT,V,radius,cmd\n0,0.5,inf,\"straight, fast\"\n\n1.5,0.25,-2,arc\n")
    ws_f = tmp_path / "a.txt"
    ws_f.write_text("# vehicle: pioneer3at\nt v radius cmd\n0   0.5\tinf straight\n1.5 0.25 -2 arc\n")
    a = read_columns(csv_f, ["t", "v"], ["radius", "pitch"], text_columns=["cmd"])
    b = read_columns(ws_f, ["t", "v"], ["radius", "pitch"], text_columns=["cmd"])
    for d in (a, b):
        assert d["_meta"] == {"vehicle": "pioneer3at"}
        assert np.array_equal(d["t"], [0.0, 1.5]) and np.array_equal(d["v"], [0.5, 0.25])
        assert np.array_equal(d["radius"], [np.inf, -2.0])
        assert "pitch" not in d
    assert a["cmd"] == ["straight, fast", "arc"] and a["_rows"] == [4, 6]
    assert b["cmd"] == ["straight", "arc"] and b["_rows"] == [3, 4]


@pytest.mark.parametrize(
    "content,match",
    [
        ("# only: meta\n", "empty file"),
        ("1,2\n3,4\n", "line 1: the first line must be a header"),
        ("t,v\n0,1\n1,2,3\n", "line 3: 3 cells but the header has 2 columns"),
        ("t,v\n0,1\n1,\n", "line 3: column 'v' is empty"),
        ("t v\n0 1\n\n1 fast\n", "line 4: column 'v': 'fast' is not a number"),
        ("t,v\n0,nan\n", "line 2: column 'v' is NaN"),
        ("t,x\n0,1\n", "missing column(s) v (header has t, x)"),
    ],
)
def test_bad_tables_name_the_line_and_column(tmp_path, content, match):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    with pytest.raises(InputError) as e:
        read_columns(f, ["t", "v"])
    assert match in str(e.value) and str(f) in str(e.value)


def test_a_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_columns(tmp_path / "nope.csv", ["t"])


def test_a_tables_header_is_its_first_line_that_is_not_a_comment(tmp_path):
    from skidsteer.planner.routes.input_files import table_columns

    f = tmp_path / "t.csv"
    f.write_text("# vehicle: x\n\n T , X\ty \n1,2,3\n")
    assert table_columns(f) == ["t", "x", "y"]
    (tmp_path / "e.csv").write_text("# only comments\n")
    assert table_columns(tmp_path / "e.csv") == []


def test_a_json_file_is_read_or_its_problem_named(tmp_path):
    from skidsteer.planner.routes.input_files import load_json

    f = tmp_path / "p.json"
    f.write_text('{"segments": [1, 2]}')
    assert load_json(f) == {"segments": [1, 2]}
    f.write_text("{nope")
    with pytest.raises(InputError, match="p.json: not valid JSON"):
        load_json(f)
    with pytest.raises(InputError, match="no such file"):
        load_json(tmp_path / "missing.json")
