"""Where the width of the Husky prediction intervals comes from, what drives the held-out
charge errors, and the floor the data impose on an honest 95 % interval
(docs/measurements.md, "What limits the intervals").

Reads the leave-one-run-out results of ``husky_intervals.py`` (its JSON, with each fold's
fitted values) and, for every held-out run, predicts it again with its own fold's values:

1. width: the variance parts (parameters, noise, run-to-run, outside coverage) and the
   Student quantile of each interval;
2. the floor: the half-widths a calibrated interval would need if the run-to-run spread of
   the charge error were known exactly (1.96 x the rms of the other runs' held-out errors),
   and with it estimated from those runs (Student t on n - 1 degrees of freedom), against
   the runs' own errors (no interval can be narrower than mean |error| and still hold them);
3. the held-out charge error of each run split by maneuver and by the motor's role
   (motoring or braking side, from the one-step wheel torques), and per side;
4. the residual's variance density over blocks of 2-40 s (AR(1) would make it flat beyond
   a few samples);
5. the held-out charge error with the derivative filter widened from 5 samples (0.62 s)
   to 1.2 s;
6. whether a relative or an additive run effect describes the errors better (leave-one-run-
   out log-likelihood).

    python3 docs/measurements/husky_interval_budget.py [--intervals husky_intervals.json] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE.parents[1].parent / "shared" / "data" / "borealtc"
MANEUVERS = ("straight", "wide arc", "tight arc", "turn in place")


def floors(errors: dict[str, list[float]]) -> dict:
    """Half-widths [%] of intervals built from the other runs' held-out errors alone."""
    from scipy.stats import t as student

    out, allk, allt, ins_k, ins_t, n = {}, [], [], 0, 0, 0
    for ter, e in errors.items():
        e = np.asarray(e, float)
        hk, ht = [], []
        for k in range(e.size):
            rest = np.delete(e, k)
            rms = math.sqrt(float(np.mean(rest**2)))
            hk.append(1.959964 * rms)
            ht.append(float(student.ppf(0.975, rest.size - 1)) * rms)
            ins_k += abs(e[k]) <= hk[-1]
            ins_t += abs(e[k]) <= ht[-1]
            n += 1
        allk += hk
        allt += ht
        out[ter] = {"mean_abs_error_pct": float(np.mean(np.abs(e))), "rms_error_pct": float(np.sqrt(np.mean(e**2))),
                    "half_width_known_spread_pct": float(np.mean(hk)), "half_width_student_pct": float(np.mean(ht))}
    every = np.concatenate([np.asarray(v, float) for v in errors.values()])
    out["all"] = {"runs": n, "mean_abs_error_pct": float(np.mean(np.abs(every))), "rms_error_pct": float(np.sqrt(np.mean(every**2))),
                  "half_width_known_spread_pct": float(np.mean(allk)), "inside_known_spread": int(ins_k),
                  "half_width_student_pct": float(np.mean(allt)), "inside_student": int(ins_t),
                  # calibrated 95 % intervals hold every one of n independent runs with this probability
                  "p_all_inside_at_95": 0.95**n, "p_at_most_2_outside_at_95": float(sum(math.comb(n, j) * 0.05**j * 0.95 ** (n - j) for j in range(3)))}
    return out


def relative_or_additive(runs: dict) -> dict:
    """Leave-one-run-out log-likelihood (normal) of the held-out charge errors under a
    relative run effect (sd of the error fraction) and an additive one (sd of the mean
    current offset [A], divided by the run's mean current), each spread from the other runs
    of the terrain, summed over all runs."""
    from scipy.stats import norm

    out = {}
    for model in ("relative", "additive"):
        ll = 0.0
        for ter in {k.split("/")[0] for k in runs}:
            rs = [r for k, r in runs.items() if k.startswith(ter + "/")]
            e = np.array([r["error_pct"] / 100 for r in rs])
            i = np.array([r["mean_current_a"] for r in rs])
            for k in range(e.size):
                rest = np.delete(np.arange(e.size), k)
                sd = math.sqrt(np.mean(e[rest] ** 2)) if model == "relative" else math.sqrt(np.mean((e[rest] * i[rest]) ** 2)) / i[k]
                ll += float(norm.logpdf(e[k], 0.0, sd))
        out[model] = ll
    return out


def block_density(s: np.ndarray, w: np.ndarray, t: np.ndarray, block_s: float) -> float:
    """Variance of the residual's sums over blocks of ``block_s`` per second [A^2 s] (nan
    with fewer than 4 full blocks)."""
    k = np.floor((t - t[0]) / block_s).astype(int)
    sums = np.bincount(k, weights=w * (s - s.mean()))
    lens = np.bincount(k, weights=w)
    ok = lens > 0.5 * block_s
    return float(np.sum(sums[ok] ** 2) / np.sum(lens[ok])) if ok.sum() >= 4 else math.nan


def run_budget(path: Path, vehicle, terrain, effects, values: dict, filt=None) -> dict:
    """The held-out charge error of one run [% of the predicted charge, measured minus
    predicted] split by maneuver, by motor role and by side; the residual's block densities."""
    from skidsteer.model import params as P
    from skidsteer.model.measurement.compare_interval import log_features
    from skidsteer.model.measurement.logs import read_log
    from skidsteer.model.measurement.predict import one_step, prepare
    from skidsteer.model.robot import DriveModel
    from skidsteer.model.measurement.signals import DerivativeFilter

    veh, ter = P.with_values(vehicle, terrain, {k: x for k, x in values.items() if k in P.PARAMETER_SPEC})
    ev = {k: x for k, x in values.items() if k not in P.PARAMETER_SPEC}
    L = read_log(path, vehicle=vehicle)
    prep = prepare(L, veh, filt=filt or DerivativeFilter())
    pr = one_step(prep, DriveModel(veh, ter, effects, ev))
    m = pr.mask
    w = prep.weights[m]
    rl = np.abs(L["i_l"][m]) - np.abs(pr.left.i[m])
    rr = np.abs(L["i_r"][m]) - np.abs(pr.right.i[m])
    Qh = float(np.sum(w * (np.abs(pr.left.i[m]) + np.abs(pr.right.i[m]))))
    pct = lambda x: 100.0 * float(x) / Qh  # noqa: E731
    F = log_features(prep, pr, veh)
    bl = np.isin(F["braking"], ["left motor", "both"])
    br = np.isin(F["braking"], ["right motor", "both"])
    out = {"error_pct": pct(np.sum(w * (rl + rr))), "duration_s": float(w.sum()), "mean_current_a": Qh / float(w.sum()),
           "mean_speed_m_s": float(np.sum(w * np.abs(veh.r * (prep.omega_l[m] + prep.omega_r[m]) / 2)) / w.sum()),
           "by_side_pct": {"left": pct(np.sum(w * rl)), "right": pct(np.sum(w * rr))},
           "by_role_pct": {"braking side": pct(np.sum(w[bl] * rl[bl]) + np.sum(w[br] * rr[br])),
                           "motoring side": pct(np.sum(w[~bl] * rl[~bl]) + np.sum(w[~br] * rr[~br]))},
           "by_maneuver": {}}
    for lab in MANEUVERS:
        sel = F["maneuver"] == lab
        if w[sel].sum() > 0:
            out["by_maneuver"][lab] = {"time_pct": 100.0 * float(w[sel].sum() / w.sum()), "error_pct": pct(np.sum(w[sel] * (rl[sel] + rr[sel]))),
                                       "mean_residual_a": float(np.sum(w[sel] * (rl[sel] + rr[sel])) / w[sel].sum())}
    s = rl + rr
    out["block_density_a2s"] = {f"{b:g} s": block_density(s, w, prep.t[m], b) for b in (2.0, 5.0, 10.0, 20.0, 40.0)}
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--intervals", default=str(HERE / "husky_intervals.json"))
    ap.add_argument("--json", default=str(HERE / "husky_interval_budget.json"))
    a = ap.parse_args(argv)
    from skidsteer.model import params as P
    from skidsteer.model.measurement.logfit import effects_from_names
    from skidsteer.model.measurement.signals import DerivativeFilter

    res = json.loads(Path(a.intervals).read_text())
    v = P.vehicle("husky-a200")
    out: dict = {"source": Path(a.intervals).name, "width": {}, "runs": {}}
    errors: dict[str, list[float]] = {}
    for ter, rows in res["terrains"].items():
        t = P.terrain(ter, vehicle="husky-a200")
        shared = [r for r in rows if r["run"].endswith(".csv")]
        errors[ter] = [r["measured_vs_predicted_pct"] for r in shared]
        parts = {k: float(np.mean([r["variance_parts_pct"].get(k, 0.0) for r in rows])) for k in rows[0]["variance_parts_pct"]}
        hw = [0.5 * (r["charge_interval_pct"][1] - r["charge_interval_pct"][0]) for r in rows]
        quant = [h / r["sd_pct"] for h, r in zip(hw, rows) if r.get("sd_pct")]
        out["width"][ter] = {"mean_half_width_pct": float(np.mean(hw)), "mean_variance_parts_pct": parts,
                             "quantile": [float(min(quant)), float(max(quant))] if quant else None,
                             "run_rel_sd_pct": [100 * r["noise"]["run_rel_sd"] for r in rows]}
        for r in shared:
            eff = effects_from_names(r["effects"])
            b = run_budget(DATA / ter / r["run"], v, t, eff, r["values"])
            b["error_pct_filter_1.2s"] = run_budget(DATA / ter / r["run"], v, t, eff, r["values"], DerivativeFilter(window_s=1.2))["error_pct"]
            out["runs"][f"{ter}/{r['run']}"] = b
            print(f"{ter} {r['run']}: held-out {b['error_pct']:+.1f} % (filter 1.2 s {b['error_pct_filter_1.2s']:+.1f} %); motoring side "
                  f"{b['by_role_pct']['motoring side']:+.1f}, braking side {b['by_role_pct']['braking side']:+.1f}; "
                  + ", ".join(f"{k} {d['time_pct']:.0f} % of time {d['error_pct']:+.1f} % ({d['mean_residual_a']:+.2f} A)" for k, d in b["by_maneuver"].items()),
                  file=sys.stderr)
    out["floor"] = floors(errors)
    out["run_effect_loglik"] = relative_or_additive(out["runs"])
    print(json.dumps(out["floor"]["all"]), file=sys.stderr)
    Path(a.json).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
