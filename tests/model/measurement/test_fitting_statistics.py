"""The fit's standard errors and correlations against the analytic linear least-squares
answer, and their meaning checked by Monte-Carlo coverage.

For a model linear in its parameters, y = X beta + noise, least squares gives
beta_hat = (X'X)^-1 X'y, s^2 = RSS/(n - k) and Cov(beta_hat) = s^2 (X'X)^-1: the standard
errors are the square roots of its diagonal and the correlations Cov_ab / (se_a se_b).
``fitting.fit`` uses a finite-difference Jacobian and an SVD; on a linear model it must give
the same numbers. And if the errors mean what they say, the 95 % interval
beta_hat +- t_{0.975, n-k} se covers the true value in 95 % of repeated experiments.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from skidsteer.model.measurement.fitting import fit
from skidsteer.model.parameter import Parameter

TRUE = {"a": 1.5, "b": -0.8, "c": 0.3}


def _design(n: int = 40) -> np.ndarray:
    x = np.linspace(0.0, 2.0, n)
    # correlated columns on purpose (x and x^2 on [0, 2]): the correlations are not ~0
    return np.column_stack([np.ones(n), x, x * x])


def _params(start: float = 0.0) -> dict[str, Parameter]:
    return {k: Parameter(k, start, vary=True) for k in TRUE}


def _fit(X: np.ndarray, y: np.ndarray):
    def residual(p):
        return X @ np.array([p["a"], p["b"], p["c"]]) - y

    return fit(residual, _params())


def test_stderr_and_correlations_equal_the_analytic_answer():
    rng = np.random.default_rng(7)
    X = _design()
    beta = np.array(list(TRUE.values()))
    y = X @ beta + rng.normal(0.0, 0.05, X.shape[0])
    res = _fit(X, y)
    assert res.status == "converged"
    XtX_inv = np.linalg.inv(X.T @ X)
    bhat = XtX_inv @ X.T @ y
    rss = float(np.sum((y - X @ bhat) ** 2))
    s2 = rss / (X.shape[0] - X.shape[1])
    cov = s2 * XtX_inv
    se = np.sqrt(np.diag(cov))
    for j, k in enumerate(TRUE):
        assert res.params[k].value == pytest.approx(bhat[j], rel=1e-6, abs=1e-9)
        assert res.params[k].stderr == pytest.approx(se[j], rel=1e-4)
    assert res.rss == pytest.approx(rss, rel=1e-8)
    names = list(TRUE)
    for a in range(3):
        for b in range(a + 1, 3):
            rho = cov[a, b] / (se[a] * se[b])
            assert res.correlations[(names[a], names[b])] == pytest.approx(rho, abs=1e-4)
    # the case is not degenerate: strong correlations to get right
    assert min(abs(r) for r in res.correlations.values()) > 0.5


def test_one_parameter_stderr_is_sigma_over_root_n():
    """The simplest closed form: fitting a constant, se = s / sqrt(n)."""
    rng = np.random.default_rng(3)
    y = 2.0 + rng.normal(0.0, 0.1, 50)
    res = fit(lambda p: p["m"] - y, {"m": Parameter("m", 0.0, vary=True)})
    s = float(np.std(y, ddof=1))
    assert res.params["m"].value == pytest.approx(float(np.mean(y)), rel=1e-9)
    assert res.params["m"].stderr == pytest.approx(s / math.sqrt(50), rel=1e-4)


def test_confidence_intervals_cover_the_true_values_at_their_nominal_rate():
    """300 repeated experiments: the 95 % t-interval covers each true value in 95 % of them.
    Binomial(300, 0.95) has sd 1.26 %; the band 90.5-99 % is > 3.5 sd on each side, while an
    error formula off by 2x (coverage 69 % or 99.99 %) lies far outside it."""
    rng = np.random.default_rng(11)
    X = _design(20)
    beta = np.array(list(TRUE.values()))
    n_rep, hits = 300, np.zeros(3)
    q = stats.t.ppf(0.975, X.shape[0] - X.shape[1])
    widths = []
    for _ in range(n_rep):
        y = X @ beta + rng.normal(0.0, 0.2, X.shape[0])
        res = _fit(X, y)
        for j, k in enumerate(TRUE):
            p = res.params[k]
            hits[j] += abs(p.value - beta[j]) <= q * p.stderr
        widths.append(res.params["a"].stderr)
    cover = hits / n_rep
    assert np.all(cover > 0.905) and np.all(cover < 0.99), cover
    # and the errors are not just wide: the mean se of a is the analytic sigma sqrt((X'X)^-1)_00
    expected = 0.2 * math.sqrt(np.linalg.inv(X.T @ X)[0, 0])
    assert np.mean(widths) == pytest.approx(expected, rel=0.05)
