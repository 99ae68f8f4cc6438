"""The planner-benchmark sweep's honesty (skidsteer/sweeps/sweep_report.py):
OMPL alone, OMPL with the lattice check and the lattice are told apart and compared with
the lattice; the Planner Arena log carries each run's own solved flag, status, seed and
memory (a run with cost inf is never "Exact solution"). Synthetic records: no planning."""

from __future__ import annotations

import math
import sqlite3

import pytest

from skidsteer.sweeps.sweep_report import planner_summary, write_ompl_logs


def _rec(planner, seed, check, result, ompl_solved, cost, mem, energy=500.0):
    inp = {"map": "outdoor", "objective": "energy", "planner": planner, "time_s": 2.0}
    if seed is not None:
        inp["seed"] = seed
    if check is not None:
        inp["lattice_check"] = check
    ok = result == "ok"
    return {"kind": "plan", "inputs": inp, "status": "done", "result": result,
            "figures": {"energy_j": energy if ok else None, "time_s": 30.0 if ok else None, "length_m": 28.0 if ok else None, "feasible": ok,
                        "planner_cost": cost if ok else None, "iterations": 100, "final_trace_cost": cost if ompl_solved else math.inf,
                        "ompl_solved": ompl_solved, "ompl_cost": cost if ompl_solved else None},
            "detail": {"cost_trace": [[0.1, 10, math.inf], [0.2, 20, cost if ompl_solved else math.inf]]},
            "timing": {"planning_s": 2.0, "seconds": 2.1, "memory_mb": mem}}


RECORDS = [
    _rec("bitstar", 7, False, "no feasible route", False, math.inf, 3.5),  # OMPL found nothing
    _rec("bitstar", 8, False, "ok", True, 600.0, 1.25, energy=612.0),
    # OMPL found nothing, the lattice check did: a route, but not OMPL's
    _rec("bitstar", 7, True, "ok", False, 480.0, 2.0, energy=490.0),
    _rec("lattice", None, None, "ok", False, 482.0, 5.0, energy=490.0),
]


@pytest.fixture(scope="module")
def arena(tmp_path_factory):
    out = tmp_path_factory.mktemp("arena")
    rep = write_ompl_logs(RECORDS, out)
    con = sqlite3.connect(rep["database"])
    try:
        runs = con.execute("select p.name, r.solved, r.status, r.best_cost, r.seed, r.memory from runs r join plannerConfigs p on p.id = r.plannerid").fetchall()
        exp = con.execute("select seed from experiments").fetchall()
    finally:
        con.close()
    return rep, runs, exp


def test_unsolved_run_is_a_timeout_with_infinite_cost(arena):
    _, runs, _ = arena
    alone = sorted(r for r in runs if r[0] == "geometric_BITstar")
    by_seed = {r[4]: r for r in alone}
    assert by_seed[7][1:4] == (0, 4, None)  # not solved, "Timeout", cost inf (NULL in the database)
    assert by_seed[8][1:4] == (1, 6, 600.0)  # OMPL's own exact solution, at OMPL's cost


def test_lattice_check_is_its_own_planner(arena):
    _, runs, _ = arena
    names = {r[0] for r in runs}
    assert names == {"geometric_BITstar", "geometric_BITstar+lattice", "geometric_lattice"}
    (row,) = [r for r in runs if r[0] == "geometric_BITstar+lattice"]
    assert row[1:4] == (1, 6, 480.0)  # solved by the check, and named so


def test_seeds_and_memory_are_the_runs_own(arena):
    rep, runs, exp = arena
    assert sorted((r[4], r[5]) for r in runs) == [(-1, 5.0), (7, 2.0), (7, 3.5), (8, 1.25)]
    text = open(rep["logs"][0]).read()
    assert "7 is the random seed" in text and "5 MB per run" in text and "4096 MB" not in text
    assert exp == [("7",)]


def test_summary_compares_with_the_lattice():
    g = {x["planner"]: x for x in planner_summary(RECORDS)["groups"]}
    assert g["bitstar"]["runs"] == 2 and g["bitstar"]["solved"] == 1 and g["bitstar"]["ompl_solved"] == 1
    assert g["bitstar"]["vs_lattice"] == pytest.approx(612.0 / 490.0)
    assert g["bitstar+lattice"]["ompl_solved"] == 0 and g["bitstar+lattice"]["vs_lattice"] == pytest.approx(1.0)
    assert g["lattice"]["vs_lattice"] == pytest.approx(1.0) and g["lattice"]["ompl_solved"] is None
