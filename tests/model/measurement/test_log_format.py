"""The log format's columns and the repair record (``model.log_format``): every column has
its SI unit, the required ones are numbers, and a repair's JSON form is plain data that
round-trips through ``json``."""

from __future__ import annotations

import json

from skidsteer.model.measurement.log_format import LABELS, NUMERIC, REQUIRED, UNITS, Repair


def test_every_numeric_column_has_an_si_unit_and_the_required_ones_are_numbers():
    assert set(UNITS) == set(NUMERIC) and set(REQUIRED) <= set(NUMERIC)
    assert REQUIRED[0] == "t" and not set(LABELS) & set(NUMERIC)
    assert {UNITS[c] for c in ("omega_l", "omega_r")} == {"rad/s"} and {UNITS[c] for c in ("heading", "pitch", "roll")} == {"rad"}


def test_a_repair_is_plain_json():
    r = Repair("nan-rows", "i_l", 3, "dropped", "dropped 3 rows", ((0.8, 0.88), (3.0, 3.04)))
    d = json.loads(json.dumps(r.to_dict()))
    assert d == {"rule": "nan-rows", "column": "i_l", "count": 3, "action": "dropped", "detail": "dropped 3 rows",
                 "ranges": [[0.8, 0.88], [3.0, 3.04]]}
    assert Repair("note", None, 0, "noted", "x").to_dict()["ranges"] == []
