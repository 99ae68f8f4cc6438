"""The lattice check in a second process (plan_parallel): the same route, statistics and
counters as in one process; the bounded search's statistics told from the unbounded one's
notes exactly where they can be and run again where not; off where forking is unsafe or
unwanted; a failing or dying child falls back to the check in this process; Ctrl-C and
SIGTERM end both processes."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from skidsteer.model import vehicle
from skidsteer.planner.search import plan as PL
from skidsteer.planner.search import plan_parallel as PP
from skidsteer.planner.search.lattice import lattice_route
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import load_map

ROOT = Path(__file__).resolve().parents[3]
#: keys that measure the computer, not the route (as benchmarks/contract_json.py drops them)
CLOCK = {"seconds", "search_s", "solve_s", "solve_cpu_s", "local_evaluation_s", "planning_s", "verify_time_s"}


def _no_clock(x):
    if isinstance(x, dict):
        return {k: _no_clock(v) for k, v in x.items() if k not in CLOCK}
    if isinstance(x, list):
        return [_no_clock(v) for v in x]
    return x


def _local(name: str, objective: str = "energy") -> tuple[LocalPlanner, tuple, tuple]:
    m = load_map(name)
    s0, g0 = PL.query_poses(m, None, None)
    return LocalPlanner(PL.arc_model(vehicle(m.vehicle_name), m), objective), s0, g0


@pytest.fixture(scope="module")
def narrow_run():
    local, s0, g0 = _local("narrow")
    return PP.lattice_run(local, s0, g0, 200), s0, g0


def test_the_bounded_search_is_told_from_the_unbounded_one_or_run_again(narrow_run):
    # narrow: the 1 m lattice has no route, the 0.5 m one has: both attempts' statistics
    run, s0, g0 = narrow_run
    assert len(run.stats["tried"]) == 2 and run.stats["tried"][0]["stopped_by"] == "exhausted" and math.isfinite(run.cost)
    assert run.stats_below(run.cost * 0.9) is None  # no route below the bound: the search to run
    told = 0
    for factor in (1.0001, 1.3, math.inf):
        bound = run.cost * factor
        local, _, _ = _local("narrow")
        lat = lattice_route(local, s0, g0, upper_bound=bound)  # the bounded search itself
        derived = run.stats_below(bound)
        if derived is not None:
            told += 1
            assert _no_clock(derived) == _no_clock(lat.stats), factor
        else:  # pruned below the optimum, or the first attempt's states pruned: run again
            assert factor < 1.3 and lat.stats["tried"][0] != run.stats["tried"][0]
    assert told == 2


@pytest.fixture(scope="module")
def lab_run():
    local, s0, g0 = _local("lab")
    return PP.lattice_run(local, s0, g0, 200), s0, g0


def test_states_below_the_bound_are_counted_where_the_route_is_found_below_it(lab_run):
    run, s0, g0 = lab_run
    states = []
    for factor in (1.0001, 1.1, math.inf):
        lat = lattice_route(_local("lab")[0], s0, g0, upper_bound=run.cost * factor)
        derived = run.stats_below(run.cost * factor)
        assert derived is not None and _no_clock(derived) == _no_clock(lat.stats)
        states.append(derived["states"])
    assert states == sorted(states) and states[0] < states[-1] == run.stats["states"]  # the bound prunes states, not the route
    assert run.stats_below(run.cost) is None  # the optimum on the bound: not told apart from rounding
    assert run.stats_below(run.cost * (1 + 1e-12)) is None


def test_notes_that_miss_states_are_not_used(lab_run):
    run = lab_run[0]
    fewer = PP.LatticeRun(run.stats, tuple(f[1:] for f in run.frontiers), run.cost, run.refined, run.refined_cost)
    assert fewer.stats_below(math.inf) is None and run.stats_below(math.inf) is not None


@pytest.fixture(scope="module")
def sequential_plan():
    os.environ[PP.ENV_VAR] = "0"
    try:
        return _plan()
    finally:
        del os.environ[PP.ENV_VAR]


def _plan(progress=None):
    m = load_map("lab")
    return PL.solve(m, vehicle(m.vehicle_name), "energy", iterations=150, time_s=120, progress=progress).to_dict(m)


def test_the_second_process_gives_the_sequential_route_and_numbers(sequential_plan, monkeypatch):
    monkeypatch.delenv(PP.ENV_VAR, raising=False)
    assert PP.sequential_reason() is None
    lines: list[str] = []
    par = _plan(lines.append)
    assert any("in a second process" in s for s in lines) and not any("in this process" in s for s in lines), lines
    assert _no_clock(par) == _no_clock(sequential_plan)
    assert par["stats"]["local_evaluations"] == sequential_plan["stats"]["local_evaluations"]  # the child's work counted once, as one process would
    assert par["stats"]["route_from"] == "lattice" and par["poses"] == sequential_plan["poses"]
    import multiprocessing

    assert multiprocessing.active_children() == []  # reaped


def _raises(*a, **k):
    raise RuntimeError("a bug in the lattice")


def _dies(*a, **k):
    os._exit(7)


@pytest.mark.parametrize("child, says", [(_raises, "the lattice process failed: RuntimeError: a bug in the lattice"),
                                         (_dies, "the lattice process ended without an answer (exit status 7)")])
def test_a_failing_child_falls_back_to_the_check_in_this_process(sequential_plan, monkeypatch, child, says):
    monkeypatch.delenv(PP.ENV_VAR, raising=False)
    monkeypatch.setattr(PP, "lattice_run", child)  # the fork runs the patched module
    lines: list[str] = []
    par = _plan(lines.append)
    assert any(s.startswith(says) and s.endswith("in this process (deterministic)") for s in lines), lines
    assert _no_clock(par) == _no_clock(sequential_plan)


def test_close_kills_and_reaps_a_child_still_running(monkeypatch):
    monkeypatch.setattr(PP, "lattice_run", lambda *a, **k: time.sleep(60))
    local, s0, g0 = _local("lab")
    t = time.monotonic()
    with PP.LatticeWorker(local, s0, g0, 10) as w:
        assert not w.done()
        proc = w._proc
    assert not proc.is_alive() and proc.exitcode == -signal.SIGKILL and time.monotonic() - t < 10


@pytest.mark.parametrize("setting, why", [("env", "SKIDSTEER_PARALLEL=0"), ("cpu", "one CPU"), ("fork", "no fork start method"),
                                          ("daemon", "inside a daemonic process"), ("thread", "other threads run")])
def test_the_check_stays_in_this_process_where_forking_is_off_or_unsafe(monkeypatch, setting, why):
    import multiprocessing

    monkeypatch.delenv(PP.ENV_VAR, raising=False)
    if setting == "env":
        monkeypatch.setenv(PP.ENV_VAR, "0")
    elif setting == "cpu":
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    elif setting == "fork":
        monkeypatch.setattr(multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    elif setting == "daemon":
        class Daemonic:
            daemon = True
        monkeypatch.setattr(multiprocessing, "current_process", lambda: Daemonic())
    stop = threading.Event()
    th = threading.Thread(target=stop.wait, daemon=True) if setting == "thread" else None
    if th:
        th.start()
    try:
        assert PP.sequential_reason() == why
    finally:
        stop.set()


def _survivors(tag: str) -> list[int]:
    """Processes (not zombies) whose command line carries ``tag``."""
    out = []
    for d in Path("/proc").iterdir():
        try:
            if d.name.isdigit() and tag in (d / "cmdline").read_bytes().decode(errors="replace") and " Z " not in (d / "stat").read_text():
                out.append(int(d.name))
        except OSError:
            pass
    return out


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, -signal.SIGTERM)])
def test_ctrl_c_and_sigterm_end_both_processes(tmp_path, sig, code):
    tag = str(tmp_path / "plots")
    env = dict(os.environ, PYTHONPATH=str(ROOT), SKIDSTEER_PROGRESS="1")
    env.pop(PP.ENV_VAR, None)
    p = subprocess.Popen([sys.executable, "-m", "skidsteer", "plan", "outdoor", "--time", "60", "--iterations", "100000000", "--out", tag],
                         cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = ""
    while "in a second process" not in seen:
        line = p.stderr.readline()
        assert line or p.poll() is None, seen
        seen += line
    time.sleep(0.3)
    assert len(_survivors(tag)) == 2  # the planner and its lattice process
    p.send_signal(sig)
    out, err = p.communicate(timeout=60)
    assert p.returncode == code, err  # SIGTERM outside a file write: the default end (143 in a shell)
    assert "Traceback" not in err
    if sig == signal.SIGINT:
        assert err.strip().splitlines()[-1] == "skidsteer plan: interrupted"
    t = time.monotonic()
    while _survivors(tag) and time.monotonic() - t < 5:  # the kernel's SIGKILL to an orphan
        time.sleep(0.05)
    assert _survivors(tag) == []
