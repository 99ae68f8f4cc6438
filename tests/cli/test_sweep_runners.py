"""Running one sweep task (skidsteer/sweeps/sweep_runners.py): each kind's record carries the
library's own answer, tested against the physics (mirror symmetry of a turn, a straight run
loading both sides alike, a climb costing more than flat ground, a noise-free simulated log
matching the model that made it and not another terrain's); a task that raises is a failed record with its message."""

from __future__ import annotations

import math
import os
import socket

import pytest

from skidsteer.sweeps.sweep_runners import run_task


def _run(kind, **inputs):
    return run_task({"kind": kind, "inputs": inputs, "key": "k", "stage": 0, "label": ""})


def _check(speed, radius, pitch=0.0):
    rec = _run("check", vehicle="pioneer3at", terrain="vinyl", speed=speed, radius=radius, pitch=pitch)
    assert rec["status"] == "done" and rec["error"] is None, rec
    return rec


def test_a_check_of_a_turn_and_its_mirror_swap_the_sides():
    left, right = _check(0.3, 1.0)["figures"], _check(0.3, -1.0)["figures"]
    assert left["P_l_w"] == pytest.approx(right["P_r_w"], rel=1e-9) and left["P_r_w"] == pytest.approx(right["P_l_w"], rel=1e-9)
    assert left["i_l_a"] == pytest.approx(right["i_r_a"], rel=1e-9) and left["i_r_a"] == pytest.approx(right["i_l_a"], rel=1e-9)
    assert left["P_r_w"] > left["P_l_w"]  # the outer (right) side of a left turn drives harder


def test_a_straight_check_loads_both_sides_alike_and_a_climb_costs_more():
    flat = _check(0.3, math.inf)["figures"]
    assert flat["P_l_w"] == pytest.approx(flat["P_r_w"], rel=1e-12) and flat["P_l_w"] > 0
    climb = _check(0.3, math.inf, pitch=0.1)["figures"]
    assert climb["P_l_w"] > flat["P_l_w"] and climb["i_l_a"] > flat["i_l_a"]
    # the fastest feasible straight run is at least the speed that was just found feasible
    assert flat["feasible"] and flat["max_feasible_speed_mps"] >= 0.3


def test_a_task_that_raises_is_a_failed_record_with_its_one_line_message():
    rec = _run("check", speed=-1.0, radius=1.0)
    assert rec["status"] == "failed" and rec["result"] is None and rec["figures"] == {}
    assert "forward speed" in rec["error"] and "\n" not in rec["error"] and not rec["error"].startswith("InputError")
    unknown = _run("dance")
    assert unknown["status"] == "failed" and unknown["error"] == "KeyError: 'dance'"
    for r in (rec, unknown):
        assert r["worker"] == f"{socket.gethostname()}:{os.getpid()}" and r["timing"]["seconds"] >= 0 and r["timing"]["cpu_s"] >= 0


def test_a_noise_free_simulated_log_matches_the_model_that_made_it(tmp_path):
    from skidsteer.model import params as P
    from skidsteer.model.programs import program
    from skidsteer.model.simulate import simulate, write_simulated_log

    v = P.vehicle("pioneer3at")
    res = simulate(v, P.terrain("vinyl", vehicle=v), program("mixed-short"), duration=6.0)
    log = tmp_path / "sim.csv"
    write_simulated_log(log, res)
    same = _run("compare", log=str(log), vehicle="pioneer3at", terrain="vinyl")
    other = _run("compare", log=str(log), vehicle="pioneer3at", terrain="asphalt")
    assert same["status"] == other["status"] == "done" and same["result"] == "ok"
    currents = [k for k in same["figures"] if k.startswith("i_") and k.endswith("_fit_pct")]
    # the comparison is steady-state (no rollout): the transients of the simulation are the
    # only mismatch, so the charge drawn agrees to 1 % and the currents fit well
    assert abs(same["figures"]["charge_error_pct"]) < 1.0 and all(same["figures"][k] > 85.0 for k in currents), same["figures"]
    assert abs(other["figures"]["charge_error_pct"]) > 10.0  # the wrong terrain misses the charge
    assert all(other["figures"][k] < same["figures"][k] - 20.0 for k in currents)
