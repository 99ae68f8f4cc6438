"""Speed of the exact model and of the fast path, measured as ratios in one run.

Usage: python benchmarks/bench_model.py [--json] [--points N]

Prints exact-model operating points per second (vectorised numpy, one core), fast-path
points per second (vectorised) and per single Python call, the fast path's max relative
error against the exact model over the envelope, and the ratio fast/exact.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the targets are stated

import numpy as np

import _checkout  # noqa: F401  (this checkout, not an installed copy)
from skidsteer.model import terrain, vehicle
from skidsteer.model.dynamics import resistance_torques
from skidsteer.model.fastpath import FastModel
from skidsteer.model.kinematics import commanded_wheel_speeds


def best_of(f, repeat: int = 3) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--vehicle", default="pioneer3at")
    ap.add_argument("--terrain", default="vinyl")
    a = ap.parse_args()
    v = vehicle(a.vehicle)
    t = terrain(a.terrain, vehicle=v)
    rng = np.random.default_rng(0)
    n = a.points
    speed = rng.uniform(0.05, v.v_max, n)
    radius = rng.choice([-1.0, 1.0], n) * 10 ** rng.uniform(-0.7, 4, n)
    wl, wr = commanded_wheel_speeds(speed, radius, v.r, v.B)

    t_exact = best_of(lambda: resistance_torques(wl, wr, v, t))
    t_build0 = time.perf_counter()
    fm = FastModel.build(v, t)
    t_build = time.perf_counter() - t_build0
    t_fast = best_of(lambda: fm.resistance(wl, wr), 5)
    m = 20_000
    curv = 1.0 / radius[:m]
    sp = speed[:m]

    def single() -> None:
        f = fm.arc_scalar
        for k in range(m):
            f(sp[k], curv[k], 0.0)

    t_single = best_of(single, 3) / m
    res = {
        "points": n,
        "exact_points_per_s": n / t_exact,
        "fast_points_per_s": n / t_fast,
        "fast_single_call_us": t_single * 1e6,
        "fast_max_rel_error": fm.max_rel_error,
        "fast_max_abs_error_nm": fm.max_abs_error,
        "fast_build_s": t_build,
        "ratio_fast_over_exact": (n / t_fast) / (n / t_exact),
        "targets": {"exact_points_per_s": 1e5, "fast_single_call_us": 5.0, "fast_max_rel_error": 5e-3},
    }
    res["targets_met"] = bool(
        res["exact_points_per_s"] >= 1e5 and res["fast_single_call_us"] <= 5.0 and res["fast_max_rel_error"] <= 5e-3
    )
    if a.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"exact model (vectorised)   {res['exact_points_per_s']:12.4g} points/s   (target >= 1e5)")
        print(f"fast path (vectorised)     {res['fast_points_per_s']:12.4g} points/s")
        print(f"fast path single call      {res['fast_single_call_us']:12.3g} us       (target <= 5 us)")
        print(f"fast path max rel error    {res['fast_max_rel_error']:12.3g}          (target <= 0.5 %)")
        print(f"fast / exact               {res['ratio_fast_over_exact']:12.4g} x")
        print(f"fast path build            {res['fast_build_s']:12.3g} s")


if __name__ == "__main__":
    main()
