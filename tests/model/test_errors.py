"""The library's errors (``model.errors``): a user's mistake is one line naming what is wrong."""

import math

import pytest

from skidsteer.model.errors import InputError, SkidsteerError, SolverError, require_finite


def test_input_error_is_a_value_error_carrying_the_parameter():
    e = InputError("maps/x.toml: field 'resolution' must be positive, got -1", param="resolution")
    assert isinstance(e, ValueError) and isinstance(e, SkidsteerError)
    assert e.param == "resolution" and "resolution" in str(e)
    assert InputError("no param").param is None
    assert isinstance(SolverError("ipopt"), RuntimeError) and not isinstance(SolverError("x"), ValueError)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "fast", None, [1.0]])
def test_require_finite_refuses_what_is_not_a_finite_number(bad):
    with pytest.raises(InputError) as err:
        require_finite("--speed", bad)
    assert err.value.param == "--speed"
    assert str(err.value).startswith("--speed must be") and repr(bad) in str(err.value)


@pytest.mark.parametrize("good, value", [("0.5", 0.5), (2, 2.0), (-1e-300, -1e-300)])
def test_require_finite_returns_the_float(good, value):
    assert require_finite("x", good) == value
