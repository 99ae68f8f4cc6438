"""diagnose at a real Husky's data quality (docs/measurements.md, "Diagnosis at Husky data
quality"): closed-loop Husky runs on asphalt simulated with a hidden effect, then degraded
as the BorealTC logs are: 6.49 Hz (154 ms), wheel speeds quantised to 1/127 m/s, unsigned
currents quantised to 0.01 A, no commands, voltages or pose. Each is diagnosed with the
library; the verdicts are printed and written as JSON.

    python3 docs/measurements/degraded_diagnose.py [--json OUT] [--cases a,b]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

RATE_HZ = 1000.0 / 154.0
CASES = {
    "clean": "",
    "side-no-load-current": "side-no-load-current.i_0l=1.6,side-no-load-current.i_0r=2.5",
    "motoring-only-current": "motoring-only-current=0.6",
    "both drive effects": "side-no-load-current.i_0l=1.6,side-no-load-current.i_0r=2.5,motoring-only-current=0.6",
    "viscous": "viscous=2.0",
    "payload +25 kg after half the run": "",
}


def degraded(sim, vehicle, rng) -> dict:
    q = 1.0 / 127.0 / vehicle.r  # rad/s per quantum
    cols = {"t": sim.t}
    for s in ("l", "r"):
        w = getattr(sim, f"omega_{s}") + rng.normal(0.0, 0.3 * q, sim.t.size)
        cols[f"omega_{s}"] = np.round(w / q) * q
        i = np.abs(getattr(sim, f"i_{s}") + rng.normal(0.0, 0.3, sim.t.size))
        cols[f"i_{s}"] = np.round(i, 2)
    return cols


def make(name: str, spec: str, d: Path, seed: int = 0):
    from skidsteer.model import params as P
    from skidsteer.model.effects import library, parse_effect_specs
    from skidsteer.model.logs import read_log, write_log
    from skidsteer.model.programs import random_program
    from skidsteer.model.simulate import simulate

    v, t = P.vehicle("husky-a200"), P.terrain("asphalt")
    prog = random_program(duration=240.0, seed=seed + 3, speed_min=0.2, speed_max=0.8, radius_min=0.4, radius_max=20.0)
    effs, vals = parse_effect_specs([spec] if spec else [], library())
    sim = simulate(v, t, prog, effects=effs, values=vals, rate_hz=RATE_HZ)
    if name.startswith("payload"):
        heavy = simulate(replace(v, m=v.m + 25.0), t, prog, effects=effs, values=vals, rate_hz=RATE_HZ)
        half = sim.t >= sim.t[-1] / 2
        sim = replace(sim, **{k: np.where(half, getattr(heavy, k), getattr(sim, k)) for k in ("omega_l", "omega_r", "i_l", "i_r")})
    cols = degraded(sim, v, np.random.default_rng(seed))
    path = write_log(d / f"{name.replace(' ', '_')}.csv", cols, {"vehicle": "husky-a200", "terrain": "asphalt", "current": "magnitude"})
    return read_log(path, vehicle=v), v, t


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    ap.add_argument("--cases", default=",".join(CASES))
    a = ap.parse_args(argv)
    from skidsteer.model.diagnose import diagnose
    from skidsteer.model.effects import library

    out = {}
    with tempfile.TemporaryDirectory() as d:
        for name in a.cases.split(","):
            log, v, t = make(name, CASES[name], Path(d))
            r = diagnose([log], v, t, library())
            out[name] = {"status": r.status, "added": r.added, "params": {k: p.value for k, p in r.added_params.items()},
                         "rms_over_noise": r.rms_final, "windows": (r.unexplained or {}).get("windows", []),
                         "ranking": [(c.effect, c.delta_bic) for c in r.ranking[:4]], "messages": r.messages}
            print(f"{name}: {r.status}, added {r.added} {out[name]['params']}, rms {r.rms_final:.2f}x; "
                  f"windows {[(round(w['start_s']), round(w['end_s'])) for w in out[name]['windows']]}", file=sys.stderr)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
