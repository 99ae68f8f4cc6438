"""Ctrl-C during a CasADi/Ipopt solve (issue 21's left-over, issue 23): the solve stops at its
next iteration (not when Ipopt returns), the command exits 130 with one line, nothing written."""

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

ROOT = Path(__file__).resolve().parents[2]


def _waypoints(path: Path) -> Path:
    th = [math.pi * k / 6 for k in range(7)]
    pts = [(-1.5, 0.0), (-0.7, 0.0)] + [(math.sin(a), 1 - math.cos(a)) for a in th] + [(-0.7, 2.0), (-1.5, 2.0)]
    path.write_text("x,y\n" + "\n".join(f"{x:.5f},{y:.5f}" for x, y in pts) + "\n")
    return path


def test_ctrl_c_stops_ipopt_at_its_next_iteration(monkeypatch):
    """A solve that would run into Ipopt's own 60 s cap (a tolerance it can never meet) is
    stopped by a Ctrl-C one second in: KeyboardInterrupt, long before the cap."""
    from skidsteer.model import params as P
    from skidsteer.planner.routes.ground_path import from_pieces
    from skidsteer.planner.profiles import profile as pr, profile_nlp as pn, profile_problem as pq

    monkeypatch.setattr(pn, "_CACHE", {})  # a solver built with the options below
    monkeypatch.setattr(pn, "_IPOPT_BASE", dict(pn._IPOPT_BASE, tol=1e-300, acceptable_iter=0, max_iter=10**6, max_cpu_time=60.0))
    path = from_pieces([1.5, 0.8 * math.pi / 2, 1.5], [0, 1 / 0.8, 0])
    pb = pq.ProfileProblem(path, P.vehicle("pioneer3at"), objective="energy", nodes=200)
    started = threading.Event()
    real = pr._solve_once

    def solve_once(*a, **k):
        started.set()
        return real(*a, **k)

    monkeypatch.setattr(pr, "_solve_once", solve_once)

    def interrupt():
        started.wait(60)
        time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGINT)

    t = threading.Thread(target=interrupt, daemon=True)
    t.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        pr.solve_profile(pb, verify_refine=False)
    assert time.monotonic() - t0 < 30.0  # Ipopt's own end is 60 s of CPU away
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is put back


def test_ctrl_c_during_a_profile_solve_exits_130_with_one_line(tmp_path):
    wp = _waypoints(tmp_path / "wp.csv")
    env = dict(os.environ, PYTHONPATH=str(ROOT), SKIDSTEER_PROGRESS="1")
    p = subprocess.Popen([sys.executable, "-m", "skidsteer", "profile", str(wp), "--objective", "energy", "--nodes", "2000", "--out", "plots"],
                         cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = ""
    deadline = time.monotonic() + 120
    while "building and solving" not in seen and time.monotonic() < deadline:
        line = p.stderr.readline()
        if not line and p.poll() is not None:
            break
        seen += line
    assert "building and solving" in seen, seen
    time.sleep(1.5)  # inside Ipopt (the build takes a fraction of a second, the solve many)
    assert p.poll() is None, "the profile ended before the signal: " + seen
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    lines = [s for s in (seen + err).strip().splitlines() if "building and solving" not in s]
    assert p.returncode == 130 and lines == ["skidsteer profile: interrupted"], seen + err
    assert out == "" and not (tmp_path / "plots").exists()


def _endless(monkeypatch):
    """A profile problem whose solve would run into Ipopt's 60 s cap (a tolerance it never meets)."""
    from skidsteer.model import params as P
    from skidsteer.planner.routes.ground_path import from_pieces
    from skidsteer.planner.profiles import profile_nlp as pn, profile_problem as pq

    monkeypatch.setattr(pn, "_CACHE", {})
    monkeypatch.setattr(pn, "_IPOPT_BASE", dict(pn._IPOPT_BASE, tol=1e-300, acceptable_iter=0, max_iter=10**6, max_cpu_time=60.0))
    path = from_pieces([1.5, 0.8 * math.pi / 2, 1.5], [0, 1 / 0.8, 0])
    return pq.ProfileProblem(path, P.vehicle("pioneer3at"), objective="energy", nodes=200)


def test_ctrl_c_while_plan_compare_profiles_stops_the_other_routes_thread_too(monkeypatch):
    """`plan --compare` profiles the time route in a second thread: a Ctrl-C in the main
    thread's profile cancels that thread's solve at its next Ipopt iteration, and the
    interrupt leaves profile_routes with no thread left running."""
    from skidsteer.planner.profiles import profile as pr, profile_nlp as pn, profile_drive as prt
    from skidsteer.planner.routes import route as R

    pb = _endless(monkeypatch)
    seen: dict[str, BaseException] = {}

    def fake_profile_route(route, vehicle, *, tmap=None, objective="time", **kw):
        if objective == "energy":  # the main thread: the user presses Ctrl-C a second in
            time.sleep(1.0)
            raise KeyboardInterrupt
        try:  # the worker: a solve that would take a minute
            pr.solve_profile(pb, verify_refine=False)
        except BaseException as e:
            seen["worker"] = e
            raise

    monkeypatch.setattr(prt, "profile_route", fake_profile_route)
    monkeypatch.setattr(R.Route, "from_dict", classmethod(lambda cls, d, source="": None))
    report = {"routes": {"energy": {"status": "ok"}, "time": {"status": "ok"}}}
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        prt.profile_routes(report, None, None)
    assert time.monotonic() - t0 < 30.0  # the worker's solve had a minute to go
    assert isinstance(seen.get("worker"), KeyboardInterrupt)  # cancelled, not finished
    assert not any(t.name.startswith("profile the") for t in threading.enumerate())
    assert not pn._CANCEL.is_set()
