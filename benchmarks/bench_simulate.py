"""Speed of the closed-loop simulator: seconds per simulated run of a shipped program.

Usage: python benchmarks/bench_simulate.py [--json] [--seconds 120] [--repeat 3]

Times ``simulate`` (1 kHz steps, 50 Hz log) of the shipped ``mixed`` program over
``--seconds`` of simulated time on pioneer3at/vinyl, three ways: the plain plant, with
``viscous`` (a torque hook) and with ``regen-efficiency`` (an electrical hook, the drive's
refreshed map). Best of ``--repeat`` per case; compare trees with ``bench_against.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import _checkout  # noqa: F401  (this checkout, not an installed copy)
from skidsteer.model import terrain, vehicle
from skidsteer.model.effects import candidates, parse_effect_specs
from skidsteer.model.programs import program
from skidsteer.model.simulate import simulate

CASES = {"plain": (), "viscous": ("viscous",), "regen": ("regen-efficiency",)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    v = vehicle("pioneer3at")
    t = terrain("vinyl", vehicle=v)
    prog = program("mixed")
    out: dict[str, float] = {}
    for name, specs in CASES.items():
        effs, vals = parse_effect_specs(specs, candidates())
        best = float("inf")
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            simulate(v, t, prog, effects=effs, values=vals, duration=a.seconds)
            best = min(best, time.perf_counter() - t0)
        out[f"{name}_s"] = best
    if a.json:
        print(json.dumps({"simulated_time": a.seconds, **out}))
    else:
        for k, s in out.items():
            print(f"{k[:-2]:10s} {s:8.3f} s per {a.seconds:g} s simulated")


if __name__ == "__main__":
    main()
