"""What the one-step model misses on the BorealTC Husky logs: the residual budget by
operating regime, and the plots of docs/measurements.md.

For each terrain the best physical model of the cross-validation (chapter + a no-load
current per motor + the drive reporting current only while motoring) is fitted on all runs;
then every sample is put in one regime:

* ``braking side``: the model says this motor generates (the inner side of a turn);
* ``transient``: |wheel acceleration| > 2 rad/s^2 on either side (starts, stops, command steps);
* ``steady``: the rest.

For each regime: its share of the samples, its share of the squared current residual, and
the pooled fit % the terrain would have if that regime's residual were zero. Also the share
of braking-side samples whose reported current exceeds 3 A (the drive motoring in pulses
while the model says it brakes: the "chatter").

    python3 docs/measurements/husky_missing.py [--data shared/data/borealtc] [--out docs/measurements]
"""

from __future__ import annotations

import argparse
import glob
import json
import os
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
FREE = ("mu", "K", "c_rr", "i_0l", "i_0r", "i_gen")

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(HERE.parents[2] / "shared" / "data" / "borealtc"))
    ap.add_argument("--out", default=str(HERE))
    a = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from skidsteer.model import params as P
    from skidsteer.model.measurement.predict import one_step
    from skidsteer.model.robot import DriveModel
    from skidsteer.model.effects import candidates
    from skidsteer.model.measurement.logfit import fit_logs
    from skidsteer.model.measurement.logs import read_log

    known = candidates()
    nl, mo = known["side-no-load-current"], known["motoring-only-current"]
    v = P.vehicle("husky-a200")
    out = {}
    fig_h, ax_h = plt.subplots(1, 3, figsize=(12, 3.2))
    for j, terr in enumerate(("asphalt", "flooring", "ice")):
        t = P.terrain(terr, vehicle="husky-a200")
        logs = [read_log(f, vehicle=v) for f in sorted(glob.glob(os.path.join(a.data, terr, "run_*.csv")))]
        res = fit_logs(logs, v, t, list(FREE), [nl, mo])
        vals = {k: x for k, x in res.values.items() if k not in P.PARAMETER_SPEC}
        ys, yh, reg, gen_meas = [], [], [], []
        for L, c in zip(logs, res.train):
            m = c.one_step.mask
            raw = one_step(L, DriveModel(res.vehicle, res.terrain, [nl], vals))  # before the report rule
            for s in "lr":
                w = raw.channel(f"omega_{s}")[m]
                gen = raw.channel(f"i_{s}")[m] * w < 0

                acc = np.maximum(np.abs(np.gradient(raw.left.omega, L.t)), np.abs(np.gradient(raw.right.omega, L.t)))[m]
                r = np.where(gen, "braking side", np.where(acc > 2.0, "transient", "steady"))
                ys.append(L[f"i_{s}"][m])
                yh.append(np.abs(c.one_step.channel(f"i_{s}")[m]))
                reg.append(r)
                gen_meas.append(L[f"i_{s}"][m][gen])
        y, yhat, rg = np.concatenate(ys), np.concatenate(yh), np.concatenate(reg)
        e2 = (yhat - y) ** 2
        spread = np.linalg.norm(y - y.mean())
        fit = 100 * (1 - np.sqrt(e2.sum()) / spread)
        rows = {}
        for name in ("steady", "transient", "braking side"):
            s = rg == name
            rows[name] = {
                "samples_pct": 100 * s.mean(),
                "sq_residual_pct": 100 * e2[s].sum() / e2.sum(),
                "fit_pct_if_zero": 100 * (1 - np.sqrt(e2[~s].sum()) / spread),
                "rmse_A": float(np.sqrt(e2[s].mean())) if s.any() else None,
            }
        g = np.concatenate(gen_meas)
        out[terr] = {
            "fit_pct_all_runs": fit, "params": {k: res.fit.params[k].value for k in FREE}, "regimes": rows,
            "braking_side_reported_over_3A_pct": 100 * float(np.mean(g > 3.0)) if g.size else None,
            "braking_side_reported_median_A": float(np.median(g)) if g.size else None,
        }
        ax = ax_h[j]
        ax.hist(g, bins=np.arange(0, 20.5, 0.5), color="C3")
        ax.set_yscale("log")
        ax.set_title(f"{terr}: reported |i| where the model says the motor brakes", fontsize=8)
        ax.set_xlabel("reported current [A]")
    fig_h.tight_layout()
    fig_h.savefig(Path(a.out) / "husky_braking_side_current.png", dpi=110)
    # a turn where the inner (braking) side chatters: asphalt run_01
    L = read_log(os.path.join(a.data, "asphalt", "run_01.csv"), vehicle=v)
    t = P.terrain("asphalt", vehicle="husky-a200")
    logs = [read_log(f, vehicle=v) for f in sorted(glob.glob(os.path.join(a.data, "asphalt", "run_*.csv")))]
    res = fit_logs(logs, v, t, list(FREE), [nl, mo])
    vals = {k: x for k, x in res.values.items() if k not in P.PARAMETER_SPEC}
    p = one_step(L, DriveModel(res.vehicle, res.terrain, [nl, mo], vals))
    raw = one_step(L, DriveModel(res.vehicle, res.terrain, [nl], vals))
    sel = (L.t > 175) & (L.t < 245)
    fig, ax = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
    ax[0].plot(L.t[sel], L["omega_l"][sel], "C0.-", ms=2, lw=0.6, label="omega_l")
    ax[0].plot(L.t[sel], L["omega_r"][sel], "C3.-", ms=2, lw=0.6, label="omega_r")
    ax[0].set_ylabel("rad/s")
    ax[0].legend(fontsize=8)
    for k, s in enumerate("lr"):
        a_ = ax[k + 1]
        a_.plot(L.t[sel], L[f"i_{s}"][sel], "k.-", ms=2, lw=0.5, label=f"i_{s} reported")
        a_.plot(L.t[sel], np.abs(p.channel(f"i_{s}"))[sel], "C1-", lw=1.2, label="one-step, motoring-only report")
        a_.plot(L.t[sel], raw.channel(f"i_{s}")[sel], "C2--", lw=1.0, label="one-step armature current (signed)")
        a_.axhline(0, color="0.5", lw=0.5)
        a_.set_ylabel("A")
        a_.legend(fontsize=7, loc="upper left")
    ax[-1].set_xlabel("t [s]")
    fig.suptitle("asphalt run_01, steady turns: the braking inner motor's reported current (0 A, or pulses to 15 A)", fontsize=9)
    fig.tight_layout()
    fig.savefig(Path(a.out) / "husky_turn_chatter.png", dpi=110)
    Path(a.out, "husky_missing.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))
    return 0

if __name__ == "__main__":
    raise SystemExit(main())
