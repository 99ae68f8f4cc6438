"""Energy objective vs OMPL's path-length objective: same planner, scenario and time budget.

Prints iterations per second of each and their ratio, the final cost, and the energy of the
energy-optimal route against the shortest route (both re-evaluated with the exact model).
Usage: python benchmarks/bench_planner.py [--json] [--planner bitstar] [--scenario outdoor] [--time 2]
"""

import argparse
import json
import sys

from skidsteer.model import vehicle
from skidsteer.planner.maps import load_map
from skidsteer.planner.plan import solve


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--planner", default="bitstar")
    ap.add_argument("--scenario", default="outdoor")
    ap.add_argument("--time", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    m = load_map(a.scenario)
    v = vehicle(m.vehicle_name)
    out = {"planner": a.planner, "scenario": a.scenario, "time_budget_s": a.time, "runs": {}}
    for obj in ("length", "energy"):
        r = solve(m, v, obj, planner=a.planner, time_s=a.time, iterations=10**9, seed=a.seed)
        st = r.stats
        out["runs"][obj] = {
            "status": r.status,
            "iterations": st["iterations"],
            "iterations_per_s": st["iterations"] / st["planning_s"],
            "local_evaluations": st["local_evaluations"],
            "exact_energy_j": r.exact.energy_j if r.exact else None,
            "exact_time_s": r.exact.time_s if r.exact else None,
            "length_m": r.exact.length_m if r.exact else None,
        }
    L, E = out["runs"]["length"], out["runs"]["energy"]
    out["iteration_rate_ratio"] = E["iterations_per_s"] / L["iterations_per_s"]
    if L["exact_energy_j"] and E["exact_energy_j"]:
        out["energy_saved_vs_shortest_j"] = L["exact_energy_j"] - E["exact_energy_j"]
        out["energy_saved_vs_shortest_pct"] = 100 * (L["exact_energy_j"] - E["exact_energy_j"]) / L["exact_energy_j"]
    if a.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        for k, r in out["runs"].items():
            if r["status"] != "ok":
                print(f"{k:7s} {r['iterations_per_s']:8.0f} it/s  {r['status']}")
                continue
            print(f"{k:7s} {r['iterations_per_s']:8.0f} it/s  energy {r['exact_energy_j']:.0f} J  length {r['length_m']:.2f} m")
        print(f"iteration-rate ratio energy/length: {out['iteration_rate_ratio']:.2f} (target >= 0.5)")
        if "energy_saved_vs_shortest_j" in out:
            print(f"energy saved vs shortest: {out['energy_saved_vs_shortest_j']:.0f} J ({out['energy_saved_vs_shortest_pct']:.0f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
