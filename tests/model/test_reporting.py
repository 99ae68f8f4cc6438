"""reporting: results become plain JSON values (NaN as null, infinities as strings, numpy
scalars as Python numbers) and numbers in text read "-" where there is none."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from skidsteer.model.reporting import fmt, jsonable


@dataclass
class _Result:
    x: float

    def to_dict(self):
        return {"x": self.x, "arr": np.array([1.0, np.nan])}


def test_results_become_plain_json():
    got = jsonable({"a": np.float64(1.5), 2: (np.int64(3), np.bool_(True)), "r": _Result(math.inf), "m": -math.inf, "n": math.nan})
    assert got == {"a": 1.5, "2": [3, True], "r": {"x": "inf", "arr": [1.0, None]}, "m": "-inf", "n": None}
    assert type(got["a"]) is float and type(got["2"][0]) is int and type(got["2"][1]) is bool
    assert json.loads(json.dumps(got, allow_nan=False)) == got


def test_numbers_in_text():
    assert fmt(1.25) == "1.2" and fmt(1.25, ".3f") == "1.250" and fmt(3, "d") == "3"
    assert fmt(None) == fmt(math.nan) == fmt(math.inf) == "-"
