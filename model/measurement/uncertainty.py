"""Prediction intervals of a calibrated model: the fitted parameters' covariance and the
residual noise model, propagated to the charge of a log and the energy of a route.

The charge of a log is ``Q = sum_k w_k (|i_l| + |i_r|)`` over its predicted samples (``w_k``
the time each stands for [s]); its prediction is ``Q_hat``. The measured charge differs
from the prediction by the sum of the charge residual ``s_k = (|i_l| + |i_r|) - (|i_l_hat| +
|i_r_hat|)`` [A]. Its variance has four parts, all carried in the parameter file:

1. **parameters**: ``g^T C g`` with ``C`` the fit's covariance and ``g = dQ_hat/dtheta``
   (finite differences of the one-step prediction);
2. **residual noise, correlated in time**: ``q T`` with ``T = sum w`` [s] and ``q`` [A^2 s]
   the long-run variance density of ``s``. A 6.5 Hz quantised log has strongly correlated
   residuals, so ``q`` is not ``sigma^2 dt``: it is ``sigma^2 dt (1 + rho)/(1 - rho)`` for
   an AR(1) residual (lag-1 autocorrelation ``rho``), and never less than the batch-means
   estimate (variance of the sums over 20 s blocks, per second) when there are enough blocks;
3. **run-to-run discrepancy**: the relative charge error of a whole run that neither the
   noise nor the parameters explain (method of moments over the training runs:
   ``mean(e_run^2) - mean(expected)``, at least 0), ``(sd_run Q_hat)^2``;
4. **outside the coverage** (``skidsteer.model.measurement.coverage``): the predicted charge in samples
   the calibration never saw, with an assumed relative sd ``unseen_rel_sd`` (0.25: nothing
   measured there constrains the model; ``UNSEEN_REL_SD``), ``(unseen_rel_sd Q_out)^2``.

The 95 % interval of ``100 (Q / Q_hat - 1)`` is ``+- k sd / Q_hat`` with ``k`` the exact
97.5 % point of the run part as Student t on ``n_runs - 1`` degrees of freedom (the
run-to-run part rests on few runs) plus the other parts as normal (``quantile``).

The parameter file's ``[uncertainty]`` table is written by ``Uncertainty.to_toml`` and read
by ``skidsteer.model.measurement.uncertainty_file``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..status import IntervalStatus

BLOCK_S = 20.0  # [s] batch-means block length
# relative sd of the charge where the calibration saw nothing (assumed: the chapter's model
# with the Husky drive effects errs by up to 23 % on held-out runs of calibrated maneuver
# mixes, docs/measurements.md; with no data there, one sd of 25 %)
UNSEEN_REL_SD = 0.25


@dataclass(frozen=True)
class NoiseModel:
    """The charge residual's noise model (see the module docstring).

    Attributes
    ----------
    sigma_a : float
        Std of the per-sample charge residual ``s`` [A].
    sigma_i_a : float
        Rms of the one-step current residual per channel [A] (what the fit's stderr uses).
    rho1 : float
        Its lag-1 autocorrelation.
    q_a2s : float
        Long-run variance density [A^2 s]: ``var(sum w s) = q T``.
    run_rel_sd : float
        Run-to-run relative charge discrepancy (1 sd).
    n_runs : int
        Training runs the estimate rests on.
    ess_fraction : float
        Effective samples per sample, (1 - rho)/(1 + rho).
    """

    sigma_a: float
    rho1: float
    q_a2s: float
    run_rel_sd: float
    n_runs: int
    ess_fraction: float = 1.0
    unseen_rel_sd: float = UNSEEN_REL_SD
    sigma_i_a: float = math.nan  # rms one-step current residual per channel [A] (the fit's sigma)

    def to_dict(self) -> dict[str, float]:
        """The noise model as a JSON/TOML-ready mapping.

        Returns
        -------
        dict
            One entry per attribute (floats, ``n_runs`` an int).
        """
        return {"sigma_a": self.sigma_a, "rho1": self.rho1, "q_a2s": self.q_a2s, "run_rel_sd": self.run_rel_sd,
                "n_runs": self.n_runs, "ess_fraction": self.ess_fraction, "unseen_rel_sd": self.unseen_rel_sd, "sigma_i_a": self.sigma_i_a}


@dataclass(frozen=True)
class Uncertainty:
    """What a calibration knows about its own error.

    Attributes
    ----------
    names : tuple of str
        The free parameters, in the order of ``cov``.
    cov : ndarray (k, k)
        Their covariance [units of each parameter squared], already inflated for the
        residual's correlation in time; an infinite diagonal entry marks a parameter the
        fit could not identify.
    noise : NoiseModel
        The charge residual's noise model.
    not_identified : dict of str to str
        The free parameters the fit's data did not identify, each with why
        (``FitResult.not_identified``): an interval resting on them is not reported.
    held : dict of str to float
        Free parameters the fit left on a bound the data push beyond, with that bound
        (``FitResult.held``): their rows and columns of ``cov`` are zero, the interval is
        the one given them, and says so.
    """

    names: tuple[str, ...]
    cov: np.ndarray
    noise: NoiseModel
    not_identified: dict = field(default_factory=dict)
    held: dict = field(default_factory=dict)

    def held_note(self) -> str:
        """The interval's condition on the parameters held at a bound ("" when none).

        Returns
        -------
        str
        """
        if not self.held:
            return ""
        return ("given " + ", ".join(f"{k} = {v:g}" for k, v in self.held.items())
                + " (held at its bound by the fit: the data push it beyond; its own uncertainty is not in the interval)")

    def advice(self) -> str:
        """Why the intervals of this calibration are not reported, and what to do ("" when
        every parameter is identified).

        Returns
        -------
        str
        """
        if not self.not_identified:
            return ""
        return (f"the calibration's parameters {', '.join(self.not_identified)} are not identified by its logs "
                f"({'; '.join(f'{k}: {w}' for k, w in self.not_identified.items())}): no interval; hold some of them in the fit "
                f"(leave them out of --free or give their value) or add manoeuvres that separate them (`skidsteer experiment`)")

    def to_toml(self) -> str:
        """The ``[uncertainty]`` table of a parameter file (read back by ``read_uncertainty``).

        Returns
        -------
        str
            TOML text ending with a newline.
        """
        import tomli_w  # the same writer as the rest of the parameter file

        cov = [[float(x) for x in row] for row in np.atleast_2d(self.cov)]
        noise = {k: (float(v) if isinstance(v, float) else v) for k, v in self.noise.to_dict().items() if v is not None}
        table: dict[str, Any] = {"names": [str(n) for n in self.names], "covariance": cov, "noise": noise}
        if self.not_identified:
            table["not_identified"] = {str(k): str(v) for k, v in self.not_identified.items()}
        if self.held:
            table["held"] = {str(k): float(v) for k, v in self.held.items()}
        return tomli_w.dumps({"uncertainty": table})


def ar1(s: np.ndarray, segments: Sequence[tuple[int, int]] | None = None) -> tuple[float, float]:
    """Std and lag-1 autocorrelation of a residual series.

    Parameters
    ----------
    s : array (n,)
        Residuals [A].
    segments : sequence of (start, stop), optional
        Index ranges of contiguous samples: lag-1 pairs are taken within them only.

    Returns
    -------
    (float, float)
        Std [A] and the autocorrelation, clipped to [-0.5, 0.98].
    """
    s = np.asarray(s, float)
    if s.size < 3:
        return float(np.std(s)), 0.0
    x = s - s.mean()
    segs = segments or [(0, s.size)]
    num = sum(float(x[a:b - 1] @ x[a + 1:b]) for a, b in segs if b - a > 1)
    den = float(x @ x)
    rho = num / den if den > 0 else 0.0
    return float(np.std(s)), float(min(max(rho, -0.5), 0.98))


def long_run_variance(s: np.ndarray, w: np.ndarray, t: np.ndarray, segments: Sequence[tuple[int, int]] | None = None, block_s: float = BLOCK_S) -> tuple[float, float, float]:
    """Long-run variance density of a residual series: AR(1), never below batch means.

    Parameters
    ----------
    s : array (n,)
        Residuals [A].
    w : array (n,)
        Time each sample stands for [s].
    t : array (n,)
        Sample times [s].
    segments : sequence of (start, stop), optional
        Contiguous index ranges (for the autocorrelation).
    block_s : float
        Batch-means block length [s]; used when the series spans at least 6 blocks.

    Returns
    -------
    (float, float, float)
        ``q`` [A^2 s] (``var(sum w s) = q T``), ``sigma`` [A] and ``rho``.
    """
    sig, rho = ar1(s, segments)
    dt = float(np.median(w[w > 0])) if np.any(w > 0) else 0.0
    q = sig**2 * dt * (1 + rho) / (1 - rho)
    if t.size and (t[-1] - t[0]) >= 6 * block_s:
        k = np.floor((t - t[0]) / block_s).astype(int)
        sums = np.bincount(k, weights=w * (s - s.mean()))
        lens = np.bincount(k, weights=w)
        ok = lens > 0.5 * block_s
        if ok.sum() >= 6:
            q = max(q, float(np.sum(sums[ok] ** 2) / np.sum(lens[ok])))
    return float(q), sig, rho


def charge_residual(pred_i_l: np.ndarray, pred_i_r: np.ndarray, i_l: np.ndarray, i_r: np.ndarray) -> np.ndarray:
    """Measured minus predicted charge rate per sample (magnitudes, as the charge is).

    Parameters
    ----------
    pred_i_l, pred_i_r, i_l, i_r : array (n,)
        Predicted and measured currents [A].

    Returns
    -------
    ndarray (n,)
        ``|i_l| + |i_r| - |pred_i_l| - |pred_i_r|`` [A].
    """
    return (np.abs(i_l) + np.abs(i_r)) - (np.abs(pred_i_l) + np.abs(pred_i_r))


def quantile(noise: NoiseModel, var_run: float, var_total: float) -> float:
    """95 % two-sided quantile of a prediction whose run-to-run variance is estimated.

    The prediction error is the sum of the run part, Student t on ``n_runs - 1`` degrees
    of freedom scaled by its sd (the spread rests on a few runs), and the other parts
    (noise, parameters, outside coverage), normal with known variance. The quantile is the
    exact 97.5 % point of that sum, ``x`` with ``E_T[Phi((x - s_r T) / s_k)] = 0.975``, in
    units of the total sd. Unlike the Welch-Satterthwaite approximation, it never lets an
    added known part narrow the interval (with 2 degrees of freedom, WS gives a run part
    plus an equal known part a half-width of 3.26 run sd, narrower than the run part alone,
    4.30; the exact one is 4.63). The expectation is a midpoint rule over 4000
    equal-probability quantiles of T.

    Parameters
    ----------
    noise : NoiseModel
        Gives ``n_runs``.
    var_run, var_total : float
        The run part and the total variance (any common unit).

    Returns
    -------
    float
        The quantile (1.96 without a run part or with fewer than 2 runs).
    """
    from scipy.optimize import brentq
    from scipy.special import ndtr
    from scipy.stats import t as student

    z = 1.959963984540054
    if not (var_total > 0 and var_run > 0 and noise.n_runs >= 2):
        return z
    nu = noise.n_runs - 1
    sr = math.sqrt(min(var_run / var_total, 1.0))
    sk = math.sqrt(max(1.0 - sr * sr, 0.0))
    tq = float(student.ppf(0.975, nu))
    if sk < 1e-6:
        return tq * sr

    u = sr * student.ppf((np.arange(4000) + 0.5) / 4000, nu)
    return float(brentq(lambda x: float(np.mean(ndtr((x - u) / sk))) - 0.975, 0.5 * z * sk, tq * sr + z * sk + 1e-9, xtol=1e-7))


@dataclass(frozen=True)
class ChargeInterval:
    """The 95 % prediction interval of a log's measured charge.

    Attributes
    ----------
    status : IntervalStatus
        ``ok``, ``not identified`` (a free parameter is not identified: no finite
        interval) or ``no samples``.
    predicted_c : float
        The predicted charge [C].
    interval_pct : (float, float) or None
        [lo, hi] of ``100 (Q / Q_hat - 1)`` [%]: a run is inside when its measured charge
        ``Q`` gives a value within it.
    sd_pct : float
        Its standard deviation [% of the predicted charge].
    parts : dict
        Variance shares (parameters, noise, run, outside coverage) [% of the total].
    note : str
        Why it was widened (outside the coverage), or why there is none.
    """

    status: IntervalStatus
    predicted_c: float
    interval_pct: tuple[float, float] | None
    sd_pct: float
    parts: dict[str, float] = field(default_factory=dict)
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The interval for ``--json``.

        Returns
        -------
        dict
            ``status``, ``predicted_c`` [C], ``interval_pct`` [%] (or None), ``sd_pct`` [%],
            ``variance_parts_pct`` and ``note``.
        """
        return {"status": self.status, "predicted_c": self.predicted_c, "interval_pct": list(self.interval_pct) if self.interval_pct else None,
                "sd_pct": self.sd_pct, "variance_parts_pct": dict(self.parts), "note": self.note}


def interval_from_parts(Q_hat: float, var: Mapping[str, float], noise: NoiseModel) -> ChargeInterval:
    """Combine the variance parts of a prediction into its 95 % interval.

    Parameters
    ----------
    Q_hat : float
        The prediction [C] (or [J]).
    var : mapping of str to float
        Variance parts [C^2] (or [J^2]) by name (``charge_variance``).
    noise : NoiseModel
        For the quantile's degrees of freedom.

    Returns
    -------
    ChargeInterval
        ``not identified`` when a part is infinite, ``no samples`` when ``Q_hat <= 0``,
        ``too wide`` (and no interval) when its half-width exceeds ``MAX_HALF_WIDTH_PCT``:
        such an interval says nothing a run could be "inside" of.
    """
    tot = float(sum(var.values()))
    if not math.isfinite(tot):
        return ChargeInterval(IntervalStatus.NOT_IDENTIFIED, Q_hat, None, math.inf, {}, "a free parameter is not identified: no finite interval")
    if not Q_hat > 0:
        return ChargeInterval(IntervalStatus.NO_SAMPLES, Q_hat, None, math.nan, {}, "no predicted charge")
    sd = math.sqrt(tot) / Q_hat
    z = quantile(noise, var.get("run", 0.0), tot)
    parts = {k: (100.0 * v / tot if tot > 0 else 0.0) for k, v in var.items()}
    if 100.0 * z * sd > MAX_HALF_WIDTH_PCT:
        return ChargeInterval(IntervalStatus.TOO_WIDE, Q_hat, None, 100.0 * sd, parts, too_wide_note(100.0 * z * sd, parts))
    return ChargeInterval(IntervalStatus.OK, Q_hat, (-100.0 * z * sd, 100.0 * z * sd), 100.0 * sd, parts, few_runs_note(noise))


# a 95 % half-width beyond this [% of the prediction] is not reported as an interval
MAX_HALF_WIDTH_PCT = 100.0


def too_wide_note(half_width_pct: float, parts: Mapping[str, float]) -> str:
    """Why an interval is not reported (its half-width, its largest part) and what would narrow it.

    Parameters
    ----------
    half_width_pct : float
        The 95 % half-width [% of the prediction].
    parts : mapping of str to float
        Variance shares [% of the total] (``charge_variance``'s names).

    Returns
    -------
    str
    """
    big = max(parts, key=lambda k: parts[k]) if parts else "parameters"
    what = {"parameters": "hold the poorly identified parameters in the fit or add manoeuvres that separate them (`skidsteer experiment`)",
            "outside coverage": "calibrate on driving like this run's (`skidsteer experiment`): most of it is outside the coverage",
            "run": "calibrate on more runs: the run-to-run spread rests on too few",
            "noise": "calibrate on longer runs"}.get(big, "add calibration runs (`skidsteer experiment`)")
    return f"the 95 % interval would be +-{half_width_pct:.0f} % (beyond +-{MAX_HALF_WIDTH_PCT:.0f} %, mostly its {big} part): not reported; {what}"


def few_runs_note(noise: NoiseModel) -> str:
    """What an interval cannot claim when the calibration had fewer than 3 runs.

    With one run the run-to-run spread of the charge is not estimated at all, with two it
    rests on their in-sample errors (3 or more give it by leaving each run out of the fit):
    the interval then holds for more of the same driving, not for another day's run.

    Parameters
    ----------
    noise : NoiseModel

    Returns
    -------
    str
        The note ("" with 3 or more training runs).
    """
    if noise.n_runs >= 3:
        return ""
    return (f"calibrated on {noise.n_runs} run{'s' if noise.n_runs != 1 else ''}: the run-to-run spread of the charge "
            f"{'is not estimated' if noise.n_runs < 2 else 'rests on in-sample errors'} (3 or more runs give it), "
            "so another day's run may lie outside")


def charge_variance(Q_hat: float, T_s: float, g: np.ndarray, unc: Uncertainty, Q_out: float = 0.0) -> dict[str, float]:
    """The four variance parts of a predicted charge (see the module docstring).

    Parameters
    ----------
    Q_hat : float
        Predicted charge [C].
    T_s : float
        Time of its predicted samples [s].
    g : array (k,)
        Sensitivity dQ_hat/dtheta [C per unit] in the order of ``unc.names``.
    unc : Uncertainty
        The calibration's covariance and noise model.
    Q_out : float
        Predicted charge outside the calibration's coverage [C].

    Returns
    -------
    dict
        ``parameters``, ``noise``, ``run``, ``outside coverage`` [C^2].
    """
    g = np.asarray(g, float)
    C = np.asarray(unc.cov, float)
    if g.size:
        nz = g != 0
        Cs = C[np.ix_(nz, nz)]
        vp = float(g[nz] @ Cs @ g[nz]) if nz.any() else 0.0
        if np.isinf(np.diag(Cs)).any():
            vp = math.inf
    else:
        vp = 0.0
    n = unc.noise
    return {"parameters": vp, "noise": n.q_a2s * T_s, "run": (n.run_rel_sd * Q_hat) ** 2, "outside coverage": (n.unseen_rel_sd * Q_out) ** 2}


def run_variance(errors: Sequence[float], noise_var: Sequence[float], *, cross_validated: bool = True) -> float:
    """Run-to-run variance of the relative charge error, by moments over the training runs.

    Each run's relative error ``e_i`` has variance ``tau^2 + v_i`` with ``v_i`` what its
    noise and the parameters explain; weighted by ``1 / v_i`` as a between-study variance
    in a meta-analysis, ``E[sum e_i^2 / v_i] = n + tau^2 sum 1 / v_i``, so
    ``tau^2 = (sum e_i^2 / v_i - n) / sum 1 / v_i`` (at least 0). In-sample errors (not
    ``cross_validated``) have lost a degree of freedom to the fit: ``n - 1``.

    Parameters
    ----------
    errors : sequence of float (n,)
        Each training run's relative charge error (a fraction), best from a fit that left
        that run out.
    noise_var : sequence of float (n,)
        Each run's expected variance of that error from noise and parameters (fraction^2):
        its own noise ``q_i T_i / Q_i^2`` is what its error contains.
    cross_validated : bool
        Whether the errors come from fits that left each run out.

    Returns
    -------
    float
        ``tau^2`` (fraction^2); 0 without finite errors.
    """
    pairs = [(float(e), max(float(v), 1e-12)) for e, v in zip(errors, noise_var) if math.isfinite(e) and math.isfinite(v)]
    n = len(pairs)
    if not n:
        return 0.0
    sw = sum(1 / v for _, v in pairs)
    return max(0.0, (sum(e * e / v for e, v in pairs) - (n if cross_validated else max(n - 1, 1))) / sw)


def energy_interval(energy_j: float, duration_s: float, unc: Uncertainty, *, charge_c: float | None = None, outside_share: float = 0.0,
                    rel_param_sd: float = 0.0) -> tuple[float, float] | None:
    """95 % interval of a route's or profile's predicted energy.

    The relative uncertainty is the charge's (the energy drawn is the charge times the
    bus voltage, which the model gives exactly): the run-to-run discrepancy, the noise
    ``q T`` relative to the predicted charge, the parameters' part, and the share outside
    the coverage at ``unseen_rel_sd`` (the interval widens there; it never shrinks).

    Parameters
    ----------
    energy_j : float
        Predicted energy [J].
    duration_s : float
        Its duration [s].
    unc : Uncertainty
        The calibration's noise model (``read_uncertainty``).
    charge_c : float, optional
        Predicted charge [C] of the route; without it the noise part is not counted
        (it is small against the run part for routes longer than a minute).
    outside_share : float
        Share (0..1) of the energy outside the calibration's coverage.
    rel_param_sd : float
        Relative sd from the parameters (e.g. ``charge_interval`` of a like log).

    Returns
    -------
    (float, float) or None
        [lo, hi] [J]; None when a parameter is not identified (infinite variance).

    Raises
    ------
    InputError
        ``outside_share`` outside [0, 1], or a negative duration or charge.
    """
    if not 0.0 <= outside_share <= 1.0:
        raise InputError(f"energy interval: outside_share {outside_share!r} must be within 0..1", param="outside_share")
    if not duration_s >= 0.0 or (charge_c is not None and not charge_c >= 0.0):
        raise InputError(f"energy interval: duration {duration_s!r} s and charge {charge_c!r} C must be >= 0")
    n = unc.noise
    if not (energy_j > 0):
        return (energy_j, energy_j)
    rv = n.run_rel_sd**2 + rel_param_sd**2 + (n.unseen_rel_sd * outside_share) ** 2
    var_run = n.run_rel_sd**2
    if charge_c is not None and charge_c > 0:
        rv += n.q_a2s * duration_s / charge_c**2
    if not math.isfinite(rv):
        return None
    z = quantile(n, var_run, rv)
    sd = math.sqrt(rv)
    return (energy_j * (1 - z * sd), energy_j * (1 + z * sd))


__all__ = ["NoiseModel", "Uncertainty", "ChargeInterval", "ar1", "long_run_variance", "charge_residual", "charge_variance",
           "interval_from_parts", "energy_interval", "quantile", "run_variance", "few_runs_note", "UNSEEN_REL_SD",
           "MAX_HALF_WIDTH_PCT", "too_wide_note"]
