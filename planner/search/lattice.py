"""A deterministic state lattice over (x, y, heading), searched with A*: the reference
planner (``plan --planner lattice``) that OMPL's sampling planners are measured against,
and a planner that gives the same answer every time (the family of SBMPO, the planner of
the chapter authors' lab).

Lattice. Positions on a square grid of ``res_m`` anchored at the start; 16 headings, the
directions of the grid vectors (1,0), (2,1), (1,1), (1,2), ... (so that a straight
primitive ends exactly on a lattice state). Motion primitives from a state of heading k:

- straight: one grid vector along k (and backwards where reversing is allowed);
- turn in place to k +- 1 (where the map allows turns in place);
- arcs: to heading k +- 1 and k +- 2, ending at the sum of the two headings' grid vectors,
  by the cheapest feasible Dubins word over the local planner's radii.

Every primitive is costed by the same ``LocalPlanner`` as OMPL's edges (same words, tables,
limits and objective), all successors of a state in one vectorised call
(``LocalPlanner.connect_many``). The start (off-lattice heading allowed) is joined to the
lattice states at its position by turns in place and by the primitives of its nearest
heading; every expanded state within ``goal_radius_m`` of the goal tries the local
planner's direct connection to it (the analytic expansion of Hybrid A*). The heuristic is
the local planner's admissible ``heuristic``, so the route is optimal over the lattice's
routes (resolution-optimal), up to the goal connections tried.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from .dubins import shortest_radii
from .local import LocalPlanner
from .local_costing import Primitives
from .local_words import wrap_angle

Pose3 = tuple[float, float, float]

#: grid vectors of the 16 lattice headings, CCW from +x
DIRECTIONS = ((1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1), (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1))
HEADINGS = tuple(math.atan2(dy, dx) for dx, dy in DIRECTIONS)


@dataclass(frozen=True)
class LatticeSpec:
    """Lattice resolution and search budget.

    Attributes
    ----------
    res_m : float
        Grid spacing [m].
    goal_radius_m : float
        Distance to the goal [m] within which expanded states try a direct connection.
    max_expansions : int
        The search budget.
    """

    res_m: float = 1.0
    goal_radius_m: float = 3.0
    max_expansions: int = 200_000


@dataclass
class LatticeResult:
    """Outcome of a lattice search.

    Attributes
    ----------
    poses : list of (float, float, float) or None
        The route (None: no route in the lattice).
    cost : float
        Its cost in the objective's unit.
    stats : dict
        What the search did.
    """

    poses: list[Pose3] | None
    cost: float = math.inf
    stats: dict[str, Any] = field(default_factory=dict)


#: lattice spacings tried in turn [m] until one has a route (a narrow gap needs a finer one)
RESOLUTIONS_M = (1.0, 0.5, 0.25)


def lattice_route(local: LocalPlanner, s0: Pose3, g0: Pose3, *, upper_bound: float = math.inf, resolutions_m: tuple[float, ...] = RESOLUTIONS_M,
                  progress: Callable[[str], None] | None = None) -> LatticeResult:
    """``lattice_search`` at the coarsest of ``resolutions_m`` that has a route below ``upper_bound``.

    Deterministic; ``stats["tried"]`` lists each attempt.

    Parameters
    ----------
    local : LocalPlanner
        Costs every primitive (the same words, tables and speed rule as OMPL's edges).
    s0, g0 : (float, float, float)
        Start and goal (x [m], y [m], heading [rad]).
    upper_bound : float
        Cost of a route already known (the objective's unit).
    resolutions_m : tuple of float
        Lattice spacings to try, coarsest first [m].
    progress : callable, optional

    Returns
    -------
    LatticeResult
    """
    tried = []
    r = LatticeResult(None)
    for res in resolutions_m:
        r = lattice_search(local, s0, g0, LatticeSpec(res_m=res), upper_bound=upper_bound, progress=progress)
        tried.append(dict(r.stats))
        if r.poses is not None:
            break
    r.stats["tried"] = tried
    return r


def _nearest_heading(h: float) -> int:
    return min(range(len(HEADINGS)), key=lambda k: abs(wrap_angle(HEADINGS[k] - h)))


def _successors(local: LocalPlanner, pose: Callable[[int, int, int], Pose3], node: tuple[int, int, int], a: Pose3) -> list[tuple[tuple[int, int, int], Pose3, list | None]]:
    """The lattice neighbours of ``node`` (at pose ``a``) with their candidate words
    (``None``: the local planner's own): one grid vector ahead (and back where reversing
    is allowed), a heading step either way in place, and the arcs to the next cell at
    the neighbouring headings (Dubins words at each radius)."""
    i, j, k = node
    nh = len(HEADINGS)
    out: list[tuple[tuple[int, int, int], Pose3, list | None]] = []
    dx, dy = DIRECTIONS[k]
    b = pose(i + dx, j + dy, k)
    out.append(((i + dx, j + dy, k), b, [("S", (math.hypot(b[0] - a[0], b[1] - a[1]),), math.inf)] if a[2] == HEADINGS[k] else None))
    if local.reverse:  # one grid vector backwards
        b = pose(i - dx, j - dy, k)
        out.append(((i - dx, j - dy, k), b, [("s", (math.hypot(b[0] - a[0], b[1] - a[1]),), math.inf)] if a[2] == HEADINGS[k] else None))
    if local.turn_in_place:
        for s in (-1, 1):
            k2 = (k + s) % nh
            out.append(((i, j, k2), pose(i, j, k2), [("T", (wrap_angle(HEADINGS[k2] - a[2]),), math.inf)]))
    if local.radii_m:
        for s in (-1, 1, -2, 2):
            k2 = (k + s) % nh
            ex, ey = DIRECTIONS[k2]
            n2 = (i + dx + ex, j + dy + ey, k2)
            b = pose(*n2)
            out.append((n2, b, [(t, (l0, l1, l2), r) for r, (t, l0, l1, l2) in zip(local.radii_m, shortest_radii(a, b, local.radii_m))]))
    return out


def _primitive_set(local: LocalPlanner, res: float, k: int) -> tuple[list[tuple[int, int, int]], Primitives]:
    """The successors of every lattice state of heading ``k`` as node offsets and their
    connections prepared from the origin (the same words as ``_successors``: a primitive's
    geometry does not depend on where it starts)."""
    origin = (0.0, 0.0, HEADINGS[k])

    def pose(i: int, j: int, kk: int) -> Pose3:
        return (i * res, j * res, HEADINGS[kk])

    succ = _successors(local, pose, (0, 0, k), origin)
    offs = [n for n, _, _ in succ]
    prim = local.primitives(HEADINGS[k], [(b, w if w is not None else local.words(origin, b)) for _, b, w in succ])
    return offs, prim


@dataclass
class _Lattice:
    """The lattice of one search: the pose of each state (anchored at the start) and the
    costed successors of a state, each heading's primitives prepared once."""

    local: LocalPlanner
    s0: Pose3
    g0: Pose3
    res: float
    prims: dict[int, tuple[list[tuple[int, int, int]], Primitives]] = field(default_factory=dict)

    def pose(self, i: int, j: int, k: int) -> Pose3:
        return (self.s0[0] + i * self.res, self.s0[1] + j * self.res, HEADINGS[k])

    def successors(self, u: Any, a: Pose3, near_goal: bool, closed: set[Any]) -> list[tuple[tuple[Any, Pose3], Any]]:
        """((state, pose), connection) of every successor of state ``u`` at pose ``a`` not
        yet closed (the goal's direct connection where ``near_goal``)."""
        local, pose = self.local, self.pose
        if u == START:
            k0 = _nearest_heading(self.s0[2])
            cand = [((0, 0, k), pose(0, 0, k), [("T", (wrap_angle(HEADINGS[k] - self.s0[2]),), math.inf)]) for k in range(len(HEADINGS)) if local.turn_in_place]
            cand += [c for c in _successors(local, pose, (0, 0, k0), self.s0) if c[0] != (0, 0, k0)]
            if near_goal:
                cand.append((GOAL, self.g0, None))
            cand = [c for c in cand if c[0] not in closed]
            return list(zip([(v, b) for v, b, _ in cand], local.connect_many([(a, b, w) for _, b, w in cand]))) if cand else []
        # a lattice state: its successors' geometry is its heading's, prepared once
        i, j, k = u
        if k not in self.prims:
            self.prims[k] = _primitive_set(local, self.res, k)
        offs, prim = self.prims[k]
        scored = [(((i + di, j + dj, k2), pose(i + di, j + dj, k2)), c) for (di, dj, k2), c in zip(offs, local.connect_primitives(prim, a[0], a[1]))]
        if near_goal and GOAL not in closed:
            scored.append(((GOAL, self.g0), local.connect_many([(a, self.g0, None)])[0]))
        return scored


#: the search's start and goal states (the lattice's are (i, j, k) tuples)
START, GOAL = "start", "goal"


def lattice_search(
    local: LocalPlanner,
    s0: Pose3,
    g0: Pose3,
    spec: LatticeSpec = LatticeSpec(),
    *,
    deadline: float | None = None,
    upper_bound: float = math.inf,
    progress: Callable[[str], None] | None = None,
) -> LatticeResult:
    """A* from ``s0`` to ``g0`` over the lattice (see the module docstring).

    Parameters
    ----------
    local : LocalPlanner
        Costs every primitive (the same words, tables and speed rule as OMPL's edges).
    s0, g0 : (float, float, float)
        Start and goal (x [m], y [m], heading [rad]).
    spec : LatticeSpec
        Spacing and headings of the lattice.
    deadline : float, optional
        A ``time.monotonic()`` value that stops the search early (then the result is not
        reproducible: ``stats["stopped_by"] == "time"``).
    upper_bound : float
        The cost of a route already known (the objective's unit); states whose admissible
        estimate reaches it are not searched (the answer is the same lattice optimum when
        that is cheaper, else no route).
    progress : callable, optional

    Returns
    -------
    LatticeResult
    """
    t0 = time.monotonic()
    lat = _Lattice(local, s0, g0, spec.res_m)
    g_best: dict[Any, float] = {START: 0.0}
    parent: dict[Any, Any] = {}
    where: dict[Any, Pose3] = {START: s0, GOAL: g0}
    heap: list[tuple[float, float, int, Any]] = [(local.heuristic(s0, g0), 0.0, 0, START)]
    tie = 0
    closed: set[Any] = set()
    expansions = 0
    stopped = "exhausted"
    goal_r2 = spec.goal_radius_m**2
    while heap:
        f, g, _, u = heapq.heappop(heap)
        if u in closed or g > g_best.get(u, math.inf):
            continue
        if u == GOAL:
            stopped = "goal"
            break
        closed.add(u)
        expansions += 1
        if expansions > spec.max_expansions:
            stopped = "expansions"
            break
        if deadline is not None and time.monotonic() >= deadline:
            stopped = "time"
            break
        if progress and expansions % 2000 == 0:
            progress(f"lattice: {expansions} states expanded, best f = {f:.1f}")
        a = where[u]
        for (v, b), c in lat.successors(u, a, (a[0] - g0[0]) ** 2 + (a[1] - g0[1]) ** 2 <= goal_r2, closed):
            if v in closed or not c.feasible:
                continue
            nv = g + c.cost
            # better than before, and below the known route's cost by the admissible estimate
            if nv < g_best.get(v, math.inf) - 1e-12 and (fv := nv + local.heuristic(b, g0)) < upper_bound:
                g_best[v] = nv
                parent[v] = u
                where[v] = b
                tie += 1
                heapq.heappush(heap, (fv, nv, tie, v))
    stats = {"expansions": expansions, "states": len(g_best), "stopped_by": stopped, "search_s": time.monotonic() - t0, "res_m": spec.res_m, "headings": len(HEADINGS)}
    if stopped != "goal":
        return LatticeResult(None, math.inf, stats)
    path = [GOAL]
    while path[-1] != START:
        path.append(parent[path[-1]])
    return LatticeResult([where[n] for n in reversed(path)], g_best[GOAL], stats)


__all__ = ["LatticeSpec", "LatticeResult", "lattice_search", "lattice_route", "RESOLUTIONS_M", "DIRECTIONS", "HEADINGS"]
