"""Leave-one-run-out check of the prediction intervals and the coverage on the BorealTC
Husky runs (docs/measurements.md, "Intervals and coverage"): for every terrain and run, the
other runs of the terrain calibrate the model (effects chosen once per terrain by
`diagnose`, or given), the held-out run is compared with the 95 % charge interval and the
coverage. A constructed point-turn-heavy run (the tight-turn and turn-in-place stretches of
asphalt run_01) is held out against a calibration on the other asphalt runs. Each fold also
records its fitted values, the training runs' cross-validated charge errors, and the interval
with the run-to-run variance estimated from each training run's own noise (``own_noise``).

    python3 docs/measurements/husky_intervals.py [--effects E1,E2] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DATA = ROOT.parent / "shared" / "data" / "borealtc"
# measure this checkout's code, not an installed copy (the script's folder comes first on
# sys.path, and `skidsteer` would otherwise resolve to site-packages)
sys.path.insert(0, str(ROOT))

DEFAULT_EFFECTS = "side-no-load-current,motoring-only-current"


def turn_heavy_run(src: Path, out: Path, vehicle) -> Path:
    """The stretches of ``src`` where |r_c| < 1 m (turns in place and pivots), with 2 s
    around each, as a log whose time gaps split it into segments."""
    from skidsteer.model.kinematics import commanded_radius
    from skidsteer.model.measurement.logs import read_log, write_log

    L = read_log(src, vehicle=vehicle)
    rc = np.abs(commanded_radius(L["omega_l"], L["omega_r"], vehicle.B))
    moving = (np.abs(L["omega_l"]) + np.abs(L["omega_r"])) > 0.1
    hit = (rc < 1.0) & moving
    keep = np.zeros(len(L), bool)
    for k in np.flatnonzero(hit):
        keep |= np.abs(L.t - L.t[k]) <= 2.0
    cols = {c: L[c][keep] for c in ("t", "omega_l", "omega_r", "i_l", "i_r")}
    return Path(write_log(out, cols, {"vehicle": "husky-a200", "terrain": "asphalt", "current": "magnitude",
                                      "description": f"turn-heavy stretches of {src.name}"}))


DIAGNOSE_FREE: tuple[str, ...] = ()  # chapter symbols diagnose refits (--diagnose-free)


def choose_effects(vehicle, terrain, train):
    """The effects diagnose adds on the training runs (library candidates, the chapter
    symbols ``DIAGNOSE_FREE`` refitted), and the free parameters: mu, K, c_rr and the
    effects' own."""
    from skidsteer.model.measurement.diagnose import diagnose
    from skidsteer.model.effects import library

    lib = library()
    r = diagnose(train, vehicle, terrain, lib, free=DIAGNOSE_FREE)
    effects = [lib[n] for n in r.added]
    return effects, ["mu", "K", "c_rr"] + [k for e in effects for k, p in e.params.items() if p.vary], r.status


def own_noise_uncertainty(res, train, effects, eff_vals, cv_errors):
    """The fit's uncertainty with the run-to-run variance estimated from each training run's
    own noise (``uncertainty.run_variance`` with ``v_i = (q_i T_i + g_i^T C g_i) / Q_i^2``,
    ``q_i`` from that run's residual) instead of the pooled noise density the fit uses for
    every run: the alternative measured in docs/measurements.md."""
    from dataclasses import replace

    from skidsteer.model.measurement.compare_interval import charge_sensitivity, predicted_charge
    from skidsteer.model.measurement.predict import one_step, prepare
    from skidsteer.model.robot import DriveModel
    from skidsteer.model.measurement.uncertainty import charge_residual, long_run_variance, run_variance

    unc = res.uncertainty
    if not cv_errors:
        return unc
    raw = unc.cov * unc.noise.ess_fraction if unc.noise.rho1 > 0 else unc.cov  # the Jacobian's, as the fit weighs runs
    C = np.where(np.isfinite(raw), raw, 0.0)
    v = []
    for L in train:
        prep = prepare(L, res.vehicle)
        pred = one_step(prep, DriveModel(res.vehicle, res.terrain, effects, eff_vals))
        m = pred.mask
        s = charge_residual(pred.left.i[m], pred.right.i[m], L["i_l"][m], L["i_r"][m])
        idx = np.flatnonzero(m)
        cut = np.flatnonzero(np.diff(idx) > 1) + 1
        q, _, _ = long_run_variance(s, prep.weights[m], prep.t[m], list(zip(np.r_[0, cut], np.r_[cut, idx.size])))
        Q = predicted_charge(pred, prep.weights)
        g = charge_sensitivity(prep, DriveModel(res.vehicle, res.terrain, effects, eff_vals), unc.names, unc.cov)
        v.append((q * float(prep.weights[m].sum()) + float(g @ C @ g)) / Q**2)
    tau2 = run_variance(cv_errors, v, cross_validated=True)
    return replace(unc, noise=replace(unc.noise, run_rel_sd=float(np.sqrt(tau2))))


def fold(vehicle, terrain, train, test, effects, free):
    import skidsteer.model.measurement.logfit as LF
    from skidsteer.model.measurement.compare import compare_log

    status = None
    if effects is None:
        effects, free, status = choose_effects(vehicle, terrain, train)

    # record (not change) the training runs' cross-validated charge errors the fit computes
    seen = {}
    orig = LF._cross_validated_charge_errors

    def spy(*a, **k):
        seen["cv"] = orig(*a, **k)
        return seen["cv"]

    LF._cross_validated_charge_errors = spy
    try:
        res = LF.fit_logs(train, vehicle, terrain, free, effects)
    finally:
        LF._cross_validated_charge_errors = orig
    eff_vals = {k: v for k, v in res.values.items() if k not in __import__("skidsteer.model.params", fromlist=["x"]).PARAMETER_SPEC}
    c = compare_log(test, res.vehicle, res.terrain, effects, eff_vals, rollout=False, region=res.region, uncertainty=res.uncertainty)
    own = compare_log(test, res.vehicle, res.terrain, effects, eff_vals, rollout=False, region=res.region,
                      uncertainty=own_noise_uncertainty(res, train, effects, eff_vals, seen.get("cv"))).charge_interval
    ch = c.channels
    return {
        "run": Path(test.path).name,
        "charge_error_pct": c.charge_error_pct,
        "measured_vs_predicted_pct": c.measured_vs_predicted_pct,
        "charge_interval_pct": list(c.charge_interval.interval_pct) if c.charge_interval.interval_pct else None,
        "inside": bool(c.charge_interval.interval_pct and c.charge_interval.interval_pct[0] <= c.measured_vs_predicted_pct <= c.charge_interval.interval_pct[1]),
        "variance_parts_pct": c.charge_interval.parts,
        "sd_pct": c.charge_interval.sd_pct,
        "predicted_c": c.charge_interval.predicted_c,
        "values": {k: float(x) for k, x in res.values.items()},
        "fit_pct": {"i_l": ch["i_l"].fit_pct, "i_r": ch["i_r"].fit_pct},
        "coverage": c.coverage.to_dict(),
        "noise": res.uncertainty.noise.to_dict(),
        "effects": [e.name for e in effects],
        "diagnose_status": status,
        "cv_errors": seen.get("cv"),
        "own_noise": {"charge_interval_pct": list(own.interval_pct) if own.interval_pct else None, "sd_pct": own.sd_pct,
                      "variance_parts_pct": own.parts,
                      "inside": bool(own.interval_pct and own.interval_pct[0] <= c.measured_vs_predicted_pct <= own.interval_pct[1])},
    }


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--effects", default=DEFAULT_EFFECTS, help="effects of every fold, or 'diagnose' to let diagnose choose them on each fold's training runs")
    ap.add_argument("--free", default="mu,K,c_rr,i_0l,i_0r,i_gen")
    ap.add_argument("--terrains", default="asphalt,flooring,ice")
    ap.add_argument("--json", default=None)
    ap.add_argument("--diagnose-free", default="", help="with --effects diagnose: the chapter symbols diagnose refits, e.g. mu,K,c_rr")
    a = ap.parse_args(argv)
    global DIAGNOSE_FREE
    DIAGNOSE_FREE = tuple(x for x in a.diagnose_free.split(",") if x)
    from skidsteer.model import params as P
    from skidsteer.model.measurement.logfit import effects_from_names
    from skidsteer.model.measurement.logs import read_log

    v = P.vehicle("husky-a200")
    effects = None if a.effects == "diagnose" else effects_from_names([e for e in a.effects.split(",") if e])
    free = [f for f in a.free.split(",") if f]
    out = {"effects": a.effects, "free": free, "terrains": {}}
    for ter in a.terrains.split(","):
        t = P.terrain(ter, vehicle="husky-a200")
        files = sorted((DATA / ter).glob("run_*.csv"))
        logs = [read_log(f, vehicle=v) for f in files]
        rows = []
        for k, test in enumerate(logs):
            rows.append(fold(v, t, [L for j, L in enumerate(logs) if j != k], test, effects, free))
            r = rows[-1]
            print(f"{ter} {r['run']}: measured {r['measured_vs_predicted_pct']:+.1f} % in {r['charge_interval_pct']} inside={r['inside']} "
                  f"fit {r['fit_pct']['i_l']:.0f}/{r['fit_pct']['i_r']:.0f} coverage {r['coverage']['outside_pct']:.1f} % {r['coverage']['status']} "
                  f"effects {r['effects']} ({r['diagnose_status']})", file=sys.stderr)
        if ter == "asphalt":
            with tempfile.TemporaryDirectory() as d:
                heavy = read_log(turn_heavy_run(files[1], Path(d) / "asphalt_run_01_turns.csv", v), vehicle=v)
                r = fold(v, t, [L for j, L in enumerate(logs) if j != 1], heavy, effects, free)
            r["run"] = "run_01 turn-heavy stretches (constructed)"
            rows.append(r)
            print(f"{ter} {r['run']}: measured {r['measured_vs_predicted_pct']:+.1f} % in {r['charge_interval_pct']} inside={r['inside']} "
                  f"coverage {r['coverage']['outside_pct']:.1f} % {r['coverage']['status']}", file=sys.stderr)
        out["terrains"][ter] = rows
    allr = [r for rows in out["terrains"].values() for r in rows]
    hw = [0.5 * (r["charge_interval_pct"][1] - r["charge_interval_pct"][0]) for r in allr if r["charge_interval_pct"]]
    out["summary"] = {"runs": len(allr), "inside": sum(r["inside"] for r in allr), "mean_half_width_pct": float(np.mean(hw)) if hw else None,
                      "abs_charge_error_le_5": sum(abs(r["charge_error_pct"]) <= 5 for r in allr)}
    hw2 = [0.5 * (r["own_noise"]["charge_interval_pct"][1] - r["own_noise"]["charge_interval_pct"][0]) for r in allr if r["own_noise"]["charge_interval_pct"]]
    out["summary"]["own_noise"] = {"inside": sum(r["own_noise"]["inside"] for r in allr), "mean_half_width_pct": float(np.mean(hw2)) if hw2 else None}
    print(json.dumps(out["summary"]), file=sys.stderr)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
