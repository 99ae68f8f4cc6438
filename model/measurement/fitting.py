"""Least-squares fitting of named parameters: each parameter has a value, unit, bounds and a
free/fixed flag; the result carries standard errors and correlations from the Jacobian, and
warns about itself (a parameter at its bound, a poorly identified one, a direction the data
do not identify, a strongly correlated pair).

This is the generic engine; ``skidsteer.model.measurement.logfit`` builds the residuals of a calibration
on measurement logs, ``skidsteer.model.chapter`` those of a calibration to the chapter's
published numbers. The caller supplies a residual function of a dict of values; the
algorithm is ``scipy.optimize.least_squares`` (trust-region reflective with bounds).

Why not lmfit (measured, ``docs/lmfit_comparison.py``: a 120 s, 50 Hz simulated log of the
Pioneer 3-AT on vinyl, 5917 samples, fitted as ``skidsteer fit`` does):

* lmfit's ``least_squares`` method runs this same scipy solver: for mu, K, c_rr the values
  are identical (difference 0), the standard errors agree to 1.5e-15, 29 model evaluations
  and 0.03 s per fit either way. It would add nothing to the numbers.
* When the data do not identify a direction (K_T and eta freed besides: the currents depend
  on their product only), lmfit reports stderr 392 for K_T (1.5e4 times its value) and
  1.05e4 for eta without a word, and its default ``leastsq`` lands on another K_T/eta split
  (K_T 3x larger) with stderr 2e7. Here eta is reported "not identified" (stderr inf, a
  warning) and the covariance is the SVD pseudo-inverse, finite along what the data fix,
  which the charge intervals (``skidsteer.model.measurement.uncertainty``) use. That code would stay.
* lmfit's ``Parameter`` carries no unit, source or description (only ``user_data``), which
  ``Parameter`` here carries into files and reports: an adapter would convert both ways.
* ``import lmfit`` takes 2.3-3.2 s against 1.1-1.9 s for ``scipy.optimize`` alone (three
  runs each on the project's loaded 2-core machine): about 1 s more on every ``skidsteer
  fit``, whose fit takes 0.03 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping

import numpy as np

from ..parameter import Parameter
from ..status import FitStatus, IdentStatus

# a pair of free parameters correlated beyond this, or a standard error beyond the value,
# leaves the parameters not identified by the data (``FitResult.identification``)
RHO_NOT_IDENTIFIED = 0.99


@dataclass(frozen=True)
class FitResult:
    """The outcome of a fit.

    Attributes
    ----------
    status : FitStatus
        ``CONVERGED``, ``MAX_EVALUATIONS`` or ``FAILED`` (equal to the strings
        ``"converged"``, ``"max-evaluations"``, ``"failed"``, which the JSON carries).
    params : dict of Parameter
        All parameters, the free ones with fitted value and ``stderr``.
    residuals : ndarray (n,)
        Final residual vector (in the caller's units).
    cost : float
        0.5 * sum(residuals**2).
    correlations : dict
        ``{(a, b): rho}`` for pairs of free parameters.
    warnings : list of str
        What the fit says about itself (bounds, identifiability, correlations).
    n_data, n_free : int
        Number of residuals and of free parameters.
    message : str
        The solver's message.
    nfev : int
        Number of residual evaluations.
    initial_residuals : ndarray (n,)
        The residuals at the starting values.
    covariance : ndarray (k, k)
        Covariance of the free parameters (order of :attr:`free`), ``s^2 (J^T J)^+`` from
        the Jacobian at the solution (pseudo-inverse: unidentified directions, named in the
        warnings, carry no variance); a held parameter's row and column are zero.
    held : tuple of str
        Free parameters the solution left on a bound the data push beyond: the bound holds
        them (an active constraint, no standard error), and the covariance of the others
        is the one given them.
    """

    status: FitStatus
    params: dict[str, Parameter]
    residuals: np.ndarray
    cost: float
    correlations: dict[tuple[str, str], float]
    warnings: list[str]
    n_data: int
    n_free: int
    message: str = ""
    nfev: int = 0
    initial_residuals: np.ndarray = field(default_factory=lambda: np.zeros(0))
    covariance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    held: tuple[str, ...] = ()

    @property
    def values(self) -> dict[str, float]:
        """Every parameter's value after the fit, by name."""
        return {k: p.value for k, p in self.params.items()}

    @property
    def free(self) -> list[str]:
        """The names of the free parameters, in order."""
        return [k for k, p in self.params.items() if p.vary]

    @property
    def rss(self) -> float:
        """Residual sum of squares at the solution."""
        return float(np.sum(self.residuals**2))

    def bic(self, sigma: float | None = None) -> float:
        """Bayesian information criterion for Gaussian residuals.

        Parameters
        ----------
        sigma : float, optional
            The residuals' known standard deviation (in the residuals' unit); unknown
            (profiled out) when None.

        Returns
        -------
        float
            ``n log(rss/n) + k log n``, or ``rss/sigma^2 + k log n`` with ``sigma``.
        """
        n, k = self.n_data, self.n_free
        if sigma is None:
            return n * math.log(max(self.rss / max(n, 1), 1e-300)) + k * math.log(max(n, 1))
        return self.rss / sigma**2 + k * math.log(max(n, 1))

    @property
    def not_identified(self) -> dict[str, str]:
        """The free parameters the data do not identify, each with why: a standard error
        that is infinite or beyond the value's magnitude, or a correlation with another free
        parameter beyond ``RHO_NOT_IDENTIFIED`` (the data fix only a combination of them).
        A value pinned to a bound is held there by it, as a fixed one would be (the
        warnings say so), and is not judged by its standard error."""
        out: dict[str, str] = {}
        for k in self.free:
            p = self.params[k]
            se = p.stderr
            if se is None:
                continue
            if k in self.held or p.at_bound(1e-4):
                # pinned to a bound (c_rr = 0 where no-load currents carry the constant
                # current): the bound holds it, as if it were fixed there (a warning says
                # so); its standard error, or its ratio to ~0, says nothing more
                continue
            if not math.isfinite(se):
                out[k] = "no finite standard error (a direction the data do not fix)"
            elif se > abs(p.value) and se > 0:
                out[k] = f"standard error {se:.3g} beyond the value {p.value:.3g}"
        for (a, b), rho in self.correlations.items():
            if abs(rho) > RHO_NOT_IDENTIFIED and not any(x in self.held or self.params[x].at_bound(1e-4) for x in (a, b)):
                for x, y in ((a, b), (b, a)):
                    out.setdefault(x, f"correlated with {y} (rho = {rho:+.3f}): the data fix a combination only")
        return out

    @property
    def held_at(self) -> dict[str, float]:
        """The bound each parameter of :attr:`held` is held at, by name."""
        out = {}
        for k in self.held:
            p = self.params[k]
            out[k] = p.min if abs(p.value - p.min) <= abs(p.max - p.value) else p.max
        return out

    @property
    def identification(self) -> IdentStatus:
        """``IDENTIFIED`` or ``NOT_IDENTIFIED`` (some free parameter is in ``not_identified``)."""
        return IdentStatus.NOT_IDENTIFIED if self.not_identified else IdentStatus.IDENTIFIED

    def identification_advice(self) -> str:
        """What to do about the parameters the data do not identify ("" when all are).

        Returns
        -------
        str
            One sentence: which parameters to hold (fix at a value) or which manoeuvres to
            add (``skidsteer experiment`` designs them).
        """
        bad = self.not_identified
        if not bad:
            return ""
        return (f"not identified: {', '.join(f'{k} ({why})' for k, why in bad.items())}; hold some of them "
                f"(leave them out of --free, or give their value) or add manoeuvres that separate them "
                f"(`skidsteer experiment` designs them)")

    def to_dict(self) -> dict[str, Any]:
        """The result as a JSON-ready dict (``status`` as its string)."""
        return {
            "status": str(self.status),
            "message": self.message,
            "params": {k: p.to_dict() | {"vary": p.vary} for k, p in self.params.items()},
            "correlations": {f"{a},{b}": rho for (a, b), rho in self.correlations.items()},
            "warnings": list(self.warnings),
            "n_data": self.n_data,
            "n_free": self.n_free,
            "rss": self.rss,
            "nfev": self.nfev,
            "identification": {"status": str(self.identification), "not_identified": self.not_identified, "held_at_bound": list(self.held)},
        }

    def report(self) -> str:
        """A plain-text report: the values with standard errors, strong correlations, warnings."""
        lines = [f"fit {self.status}: {self.n_free} free parameter(s), {self.n_data} residuals, rss {self.rss:.6g}"]
        for k, p in self.params.items():
            if p.vary:
                se = " (held at its bound)" if k in self.held else "" if p.stderr is None else (f" +- {p.stderr:.3g}" if math.isfinite(p.stderr) else " +- (not identified)")
                rel = ""
                if p.stderr is not None and math.isfinite(p.stderr) and p.value != 0:
                    rel = f" ({100 * p.stderr / abs(p.value):.1f} %)"
                lines.append(f"  {k:8s} = {p.value:.6g}{se}{rel} {p.unit}  [{p.min:g}, {p.max:g}]")
        strong = [(a, b, r) for (a, b), r in self.correlations.items() if abs(r) > 0.9]
        for a, b, r in strong:
            lines.append(f"  correlation {a}-{b}: {r:+.3f}")
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        if self.not_identified:
            lines.append(f"  identification: {self.identification_advice()}")
        return "\n".join(lines)


def _covariance(J: np.ndarray, res: np.ndarray, free: list[str], held: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The free parameters' covariance ``s^2 (J^T J)^+`` over the columns not ``held`` (a
    held one's row and column zero), their standard errors (inf along a direction the data
    do not fix), and the warnings naming such directions."""
    n, k = J.shape
    act = np.flatnonzero(~held)
    Ja = J[:, act]
    dof = max(n - act.size, 1)
    s2 = float(res @ res) / dof
    warnings: list[str] = []
    cov = np.zeros((k, k))
    stderr = np.zeros(k)
    try:
        # pseudo-inverse via SVD: a rank-deficient Jacobian means unidentified directions
        U, S, Vt = np.linalg.svd(Ja, full_matrices=False)
        tol = S.max() * max(Ja.shape) * np.finfo(float).eps if S.size else 0.0
        inv = np.where(S > tol, 1.0 / np.where(S > tol, S, 1.0) ** 2, np.inf)
        cov_a = (Vt.T * np.where(np.isfinite(inv), inv, 0.0)) @ Vt * s2
        unident = ~np.isfinite(inv)
        if unident.any():
            for idx in np.flatnonzero(unident):
                names = [free[act[j]] for j in np.flatnonzero(np.abs(Vt[idx]) > 0.3)]
                warnings.append(f"not identified by these data: {', '.join(names) or 'a combination of parameters'}")
        se_a = np.sqrt(np.clip(np.diag(cov_a), 0.0, None))
        if unident.any():
            bad = np.abs(Vt[unident]).max(axis=0) > 0.3
            se_a = np.where(bad, math.inf, se_a)
        cov[np.ix_(act, act)] = cov_a
        stderr[act] = se_a
    except np.linalg.LinAlgError:
        cov[np.ix_(act, act)] = np.nan
        stderr[act] = math.inf
    return cov, stderr, warnings


def _start(params: Mapping[str, Parameter], free: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The free parameters' bounds and starting point, the start strictly inside the
    bounds (the trust-region reflective solver requires it)."""
    lo = np.array([params[k].min for k in free])
    hi = np.array([params[k].max for k in free])
    x0 = np.clip([params[k].value for k in free], lo, hi)
    span = np.where(np.isfinite(hi - lo), hi - lo, np.maximum(np.abs(x0), 1.0))
    return lo, hi, np.minimum(np.maximum(x0, lo + 1e-9 * span), hi - 1e-9 * span)


def _fitted(params: Mapping[str, Parameter], free: list[str], x: np.ndarray, stderr: np.ndarray, held: np.ndarray, rel_stderr_warn: float,
            warnings: list[str]) -> dict[str, Parameter]:
    """Every parameter with the free ones at the solution ``x`` and their standard errors
    (None for one held at its bound: the bound fixes it); a held or poorly identified one
    is warned about (appended to ``warnings``)."""
    out = dict(params)
    for j, name in enumerate(free):
        p = replace(params[name], value=float(x[j]), stderr=None if held[j] else float(stderr[j]))
        out[name] = p
        if held[j]:
            warnings.append(f"{name} = {p.value:.6g} is at its bound [{p.min:g}, {p.max:g}]: the data push it beyond; "
                            f"held there, the other parameters' uncertainty is given it")
        elif math.isfinite(p.stderr) and p.value != 0 and p.stderr > rel_stderr_warn * abs(p.value):
            warnings.append(f"{name} is poorly identified: stderr {p.stderr:.3g} is {100 * p.stderr / abs(p.value):.0f} % of its value")
    return out


def _correlations(cov: np.ndarray, free: list[str], warnings: list[str]) -> dict[tuple[str, str], float]:
    """The correlation of each pair of free parameters with finite covariances; a pair
    beyond |rho| = 0.95 is warned about (appended to ``warnings``)."""
    corr: dict[tuple[str, str], float] = {}
    d = np.sqrt(np.abs(np.diag(cov)))
    k = len(free)
    for a in range(k):
        for b in range(a + 1, k):
            if d[a] > 0 and d[b] > 0 and np.isfinite(cov[a, b]):
                rho = float(cov[a, b] / (d[a] * d[b]))
                corr[(free[a], free[b])] = rho
                if abs(rho) > 0.95:
                    warnings.append(f"{free[a]} and {free[b]} are strongly correlated (rho = {rho:+.3f}): the data fix a combination of them")
    return corr


def fit(
    residual: Callable[[dict[str, float]], np.ndarray],
    params: Mapping[str, Parameter],
    *,
    max_nfev: int | None = 200,
    x_scale: str | np.ndarray = "jac",
    loss: str = "linear",
    rel_stderr_warn: float = 0.5,
    diff_step: float | None = 1e-6,
) -> FitResult:
    """Minimise ``sum(residual(values)**2)`` over the free parameters.

    Parameters
    ----------
    residual : callable
        Maps a dict ``{name: value}`` of *all* parameters to a 1-D residual array (n,);
        non-finite residuals count as 1e6.
    params : mapping of str to Parameter
        Starting values, bounds and ``vary`` flags.
    max_nfev : int or None
        Most residual evaluations of the solver.
    x_scale : str or ndarray
        ``scipy.optimize.least_squares``'s variable scaling (``"jac"``: from the Jacobian).
    loss : str
        ``least_squares``'s loss (``"linear"``: ordinary least squares).
    rel_stderr_warn : float
        Warn when a parameter's standard error exceeds this fraction of its value.
    diff_step : float or None
        Relative step of the finite-difference Jacobian.

    Returns
    -------
    FitResult
        Status, fitted parameters with standard errors, covariance, correlations, warnings.
        A numerical failure inside the solver is reported as ``FitStatus.FAILED``, not raised.
    """
    params = dict(params)
    free = [k for k, p in params.items() if p.vary]
    base = {k: p.value for k, p in params.items()}

    def values_of(x: np.ndarray) -> dict[str, float]:
        d = dict(base)
        d.update({k: float(v) for k, v in zip(free, x)})
        return d

    r0 = np.asarray(residual(base), float)
    if not free:
        return FitResult(FitStatus.CONVERGED, params, r0, 0.5 * float(r0 @ r0), {}, [], r0.size, 0, "nothing to fit", 1, r0)
    lo, hi, x0 = _start(params, free)

    def fun(x: np.ndarray) -> np.ndarray:
        r = np.asarray(residual(values_of(x)), float)
        return np.where(np.isfinite(r), r, 1e6)

    from scipy.optimize import least_squares  # scipy.optimize only when a fit runs (start-up)

    try:
        sol = least_squares(fun, x0, bounds=(lo, hi), x_scale=x_scale, loss=loss, max_nfev=max_nfev, diff_step=diff_step)
    except Exception as e:  # numerical failure inside scipy: report, don't crash
        return FitResult(FitStatus.FAILED, params, r0, 0.5 * float(r0 @ r0), {}, [f"solver failed: {e}"], r0.size, len(free), str(e), 0, r0)
    status = FitStatus.CONVERGED if sol.status > 0 else (FitStatus.MAX_EVALUATIONS if sol.status == 0 else FitStatus.FAILED)
    res = sol.fun
    n, k = res.size, len(free)
    # A free parameter the solution leaves on a bound (the data push it beyond) is held
    # there by an active constraint: locally the estimate is the one with that parameter
    # fixed at the bound, so its covariance is that of the other parameters given it (their
    # Jacobian's, as for a fixed parameter), and the held one carries none. Left in, its
    # column would make its trade-off partners look unidentified (c_rr = 0 against the
    # no-load currents: rho = -1) although the bound fixes it.
    held = np.array([replace(params[name], value=float(x)).at_bound(1e-4) or a != 0
                     for name, x, a in zip(free, sol.x, getattr(sol, "active_mask", np.zeros(k)))], bool)
    cov, stderr, warnings = _covariance(sol.jac, res, free, held)
    out = _fitted(params, free, sol.x, stderr, held, rel_stderr_warn, warnings)
    corr = _correlations(cov, free, warnings)
    # the pseudo-inverse covariance: finite; unidentified directions carry no variance here
    # (the warnings name them), so a prediction along the data's combination stays finite
    cov_out = np.where(np.isfinite(cov), cov, 0.0)
    return FitResult(status, out, res, float(sol.cost), corr, warnings, n, k, sol.message, int(sol.nfev), r0, cov_out,
                     tuple(name for name, h in zip(free, held) if h))


__all__ = ["FitResult", "fit", "RHO_NOT_IDENTIFIED"]
