"""The energy objective against OMPL's path-length objective: same planner, scenario and
time budget.

For each scenario and planner (BIT* and RRT* by default) it plans the shortest route
(OMPL's ``PathLengthOptimizationObjective``) and the energy-optimal route, and reports

- iterations per second of each and their ratio (target: energy keeps >= 0.5 of the
  path-length rate), with the Python callbacks OMPL made per iteration and the time per
  local-planner evaluation, which explain the ratio;
- the solution cost over time (the planner's best cost every ``--dt`` seconds; the
  planners continue their search across the increments);
- the energy saved against the shortest route, both routes re-evaluated with the exact
  model.

PRM* is not benchmarked: ``PRMstar.solve`` deadlocks with a Python objective in the
``ompl`` 2.0.1 wheel (its solution-checking thread waits for the GIL that ``solve`` holds);
``skidsteer plan --planner prmstar`` grows the roadmap on the calling thread instead.
AORRTC ignores the objective (it costs paths with the state space's distance), so it has
no energy run to compare.

``--arena DIR`` also runs OMPL's own ``ompl.tools.Benchmark`` for each scenario and
objective and writes its logs plus ``DIR/planner_arena.db`` (``ompl.tools.readBenchmarkLog``,
as ``ompl_benchmark_statistics`` does), which opens in Planner Arena
(https://plannerarena.org: "Change database" -> upload the .db). Its "best cost" progress
property is the cost over time per run.

``--optimality`` instead measures route quality: per scenario and objective (energy,
time) the state lattice's route (``--planner lattice``, deterministic: the reference) and
each planner's route for seeds 1..``--seeds`` (a scenario ``outdoor:free`` is the map with its
``radii_m`` removed), each judged by its exact re-evaluation, with
``plan``'s default deterministic lattice check after OMPL (``default``), without it
(``ompl``: the sampled route plus its local descent alone) and OMPL's own route (``raw``:
``plan --no-lattice --no-refine``); reported as cost / lattice cost and the spread
(max - min) / min over the seeds.

Iteration rates are per second of the search thread's CPU time (``solve_cpu_s``; the
wall-clock rate is reported too): on a shared machine the wall clock measures the load.

``--alone`` measures OMPL alone as the README's example sets it up (the plug-in's map
checker, motion validator and energy objective on its Dubins space, ``make_planner``'s
settings; no lattice, no local descent): per planner and seed 1..``--seeds``, OMPL's own
route after ``--cpu`` seconds of the search thread's CPU time (the outcome of issue 23:
within 5 % of the lattice route in 5 s on ``outdoor``), costed by the same local planner as
the lattice route, with its cost over CPU time and where the callbacks went. The shipped
``plan`` (OMPL, local descent, lattice check) is ``--optimality``'s ``default``.

``--verification`` measures what the dense verification of every returned route costs:
the outdoor energy route planned with and without it (``solve(verify=False)``: the speeds
from 5 cm samples, as before the verification), alternated ``--runs`` times in one run,
as a ratio of the median plan times.

Usage: python benchmarks/bench_planner.py [--json] [--scenarios outdoor,lab]
       [--planners bitstar,rrtstar] [--time 2] [--dt 0.25] [--seed 1] [--arena DIR] [--runs 3]
       [--optimality [--seeds 3] [--objectives energy,time]] [--verification [--runs 3]]
       [--alone [--cpu 5] [--seeds 3]]
"""

from __future__ import annotations

import argparse
import os
import json
import math
import sys
from pathlib import Path
from typing import Any

import _checkout  # noqa: F401  (this checkout, not an installed copy)
from skidsteer.model import vehicle
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.plan import solve

TARGET_RATIO = 0.5


def _exact_cost(r: Any, objective: str, weight_w: float = 20.0) -> float:
    """The route's objective by its exact re-evaluation (inf: no route)."""
    if not r.ok or r.exact is None:
        return math.inf
    ex = r.exact
    return {"energy": ex.energy_j, "time": ex.time_s, "weighted": ex.energy_j + weight_w * ex.time_s, "length": ex.length_m}[objective]


def _optimality(scenarios: list[str], planners: list[str], objectives: list[str], seeds: int, time_s: float) -> list[dict[str, Any]]:
    from dataclasses import replace

    rows = []
    for name in scenarios:
        # "<map>:free": the map with its radii_m line removed (the planner picks its radii)
        m = load_map(name.split(":")[0])
        if name.endswith(":free"):
            m = replace(m, radii_m=(), arcs=True)
        v = vehicle(m.vehicle_name)
        for objective in objectives:
            print(f"bench_planner: optimality {name} / {objective} / lattice", file=sys.stderr)
            ref = solve(m, v, objective, planner="lattice")
            c_ref = _exact_cost(ref, objective)
            row: dict[str, Any] = {"scenario": name, "objective": objective, "lattice": {"cost": c_ref, "feasible": bool(ref.exact and ref.exact.feasible),
                                                                                     "planning_s": ref.stats.get("planning_s"), "lattice": ref.stats.get("lattice")}, "planners": {}}
            for p in planners:
                # default: plan as shipped (OMPL, local descent, lattice check); ompl: OMPL and
                # its local descent; raw: OMPL's own route (plan --no-lattice --no-refine)
                for mode, check, refine in (("default", True, True), ("ompl", False, True), ("raw", False, False)):
                    costs, froms, feas = [], [], []
                    for seed in range(1, seeds + 1):
                        print(f"bench_planner: optimality {name} / {objective} / {p} / {mode} / seed {seed}", file=sys.stderr)
                        r = solve(m, v, objective, planner=p, time_s=time_s, seed=seed, lattice_check=check, shortcut=refine)
                        costs.append(_exact_cost(r, objective))
                        froms.append(r.stats.get("route_from"))
                        feas.append(bool(r.exact and r.exact.feasible))
                    fin = [c for c in costs if math.isfinite(c)]
                    row["planners"][f"{p}/{mode}"] = {
                        "costs": costs, "route_from": froms, "feasible": feas,
                        "vs_lattice": [c / c_ref if math.isfinite(c_ref) else None for c in costs],
                        "spread_pct": 100 * (max(fin) - min(fin)) / min(fin) if fin else None,
                    }
            rows.append(row)
    return rows


def _print_optimality(rows: list[dict[str, Any]]) -> None:
    for row in rows:
        unit = "J" if row["objective"] == "energy" else "s"
        print(f"{row['scenario']} / {row['objective']}: lattice {row['lattice']['cost']:.4g} {unit} ({row['lattice']['planning_s']:.1f} s)")
        for k, d in row["planners"].items():
            cs = ", ".join(f"{c:.4g}" for c in d["costs"])
            rel = ", ".join(f"{x:.3f}" if x is not None and math.isfinite(x) else "-" for x in d["vs_lattice"])
            sp = f"{d['spread_pct']:.2f} %" if d["spread_pct"] is not None else "-"
            print(f"  {k:18s} seeds: {cs} {unit}; / lattice: {rel}; spread {sp}; from {', '.join(str(f) for f in d['route_from'])}")


def _alone_run(m: Any, local: Any, planner: str, cpu_s: float, seed: int) -> dict[str, Any]:
    """OMPL alone in the README example's setup for ``cpu_s`` seconds of this thread's CPU
    time (solved in 0.25 s increments; the planners continue across them)."""
    import time

    from skidsteer.planner.search import ompl_adapter as oa
    from skidsteer.planner.search.ompl_messages import ompl_log
    from skidsteer.planner.search.plan_ompl import ompl_setup

    s0, g0 = (m.start.x, m.start.y, m.start.heading), (m.goal.x, m.goal.y, m.goal.heading)
    guard = oa.CallbackGuard()
    oa.seed_ompl(seed)
    counter, trace, poses = [0, 0], [], None
    key = oa.planner_key(planner)
    with ompl_log() as log, ompl_setup(m, local, s0, g0, guard, symmetric=key in oa._SYMMETRIC_SPACE) as ss:
        pl = oa.make_planner(key, ss.getSpaceInformation())
        ss.setPlanner(pl)
        ss.setup()
        c0 = time.thread_time()
        while time.thread_time() - c0 < cpu_s and not guard.failed:
            ss.solve(oa.termination(guard, 0.25, None, counter))
            trace.append([time.thread_time() - c0, counter[0], float(pl.bestCost().value())])
        if ss.haveExactSolutionPath():
            poses = [oa.pose_of(s) for s in ss.getSolutionPath().getStates()]
        pl.clear()
        del pl
    del ss
    guard.reraise()
    cost = refined = math.inf
    if poses:
        poses[0], poses[-1] = s0, g0
        cost = sum(local.connect(a, b).cost for a, b in zip(poses, poses[1:]))
        # what the README example returns next: the plug-in's optional local descent
        from skidsteer.planner.search.plan_refine import refine_route

        refined = refine_route(local, poses)[1].cost_after
    return {"seed": seed, "cost": cost, "refined_cost": refined, "vertices": len(poses) if poses else 0, "iterations": counter[0], "cost_trace": trace,
            "callbacks": dict(guard.calls), "local_evaluations": local.evaluations, "ompl_messages": log.to_dict()}


def _alone(scenarios: list[str], planners: list[str], seeds: int, cpu_s: float) -> list[dict[str, Any]]:
    from skidsteer.planner.search.local import LocalPlanner
    from skidsteer.planner.search.plan import arc_model

    rows = []
    for name in scenarios:
        m = load_map(name)
        v = vehicle(m.vehicle_name)
        print(f"bench_planner: alone {name} / lattice", file=sys.stderr)
        ref = solve(m, v, "energy", planner="lattice")
        row: dict[str, Any] = {"scenario": name, "cpu_s": cpu_s, "lattice_cost": ref.planner_cost, "lattice_exact_energy_j": _exact_cost(ref, "energy"), "planners": {}}
        for p in planners:
            runs = []
            for seed in range(1, seeds + 1):
                print(f"bench_planner: alone {name} / {p} / seed {seed}", file=sys.stderr)
                # a fresh local planner per run: no motion cached from an earlier search
                runs.append(_alone_run(m, LocalPlanner(arc_model(v, m), "energy"), p, cpu_s, seed))
            row["planners"][p] = {"runs": runs, "vs_lattice": [r["cost"] / ref.planner_cost for r in runs],
                                  "refined_vs_lattice": [r["refined_cost"] / ref.planner_cost for r in runs]}
        rows.append(row)
    return rows


def _print_alone(rows: list[dict[str, Any]]) -> None:
    for row in rows:
        print(f"{row['scenario']}: OMPL alone, {row['cpu_s']:g} CPU-s, README setup; lattice route {row['lattice_cost']:.1f} J (planner cost)")
        for p, d in row["planners"].items():
            for r, q, qr in zip(d["runs"], d["vs_lattice"], d["refined_vs_lattice"]):
                first = next((t for t, _, c in r["cost_trace"] if math.isfinite(c)), None)
                print(f"  {p:8s} seed {r['seed']}: {r['cost']:.1f} J = {q:.3f} x lattice (after the plug-in's descent {r['refined_cost']:.1f} J = {qr:.3f} x); {r['iterations']} iterations, "
                      f"{r['local_evaluations']} motions evaluated, {r['callbacks']['motionCostHeuristic']} heuristic calls; "
                      f"first route at {first:.2f} CPU-s" if first is not None else f"  {p:8s} seed {r['seed']}: no route")


def _run(m: Any, v: Any, objective: str, planner: str, time_s: float, dt: float, seed: int) -> dict[str, Any]:
    # the OMPL search alone (no lattice check): its iteration rate is what is measured
    r = solve(m, v, objective, planner=planner, time_s=time_s, iterations=10**9, seed=seed, trace_dt=dt, lattice_check=False)
    st = r.stats
    it = max(st["iterations"], 1)
    ev = st["local_evaluations"]
    return {
        "status": r.status,
        "stopped_by": st["stopped_by"],
        "iterations": st["iterations"],
        "solve_s": st["solve_s"],
        "iterations_per_s": st["iterations"] / st["solve_s"] if st["solve_s"] > 0 else math.nan,
        # per second of the search thread's CPU time: on a loaded machine the wall-clock
        # rate measures the load, this one the planner (the ratio is taken on it)
        "solve_cpu_s": st.get("solve_cpu_s"),
        "iterations_per_cpu_s": st["iterations"] / st["solve_cpu_s"] if st.get("solve_cpu_s") else math.nan,
        "callbacks_per_iteration": {k: c / it for k, c in st["callbacks"].items()},
        "local_evaluations": ev,
        "local_evaluation_us": 1e6 * st["local_evaluation_s"] / ev if ev else None,
        "python_share_of_solve": st["local_evaluation_s"] / st["solve_s"] if st["solve_s"] > 0 else None,
        "cost_trace": st.get("cost_trace", []),
        "cost_unit": "m" if objective == "length" else "J",
        "final_cost": st["cost_trace"][-1][2] if st.get("cost_trace") else math.inf,
        "exact_energy_j": r.exact.energy_j if r.exact else None,
        "exact_time_s": r.exact.time_s if r.exact else None,
        "length_m": r.exact.length_m if r.exact else None,
        "ompl_messages": st.get("ompl_messages", {}),
    }


def _explain(L: dict[str, Any], E: dict[str, Any]) -> str:
    """Why the ratio is what it is, from the counts measured in this run."""
    if L["stopped_by"] == "converged":
        return (
            f"not comparable: with path length the planner stopped after {L['iterations']} iterations because its "
            "first solution already costs the heuristic lower bound (the straight Dubins curve is collision-free)"
        )
    mcL = L["callbacks_per_iteration"]["motionCost"] + L["callbacks_per_iteration"]["checkMotion"]
    mcE = E["callbacks_per_iteration"]["motionCost"] + E["callbacks_per_iteration"]["checkMotion"]
    us = E["local_evaluation_us"] or 0.0
    evE = E["local_evaluations"] / max(E["iterations"], 1)
    evL = L["local_evaluations"] / max(L["iterations"], 1)
    return (
        f"per iteration: {evE:.1f} local-planner evaluations with energy ({mcE:.1f} motionCost/checkMotion callbacks) "
        f"against {evL:.1f} with path length ({mcL:.1f} checkMotion; OMPL's own C++ path length costs the rest); "
        f"{us:.0f} us per evaluation (4 candidate radii, ~0.2 m samples); the Python evaluations take "
        f"{100 * (E['python_share_of_solve'] or 0):.0f} % of the energy run's solve time; "
        + _callback_budget(L, E, mcE)
    )


def _callback_budget(L: dict[str, Any], E: dict[str, Any], mcE: float) -> str:
    """The most a Python callback of the energy run may take for the target ratio.

    Even if OMPL's own work per iteration were free, the energy run's iteration (``mcE``
    motionCost/checkMotion callbacks) must take at most ``t_L / TARGET_RATIO``, with ``t_L``
    the path-length run's CPU time per iteration: so each callback at most
    ``t_L / (TARGET_RATIO mcE)``. Measured per callback: the energy run's CPU time per
    iteration over its callbacks (OMPL's own share included, so an upper estimate).
    """
    rL, rE = L["iterations_per_cpu_s"], E["iterations_per_cpu_s"]
    if not (rL > 0 and rE > 0 and mcE > 0):
        return "callback budget: n/a"
    budget_us = 1e6 / (rL * TARGET_RATIO * mcE)
    now_us = 1e6 / (rE * mcE)
    return (f"for the target each callback may take at most {budget_us:.0f} us even with OMPL's own work free "
            f"(now {now_us:.0f} us per callback, OMPL's share included)")


def _arena(scenarios: list[str], planners: list[str], time_s: float, dt: float, runs: int, seed: int, out: Path) -> dict[str, Any]:
    """OMPL's Benchmark per scenario and objective; logs and a Planner Arena database."""
    from ompl import geometric as og
    from ompl import tools as ot

    from skidsteer.planner.search import ompl_adapter as oa
    from skidsteer.planner.search.local import LocalPlanner
    from skidsteer.planner.search.ompl_messages import ompl_log
    from skidsteer.planner.search.plan import arc_model
    from skidsteer.planner.search.plan_ompl import ompl_setup

    out.mkdir(parents=True, exist_ok=True)
    logs = []
    for name in scenarios:
        m = load_map(name)
        v = vehicle(m.vehicle_name)
        s0 = (m.start.x, m.start.y, m.start.heading)
        g0 = (m.goal.x, m.goal.y, m.goal.heading)
        for objective in ("length", "energy"):
            local = LocalPlanner(arc_model(v, m), objective)
            guard = oa.CallbackGuard()
            oa.seed_ompl(seed)
            with ompl_log(), ompl_setup(m, local, s0, g0, guard, symmetric=True) as ss:
                bench = ot.Benchmark(ss, f"{name}-{objective}")
                bench.addExperimentParameter("objective", "STRING", objective)
                for p in planners:
                    bench.addPlanner(getattr(og, oa.PLANNERS[oa.planner_key(p)])(ss.getSpaceInformation()))
                req = ot.Request()
                req.maxTime = time_s
                req.maxMem = 4096.0
                req.runCount = runs
                req.timeBetweenUpdates = dt
                req.displayProgress = False
                req.simplify = False
                # OMPL's Benchmark writes its ompl_vm_*.console files into the working directory
                cwd = os.getcwd()
                os.chdir(out)
                try:
                    bench.benchmark(req)
                finally:
                    os.chdir(cwd)
                path = out / f"{name}_{objective}.log"
                bench.saveResultsToFile(str(path))
                logs.append(str(path))
                bench.clearPlanners()
                del bench
            guard.reraise()
    db = out / "planner_arena.db"
    if db.exists():
        db.unlink()
    ot.readBenchmarkLog(str(db), logs, False)
    ot.computeViews(str(db), False)
    return {"logs": logs, "database": str(db)}


def _verification(scenario: str, objective: str, runs: int, iterations: int) -> dict[str, Any]:
    """Plan time with and without the dense route verification (``solve(verify=...)``), the
    two alternated ``runs`` times in this process on the same seeded, iteration-bounded
    problem (so both plan the same route), and what the verification finds."""
    import statistics
    import time

    m = load_map(scenario)
    v = vehicle(m.vehicle_name)
    kw = dict(seed=1, iterations=iterations, time_s=600.0)
    solve(m, v, objective, **kw)  # warm caches (the fast model's tables, imports)
    t: dict[bool, list[float]] = {True: [], False: []}
    last: dict[bool, Any] = {}
    for _ in range(runs):
        for ver in (False, True):
            t0 = time.perf_counter()
            last[ver] = solve(m, v, objective, verify=ver, **kw)
            t[ver].append(time.perf_counter() - t0)
    on, off = statistics.median(t[True]), statistics.median(t[False])
    r_on, r_off = last[True], last[False]
    return {"scenario": scenario, "objective": objective, "runs": runs, "iterations": iterations,
            "plan_s_with": on, "plan_s_without": off, "ratio": on / off,
            "verified": r_on.verified, "peak_power_w_with": r_on.to_dict(m)["peak_power_w"] if r_on.ok else None,
            "peak_power_w_without_at_5cm": r_off.exact.peak_power_w if r_off.ok else None,
            "energy_j_with": r_on.exact.energy_j if r_on.ok else None, "energy_j_without": r_off.exact.energy_j if r_off.ok else None}


def _rate_rows(scenarios: list[str], planners: list[str], time_s: float, dt: float, seed: int) -> list[dict[str, Any]]:
    """Per scenario and planner: the path-length run, the energy run and their iteration-rate ratio."""
    rows = []
    for name in scenarios:
        m = load_map(name)
        v = vehicle(m.vehicle_name)
        for p in planners:
            print(f"bench_planner: {name} / {p}", file=sys.stderr)
            L = _run(m, v, "length", p, time_s, dt, seed)
            E = _run(m, v, "energy", p, time_s, dt, seed)
            row: dict[str, Any] = {"scenario": name, "planner": p, "runs": {"length": L, "energy": E}}
            comparable = L["stopped_by"] != "converged" and E["stopped_by"] != "converged"
            row["iteration_rate_ratio"] = E["iterations_per_cpu_s"] / L["iterations_per_cpu_s"] if comparable else None
            row["iteration_rate_ratio_wall"] = E["iterations_per_s"] / L["iterations_per_s"] if comparable else None
            row["meets_target"] = None if not comparable else row["iteration_rate_ratio"] >= TARGET_RATIO
            row["explanation"] = _explain(L, E)
            if L["exact_energy_j"] and E["exact_energy_j"]:
                row["energy_saved_vs_shortest_j"] = L["exact_energy_j"] - E["exact_energy_j"]
                row["energy_saved_vs_shortest_pct"] = 100 * (L["exact_energy_j"] - E["exact_energy_j"]) / L["exact_energy_j"]
            rows.append(row)
    return rows


def _print_rates(out: dict[str, Any]) -> None:
    for row in out["results"]:
        print(f"{row['scenario']} / {row['planner']}:")
        for k, r in row["runs"].items():
            if r["status"] != "ok":
                print(f"  {k:6s} {r['iterations_per_s']:7.0f} it/s  {r['status']} ({r['iterations']} iterations)")
                continue
            tr = ", ".join(f"{t:.2f}s:{c:.4g}" for t, _, c in r["cost_trace"][:: max(1, len(r["cost_trace"]) // 4)] if math.isfinite(c))
            print(
                f"  {k:6s} {r['iterations_per_cpu_s']:7.0f} it/CPU-s, {r['iterations_per_s']:7.0f} it/s wall ({r['iterations']} it, stopped by {r['stopped_by']})  "
                f"exact energy {r['exact_energy_j']:.0f} J, length {r['length_m']:.2f} m  cost over time [{r['cost_unit']}]: {tr or 'none'}"
            )
        ratio = row["iteration_rate_ratio"]
        if ratio is None:
            print("  iteration-rate ratio: n/a")
        else:
            print(f"  iteration-rate ratio energy/length: {ratio:.2f} (target >= {TARGET_RATIO}: {'met' if row['meets_target'] else 'NOT met'})")
        if ratio is None or ratio < TARGET_RATIO:
            print(f"  why: {row['explanation']}")
        if "energy_saved_vs_shortest_j" in row:
            print(f"  energy saved vs shortest: {row['energy_saved_vs_shortest_j']:.0f} J ({row['energy_saved_vs_shortest_pct']:.0f} %)")
    if "arena" in out:
        print(f"Planner Arena database: {out['arena']['database']} (open at https://plannerarena.org, or run the plannerarena app locally)")


def _print_verification(row: dict[str, Any]) -> None:
    print(f"{row['scenario']} / {row['objective']}: plan {row['plan_s_with']:.2f} s with the dense verification, {row['plan_s_without']:.2f} s without "
          f"(ratio {row['ratio']:.3f}, median of {row['runs']}); verified {row['verified']['points']} points, "
          f"largest excess {max(row['verified']['max_excess_pct'].values()):+.2f} %")


def _emit(as_json: bool, data: Any, printer: Any, rows: Any = None) -> int:
    """Write ``data`` as JSON, or print ``rows`` (default ``data``) with ``printer``."""
    if as_json:
        json.dump(data, sys.stdout, indent=2, default=float)
        print()
    else:
        printer(data if rows is None else rows)
    return 0


def _args() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--scenarios", default="outdoor,lab")
    ap.add_argument("--planners", default="bitstar,rrtstar")
    ap.add_argument("--time", type=float, default=2.0, help="time budget per route [s]")
    ap.add_argument("--dt", type=float, default=0.25, help="cost-over-time sampling interval [s]")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--arena", default=None, help="directory for OMPL Benchmark logs and the Planner Arena database")
    ap.add_argument("--runs", type=int, default=3, help="runs per planner in the --arena benchmark")
    ap.add_argument("--optimality", action="store_true", help="route quality against the state lattice and the spread over seeds")
    ap.add_argument("--seeds", type=int, default=3, help="--optimality, --alone: seeds 1..N per planner")
    ap.add_argument("--objectives", default="energy,time", help="--optimality: objectives")
    ap.add_argument("--verification", action="store_true", help="plan time with / without the dense route verification (outdoor, energy)")
    ap.add_argument("--alone", action="store_true", help="OMPL alone in the README example's setup against the lattice route")
    ap.add_argument("--cpu", type=float, default=5.0, help="--alone: CPU seconds of search per run")
    return ap.parse_args()


def main() -> int:
    a = _args()
    if a.verification:
        return _emit(a.json, _verification("outdoor", "energy", a.runs, 1500), _print_verification)
    scenarios = [s for s in a.scenarios.split(",") if s]
    planners = [p for p in a.planners.split(",") if p]
    if any(p.lower().startswith("prm") for p in planners):
        print("PRM* is not benchmarked: PRMstar.solve deadlocks with a Python objective in the ompl 2.0.1 wheel", file=sys.stderr)
        planners = [p for p in planners if not p.lower().startswith("prm")]
    if a.alone:
        rows = _alone(scenarios, planners, a.seeds, a.cpu)
        return _emit(a.json, {"alone": rows}, _print_alone, rows)
    if a.optimality:
        rows = _optimality(scenarios, planners, [o for o in a.objectives.split(",") if o], a.seeds, a.time)
        return _emit(a.json, {"time_budget_s": a.time, "optimality": rows}, _print_optimality, rows)
    out: dict[str, Any] = {"time_budget_s": a.time, "dt_s": a.dt, "seed": a.seed, "target_ratio": TARGET_RATIO,
                           "results": _rate_rows(scenarios, planners, a.time, a.dt, a.seed)}
    if a.arena:
        print(f"bench_planner: OMPL Benchmark -> {a.arena}", file=sys.stderr)
        if any(p.lower().startswith("bit") for p in planners):
            print(
                "bench_planner: note: OMPL's Benchmark asks BIT* for its planner data, which BIT* copies into a static set "
                "inside OMPL (BITstar::ImplicitGraph::getGraphAsPlannerData); that keeps one SpaceInformation per "
                "experiment alive until exit, so nanobind reports them as leaked (docs/planner.md)",
                file=sys.stderr,
            )
        out["arena"] = _arena(scenarios, planners, a.time, a.dt, a.runs, a.seed, Path(a.arena))
    return _emit(a.json, out, _print_rates)


if __name__ == "__main__":
    sys.exit(main())
