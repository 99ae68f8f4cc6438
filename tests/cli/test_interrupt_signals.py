"""Ctrl-C anywhere (issue 21): inside OMPL's callbacks (RRT*, BIT*, PRM*), a sweep on Dask,
exits 130 with one line, no traceback, nothing written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), SKIDSTEER_PROGRESS="1")


def _interrupt_after(argv, marker, cwd, delay_s):
    """Start ``skidsteer ARGV``, wait for ``marker`` on its stderr, then ``delay_s`` more, then Ctrl-C."""
    p = subprocess.Popen([sys.executable, "-m", "skidsteer", *argv], cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = ""
    deadline = time.monotonic() + 120
    while marker not in seen and time.monotonic() < deadline:
        line = p.stderr.readline()
        if not line and p.poll() is not None:
            break
        seen += line
    assert marker in seen, seen
    time.sleep(delay_s)
    assert p.poll() is None, "the command ended before the signal: " + seen
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    return p.returncode, out, seen + err


@pytest.mark.parametrize("planner", ["rrtstar", "bitstar", "prmstar"])
def test_ctrl_c_inside_an_ompl_search_is_130_and_writes_nothing(tmp_path, planner):
    # the outdoor map's callbacks (the local planner on a hill) take most of the search's
    # time, so the signal is raised inside one of them (before: exit 3 "CallbackError ...
    # KeyboardInterrupt")
    code, out, err = _interrupt_after(["plan", "outdoor", "--planner", planner, "--time", "60", "--iterations", "100000000", "--out", "plots"],
                                      "planning energy route", tmp_path, 1.0)
    lines = [s for s in err.strip().splitlines() if not s.startswith("skidsteer plan: planning")]
    assert code == 130 and lines == ["skidsteer plan: interrupted"], err
    assert "Traceback" not in err and out == ""
    assert not (tmp_path / "plots").exists() or list((tmp_path / "plots").iterdir()) == []


def test_an_interrupt_recorded_by_the_callback_guard_leaves_as_itself():
    from skidsteer.planner.search import ompl_adapter as oa

    g = oa.CallbackGuard()
    g.record(ValueError("a bug in a callback"), "objective (motionCost)")
    g.record(KeyboardInterrupt(), "motion validator (checkMotion)")  # the user's Ctrl-C wins
    with pytest.raises(KeyboardInterrupt):
        g.reraise()
    g = oa.CallbackGuard()
    g.record(ValueError("a bug"), "objective (motionCost)")
    with pytest.raises(oa.CallbackError, match="ValueError"):
        g.reraise()


def test_ctrl_c_in_the_termination_condition_stops_the_planner():
    from skidsteer.planner.search import ompl_adapter as oa

    g = oa.CallbackGuard()
    counter = [0, 0]
    ptc = oa.termination(g, 10.0, None, counter)
    real = oa.time.monotonic

    def boom():
        raise KeyboardInterrupt

    oa.time.monotonic = boom
    try:
        assert ptc() is True  # stopped, nothing raised into OMPL
    finally:
        oa.time.monotonic = real
        del ptc  # an OMPL object: freed here, not at the interpreter's exit
    assert g.failed and isinstance(g.error, KeyboardInterrupt)  # reraise() raises it as itself (test above)


def test_ctrl_c_mid_sweep_on_dask_is_one_line_and_keeps_the_finished_records(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group (the workers too): the workers
    ignore it, this process closes the cluster; no Dask traceback, exit 130, and every
    record on disk is a whole one (written as each task finished)."""
    import json

    (tmp_path / "plan.toml").write_text('[sweep]\nname = "p"\ntask = "plan"\n\n[set]\nmap = "outdoor"\ntime_s = 3.0\niterations = 100000000\n\n'
                                        "[grid]\nseed = [1, 2, 3, 4, 5, 6, 7, 8]\n")
    p = subprocess.Popen([sys.executable, "-m", "skidsteer", "sweep", "plan.toml", "--workers", "2", "--out", "o"], cwd=tmp_path, env=_env(),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    seen = ""
    deadline = time.monotonic() + 120
    while "local cluster of" not in seen and time.monotonic() < deadline:
        line = p.stderr.readline()
        if not line and p.poll() is not None:
            break
        seen += line
    assert "local cluster of" in seen, seen
    time.sleep(5.0)  # tasks running on both workers
    assert p.poll() is None
    os.killpg(p.pid, signal.SIGINT)
    out, err = p.communicate(timeout=120)
    err = seen + err
    assert p.returncode == 130, err
    assert "Traceback" not in err and "ERROR" not in err and err.strip().splitlines()[-1] == "skidsteer sweep: interrupted", err
    for rec in (tmp_path / "o" / "tasks").glob("*.json"):
        assert json.loads(rec.read_text())["status"] in ("done", "failed")
    assert not list((tmp_path / "o").rglob("*.part"))
