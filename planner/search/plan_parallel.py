"""The lattice check of a sampled route in a second process, while OMPL searches.

``plan.solve`` checks an OMPL route against the deterministic state lattice (A* over the
lattice, then the local descent of its route: ``plan._lattice_post_pass``). That stage needs
nothing of OMPL's result but its cost, which only prunes the A*: with its consistent
heuristic the A* expands states in the order of their estimate ``f = g + h``, so a bound
``B`` removes exactly the states first reached at ``f >= B`` and the search is otherwise the
unbounded one. So the stage runs unbounded in a forked process (:class:`LatticeWorker`,
started before OMPL's objects exist) on the machine's other core, and once the sampled route's
cost is known :meth:`LatticeRun.stats_below` gives the bounded search's statistics from the
estimates of the states it reached (:func:`lattice_run` notes them); where they cannot be
told apart (the bound at or under the lattice's optimum, or an estimate at the bound to
1e-9) the bounded search is run again in the planning process, so every result and
statistic is the sequential one's.

The work counters stay those of the sequential run: the connections the child computed are
replayed through the planning process's own cache (:func:`replay`), so
``stats["local_evaluations"]`` counts what one process would have computed, and
``local_evaluation_s`` adds the child's seconds. ``SKIDSTEER_PARALLEL=0`` turns the worker off
(:func:`sequential_reason` lists when it is off by itself).
"""

from __future__ import annotations

import bisect
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .lattice import lattice_route
from .local import LocalPlanner
from .local_words import Connection
from .plan_refine import refine_route

Pose3 = tuple[float, float, float]
Key = tuple[Pose3, Pose3]

#: ``0`` (or ``off``, ``no``, ``false``) turns the worker process off: every stage in one process
ENV_VAR = "SKIDSTEER_PARALLEL"

#: relative distance from the bound below which an estimate is taken as on it (the bounded
#: search's pruning there is not told apart from rounding: it is run again)
BOUND_TOLERANCE = 1e-9


def sequential_reason() -> str | None:
    """Why the lattice check runs in this process (None: a worker process may run it).

    Off when the user asks (``SKIDSTEER_PARALLEL=0``), with one CPU to run on, without the
    ``fork`` start method (or on macOS, where forking is unsafe), inside a daemonic process
    (a Dask or pool worker cannot start processes) and where other threads run (a lock one of
    them holds would stay held in the fork).

    Returns
    -------
    str or None
    """
    if os.environ.get(ENV_VAR, "1").strip().lower() in ("0", "off", "no", "false"):
        return f"{ENV_VAR}={os.environ[ENV_VAR]}"
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if cpus < 2:
        return "one CPU"
    if "fork" not in multiprocessing.get_all_start_methods() or sys.platform == "darwin":
        return "no fork start method"
    if multiprocessing.current_process().daemon:
        return "inside a daemonic process"
    if threading.current_thread() is not threading.main_thread() or threading.active_count() > 1:
        return "other threads run"
    return None


@dataclass(frozen=True)
class LatticeRun:
    """What the lattice check computed without a bound, as plain data.

    Attributes
    ----------
    stats : dict
        The unbounded ``lattice_route``'s statistics (``tried``: one entry per resolution).
    frontiers : tuple of tuple of float
        Per attempt of ``tried``: the least estimate ``f`` [objective's unit] at which the
        search reached each state other than the start, sorted.
    cost : float
        The lattice route's cost (``inf``: none).
    refined : list of (float, float, float) or None
        The route after the local descent (None: no lattice route).
    refined_cost : float or None
        Its cost by the local planner.
    calls : tuple of ((x, y, heading), (x, y, heading))
        Every ``LocalPlanner.connect`` of the stage, in order.
    computed : dict
        The connection of each pair the child computed (not taken from its cache).
    evaluations : int
        Connections the stage computed outside ``connect`` (its vectorised batches).
    evaluation_s, seconds : float
        The child's seconds in connections, and in the whole stage [s].
    """

    stats: dict[str, Any]
    frontiers: tuple[tuple[float, ...], ...]
    cost: float
    refined: list[Pose3] | None
    refined_cost: float | None
    calls: tuple[Key, ...] = ()
    computed: dict[Key, Connection] = field(default_factory=dict)
    evaluations: int = 0
    evaluation_s: float = 0.0
    seconds: float = 0.0

    def stats_below(self, bound: float) -> dict[str, Any] | None:
        """The statistics ``lattice_route(..., upper_bound=bound)`` reports (None: not told by this run).

        Where they cannot be told, the bounded search has to be run. An attempt all of whose states were reached below ``bound`` is the bounded one as it
        is; the attempt that found the route below ``bound`` differs only in the states it
        reached (``states``: the start and those reached below the bound).

        Parameters
        ----------
        bound : float
            The bounded search's ``upper_bound`` (the objective's unit).

        Returns
        -------
        dict or None
        """
        tried = self.stats.get("tried", [])
        if len(tried) != len(self.frontiers) or not tried:
            return None
        out = []
        for i, (att, fr) in enumerate(zip(tried, self.frontiers)):
            if att.get("states") != 1 + len(fr):  # the notes missed states: not this search
                return None
            if not fr or fr[-1] < bound:
                out.append(dict(att))
                continue
            last = i == len(tried) - 1
            tol = BOUND_TOLERANCE * abs(bound)
            near = bisect.bisect_left(fr, bound - tol) != bisect.bisect_left(fr, bound + tol)
            if not last or att.get("stopped_by") != "goal" or not self.cost < bound - tol or near:
                return None
            out.append({**att, "states": 1 + bisect.bisect_left(fr, bound)})
        stats = {k: v for k, v in self.stats.items() if k != "tried"}
        stats.update(out[-1])
        stats["tried"] = out
        return stats


class _FrontierNotes(np.float64):
    """``+inf`` as the lattice search's ``upper_bound`` that notes each estimate compared
    with it: the search compares a state's ``f`` with its bound when it would open the state
    (``fv < upper_bound``: Python asks the right operand's ``__gt__`` first when its type
    derives from the left's, here both ``float`` and NumPy's ``float64``)."""

    def __new__(cls, view: "_NotingView") -> "_FrontierNotes":
        obj = super().__new__(cls, math.inf)
        obj.view = view
        return obj

    def __gt__(self, f: object) -> bool:  # type: ignore[override]
        if isinstance(f, float):
            self.view.note(float(f))
        return True


class _NotingView:
    """The local planner as the lattice search sees it, noting the pose of the state each
    heuristic call asks about (the state whose estimate the bound sees next) and where each
    attempt starts (the search's first call, at its start pose)."""

    def __init__(self, local: LocalPlanner, s0: Pose3, g0: Pose3) -> None:
        self._local, self._s0, self._g0 = local, s0, g0
        self._last: Any = None
        self.attempts: list[dict[Any, float]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self._local, name)

    def heuristic(self, a: Pose3, b: Pose3) -> float:
        if a is self._s0:  # lattice_search's heap starts at the start: a new attempt
            self.attempts.append({})
        self._last = "goal" if a is self._g0 else a  # the goal state, not a lattice state at its pose
        return self._local.heuristic(a, b)

    def note(self, f: float) -> None:
        if self.attempts:
            seen = self.attempts[-1]
            if f < seen.get(self._last, math.inf):
                seen[self._last] = f


def lattice_run(local: LocalPlanner, s0: Pose3, g0: Pose3, refine_trials: int) -> LatticeRun:
    """The lattice check without a bound, noting what the bounded one needs to be told.

    ``lattice_route`` and the local descent of its route (``2 * refine_trials`` trials, no
    deadline), as ``plan._lattice_post_pass`` runs them. Meant for a process of its own (it wraps ``local.connect`` to note every call); the
    planning process applies the result with :func:`replay`.

    Parameters
    ----------
    local : LocalPlanner
    s0, g0 : (float, float, float)
        Start and goal (x [m], y [m], heading [rad]).
    refine_trials : int
        The plan's ``refine_trials``.

    Returns
    -------
    LatticeRun
    """
    t = time.monotonic()
    e0, s0_eval = local.evaluations, local.evaluation_s
    calls: list[Key] = []
    computed: dict[Key, Connection] = {}
    in_connect = [0]
    real = local.connect

    def connect(a: Pose3, b: Pose3) -> Connection:
        n = local.evaluations
        c = real(a, b)
        key = (tuple(a), tuple(b))
        calls.append(key)  # type: ignore[arg-type]
        if local.evaluations != n:
            computed[key] = c  # type: ignore[index]
            in_connect[0] += local.evaluations - n
        return c

    local.connect = connect  # type: ignore[method-assign]
    try:
        view = _NotingView(local, s0, g0)
        lat = lattice_route(view, s0, g0, upper_bound=_FrontierNotes(view))  # type: ignore[arg-type]
        refined, refined_cost = None, None
        if lat.poses is not None:
            refined, rs = refine_route(local, lat.poses, max_trials=2 * refine_trials)
            refined_cost = rs.cost_after
    finally:
        del local.connect
    frontiers = tuple(tuple(sorted(a.values())) for a in view.attempts)
    return LatticeRun(lat.stats, frontiers, lat.cost, refined, refined_cost, tuple(calls), computed, local.evaluations - e0 - in_connect[0],
                      local.evaluation_s - s0_eval, time.monotonic() - t)


def replay(local: LocalPlanner, run: LatticeRun) -> None:
    """Make the planning process's local planner as if it had run the stage itself.

    Every ``connect`` of the stage goes through its own cache (with the child's answer for a
    pair it computed: the same function of the pair), and the stage's other evaluations are
    counted.

    Parameters
    ----------
    local : LocalPlanner
        The planning process's (mutated: its cache and counters).
    run : LatticeRun
    """
    real = local._connect
    known = run.computed

    def computed(a: Pose3, b: Pose3) -> Connection:
        c = known.get((a, b))
        if c is None:
            return real(a, b)
        local.evaluations += 1  # as ``_connect`` counts each connection it computes
        return c

    local._connect = computed  # type: ignore[method-assign]
    try:
        for a, b in run.calls:
            local.connect(a, b)
    finally:
        del local._connect
    local.evaluations += run.evaluations
    local.evaluation_s += run.evaluation_s


class LatticeWorker:
    """:func:`lattice_run` in a forked process; :meth:`result` waits for it.

    Start it before any OMPL object exists (the fork copies the process); the child ignores
    Ctrl-C (the parent, interrupted, ends it in :meth:`close`) and is killed by the kernel
    if the parent dies first (Linux ``PR_SET_PDEATHSIG``). Use as a context manager.

    Parameters
    ----------
    local : LocalPlanner
    s0, g0 : (float, float, float)
    refine_trials : int
    """

    def __init__(self, local: LocalPlanner, s0: Pose3, g0: Pose3, refine_trials: int) -> None:
        ctx = multiprocessing.get_context("fork")
        self._recv, send = ctx.Pipe(duplex=False)
        for stream in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__):
            if stream is not None:  # the child flushes its copies at exit: nothing pending twice
                stream.flush()
        self._proc = ctx.Process(target=_child, args=(send, local, s0, g0, refine_trials, os.getpid()), daemon=True, name="skidsteer-lattice")
        self._proc.start()
        send.close()  # the child's end: EOF here when it ends without an answer
        self._answered = False

    def done(self) -> bool:
        """Whether the answer is ready (:meth:`result` will not wait)."""
        return self._recv.poll(0) or not self._proc.is_alive()

    def result(self) -> LatticeRun | str:
        """The child's :class:`LatticeRun`, or a message saying why there is none.

        Returns
        -------
        LatticeRun or str
        """
        try:
            status, value = self._recv.recv()
            self._answered = True
        except (EOFError, OSError):
            self._proc.join()
            return f"the lattice process ended without an answer (exit status {self._proc.exitcode})"
        finally:
            self._recv.close()
        return value if status == "ok" else f"the lattice process failed: {value}"

    def close(self) -> None:
        """End the child if it still runs, and reap it."""
        if self._answered:  # it is leaving by itself
            self._proc.join(timeout=1.0)
        if self._proc.is_alive():
            self._proc.kill()
        self._proc.join()
        self._recv.close()

    def __enter__(self) -> "LatticeWorker":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _child(send: Any, local: LocalPlanner, s0: Pose3, g0: Pose3, refine_trials: int, parent: int) -> None:
    """The worker's body: ``("ok", LatticeRun)`` or ``("error", text)`` down the pipe."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with(parent)
    try:
        msg: tuple[str, Any] = ("ok", lattice_run(local, s0, g0, refine_trials))
    except BaseException as e:  # told to the parent, which then checks in its own process
        msg = ("error", f"{type(e).__name__}: {e}")
    try:
        send.send(msg)
    except (BrokenPipeError, OSError):  # the parent is gone
        pass
    finally:
        send.close()


def _die_with(parent: int) -> None:
    """Have the kernel kill this process when its parent ends (Linux), and end now if the
    parent already has."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        os._exit(0)


__all__ = ["LatticeRun", "LatticeWorker", "lattice_run", "replay", "sequential_reason", "ENV_VAR", "BOUND_TOLERANCE"]
