"""The ``[uncertainty]`` table of a parameter file written by ``skidsteer fit --out``: read
and checked (names, a covariance that is a covariance, a noise model within its ranges)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..params import read_toml
from .uncertainty import UNSEEN_REL_SD, NoiseModel, Uncertainty
from ..validate import known_keys, nearest


def read_uncertainty(path: Any) -> Uncertainty | None:
    """The ``[uncertainty]`` of a parameter file written by ``skidsteer fit --out``.

    Parameters
    ----------
    path : str or Path or None
        The parameter file.

    Returns
    -------
    Uncertainty or None
        None when the file has no ``[uncertainty]`` or ``path`` is None.

    Raises
    ------
    InputError
        A malformed table or a negative variance, naming the file.
    """
    if path is None:
        return None
    p = Path(path)
    u = read_toml(p).get("uncertainty")  # the file's table; params_file reads the file through here
    if u is None:
        return None
    if not isinstance(u, Mapping):
        raise InputError(f"{p}: [uncertainty] must be a table (names, covariance, [uncertainty.noise])")
    known_keys(u, ("names", "covariance", "noise", "not_identified", "held"), f"{p}: [uncertainty]")
    try:
        names = tuple(str(n) for n in u["names"])
        cov = np.array(u["covariance"], float).reshape(len(names), len(names))
        nz = dict(u["noise"])
        known_keys(nz, _NOISE_KEYS, f"{p}: [uncertainty.noise]")
        noise = NoiseModel(float(nz["sigma_a"]), float(nz["rho1"]), float(nz["q_a2s"]), float(nz["run_rel_sd"]), int(nz["n_runs"]),
                           float(nz.get("ess_fraction", 1.0)), float(nz.get("unseen_rel_sd", UNSEEN_REL_SD)), float(nz.get("sigma_i_a", math.nan)))
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(f"{p}: [uncertainty] is malformed ({type(e).__name__}: {e}); write it with `skidsteer fit --out`") from None
    _check_names(p, names)
    _check_covariance(p, names, cov, noise)
    _check_noise(p, noise, nz)
    bad = u.get("not_identified", {})
    if not isinstance(bad, dict):
        raise InputError(f"{p}: [uncertainty] not_identified must be a table of parameter = reason")
    held = u.get("held", {})
    if not isinstance(held, dict) or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in held.values()):
        raise InputError(f"{p}: [uncertainty] held must be a table of parameter = the bound it is held at (a finite number)")
    for k in held:
        if k not in names:
            raise InputError(f"{p}: [uncertainty] held: {k!r} is not one of names ({', '.join(names)})")
    return Uncertainty(names, cov, noise, {str(k): str(v) for k, v in bad.items()}, {str(k): float(v) for k, v in held.items()})


_NOISE_KEYS = ("sigma_a", "rho1", "q_a2s", "run_rel_sd", "n_runs", "ess_fraction", "unseen_rel_sd", "sigma_i_a")


def _file_stderrs(p: Any) -> dict[str, float | None]:
    """The fitted parameters of a parameter file ([parameters] and [effects.values]) and
    their ``stderr`` (None where not given)."""
    data = read_toml(p)
    out: dict[str, float | None] = {}
    for table in (data.get("parameters"), (data.get("effects") or {}).get("values") if isinstance(data.get("effects"), Mapping) else None):
        if isinstance(table, Mapping):
            for k, v in table.items():
                se = v.get("stderr") if isinstance(v, Mapping) else None
                out[k] = float(se) if isinstance(se, (int, float)) and not isinstance(se, bool) else None
    return out


def _check_names(p: Any, names: Sequence[str]) -> None:
    known = _file_stderrs(p)
    seen = set()
    for n in names:
        if n in seen:
            raise InputError(f"{p}: [uncertainty] names lists {n!r} twice")
        seen.add(n)
        if n not in known:
            near = nearest(n, known)
            raise InputError(f"{p}: [uncertainty] names: {n!r} is not a parameter of the file" + (f"; did you mean {near!r}?" if near else "")
                             + f" (its parameters: {', '.join(known) or 'none'})")


def _check_covariance(p: Any, names: Sequence[str], cov: np.ndarray, noise: NoiseModel) -> None:
    """A covariance is symmetric, its variances >= 0 (inf: not identified), positive
    semi-definite, and its diagonal agrees with the file's stderrs."""

    k = len(names)
    for i in range(k):
        for j in range(k):
            c = cov[i, j]
            if math.isnan(c):
                raise InputError(f"{p}: [uncertainty] covariance[{i}][{j}] ({names[i]}, {names[j]}) is NaN")
            if math.isinf(c) and i != j:
                raise InputError(f"{p}: [uncertainty] covariance[{i}][{j}] ({names[i]}, {names[j]}) is infinite: only a variance may be inf (not identified)")
    d = np.diag(cov)
    for i in range(k):
        if d[i] < 0:
            raise InputError(f"{p}: [uncertainty] covariance[{i}][{i}], the variance of {names[i]}, is {d[i]:g}: negative")
    sd = np.sqrt(np.where(np.isfinite(d), d, 0.0))
    for i in range(k):
        for j in range(i + 1, k):
            if abs(cov[i, j] - cov[j, i]) > 1e-9 * sd[i] * sd[j] + 1e-300:
                raise InputError(f"{p}: [uncertainty] covariance[{i}][{j}] = {cov[i, j]:g} but covariance[{j}][{i}] = {cov[j, i]:g} "
                                 f"({names[i]}, {names[j]}): a covariance is symmetric")
    ok = np.flatnonzero(np.isfinite(d))
    if ok.size:
        C = cov[np.ix_(ok, ok)]
        s = sd[ok]
        zero = s == 0
        if np.any(np.abs(C[np.ix_(zero, ~zero)]) > 0):
            raise InputError(f"{p}: [uncertainty] covariance is not positive semi-definite: a parameter of zero variance co-varies")
        nz = ~zero
        R = C[np.ix_(nz, nz)] / np.outer(s[nz], s[nz])  # the correlation matrix: scale-free
        lam = float(np.min(np.linalg.eigvalsh(R))) if nz.any() else 0.0
        if lam < -1e-8:
            raise InputError(f"{p}: [uncertainty] covariance is not positive semi-definite (its correlation matrix has eigenvalue {lam:.3g} < 0): "
                             "no distribution has it; write it with `skidsteer fit --out`")
    stderr = _file_stderrs(p)
    for i, n in enumerate(names):
        se = stderr.get(n)
        if se is None or not math.isfinite(se) or not math.isfinite(d[i]):
            continue  # no stderr, or not identified
        # the fit's stderr assumes white residuals; the covariance here is grown by
        # 1 / ess_fraction for correlated ones: either agrees
        cands = (math.sqrt(d[i]), math.sqrt(d[i] * noise.ess_fraction))
        if not any(math.isclose(se, c, rel_tol=0.01, abs_tol=1e-300) for c in cands):
            raise InputError(f"{p}: [uncertainty] the variance of {n} ({d[i]:g}) gives a standard error {cands[0]:.4g}, "
                             f"but its stderr in the file is {se:.4g}: they contradict")


def _check_noise(p: Any, noise: NoiseModel, raw: Mapping[str, Any]) -> None:

    where = f"{p}: [uncertainty.noise]"
    for key, lo, finite in (("sigma_a", 0.0, True), ("q_a2s", 0.0, True), ("run_rel_sd", 0.0, True), ("unseen_rel_sd", 0.0, True)):
        x = getattr(noise, key)
        if math.isnan(x):
            raise InputError(f"{where} {key} is NaN")
        if x < lo or (finite and math.isinf(x)):
            raise InputError(f"{where} {key} = {x:g} must be a finite number >= 0 (a {'variance' if key == 'q_a2s' else 'standard deviation'})")
    if not math.isnan(noise.sigma_i_a) and noise.sigma_i_a < 0:
        raise InputError(f"{where} sigma_i_a = {noise.sigma_i_a:g} is negative (a standard deviation)")
    if not -1.0 < noise.rho1 < 1.0:
        raise InputError(f"{where} rho1 = {noise.rho1:g} must be within (-1, 1): a lag-1 autocorrelation")
    if not (noise.ess_fraction > 0 and math.isfinite(noise.ess_fraction)):
        raise InputError(f"{where} ess_fraction = {noise.ess_fraction:g} must be > 0")
    n = raw.get("n_runs")
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise InputError(f"{where} n_runs = {n!r} must be a whole number >= 0")


__all__ = ["read_uncertainty"]
