"""``json_text`` writes what ``json.dumps(x, indent=2, allow_nan=False)`` writes, character for
character (the reports' text must not move), and refuses what it refuses."""

from __future__ import annotations

import enum
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skidsteer.model.reporting import json_text, jsonable


class _Kind(enum.IntEnum):
    A = 3


class _Name(str, enum.Enum):
    OK = "ok"


def _ref(x, indent=2):
    return json.dumps(x, indent=indent, allow_nan=False)


_scalars = st.one_of(st.none(), st.booleans(), st.integers(min_value=-(10 ** 30), max_value=10 ** 30),
                     st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=8))
_values = st.recursive(_scalars, lambda inner: st.one_of(st.lists(inner, max_size=6), st.tuples(inner, inner),
                                                          st.dictionaries(st.text(max_size=6), inner, max_size=5)), max_leaves=20)


@settings(max_examples=60, deadline=None)
@given(_values)
def test_any_plain_value_is_written_as_json_writes_it(x):
    assert json_text(x) == _ref(x)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=50), st.lists(st.integers(), max_size=20),
       st.lists(st.text(max_size=5), max_size=20))
def test_arrays_written_in_one_join_match(fl, ints, texts):
    doc = {"f": fl, "i": ints, "s": texts, "nested": [fl, ints, texts]}
    assert json_text(doc) == _ref(doc)
    assert json_text(doc, indent=4) == _ref(doc, indent=4)


@pytest.mark.parametrize("x", [
    {}, [], {"a": []}, {"a": {}}, [[]], -0.0, 1e-300, 1e16, 123456789.123456789, 2 ** 70, "é\n\"\\\u2028", True, [True, False, None],
    [1, 2.0], [0.5, None], {1: "int key", 2.5: "float key", True: "bool key", None: "null key"}, (1, (2, 3)),
    [_Kind.A, _Kind.A], {"status": _Name.OK}, [_Name.OK], [1.0, float("1e-7")],
])
def test_edge_cases_match(x):
    assert json_text(x) == _ref(x)


def test_a_report_with_numpy_values_matches_after_jsonable():
    doc = jsonable({"v": np.linspace(0, 1, 7), "n": np.arange(4), "nan": np.nan, "inf": -np.inf, "ok": np.bool_(True)})
    assert json_text(doc) == _ref(doc)


@pytest.mark.parametrize("x", [math.nan, [1.0, math.inf], {"a": [0.0, -math.inf]}])
def test_nan_and_infinities_are_refused_as_json_refuses_them(x):
    with pytest.raises(ValueError, match="Out of range float values are not JSON compliant"):
        _ref(x)
    with pytest.raises(ValueError, match="Out of range float values are not JSON compliant"):
        json_text(x)


@pytest.mark.parametrize("x", [object(), [1, object()], {"a": {1, 2}}, {(1, 2): "tuple key"}])
def test_other_types_are_refused(x):
    with pytest.raises(TypeError):
        _ref(x)
    with pytest.raises(TypeError):
        json_text(x)
