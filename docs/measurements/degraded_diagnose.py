"""diagnose at a real Husky's data quality against 50 Hz (docs/measurements.md, "Diagnosis
at Husky data quality"): closed-loop Husky runs on asphalt simulated with a hidden effect
(every library effect, none, or a payload put on board half-way: an effect outside the
library), each logged twice:

- ``50hz``: 50 Hz, the practice logs' logger noise, currents, voltages and pose;
- ``husky``: degraded as the BorealTC logs are: 6.49 Hz (154 ms), wheel speeds quantised to
  1/127 m/s, unsigned currents with 0.3 A of noise quantised to 0.01 A, no commands,
  voltages or pose.

Each log is diagnosed with the library's candidates; the verdicts, effects added, their
parameters, the change spans and the candidates the log could not reveal are printed and
written as JSON.

    python3 docs/measurements/degraded_diagnose.py [--json OUT] [--cases a,b] [--seeds 0,1,2]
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
DURATION_S = 240.0
CASES = {
    "clean": "",
    "grade": "grade=1.0",
    "viscous": "viscous=2.0",
    "rolling-speed": "rolling-speed=4.0",
    "load-split": "load-split=0.08",
    "load-transfer": "load-transfer=0.4",
    "winding-temperature": "winding-temperature.wt_k=0.05",
    "regen-efficiency": "regen-efficiency=0.5",
    "no-load-current": "no-load-current=1.5",
    "side-asymmetry": "side-asymmetry=0.3",
    "side-no-load-current": "side-no-load-current.i_0l=1.6,side-no-load-current.i_0r=2.5",
    "motoring-only-current": "motoring-only-current=0.6",
    "both drive effects": "side-no-load-current.i_0l=1.6,side-no-load-current.i_0r=2.5,motoring-only-current=0.6",
    "payload +25 kg from half-way": "",
}


def degraded(sim, vehicle, rng) -> dict:
    """The BorealTC logger's columns of a simulated run."""
    q = 1.0 / 127.0 / vehicle.r  # rad/s per quantum
    cols = {"t": sim.t}
    for s in ("l", "r"):
        w = getattr(sim, f"omega_{s}") + rng.normal(0.0, 0.3 * q, sim.t.size)
        cols[f"omega_{s}"] = np.round(w / q) * q
        i = np.abs(getattr(sim, f"i_{s}") + rng.normal(0.0, 0.3, sim.t.size))
        cols[f"i_{s}"] = np.round(i, 2)
    return cols


def make(name: str, spec: str, d: Path, seed: int = 0, quality: str = "husky"):
    """Simulate case ``name`` and log it at ``quality``; returns (log, vehicle, terrain)."""
    from skidsteer.model import params as P
    from skidsteer.model.effects import library, parse_effect_specs
    from skidsteer.model.measurement.logs import read_log, write_log
    from skidsteer.model.programs import random_program
    from skidsteer.model.simulate import Ground, Noise, simulate, write_simulated_log

    v, t = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    rate = RATE_HZ if quality == "husky" else 50.0
    prog = random_program(duration=DURATION_S, seed=seed + 3, speed_min=0.2, speed_max=0.8, radius_min=0.4, radius_max=20.0)
    effs, vals = parse_effect_specs([spec] if spec else [], library())
    # the grade effect needs a slope: a ramp of 6 % along x (the logged pitch carries it)
    ground = Ground(ramp_x=0.06) if name == "grade" else None
    sim = simulate(v, t, prog, effects=effs, values=vals, rate_hz=rate, ground=ground)
    if name.startswith("payload"):
        heavy = simulate(replace(v, m=v.m + 25.0), t, prog, effects=effs, values=vals, rate_hz=rate)
        after = sim.t >= DURATION_S / 2
        sim = replace(sim, **{k: np.where(after, getattr(heavy, k), getattr(sim, k)) for k in sim.__dataclass_fields__
                              if k != "t" and isinstance(getattr(sim, k), np.ndarray) and getattr(sim, k).shape == sim.t.shape})
    path = d / f"{name.replace(' ', '_')}_{quality}_{seed}.csv"
    if quality == "husky":
        write_log(path, degraded(sim, v, np.random.default_rng(seed)), {"vehicle": "husky-a200", "terrain": "asphalt", "current": "magnitude"})
    else:
        write_simulated_log(path, sim, Noise.realistic(), seed=seed)
    return read_log(path, vehicle=v), v, t


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--qualities", default="50hz,husky")
    a = ap.parse_args(argv)
    from skidsteer.model.measurement.diagnose import diagnose
    from skidsteer.model.effects import library

    out = []
    with tempfile.TemporaryDirectory() as d:
        for name in a.cases.split(","):
            for seed in (int(s) for s in a.seeds.split(",")):
                for quality in a.qualities.split(","):
                    log, v, t = make(name, CASES[name], Path(d), seed, quality)
                    r = diagnose([log], v, t, library())
                    periods = (r.unexplained or {}).get("periods", [])
                    row = {"case": name, "seed": seed, "quality": quality, "status": str(r.status), "added": r.added,
                           "params": {k: p.value for k, p in r.added_params.items()}, "rms_over_noise": r.rms_final,
                           "periods": [{k: p[k] for k in ("start_s", "end_s", "rms", "rms_rest")} for p in periods],
                           "not_revealed": sorted(k for k, x in r.detectability.items() if not x["detectable"]),
                           "ranking": [(c.effect, c.delta_bic) for c in r.ranking[:3]], "messages": r.messages}
                    out.append(row)
                    print(f"{name:28s} s{seed} {quality:6s} {r.status:12s} added {r.added} "
                          f"{ {k: round(x, 3) for k, x in row['params'].items()} } rms {r.rms_final:.2f}x; "
                          f"spans {[(round(p['start_s']), round(p['end_s'])) for p in periods]}; not revealed {row['not_revealed']}",
                          file=sys.stderr, flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
