"""Running one sweep task: one library call per task kind (``planner.plan.solve``,
``planner.profile_drive.profile_route`` / ``solve_profile``, ``model.feasibility.check_arc``,
``model.logfit.fit_logs``, ``model.compare.compare_log``) made by :func:`run_task` from the
task's plain inputs, so a worker on any machine with skidsteer installed can run it.

Each runner imports the library it calls when it runs: a worker loads OMPL, CasADi or
SciPy only for the task kinds that need them.
"""

from __future__ import annotations

import os
import socket
import time
from dataclasses import replace
from typing import Any, Callable, Mapping

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log, read_log_meta
from skidsteer.model.reporting import jsonable
from skidsteer.planner.world.maps import load_map, map_with_values

def _plan_model(inp: Mapping[str, Any]) -> tuple[Any, P.Vehicle]:
    from skidsteer.model.robot_files import params_vehicle

    tmap = load_map(inp.get("map") or "outdoor", vehicle=inp.get("vehicle"))
    # a parameter file names its vehicle: the map's terrains take that vehicle's values
    vname, _ = params_vehicle(inp.get("vehicle"), inp.get("params"), tmap.vehicle_name)
    if inp.get("vehicle") is None and vname != tmap.vehicle_name:
        tmap = load_map(inp.get("map") or "outdoor", vehicle=vname)
    veh = P.vehicle(vname)
    vals = inp.get("values")
    if vals is None and inp.get("params"):
        vals = {k: p.value for k, p in PF.load_params_file(inp["params"]).items()}
    if vals:
        terr = inp.get("params_terrain") or (PF.params_file_terrain(inp["params"]) if inp.get("params") else None)
        tmap, veh = map_with_values(tmap, veh, vals, terr)
    return tmap, veh


def _plan_robot(inp: Mapping[str, Any], tmap: Any, veh: P.Vehicle) -> Any:
    """The calibrated robot of a task's parameter file on its map (``assessment.robot_for_map``:
    the file's effects that draw power, with its values and any sampled effect ``values``),
    as ``skidsteer plan --params`` plans with it; None without a file."""
    if not inp.get("params"):
        return None
    from skidsteer.planner.routes.calibrated_map import robot_for_map

    terr = inp.get("params_terrain") or PF.params_file_terrain(inp["params"])
    robot = robot_for_map(inp["params"], tmap, veh, terr)
    sampled = {k: float(v) for k, v in (inp.get("values") or {}).items() if k in robot.values}
    return replace(robot, values={**robot.values, **sampled}) if sampled else robot


def _run_plan(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.planner.search.plan import solve

    tmap, veh = _plan_model(inp)
    mem0 = _rss_mb()
    r = solve(tmap, veh, inp.get("objective", "energy"), planner=inp.get("planner", "bitstar"), weight_w=inp.get("weight_w", 20.0),
              speed_mps=inp.get("speed_mps"), time_s=inp.get("time_s", 2.0), iterations=inp.get("iterations"), seed=inp.get("seed", 1),
              trace_dt=inp.get("trace_dt"), lattice_check=inp.get("lattice_check", True), robot=_plan_robot(inp, tmap, veh))
    st = r.stats
    ex = r.exact
    trace = st.get("cost_trace") or []
    figures = {
        "energy_j": ex.energy_j if ex else None, "time_s": ex.time_s if ex else None, "length_m": ex.length_m if ex else None,
        "feasible": bool(ex.feasible) if ex else None, "planner_cost": r.planner_cost if r.ok else None,
        "iterations": st.get("iterations"), "stopped_by": st.get("stopped_by"),
        "final_trace_cost": trace[-1][2] if trace else None,
        # OMPL's own answer (before the refinement and the lattice check): found or not, its cost
        "ompl_solved": st.get("ompl_solved"), "ompl_cost": st.get("ompl_cost"), "route_from": st.get("route_from"),
        "seed": st.get("seed"),
    }
    # the memory this run took: the process's resident set after the run less before, as
    # OMPL's Benchmark measures it [MB]
    timing = {"planning_s": st.get("planning_s"), "solve_s": st.get("solve_s"), "memory_mb": max(_rss_mb() - mem0, 0.0)}
    d = r.to_dict(tmap)
    detail = {"plan": {k: d[k] for k in ("status", "scenario", "objective", "planner", "segments", "poses", "energy_j", "time_s", "length_m") if k in d},
              "cost_trace": trace, "message": r.message}
    return r.status, figures, detail, timing


def _rss_mb() -> float:
    """This process's resident set size [MB] (``/proc/self/statm``; elsewhere the peak from
    ``resource``)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _run_route_profile(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.planner.profiles import profile_drive as prt
    from skidsteer.planner.routes.route import Route
    from skidsteer.planner.routes.calibrated_map import robot_profile_settings

    tmap, veh = _plan_model(inp)
    # the candidate's route as planned: its runs from rest to rest, its turns in place, on the map's grade
    route = Route.from_dict(inp["route"], source=f"candidate {inp.get('candidate_label', '')}")
    obj = inp.get("profile_objective", "weighted")

    robot = _plan_robot(inp, tmap, veh)
    # the optimiser takes the smooth effects (as `skidsteer profile --params`), the turns every one
    settings = {"nodes": inp.get("nodes"), "weight_w": inp.get("time_cost_w", 10.0), **robot_profile_settings(robot)}
    rp = prt.profile_route(route, veh, tmap=tmap, objective=obj, settings=settings, robot=robot)
    figures = {"energy_j": rp.energy_j if rp.success else None, "time_s": rp.time_s if rp.success else None,
               "sample": inp["sample"], "candidate": inp["candidate"], "iterations": int(sum(r.iterations for r in rp.runs))}
    return str(rp.status), figures, {"message": rp.message, "values": dict(inp["values"])}, {"solve_s": float(sum(r.solve_time_s for r in rp.runs))}


def _model(inp: Mapping[str, Any]) -> tuple[P.Vehicle, P.Terrain]:
    v = P.vehicle(inp.get("vehicle") or "pioneer3at")
    return PF.apply_params_file(v, P.terrain(inp.get("terrain") or "vinyl", vehicle=v), inp.get("params"))


def _run_check(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.model.feasibility import check_arc

    v, t = _model(inp)
    res = check_arc(v, t, inp["speed"], inp["radius"], pitch=inp.get("pitch", 0.0), law=inp.get("friction", "exponential"))
    st = res.state
    figures = {"feasible": bool(res.feasible), "P_l_w": st["P_l"], "P_r_w": st["P_r"], "i_l_a": st["i_l"], "i_r_a": st["i_r"],
               "max_feasible_speed_mps": res.max_feasible_speed_mps, "min_feasible_radius_m": res.min_feasible_radius_m}
    return res.status, figures, {"check": res.to_dict()}, {}


def _run_profile(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.planner.routes import ground_path_files as gpf
    from skidsteer.planner.profiles import profile as pr
    from skidsteer.planner.profiles import profile_problem as pq

    v, t = _model(inp)
    path = gpf.load_path(inp["path"], terrain=t.name)
    res = pr.solve_profile(pq.ProfileProblem(path=path, vehicle=v, terrains={t.name: t}, objective=inp.get("objective", "time"),
                                             nodes=inp.get("nodes"), deadline_s=inp.get("deadline_s"), weight_w=inp.get("time_cost_w", 10.0)))
    figures = {"energy_j": res.total_energy_J if res.success else None, "time_s": res.total_time_s if res.success else None, "iterations": res.iterations}
    return res.status_text, figures, {"message": res.message}, {"solve_s": res.solve_time_s}


def _log_model(inp: Mapping[str, Any], first_log: str) -> tuple[P.Vehicle, P.Terrain]:
    meta = read_log_meta(first_log)
    v = P.vehicle(inp.get("vehicle") or meta.get("vehicle") or "pioneer3at")
    t = P.terrain(inp.get("terrain") or meta.get("terrain") or "vinyl", vehicle=v)
    return PF.apply_params_file(v, t, inp.get("params"))


def _run_fit(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.model.measurement.logfit import effects_from_names, fit_logs, split_holdout

    files = list(inp["logs"])
    v, t = _log_model(inp, files[0])
    logs = [read_log(f, vehicle=v) for f in files]
    train, held = split_holdout(logs, inp.get("holdout", 0))
    res = fit_logs(train, v, t, list(inp.get("free") or P.DEFAULT_FREE), effects_from_names(list(inp.get("effects") or [])), held_out=held,
                   max_nfev=inp.get("max_nfev", 200))
    figures: dict[str, Any] = {"robot": inp.get("robot"), "day": inp.get("day"), "logs": len(files)}
    for k in res.free:
        p = res.fit.params[k]
        figures[k] = p.value
        figures[f"{k}_stderr"] = p.stderr
    s = res.summary()
    figures["train_current_fit_pct"] = s["train_current_fit_pct"]
    figures["held_out_current_fit_pct"] = s["held_out_current_fit_pct"]
    detail = {"warnings": list(res.fit.warnings), "correlations": [{"a": a, "b": b, "rho": r} for (a, b), r in res.fit.correlations.items()]}
    return res.status, figures, detail, {}


def _run_compare(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.model.measurement.compare import compare_log
    from skidsteer.model.measurement.logfit import effects_from_names

    v, t = _log_model(inp, inp["log"])
    names, vals = PF.read_params_effects(inp.get("params"))
    effects = effects_from_names(list(names) + [n for n in inp.get("effects") or [] if n not in names])
    c = compare_log(read_log(inp["log"], vehicle=v), v, t, effects, vals, rollout=False)
    figures = {f"{k}_fit_pct": ch.fit_pct for k, ch in c.channels.items()}
    figures["charge_error_pct"] = c.charge_error_pct
    return "ok", figures, {}, {}


RUNNERS: dict[str, Callable[[Mapping[str, Any]], tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]]] = {
    "plan": _run_plan, "route-profile": _run_route_profile, "check": _run_check, "profile": _run_profile, "fit": _run_fit, "compare": _run_compare,
}


def run_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one task (a :meth:`Task.to_dict`) and return its record.

    A task that raises is recorded, not raised: ``status = "failed"`` with the message in
    ``error``; otherwise ``status = "done"`` and ``result`` is the library's own status
    (``ok``, ``no feasible route``, ``optimal``, ``infeasible``, ``converged``, ...).
    ``figures`` are the numbers of the row; ``timing`` (seconds) is kept apart because it
    differs from run to run.

    Parameters
    ----------
    task : dict
        ``Task.to_dict()``.

    Returns
    -------
    dict
        The record (``key``, ``status``, ``result``, ``figures``, ``detail``, ``timing``, ...).
    """
    t0, c0 = time.perf_counter(), time.thread_time()
    rec: dict[str, Any] = {**dict(task), "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        result, figures, detail, timing = RUNNERS[task["kind"]](task["inputs"])
        rec.update(status="done", result=result, figures=figures, detail=detail, timing=timing, error=None)
    except Exception as e:  # recorded with its message; the sweep goes on
        msg = str(e) if isinstance(e, InputError) else f"{type(e).__name__}: {e}"
        rec.update(status="failed", result=None, figures={}, detail={}, timing={}, error=msg.splitlines()[0] if msg else type(e).__name__)
    rec["timing"]["seconds"] = time.perf_counter() - t0
    rec["timing"]["cpu_s"] = time.thread_time() - c0  # this thread's CPU time: apart from the machine's load
    return jsonable(rec)


__all__ = ["RUNNERS", "run_task"]
