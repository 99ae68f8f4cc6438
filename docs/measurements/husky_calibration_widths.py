"""The interval widths the kept-aside check will see: each terrain calibrated on ALL its
shared runs (as the check does; the leave-one-out of ``husky_intervals.py`` calibrates on
one run fewer), and the 95 % charge interval each shared run's driving would get. These
runs are in the calibration, so whether they are inside says nothing; the widths are what
a new run with the same driving gets (docs/measurements.md, "What limits the intervals").

    python3 docs/measurements/husky_calibration_widths.py [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE.parents[1].parent / "shared" / "data" / "borealtc"
EFFECTS = "side-no-load-current,motoring-only-current"
sys.path.insert(0, str(HERE.parents[1]))  # measure this checkout, not an installed copy
FREE = ["mu", "K", "c_rr", "i_0l", "i_0r", "i_gen"]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=str(HERE / "husky_calibration_widths.json"))
    a = ap.parse_args(argv)
    from skidsteer.model import params as P
    from skidsteer.model.measurement.compare import compare_log
    from skidsteer.model.measurement.logfit import effects_from_names, fit_logs
    from skidsteer.model.measurement.logs import read_log

    v = P.vehicle("husky-a200")
    effects = effects_from_names(EFFECTS.split(","))
    out: dict = {"effects": EFFECTS, "free": FREE, "terrains": {}}
    for ter in ("asphalt", "flooring", "ice"):
        files = sorted((DATA / ter).glob("run_*.csv"))
        logs = [read_log(f, vehicle=v) for f in files]
        res = fit_logs(logs, v, P.terrain(ter, vehicle="husky-a200"), FREE, effects)
        ev = {k: x for k, x in res.values.items() if k not in P.PARAMETER_SPEC}
        rows = []
        for f, L in zip(files, logs):
            ci = compare_log(L, res.vehicle, res.terrain, effects, ev, rollout=False, region=res.region, uncertainty=res.uncertainty).charge_interval
            rows.append({"run": f.name, "half_width_pct": ci.interval_pct[1] if ci.interval_pct else None, "variance_parts_pct": ci.parts})
        n = res.uncertainty.noise
        hw = [r["half_width_pct"] for r in rows if r["half_width_pct"] is not None]
        out["terrains"][ter] = {"runs": rows, "n_runs": n.n_runs, "run_rel_sd_pct": 100 * n.run_rel_sd, "q_a2s": n.q_a2s,
                                "mean_half_width_pct": float(np.mean(hw)) if hw else None}
        print(f"{ter}: {n.n_runs} runs, run-to-run sd {100 * n.run_rel_sd:.1f} %, q {n.q_a2s:.2f} A^2 s; half-widths "
              + ", ".join(f"{r['run'][:-4]} {r['half_width_pct']:.1f}" for r in rows), file=sys.stderr)
    allhw = [r["half_width_pct"] for t in out["terrains"].values() for r in t["runs"] if r["half_width_pct"] is not None]
    out["mean_half_width_pct"] = float(np.mean(allhw))
    print(f"mean half-width {out['mean_half_width_pct']:.1f} %", file=sys.stderr)
    Path(a.json).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
