"""The OMPL half of a plan: one query's ``SimpleSetup`` with this package's checks and
objective (``ompl_setup``), the search within its budgets (``run_ompl``) and PRM*'s roadmap
query. Everything OMPL is created and released inside these functions.
"""

from __future__ import annotations

import contextlib
import heapq
import math
import time
from typing import Any, Iterator

import numpy as np

from .local import LocalPlanner
from ..world.maps_model import TerrainMap
from .plan_refine import route_cost

Pose3 = tuple[float, float, float]

#: default iteration budget per planner (checks of the termination condition), sized to
#: finish in about a second on one core for the embedded maps
DEFAULT_ITERATIONS = {"rrtstar": 1500, "bitstar": 4000, "prmstar": 400, "aorrtc": 3000}


@contextlib.contextmanager
def ompl_setup(tmap: TerrainMap, local: LocalPlanner, s0: Pose3, g0: Pose3, guard: Any, *, symmetric: bool = False) -> Iterator[Any]:
    """An OMPL ``SimpleSetup`` for one query, with this package's checks and objective.

    The validity checker, motion validator and objective are this package's (OMPL's
    ``PathLengthOptimizationObjective`` for ``length``). Use it as a context manager and keep
    nothing OMPL beyond the block: on exit the problem is cleared and every reference
    dropped, so that no ``SpaceInformation`` (and no Python callback object it holds) is
    alive at interpreter exit, which nanobind would report as leaked.

    Parameters
    ----------
    tmap : TerrainMap
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    s0, g0 : (float, float, float)
        Start and goal (x [m], y [m], heading [rad]).
    guard : CallbackGuard
        Collects the callbacks' exceptions.
    symmetric : bool
        The symmetrised Dubins space (RRT*, PRM* assume a symmetric distance).

    Yields
    ------
    ompl.geometric.SimpleSetup
    """
    from ompl import base as ob
    from ompl import geometric as og

    from . import ompl_adapter as oa

    space = oa.make_space(tmap, local, symmetric=symmetric)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    ss.setStateValidityChecker(oa.MapValidityChecker(si, tmap, guard))
    si.setMotionValidator(oa.ArcMotionValidator(si, local, guard))
    if local.objective == "length":
        obj = ob.PathLengthOptimizationObjective(si)
    else:
        # no cost-to-go for informed samplers: the wheel cannot take a Python one
        # (EXPLAINED_MESSAGES); BIT*'s queue orders by motionCostHeuristic to the goal
        obj = oa.ArcObjective(si, local, guard)
    ss.setOptimizationObjective(obj)
    a = space.allocState()
    a.setX(s0[0]); a.setY(s0[1]); a.setYaw(s0[2])  # noqa: E702
    b = space.allocState()
    b.setX(g0[0]); b.setY(g0[1]); b.setYaw(g0[2])  # noqa: E702
    ss.setStartAndGoalStates(a, b, 1e-6)
    del obj, a, b, si, space
    try:
        yield ss
    finally:
        ss.clear()
        del ss


def run_ompl(
    tmap: TerrainMap, local: LocalPlanner, key: str, s0: Pose3, g0: Pose3, time_s: float, iterations: int, seed: int, trace_dt: float | None = None
) -> tuple[list[Pose3] | None, dict[str, Any]]:
    """Build the OMPL setup, solve, and return plain poses and statistics (all OMPL released).

    Parameters
    ----------
    tmap, local, key : TerrainMap, LocalPlanner, str
        The map, its local planner (the edges' costs) and the planner (``ompl_adapter.PLANNERS``).
    s0, g0 : (float, float, float)
        Start and goal (x [m], y [m], heading [rad]).
    time_s, iterations, seed : float, int, int
        The budgets (wall clock [s], iterations: whichever ends first) and OMPL's RNG seed.
    trace_dt : float, optional
        Solve in steps of this length [s]; ``stats["cost_trace"]``: [elapsed s, iterations, best cost].

    Returns
    -------
    poses, stats : list of (float, float, float) or None, dict
        OMPL's route (None: no exact solution; its ends set to ``s0``, ``g0``), what it did.
    """
    from . import ompl_adapter as oa
    from .ompl_messages import ompl_log

    guard = oa.CallbackGuard()
    oa.seed_ompl(seed)
    counter = [0, 0]
    stats: dict[str, Any] = {"seed": seed}
    poses: list[Pose3] | None = None
    with ompl_log() as log, ompl_setup(tmap, local, s0, g0, guard, symmetric=key in oa._SYMMETRIC_SPACE) as ss:
        si = ss.getSpaceInformation()
        planner = oa.make_planner(key, si)
        try:
            ss.setPlanner(planner)
            ss.setup()
            t0, c0 = time.monotonic(), time.thread_time()
            if key == "prmstar":
                planner.growRoadmapPtc(oa.termination(guard, time_s, iterations, counter))
                stats["solve_s"] = time.monotonic() - t0
                if not guard.failed:
                    poses = _roadmap_query(planner, si, local, s0, g0)
            else:
                trace = []
                while True:
                    left = time_s - (time.monotonic() - t0)
                    before = counter[0]
                    ss.solve(oa.termination(guard, min(left, trace_dt or left), iterations, counter))
                    el = time.monotonic() - t0
                    if trace_dt:
                        trace.append([el, counter[0], float(planner.bestCost().value())])
                    # stop: budget spent, or the planner returned on its own (BIT* stops once
                    # its solution costs no more than the heuristic lower bound)
                    if guard.failed or trace_dt is None or el >= time_s or counter[0] > iterations or counter[0] - before <= 1:
                        break
                stats["solve_s"] = time.monotonic() - t0
                if trace_dt:
                    stats["cost_trace"] = trace
                if ss.haveExactSolutionPath() and not guard.failed:
                    poses = [oa.pose_of(s) for s in ss.getSolutionPath().getStates()]
            # OMPL's own answer before any refinement ("OMPL alone"), and this thread's CPU
            # time in the search (the planners run on it): a rate apart from the machine's load
            spent = time.monotonic() - t0
            stats["solve_cpu_s"] = time.thread_time() - c0
            stats["ompl_solved"] = poses is not None
            stats["ompl_cost"] = route_cost(local, poses) if poses is not None else None
            stats["iterations"] = counter[0]
            stats["stopped_by"] = "iterations" if counter[0] > iterations else "time" if spent >= time_s * 0.999 else "converged"
            stats.update(_graph_size(planner, si, key))
            stats["callbacks"] = dict(guard.calls)
        finally:
            # the planner first (it holds the problem), then the setup (ompl_setup's exit)
            planner.clear()
            del planner, si
    del ss  # the with-target stays bound: drop it before a traceback could hold this frame
    stats["ompl_messages"] = log.to_dict()
    guard.reraise()  # after the setup is released
    if poses is not None and len(poses) >= 2:
        poses[0] = s0
        poses[-1] = g0
    return poses, stats


def _graph_size(planner: Any, si: Any, key: str) -> dict[str, int]:
    """Size of the planner's graph. BIT* is asked for its batch count only: its
    ``getPlannerData`` copies every sample into a function-local *static* set inside OMPL
    (``BITstar::ImplicitGraph::getGraphAsPlannerData``, "so that the states live as long as
    the program"), which keeps the ``SpaceInformation`` alive until exit and makes nanobind
    report it as leaked (see docs/planner.md)."""
    from ompl import base as ob

    if key == "bitstar":
        return {"batches": int(planner.numBatches())}
    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    n = int(pd.numVertices())
    del pd
    return {"vertices": n}


def _roadmap_query(planner: Any, si: Any, local: LocalPlanner, s0: Pose3, g0: Pose3, k_conn: int = 15) -> list[Pose3] | None:
    """Directed A* over PRM*'s roadmap (edges costed by the local planner in the direction
    of travel; start and goal joined to their nearest roadmap vertices)."""
    from ompl import base as ob

    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    n = pd.numVertices()
    verts = [(pd.getVertex(i).getState()) for i in range(n)]
    pts: list[Pose3] = [(s.getX(), s.getY(), s.getYaw()) for s in verts]
    adj: list[set[int]] = [set(pd.getEdges(i)) for i in range(n)]
    for i in range(n):
        for j in adj[i]:
            adj[j].add(i)
    S, Gi = n, n + 1
    pts += [s0, g0]
    adj += [set(), set()]
    xy = np.array([(p[0], p[1]) for p in pts[:n]]) if n else np.zeros((0, 2))
    for idx, p in ((S, s0), (Gi, g0)):
        if n:
            d = np.hypot(xy[:, 0] - p[0], xy[:, 1] - p[1])
            for j in np.argsort(d)[:k_conn]:
                adj[idx].add(int(j))
                adj[int(j)].add(idx)
    adj[S].add(Gi)
    best = {S: 0.0}
    parent: dict[int, int] = {}
    heap = [(local.heuristic(s0, g0), 0.0, S)]
    done: set[int] = set()
    while heap:
        _, g, u = heapq.heappop(heap)
        if u in done:
            continue
        if u == Gi:
            path = [u]
            while path[-1] != S:
                path.append(parent[path[-1]])
            return [pts[i] for i in reversed(path)]
        done.add(u)
        for v in adj[u]:
            if v in done:
                continue
            c = local.connect(pts[u], pts[v])
            if not c.feasible:
                continue
            nv = g + c.cost
            if nv < best.get(v, math.inf):
                best[v] = nv
                parent[v] = u
                heapq.heappush(heap, (nv + local.heuristic(pts[v], g0), nv, v))
    return None


__all__ = ["ompl_setup", "run_ompl", "DEFAULT_ITERATIONS"]
