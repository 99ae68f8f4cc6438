"""Measured: lmfit against skidsteer's own least-squares path on a representative log fit.

Usage: python docs/lmfit_comparison.py [--seconds 120] [--reps 3]
(needs ``pip install lmfit``: not a dependency of skidsteer, see README "Dependencies")

A closed-loop run of the Pioneer 3-AT on vinyl (random circles and straights, 50 Hz, logger
noise; the same log as ``benchmarks/bench_fit.py``), fitted for mu, K, c_rr from a perturbed
start with the one-step current residuals of ``skidsteer fit``, by

* ``skidsteer``: ``skidsteer.model.measurement.fitting.fit`` (``scipy.optimize.least_squares``, TRF,
  ``x_scale="jac"``, ``diff_step=1e-6``; covariance from an SVD pseudo-inverse of J);
* ``lmfit-least_squares``: ``lmfit.minimize(method="least_squares")`` with the same options
  (the same scipy solver behind lmfit's ``Parameters``);
* ``lmfit-leastsq``: lmfit's default, MINPACK Levenberg-Marquardt with its bound transform.

Prints the wall time per fit (best of ``--reps``), the model evaluations, the largest
relative difference of values and standard errors against ``skidsteer``, and the standard
errors; twice: for mu, K, c_rr (identified) and with K_T and eta freed besides (the currents
depend on their product only: a rank-deficient Jacobian).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import lmfit
import numpy as np

from skidsteer.model import params as P
from skidsteer.model.measurement.fitting import fit
from skidsteer.model.measurement.logfit import _residuals, fit_parameters
from skidsteer.model.robot import DriveModel
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.measurement.predict import prepare
from skidsteer.model.programs import random_program
from skidsteer.model.simulate import simulate


def make_log(path: Path, seconds: float, rate: float = 50.0, seed: int = 0):
    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    s = simulate(v, t, random_program(duration=seconds, seed=seed), rate_hz=rate)
    rng = np.random.default_rng(seed)
    n = s.t.size
    cols = {"t": s.t, "omega_l": s.omega_l + rng.normal(0, 0.01, n), "omega_r": s.omega_r + rng.normal(0, 0.01, n),
            "i_l": s.i_l + rng.normal(0, 0.05, n), "i_r": s.i_r + rng.normal(0, 0.05, n),
            "cmd_v": s.cmd_v, "cmd_radius": s.cmd_radius}
    return read_log(write_log(path, cols, {"vehicle": "pioneer3at", "terrain": "vinyl"}))


def best_of(reps: int, f):
    times, out = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    start = replace(t, mu=0.3, K=0.01, c_rr=0.03)
    with tempfile.TemporaryDirectory() as d:
        log = make_log(Path(d) / "run.csv", args.seconds)
    preps = [prepare(log, v)]
    for names in (["mu", "K", "c_rr"], ["mu", "K", "c_rr", "K_T", "eta"]):
        compare(v, start, preps, fit_parameters(DriveModel(v, start), names), args.reps)


def compare(v, start, preps, params, reps: int) -> None:
    free = [k for k, p in params.items() if p.vary]
    base = {k: p.value for k, p in params.items()}
    calls = [0]

    def residual(vals):
        calls[0] += 1
        return _residuals(preps, DriveModel(v, start, (), vals))

    def ours():
        calls[0] = 0
        r = fit(residual, params)
        return {k: r.params[k].value for k in free}, {k: r.params[k].stderr for k in free}, calls[0]

    def lm(method, **kw):
        lp = lmfit.Parameters()
        for k in free:
            p = params[k]
            lp.add(k, value=p.value, min=p.min, max=p.max)

        def fcn(lpar):
            return residual(base | {k: lpar[k].value for k in free})

        def run():
            calls[0] = 0
            r = lmfit.minimize(fcn, lp, method=method, **kw)
            return {k: r.params[k].value for k in free}, {k: r.params[k].stderr for k in free}, calls[0]

        return run

    rows = [("skidsteer", ours),
            ("lmfit-least_squares", lm("least_squares", x_scale="jac", diff_step=1e-6, max_nfev=200)),
            ("lmfit-leastsq", lm("leastsq"))]
    ref = None
    print(f"\nlog: {preps[0].n_used} samples used, free {', '.join(free)}")
    print(f"{'engine':22s} {'s/fit':>7s} {'nfev':>5s} {'max rel dvalue':>15s} {'max rel dstderr':>16s}  values")
    for name, f in rows:
        sec, (vals, se, nfev) = best_of(reps, f)
        if ref is None:
            ref = (vals, se)
        dv = max(abs(vals[k] - ref[0][k]) / abs(ref[0][k]) for k in free)
        ds = max((abs(se[k] - ref[1][k]) / abs(ref[1][k]) if se[k] is not None and np.isfinite(ref[1][k]) else 0.0 for k in free), default=0.0)
        print(f"{name:22s} {sec:7.2f} {nfev:5d} {dv:15.2e} {ds:16.2e}  " + ", ".join(f"{k}={vals[k]:.6g}" for k in free))
        print(f"{'':22s} stderr: " + ", ".join(f"{k}={'None' if se[k] is None else f'{se[k]:.3g}'}" for k in free))


if __name__ == "__main__":
    main()
