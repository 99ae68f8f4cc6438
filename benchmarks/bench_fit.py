"""Time to fit and to diagnose a measurement log, and how it grows with the log's length.

Usage: python benchmarks/bench_fit.py [--json] [--minutes 10] [--rate 50] [--no-diagnose]
       [--coverage-reps N] [--coverage-only] [--search-cost] [--search-only]

Makes closed-loop runs of the Pioneer 3-AT on vinyl (random circles and straights,
``skidsteer.model.simulate``) at ``--rate`` Hz with logger noise, of 1/8, 1/4, 1/2 and 1
times ``--minutes`` minutes, and times on each (one core):

* ``read``: reading the CSV (bad-data rules included);
* ``fit``: ``skidsteer fit`` of mu, K, c_rr from a perturbed start (one-step current
  residuals, trust-region least squares), with the number of model evaluations;
* ``diagnose``: ``skidsteer.model.measurement.diagnose.diagnose`` with the effects library;
* ``record``: what the fit adds to the parameter file (operating region, parameter
  covariance, the correlated-noise model: ``logfit.calibration_record``), and
  ``interval``: the 95 % charge interval of the log (``compare_interval.log_charge_interval``:
  one-step sensitivities of the charge to each free parameter);
* ``experiment``: designing a 120 s calibration drive (``model.experiment.design``; its
  cost does not depend on the log's length), once.

``--coverage-reps N`` also checks the intervals themselves: N seeded repetitions of a fit
on one simulated log with AR(1) current noise and the interval of another log's charge;
the share of repetitions inside should be near 95 %.

``--search-cost`` times ``diagnose``'s model search on the full-length log both ways in this
process: the earlier greedy forward selection (``search="greedy"``: one candidate at a time,
stability across the halves only) and the current one (``"lookahead"``: pairs when none pays
alone, the stability split where the residual shifts most, backward elimination), on the
clean log and on one with a grade and a viscous loss hidden together; the cost is the ratio
of the two times. ``--search-only`` runs only that.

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

import _checkout  # noqa: F401  (this checkout, not an installed copy)
from skidsteer.model import params as P
from skidsteer.model.measurement.logfit import fit_logs
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.programs import random_program
from skidsteer.model.robot import DriveModel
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
    ap.add_argument("--coverage-reps", type=int, default=0)
    ap.add_argument("--search-cost", action="store_true")
    ap.add_argument("--search-only", action="store_true")
    ap.add_argument("--coverage-only", action="store_true", help="only the interval coverage check (--coverage-reps, default 200)")
    args = ap.parse_args()
    if args.coverage_only:
        out = {"interval_coverage": interval_coverage(args.coverage_reps or 200)}
        c = out["interval_coverage"]
        print(json.dumps(out, indent=1) if args.json else
              f"interval coverage: {c['inside']} of {c['reps']} seeded repetitions inside their 95 % interval ({100 * c['share']:.1f} %, binomial sd {100 * c['sd']:.1f} %)")
        return 0
    if args.search_only:
        out = {"search_cost": search_cost(args.minutes, args.rate)}
        _print_search(out["search_cost"], args.json)
        return 0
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
            from skidsteer.model.measurement.predict import one_step, prepare
            from skidsteer.model.robot import DriveModel
            from skidsteer.model.measurement.compare_interval import log_charge_interval
            from skidsteer.model.measurement.logfit import calibration_record

            prep = prepare(log, res.vehicle)
            t0 = time.perf_counter()
            calibration_record([prep], DriveModel(res.vehicle, res.terrain), res.free, res.fit.covariance)
            t_record = time.perf_counter() - t0
            t0 = time.perf_counter()
            ci = log_charge_interval(prep, one_step(prep, DriveModel(res.vehicle, res.terrain)), DriveModel(res.vehicle, res.terrain), res.uncertainty)
            t_interval = time.perf_counter() - t0
            row = {
                "record_s": t_record, "interval_s": t_interval, "charge_interval_pct": list(ci.interval_pct),
                "seconds": sec, "samples": len(log), "read_s": t_read, "fit_s": t_fit, "fit_nfev": res.fit.nfev,
                "fit_s_per_eval": t_fit / max(res.fit.nfev, 1), "fit_status": res.status,
                "mu": res.fit.values["mu"], "K": res.fit.values["K"], "c_rr": res.fit.values["c_rr"],
            }
            if not args.no_diagnose:
                from skidsteer.model.measurement.diagnose import diagnose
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
    from skidsteer.model.measurement.experiment import design

    t0 = time.perf_counter()
    des = design(DriveModel(v, t), ["mu", "K", "c_rr"], budget_s=120.0)
    out["experiment"] = {"seconds": time.perf_counter() - t0, "budget_s": 120.0, "predicted_stderr": des.stderr, "naive_stderr": des.naive_stderr}
    if args.coverage_reps:
        out["interval_coverage"] = interval_coverage(args.coverage_reps)
    if not args.no_diagnose:
        out["diagnose_exponent"] = float(np.polyfit(n, np.log([r["diagnose_s"] for r in rows]), 1)[0])
    if args.search_cost:
        out["search_cost"] = search_cost(args.minutes, args.rate)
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
        for r in rows:
            print(f"{r['seconds']:7.0f}s: parameter-file record {r['record_s']:.2f} s ({100 * r['record_s'] / r['fit_s']:.0f} % of the fit), "
                  f"charge interval {r['interval_s']:.2f} s ({100 * r['interval_s'] / r['fit_s']:.0f} % of the fit): {r['charge_interval_pct'][1]:.2f} % half-width")
        e = out["experiment"]
        print(f"experiment (120 s drive, mu, K, c_rr): {e['seconds']:.1f} s")
        if "interval_coverage" in out:
            c = out["interval_coverage"]
            print(f"interval coverage: {c['inside']} of {c['reps']} inside ({100 * c['share']:.1f} %; 95 % expected, binomial sd {100 * c['sd']:.1f} %)")
        if "search_cost" in out:
            _print_search(out["search_cost"], False)
    return 0


def search_cost(minutes: float, rate: float) -> list[dict]:
    """``diagnose`` on a ``minutes`` log at ``rate`` Hz with the greedy and the look-ahead
    search, in this process: seconds, ratio, effects added (a clean log, and one with a
    grade and a viscous loss hidden together)."""
    from skidsteer.model.measurement.diagnose import diagnose
    from skidsteer.model.effects import library, parse_effect_specs
    from skidsteer.model.simulate import Noise, write_simulated_log

    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    out = []
    with tempfile.TemporaryDirectory() as d:
        for spec in ("", "grade=1.0,viscous=0.25"):
            print(f"bench_fit: search cost, {minutes * 60:.0f} s log, hidden {spec or 'nothing'} ...", file=sys.stderr)
            effs, vals = parse_effect_specs([spec] if spec else [], library())
            sim = simulate(v, t, random_program(duration=minutes * 60, seed=1), effects=effs, values=vals, rate_hz=rate)
            path = Path(d) / f"search_{len(out)}.csv"
            write_simulated_log(path, sim, Noise.realistic(), seed=1)
            log = read_log(path, vehicle=v)
            row = {"hidden": spec or "none", "samples": len(log)}
            diagnose([log], v, t, library(), max_effects=0)  # untimed: imports and caches, paid by neither mode
            for mode in ("greedy", "lookahead"):
                t0 = time.perf_counter()
                r = diagnose([log], v, t, library(), search=mode)
                row[f"{mode}_s"] = time.perf_counter() - t0
                row[f"{mode}_added"] = list(r.added)
                row[f"{mode}_status"] = str(r.status)
            row["ratio"] = row["lookahead_s"] / row["greedy_s"]
            out.append(row)
    return out


def _print_search(rows: list[dict], as_json: bool) -> None:
    if as_json:
        json.dump({"search_cost": rows}, sys.stdout, indent=2)
        print()
        return
    for r in rows:
        print(f"diagnose search on {r['samples']} samples, hidden {r['hidden']}: greedy {r['greedy_s']:.1f} s ({', '.join(r['greedy_added']) or 'none'}; "
              f"{r['greedy_status']}), look-ahead {r['lookahead_s']:.1f} s ({', '.join(r['lookahead_added']) or 'none'}; {r['lookahead_status']}): "
              f"cost x{r['ratio']:.2f}")


def interval_coverage(reps: int, rho: float = 0.9, sigma: float = 0.3) -> dict:
    """Share of ``reps`` seeded repetitions whose held-out measured charge lies inside its
    95 % interval: one closed-loop 60 s run, first half to fit (mu, c_rr), second half to
    predict, currents = true one-step currents + AR(1) noise (``rho``, ``sigma`` [A])."""
    from scipy.signal import lfilter

    from skidsteer.model.measurement.predict import one_step
    from skidsteer.model.robot import DriveModel
    from skidsteer.model.measurement.compare import compare_log
    from skidsteer.model.simulate import Noise, log_columns

    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    s = simulate(v, t, random_program(duration=60.0, seed=1))
    cols = log_columns(s, Noise(omega=0.01), seed=5)
    with tempfile.TemporaryDirectory() as d:
        log = read_log(write_log(Path(d) / "clean.csv", {k: cols[k] for k in ("t", "omega_l", "omega_r", "i_l", "i_r")}, {}), vehicle=v)
    true = one_step(log, DriveModel(v, t))
    n = len(log)
    halves = []
    for a, b in ((0, n // 2), (n // 2, n)):
        data = {k: np.asarray(x)[a:b].copy() for k, x in log.data.items()}
        for side in ("l", "r"):
            data[f"i_{side}"] = np.nan_to_num(true.channel(f"i_{side}")[a:b])
        halves.append(replace(log, data=data, segments=((0, b - a),), lines=log.lines[a:b]))
    inside = 0
    for seed in range(reps):
        rng = np.random.default_rng(seed)
        logs = []
        for L in halves:
            data = dict(L.data)
            for side in ("l", "r"):
                e = rng.normal(0.0, sigma * np.sqrt(1 - rho * rho), len(L))
                e[0] = rng.normal(0.0, sigma)
                data[f"i_{side}"] = L[f"i_{side}"] + np.r_[e[0], lfilter([1.0], [1.0, -rho], e[1:], zi=[rho * e[0]])[0]]
            logs.append(replace(L, data=data))
        res = fit_logs([logs[0]], v, t, ["mu", "c_rr"], values={"mu": t.mu * 1.1, "c_rr": t.c_rr * 0.9})
        c = compare_log(logs[1], res.vehicle, res.terrain, rollout=False, uncertainty=res.uncertainty)
        lo, hi = c.charge_interval.interval_pct
        inside += lo <= c.measured_vs_predicted_pct <= hi
    share = inside / reps
    return {"reps": reps, "inside": inside, "share": share, "sd": float(np.sqrt(0.95 * 0.05 / reps)), "rho": rho, "sigma_a": sigma}


if __name__ == "__main__":
    sys.exit(main())
