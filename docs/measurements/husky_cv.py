"""Leave-one-run-out cross-validation of the model on the BorealTC Husky logs.

For every terrain and every model variant, each run in turn is held out: the free
parameters are fitted (``skidsteer.model.measurement.logfit.fit_logs``, one-step currents, |predicted|
against the unsigned logged currents) on the other runs of that terrain, and the held-out
run is scored: one-step current fit % per side and pooled, and the charge error.

    python3 docs/measurements/husky_cv.py [--data shared/data/borealtc] [--jobs 2] [--out docs/measurements/husky_cv.json]

The table of docs/measurements.md is printed from the JSON written here.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
TERRAINS = ("asphalt", "flooring", "ice")

#: model variants: (effects, free parameters); each adds one piece of physics to the last
VARIANTS = {
    "chapter": ((), ("mu", "K", "c_rr")),
    "+no-load per motor": (("side-no-load-current",), ("mu", "K", "c_rr", "i_0l", "i_0r")),
    "+motoring-only report": (("side-no-load-current", "motoring-only-current"), ("mu", "K", "c_rr", "i_0l", "i_0r", "i_gen")),
    "+alpha free": (("side-no-load-current", "motoring-only-current"), ("mu", "K", "c_rr", "i_0l", "i_0r", "i_gen", "alpha")),
}


def _effects(names):
    from skidsteer.model.effects import candidates

    known = candidates()
    return [known[n] for n in names]


def _pooled(c) -> float:
    m = c.one_step.mask
    y = np.concatenate([c.log[f"i_{s}"][m] for s in "lr"])
    yh = np.concatenate([np.abs(c.one_step.channel(f"i_{s}")[m]) for s in "lr"])
    return float(100 * (1 - np.linalg.norm(yh - y) / np.linalg.norm(y - y.mean())))


def one_fold(job):
    terrain, variant, files, k = job
    from skidsteer.model import params as P
    from skidsteer.model.measurement.logfit import fit_logs
    from skidsteer.model.measurement.logs import read_log

    v, t = P.vehicle("husky-a200"), P.terrain(terrain, vehicle="husky-a200")
    logs = [read_log(f, vehicle=v) for f in files]
    effects, free = VARIANTS[variant]
    t0 = time.perf_counter()
    res = fit_logs([L for j, L in enumerate(logs) if j != k], v, t, list(free), _effects(effects), held_out=[logs[k]])
    c = res.held_out[0]
    return {
        "terrain": terrain, "variant": variant, "held_out": Path(files[k]).name,
        "fit_i_l": c.channels["i_l"].fit_pct, "fit_i_r": c.channels["i_r"].fit_pct, "fit_pooled": _pooled(c),
        "charge_error_pct": c.charge_error_pct, "train_fit_pooled": res.summary()["train_current_fit_pct"],
        "params": {p: res.fit.params[p].value for p in res.free}, "status": res.status,
        "warnings": list(res.fit.warnings), "seconds": time.perf_counter() - t0,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(HERE.parents[2] / "shared" / "data" / "borealtc"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--out", default=str(HERE / "husky_cv.json"))
    a = ap.parse_args(argv)
    jobs = []
    for terr in TERRAINS:
        files = sorted(glob.glob(os.path.join(a.data, terr, "run_*.csv")))
        for var in a.variants.split(","):
            jobs += [(terr, var, files, k) for k in range(len(files))]
    out = []
    with ProcessPoolExecutor(a.jobs) as ex:
        for j, r in enumerate(ex.map(one_fold, jobs)):
            out.append(r)
            print(f"[{j + 1}/{len(jobs)}] {r['terrain']:8s} {r['variant']:24s} {r['held_out']}: fit l {r['fit_i_l']:6.1f} r {r['fit_i_r']:6.1f} "
                  f"pooled {r['fit_pooled']:6.1f} %, charge {r['charge_error_pct']:+6.1f} % ({r['seconds']:.0f} s)", file=sys.stderr, flush=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    print(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
