"""Time to fit and to diagnose a measurement log, and how it grows with the log's length.

Usage: python benchmarks/bench_fit.py [--json] [--minutes 10] [--rate 50] [--no-diagnose]

Makes closed-loop runs of the Pioneer 3-AT on vinyl (random circles and straights,
``skidsteer.model.simulate``) at ``--rate`` Hz with logger noise, of 1/8, 1/4, 1/2 and 1
times ``--minutes`` minutes, and times on each (one core):

* ``read``: reading the CSV (bad-data rules included);
* ``fit``: ``skidsteer fit`` of mu, K, c_rr from a perturbed start (one-step current
  residuals, trust-region least squares), with the number of model evaluations;
* ``diagnose``: ``skidsteer.model.diagnose.diagnose`` with the effects library.

Figures are wall times of one run on this machine; the growth is reported as the ratio to
the shortest log and as the fitted exponent of time ~ length^p.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.logfit import fit_logs
from skidsteer.model.logs import read_log, write_log
from skidsteer.model.programs import random_program
from skidsteer.model.simulate import simulate


def make_log(path: Path, seconds: float, rate: float, seed: int = 0) -> str:
    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    s = simulate(v, t, random_program(duration=seconds, seed=seed), rate_hz=rate)
    rng = np.random.default_rng(seed)
    n = s.t.size
    cols = {
        "t": s.t, "omega_l": s.omega_l + rng.normal(0, 0.01, n), "omega_r": s.omega_r + rng.normal(0, 0.01, n),
        "i_l": s.i_l + rng.normal(0, 0.05, n), "i_r": s.i_r + rng.normal(0, 0.05, n),
        "u_l": s.u_l + rng.normal(0, 0.05, n), "u_r": s.u_r + rng.normal(0, 0.05, n),
        "cmd_v": s.cmd_v, "cmd_radius": s.cmd_radius,
    }
    return write_log(path, cols, {"vehicle": "pioneer3at", "terrain": "vinyl", "rate_hz": f"{rate:g}"})


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=50.0)
    ap.add_argument("--no-diagnose", action="store_true")
    args = ap.parse_args()
    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    start = replace(t, mu=0.3, K=0.01, c_rr=0.03)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for frac in (0.125, 0.25, 0.5, 1.0):
            sec = args.minutes * 60 * frac
            print(f"bench_fit: {sec:.0f} s log ...", file=sys.stderr)
            path = make_log(Path(d) / f"run_{frac}.csv", sec, args.rate)
            t0 = time.perf_counter()
            log = read_log(path)
            t_read = time.perf_counter() - t0
            t0 = time.perf_counter()
            res = fit_logs([log], v, start, ["mu", "K", "c_rr"])
            t_fit = time.perf_counter() - t0
            row = {
                "seconds": sec, "samples": len(log), "read_s": t_read, "fit_s": t_fit, "fit_nfev": res.fit.nfev,
                "fit_s_per_eval": t_fit / max(res.fit.nfev, 1), "fit_status": res.status,
                "mu": res.fit.values["mu"], "K": res.fit.values["K"], "c_rr": res.fit.values["c_rr"],
            }
            if not args.no_diagnose:
                from skidsteer.model.diagnose import diagnose
                from skidsteer.model.effects import library

                t0 = time.perf_counter()
                dres = diagnose([log], v, t, library())
                row["diagnose_s"] = time.perf_counter() - t0
                added = getattr(dres, "added", None) or getattr(dres, "effects", None) or []
                row["diagnose_added"] = [getattr(e, "name", str(e)) for e in added]
            rows.append(row)
    base = rows[0]
    for r in rows:
        r["fit_ratio"] = r["fit_s"] / base["fit_s"]
        r["length_ratio"] = r["samples"] / base["samples"]
        if "diagnose_s" in r:
            r["diagnose_ratio"] = r["diagnose_s"] / base["diagnose_s"]
    n = np.log([r["samples"] for r in rows])
    out = {
        "rate_hz": args.rate,
        "rows": rows,
        "fit_exponent": float(np.polyfit(n, np.log([r["fit_s"] for r in rows]), 1)[0]),
        "truth": {"mu": t.mu, "K": t.K, "c_rr": t.c_rr},
    }
    if not args.no_diagnose:
        out["diagnose_exponent"] = float(np.polyfit(n, np.log([r["diagnose_s"] for r in rows]), 1)[0])
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        print(f"fit of mu, K, c_rr (truth {t.mu}, {t.K}, {t.c_rr}) on closed-loop logs at {args.rate:g} Hz, one core")
        print(f"{'length':>8s} {'samples':>8s} {'read s':>7s} {'fit s':>7s} {'evals':>6s} {'ms/eval':>8s} {'x':>5s} {'diag s':>7s} {'x':>5s}  fitted mu, K, c_rr")
        for r in rows:
            diag = f"{r['diagnose_s']:7.2f} {r['diagnose_ratio']:5.2f}" if "diagnose_s" in r else f"{'-':>7s} {'-':>5s}"
            print(f"{r['seconds']:7.0f}s {r['samples']:8d} {r['read_s']:7.2f} {r['fit_s']:7.2f} {r['fit_nfev']:6d} {1000 * r['fit_s_per_eval']:8.1f} {r['fit_ratio']:5.2f} {diag}  {r['mu']:.4f}, {r['K']:.5f}, {r['c_rr']:.4f}")
        print(f"growth: fit time ~ length^{out['fit_exponent']:.2f}" + (f", diagnose time ~ length^{out['diagnose_exponent']:.2f}" if "diagnose_exponent" in out else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
