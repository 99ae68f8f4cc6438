"""What the fit says about itself, on problems whose answer is known in closed form: a
parameter the data push beyond its bound, a combination the data cannot separate
(a + b only), a parameter whose standard error exceeds half its value, a residual function
that raises. Added after the mutation run (docs/testing.md) showed these warnings could be
silenced without a test noticing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.measurement.fitting import fit
from skidsteer.model.parameter import Parameter

X = np.linspace(0.0, 1.0, 30)


def test_a_parameter_pushed_beyond_its_bound_is_reported():
    y = 2.0 * X  # the slope is 2, the bound 1.5
    res = fit(lambda p: p["k"] * X - y, {"k": Parameter("k", 1.0, min=0.0, max=1.5, vary=True)})
    assert res.params["k"].value == pytest.approx(1.5, abs=1e-6)
    assert any("k = 1.5 is at its bound [0, 1.5]" in w for w in res.warnings), res.warnings
    # and a slope well inside its bounds is not flagged
    ok = fit(lambda p: p["k"] * X - 1.2 * X, {"k": Parameter("k", 1.0, min=0.0, max=1.5, vary=True)})
    assert ok.params["k"].value == pytest.approx(1.2, rel=1e-6) and not any("bound" in w for w in ok.warnings)


def test_a_parameter_the_data_do_not_depend_on_is_named_and_has_infinite_stderr():
    """A free parameter with no effect on the residuals (a zero Jacobian column): not
    identified, infinite stderr, named; the others unaffected; and the sum a + b of two
    parameters that enter only together comes out right with a correlation of -1."""
    rng = np.random.default_rng(1)
    y = 3.0 * X + 0.5 + 0.01 * rng.normal(size=X.size)
    pars = {"a": Parameter("a", 1.0, vary=True), "b": Parameter("b", 1.0, vary=True), "c": Parameter("c", 0.0, vary=True)}
    res = fit(lambda p: p["a"] * X + p["c"] - y, pars)
    assert math.isinf(res.params["b"].stderr)
    assert math.isfinite(res.params["a"].stderr) and math.isfinite(res.params["c"].stderr)
    assert res.params["a"].value == pytest.approx(3.0, abs=0.03)
    assert "not identified by these data: b" in res.warnings, res.warnings
    both = fit(lambda p: (p["a"] + p["b"]) * X + p["c"] - y, pars)
    assert both.params["a"].value + both.params["b"].value == pytest.approx(3.0, abs=0.03)
    assert both.correlations[("a", "b")] == pytest.approx(-1.0, abs=1e-6)


def test_a_poorly_identified_parameter_says_by_how_much():
    rng = np.random.default_rng(5)
    y = 0.01 + rng.normal(0.0, 1.0, X.size)  # a tiny mean under unit noise
    res = fit(lambda p: p["m"] - y, {"m": Parameter("m", 0.5, vary=True)})
    m, se = res.params["m"].value, res.params["m"].stderr
    assert se > 0.5 * abs(m)
    pct = 100 * se / abs(m)
    assert any(f"m is poorly identified: stderr {se:.3g} is {pct:.0f} % of its value" == w for w in res.warnings), res.warnings


def test_a_residual_that_raises_is_a_failed_fit_not_a_crash():
    calls = {"n": 0}

    def residual(p):
        calls["n"] += 1
        if calls["n"] > 1:
            raise ValueError("model blew up")
        return np.array([3.0, 4.0])

    res = fit(residual, {"m": Parameter("m", 0.5, vary=True)})
    assert res.status == "failed" and "model blew up" in res.warnings[0]
    assert res.cost == pytest.approx(0.5 * 25.0)  # 0.5 * |r0|^2 of the initial residuals


def test_an_evaluation_budget_that_runs_out_says_so():
    y = np.exp(-3.0 * X)
    res = fit(lambda p: np.exp(-p["k"] * X) - y, {"k": Parameter("k", 0.1, vary=True)}, max_nfev=2)
    assert res.status == "max-evaluations"
    assert fit(lambda p: np.exp(-p["k"] * X) - y, {"k": Parameter("k", 0.1, vary=True)}).status == "converged"


def test_the_fit_starts_where_it_is_told_and_inside_its_bounds():
    """The first point the solver evaluates is the given start (inside the bounds), or the
    nearest point strictly inside them; a very narrow bound interval is honoured too."""
    y = 1.2 * X
    for start, lo, hi, want in ((0.3, 0.0, 1.5, 0.3), (1.5, 0.0, 1.5, 1.5), (2.0, 1.0, 1.0 + 1e-6, 1.0 + 1e-6), (0.5, 1.0, 1.0 + 1e-6, 1.0)):
        seen: list[float] = []

        def residual(p):
            seen.append(p["k"])
            return p["k"] * X - y

        res = fit(residual, {"k": Parameter("k", start, min=lo, max=hi, vary=True)})
        assert res.status == "converged", (start, res.warnings)
        first = seen[1]  # seen[0] is the residual at the unclipped start values
        assert lo <= first <= hi
        assert first == pytest.approx(want, rel=1e-8, abs=1e-8 * (hi - lo)), (start, first)


def test_a_well_identified_parameter_gets_no_warning_and_value_one_is_not_special():
    """Warnings are for parameters whose stderr exceeds half their value: none for a slope of
    1 known to 1e-3, one for a parameter of value 1 known only to +-3 (1 is no special value)."""
    good = fit(lambda p: p["k"] * X - (X + 1e-3 * np.sin(40 * X)), {"k": Parameter("k", 0.5, vary=True)})
    assert good.params["k"].value == pytest.approx(1.0, abs=1e-2)
    assert not good.warnings, good.warnings
    y = 1.0 + 15.0 * np.where(np.arange(X.size) % 2, 1.0, -1.0)  # mean exactly 1, stderr 15/sqrt(29) ~ 2.8
    # started at the optimum the solver stops there: the value is exactly 1.0
    one = fit(lambda p: p["m"] - y, {"m": Parameter("m", 1.0, vary=True)})
    assert one.params["m"].value == 1.0
    assert any(w.startswith("m is poorly identified") for w in one.warnings), one.warnings


def _underdetermined():
    return fit(lambda p: np.array([p["a"] + p["b"] - 3.0]), {"a": Parameter("a", 1.0, vary=True), "b": Parameter("b", 1.0, vary=True)})


def test_fewer_residuals_than_parameters_is_a_result_not_a_crash():
    """One residual, two parameters (a + b = 3 only): the fit returns a result with a 2 x 2
    covariance whatever the SVD's shapes (U, S, Vt of a 1 x 2 Jacobian), the pseudo-inverse one."""
    res = _underdetermined()
    assert res.status in ("converged", "max-evaluations", "failed")
    # the covariance is s^2 (J^T J)^+ with the analytic Jacobian [1, 1] of a + b - 3 and
    # s^2 = |r|^2 / max(n - k, 1): no variance along the unidentified a - b
    J = np.array([[1.0, 1.0]])
    s2 = 2.0 * res.cost / 1
    assert res.covariance == pytest.approx(s2 * np.linalg.pinv(J.T @ J), rel=1e-6, abs=1e-12)


@pytest.mark.xfail(strict=True, reason="measured: a + b = 2.5 (a = b = 1.25, residual 0.5 left) reported 'converged' by scipy's ftol test; the exact answer is a + b = 3")
def test_fewer_residuals_than_parameters_solves_the_sum():
    res = _underdetermined()
    assert res.params["a"].value + res.params["b"].value == pytest.approx(3.0, abs=1e-6)


def test_status_is_a_fit_status_and_serialises_to_the_old_strings():
    import json

    from skidsteer.model.status import FitStatus

    ok = fit(lambda p: p["k"] * X - 1.2 * X, {"k": Parameter("k", 1.0, min=0.0, max=1.5, vary=True)})
    assert ok.status is FitStatus.CONVERGED
    assert json.loads(json.dumps(ok.to_dict()))["status"] == "converged"
    short = fit(lambda p: np.exp(p["k"] * X) - np.exp(1.2 * X), {"k": Parameter("k", 0.0, min=-5.0, max=5.0, vary=True)}, max_nfev=1)
    assert short.status is FitStatus.MAX_EVALUATIONS and short.to_dict()["status"] == "max-evaluations"
    nothing = fit(lambda p: X, {"k": Parameter("k", 1.0)})
    assert nothing.status is FitStatus.CONVERGED
