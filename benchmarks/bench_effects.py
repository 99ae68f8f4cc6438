"""Planning with the calibrated robot's effects against the chapter's model, in one run.

The Husky's asphalt calibration of the README's recipe (``fit run_00..02 --effects
regen-efficiency,side-no-load-current``; its values below, rounded) is planned on the
outdoor map with and without its effects: the same planner, seed and time budget, the OMPL
search alone (no lattice check). Reported per model: the edge tables' build time (with
effects the tables hold each row's energy on a grid of speeds), the iteration rate of the
energy objective and its ratio (with effects / without; target >= 0.5), and the time of the
final exact speed assignment and re-evaluation.

Usage: python benchmarks/bench_effects.py [--json] [--scenario outdoor] [--planner bitstar] [--time 2] [--seed 1]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

import _checkout  # noqa: F401  (this checkout, not an installed copy)
from skidsteer.model import params as P
from skidsteer.model.effects import library
from skidsteer.model.robot import RobotModel
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map, map_with_values
from skidsteer.planner.search.plan import arc_model, solve

TARGET_RATIO = 0.5
#: the README recipe's Husky asphalt fit (robot.toml), rounded
FIT = {"mu": 0.858, "K": 0.00349, "c_rr": 0.0}
EFFECTS = {"regen-efficiency": {"eta_gen": 0.52}, "side-no-load-current": {"i_0l": 1.83, "i_0r": 2.48}}


def _robot(tmap: Any, veh: Any) -> RobotModel:
    lib = library()
    values = {k: v for d in EFFECTS.values() for k, v in d.items()}
    return RobotModel(veh, {t.name: t for t in tmap.terrains}, tuple(lib[n] for n in EFFECTS), values, ("asphalt",))


def _run(tmap: Any, veh: Any, robot: Any, planner: str, time_s: float, seed: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    LocalPlanner(arc_model(veh, tmap, robot), "energy")  # the tables (cached model, fresh tables)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = solve(tmap, veh, "energy", planner=planner, time_s=time_s, iterations=10**9, seed=seed, lattice_check=False, robot=robot)
    total_s = time.perf_counter() - t0
    st = r.stats
    return {"status": str(r.status), "tables_s": build_s, "iterations": st["iterations"], "solve_s": st["solve_s"],
            "iterations_per_s": st["iterations"] / st["solve_s"] if st["solve_s"] > 0 else math.nan,
            "local_evaluation_us": 1e6 * st["local_evaluation_s"] / st["local_evaluations"] if st["local_evaluations"] else None,
            "total_s": total_s, "energy_j": r.exact.energy_j if r.exact else None, "time_s": r.exact.time_s if r.exact else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--scenario", default="outdoor")
    ap.add_argument("--planner", default="bitstar")
    ap.add_argument("--time", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    tmap0 = load_map(a.scenario)
    veh = P.vehicle("husky-a200")
    tmap, veh = map_with_values(tmap0, veh, FIT, "asphalt" if "asphalt" in [t.name for t in tmap0.terrains] else tmap0.terrains[0].name)
    plain = _run(tmap, veh, None, a.planner, a.time, a.seed)
    fx = _run(tmap, veh, _robot(tmap, veh), a.planner, a.time, a.seed)
    ratio = fx["iterations_per_s"] / plain["iterations_per_s"]
    out = {"scenario": a.scenario, "planner": a.planner, "effects": EFFECTS, "without": plain, "with": fx,
           "iteration_rate_ratio": ratio, "target": TARGET_RATIO, "meets_target": ratio >= TARGET_RATIO}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    for k, d in (("without effects", plain), ("with effects", fx)):
        print(f"{k:16s} tables {d['tables_s']:.2f} s, {d['iterations_per_s']:.0f} it/s ({d['iterations']} it), "
              f"{d['local_evaluation_us']:.0f} us per local evaluation, whole plan {d['total_s']:.1f} s, route {d['energy_j']:.0f} J in {d['time_s']:.1f} s")
    print(f"iteration-rate ratio with/without effects: {ratio:.2f} (target >= {TARGET_RATIO}: {'met' if out['meets_target'] else 'NOT met'})")


if __name__ == "__main__":
    main()
