"""Solve times of the velocity-profile optimiser against TOPP-RA.

For N = 100, 200, 400, 1000 nodes on one path (straight, left turn, straight, right turn,
straight; 7.1 m): minimum time and minimum energy with the full motor model, cold (heuristic
initial guess) and warm-started (Ipopt ``warm_start_init_point`` from the solution of a
neighbouring problem: the same path with 3 % tighter turns; and, separately, from the
same problem). TOPP-RA (``toppra``, seidel solver) solves the speed-and-acceleration-only
version of the same path and bounds; for that version the minimum-time NLP is solved too,
so the comparison is on identical problems. All times in one run, reported as ratios.

Verification: every profile is also solved with the dense verification on its path (every
5 mm, exact model) and the refinement it may trigger (``verify_refine``, the default of
``solve_profile``), and without (``verify_refine=False``): ``verify_*`` columns give the
wall time of both and the ratio, and the excess over each limit that the dense check finds
in the unverified solution.

Usage: python benchmarks/bench_profile.py [--json] [--repeat R] [--sizes 100,200,400,1000]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time

import numpy as np

import _checkout  # noqa: F401  (this checkout, not an installed copy)
from skidsteer.model import params as P
from skidsteer.planner.routes.ground_path import GroundPath
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_problem as pq


def make_path(scale: float = 1.0) -> GroundPath:
    r1, r2 = 0.8 / scale, 1.2 / scale
    return from_pieces([1.5, 0.8 * math.pi / 2, 1.0, 1.2 * math.pi / 3, 1.5], [0, 1 / r1, 0, -1 / r2, 0])


def toppra_time(nd: pq.NodeData, a_max: float, d_max: float) -> tuple[float, float]:
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as tc

    s, cap = nd.s, nd.v_wheel_cap
    t0 = time.perf_counter()
    geo = ta.SplineInterpolator(s, s.reshape(-1, 1))
    vel = tc.JointVelocityConstraintVarying(lambda x: np.array([[-np.interp(x, s, cap), np.interp(x, s, cap)]]))
    acc = tc.JointAccelerationConstraint(np.array([[-d_max, a_max]]), discretization_scheme=tc.DiscretizationType.Collocation)
    inst = algo.TOPPRA([vel, acc], geo, gridpoints=s, parametrizer="ParametrizeConstAccel")
    _sdd, sd, _ = inst.compute_parameterization(0.0, 0.0)
    wall = time.perf_counter() - t0
    return float(np.sum(2 * np.diff(s) / (sd[:-1] + sd[1:]))), wall


def best(f, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sizes", default="100,200,400,1000")
    args = ap.parse_args(argv)
    sizes = [int(x) for x in args.sizes.split(",")]
    veh = P.vehicle("pioneer3at")
    big = dataclasses.replace(veh, P_max=1e7, U_max=math.inf, i_max=math.inf, P_total_max=None)
    a_max, d_max = 0.5, 0.8
    path, near = make_path(), make_path(1.03)
    rows = []
    for n in sizes:
        sys.stderr.write(f"N = {n} ...\n")
        row: dict[str, object] = {"N": n}
        # --- speed + acceleration bounds only: our NLP vs TOPP-RA on the same grid
        pb_k = pq.ProfileProblem(path, big, objective="time", nodes=n, accel_max=a_max, decel_max=d_max)
        nd = pq.node_data(pb_k)
        pr.solve_profile(pb_k, verify_refine=False)  # build and cache the NLP (build time reported separately)
        t_ta, wall_ta = min((toppra_time(nd, a_max, d_max) for _ in range(args.repeat)), key=lambda x: x[1])
        w_k, r_k = best(lambda: pr.solve_profile(pb_k, verify_refine=False), args.repeat)
        near_k = pr.solve_profile(dataclasses.replace(pb_k, path=near), verify_refine=False)
        ww_k, rw_k = best(lambda: pr.solve_profile(pb_k, warm=near_k, verify_refine=False), args.repeat)
        row["kinematic"] = {
            "toppra_s": wall_ta,
            "toppra_total_time_s": t_ta,
            "nlp_cold_s": w_k,
            "nlp_warm_neighbour_s": ww_k,
            "nlp_total_time_s": r_k.total_time_s,
            "time_rel_diff": r_k.total_time_s / t_ta - 1,
            "cold_over_toppra": w_k / wall_ta,
            "warm_over_toppra": ww_k / wall_ta,
        }
        # --- full motor model (power, voltage, wheel speed), same acceleration bounds
        for obj in ("time", "energy"):
            pb = pq.ProfileProblem(path, veh, objective=obj, nodes=n, accel_max=a_max, decel_max=d_max)
            first = pr.solve_profile(pb, verify_refine=False)
            cold_s, cold = best(lambda: pr.solve_profile(pb, verify_refine=False), args.repeat)
            nb = pr.solve_profile(dataclasses.replace(pb, path=near), verify_refine=False)
            warm_s, warm = best(lambda: pr.solve_profile(pb, warm=nb, verify_refine=False), args.repeat)
            same_s, same = best(lambda: pr.solve_profile(pb, warm=cold, verify_refine=False), args.repeat)
            pr.solve_profile(pb)  # builds the NLPs of any refined node count
            ver_s, ver = best(lambda: pr.solve_profile(pb), args.repeat)
            unver = pr.verify(cold)
            row[obj] = {
                "cold_s": cold_s,
                "cold_ipopt_s": cold.solve_time_s,
                "cold_main_solve_s": cold.main_solve_time_s if cold.main_solve_time_s is not None else cold.solve_time_s,
                "warm_neighbour_main_solve_s": warm.main_solve_time_s if warm.main_solve_time_s is not None else warm.solve_time_s,
                "cold_iterations": cold.iterations,
                "warm_neighbour_s": warm_s,
                "warm_neighbour_iterations": warm.iterations,
                "warm_same_s": same_s,
                "build_s": first.build_time_s,
                "total_time_s": cold.total_time_s,
                "total_energy_J": cold.total_energy_J,
                "status": cold.status,
                "warm_over_toppra": warm_s / wall_ta,
                "cold_over_toppra": cold_s / wall_ta,
                "verify_s": ver_s,
                "verify_ipopt_s": ver.solve_time_s,
                "verify_check_s": ver.verify_time_s,
                "verify_over_plain": ver_s / cold_s,
                "verify_over_toppra": ver_s / wall_ta,
                "refinements": ver.refinements,
                "nodes_after": ver.n,
                "excess_pct_unverified": {k: v for k, v in unver.max_excess_pct.items() if v is not None},
                "excess_pct_verified": {k: v for k, v in ver.verification.max_excess_pct.items() if v is not None},
            }
        rows.append(row)
    if args.json:
        json.dump({"benchmark": "profile", "rows": rows}, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print("speed+acceleration bounds only (same grid):")
    print(f"{'N':>5} {'TOPP-RA ms':>10} {'NLP cold ms':>11} {'NLP warm ms':>11} {'cold/TOPP':>9} {'warm/TOPP':>9} {'dT rel':>9}")
    for r in rows:
        k = r["kinematic"]
        print(f"{r['N']:>5} {1e3 * k['toppra_s']:10.2f} {1e3 * k['nlp_cold_s']:11.2f} {1e3 * k['nlp_warm_neighbour_s']:11.2f} {k['cold_over_toppra']:9.1f} {k['warm_over_toppra']:9.1f} {k['time_rel_diff']:9.1e}")
    print("full motor model (wall time of solve_profile; no minimum-time pre-solve without a deadline):")
    print(f"{'N':>5} {'obj':>6} {'cold ms':>9} {'(own)':>7} {'iters':>6} {'warm(nb) ms':>11} {'(own)':>7} {'iters':>6} {'warm(same) ms':>13} {'build ms':>9} {'warm/TOPP':>9}")
    for r in rows:
        for obj in ("time", "energy"):
            o = r[obj]
            print(f"{r['N']:>5} {obj:>6} {1e3 * o['cold_s']:9.1f} {1e3 * o['cold_main_solve_s']:7.1f} {o['cold_iterations']:6d} {1e3 * o['warm_neighbour_s']:11.1f} {1e3 * o['warm_neighbour_main_solve_s']:7.1f} {o['warm_neighbour_iterations']:6d} {1e3 * o['warm_same_s']:13.1f} {1e3 * o['build_s']:9.0f} {o['warm_over_toppra']:9.1f}")
    print("verification (dense check every 5 mm with the exact model) and refinement, same runs:")
    print(f"{'N':>5} {'obj':>6} {'plain ms':>9} {'verified ms':>11} {'(check ms)':>10} {'ratio':>6} {'refin.':>6} {'N after':>7} {'/TOPP':>6} {'max excess % before -> after':>30}")
    for r in rows:
        for obj in ("time", "energy"):
            o = r[obj]
            b = max(o["excess_pct_unverified"].get(q, -1e9) for q in ("power", "voltage"))
            a = max(o["excess_pct_verified"].get(q, -1e9) for q in ("power", "voltage"))
            print(f"{r['N']:>5} {obj:>6} {1e3 * o['cold_s']:9.1f} {1e3 * o['verify_s']:11.1f} {1e3 * o['verify_check_s']:10.1f} {o['verify_over_plain']:6.2f} {o['refinements']:6d} {o['nodes_after']:7d} {o['verify_over_toppra']:6.1f} {b:14.3f} -> {a:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
