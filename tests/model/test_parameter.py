"""A first-class parameter: where it is at a bound, and its JSON form (finite bounds and
stderr only)."""

from __future__ import annotations

import math

import pytest

from skidsteer.model.parameter import Parameter


def test_at_bound_is_relative_to_the_value_and_absolute_near_zero():
    assert Parameter("mu", 0.8, "1", 0.0, 0.8).at_bound()
    assert Parameter("mu", 0.8 * (1 - 1e-7), "1", 0.0, 0.8).at_bound()  # within 1e-6 of the upper bound
    assert not Parameter("mu", 0.79, "1", 0.0, 0.8).at_bound()
    assert Parameter("c", 1e-7, "1", 0.0, 1.0).at_bound()  # near zero the tolerance is absolute
    assert not Parameter("K", 0.01, "m").at_bound()  # open bounds: never at one
    assert Parameter("K", 1000.0, "m", 999.5, 2000.0).at_bound(rtol=1e-3)  # 0.5 <= 1000 * 1e-3


def test_to_dict_holds_the_finite_bounds_and_the_stderr_only():
    p = Parameter("mu", 0.6, "1", 0.0, math.inf, True, "fit", 0.01, "friction")
    assert p.to_dict() == {"value": 0.6, "unit": "1", "source": "fit", "min": 0.0, "stderr": 0.01}
    assert Parameter("m", 12.0, "kg").to_dict() == {"value": 12.0, "unit": "kg", "source": ""}


def test_a_parameter_is_frozen():
    p = Parameter("m", 12.0, "kg")
    with pytest.raises(AttributeError):
        p.value = 13.0  # type: ignore[misc]
