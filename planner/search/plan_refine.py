"""Refinement of a planned route with the local planner's costs: greedy shortcutting
(``shortcut_route``), a coarse pattern search over its poses and the continuous polish of
its vertices (``polish_vertices``), together ``refine_route``. Deterministic unless a
deadline stops them; never a dearer route.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from .dubins import propagate
from .local import LocalPlanner
from .local_words import Connection
from .plan_verify import path_points

Pose3 = tuple[float, float, float]


def route_cost(local: LocalPlanner, poses: Sequence[Pose3]) -> float:
    """A route's cost by the local planner: the sum of its connections' (the objective's unit).

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal.

    Returns
    -------
    float
        ``inf`` when an edge is infeasible.
    """
    return sum(local.connect(a, b).cost for a, b in zip(poses[:-1], poses[1:]))


def shortcut_route(local: LocalPlanner, poses: Sequence[Pose3]) -> list[Pose3]:
    """Greedy shortcutting with the local planner (deterministic).

    A run of edges is replaced by one direct connection when that is feasible and cheaper
    for the objective.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal.

    Returns
    -------
    list of (float, float, float)
        A subsequence of ``poses`` with the same ends.
    """
    pts = list(poses)
    i = 0
    while i < len(pts) - 2:
        seg_costs = [local.connect(a, b).cost for a, b in zip(pts[i:-1], pts[i + 1 :])]
        cum = np.cumsum(seg_costs)
        best = None
        for j in range(len(pts) - 1, i + 1, -1):
            c = local.connect(pts[i], pts[j])
            if c.feasible and c.cost < cum[j - i - 1] - 1e-9:
                best = j
                break
        if best is not None:
            pts = pts[: i + 1] + pts[best:]
        i += 1
    return pts


def _poses_near_ends(local: LocalPlanner, poses: Sequence[Pose3], spacing_m: float) -> list[Pose3]:
    """Insert poses on each edge's own connection ``spacing_m`` from both of its ends (one in
    the middle of an edge shorter than twice that, none on one shorter than ``spacing_m``):
    the route is unchanged, the new poses are degrees of freedom next to its vertices."""
    out: list[Pose3] = [poses[0]]
    for a, b in zip(poses[:-1], poses[1:]):
        c = local.connect(a, b)
        L = c.length_m if c.feasible and math.isfinite(c.length_m) else 0.0
        at = [spacing_m, L - spacing_m] if L > 2 * spacing_m else [L / 2] if L > spacing_m else []
        pieces = c.pieces(a) if at else []
        new: list[Pose3] = []
        for s in at:
            for p in pieces:
                if p.turn_in_place:
                    continue
                if s <= p.length_m:
                    q = propagate(p.travel_start, p.curvature, s)
                    new.append((q[0], q[1], q[2] - math.pi) if p.reverse else q)
                    break
                s -= p.length_m
        # kept where the pieces reconnect feasibly and within 1 % of the edge's cost (their
        # chunks differ; a pose next to an obstacle may not reconnect)
        chain = [a] + new + [b]
        parts = [local.connect(u, w) for u, w in zip(chain[:-1], chain[1:])]
        if new and all(q.feasible for q in parts) and sum(q.cost for q in parts) <= c.cost + 0.01 * max(1.0, abs(c.cost)):
            out += new
        out.append(b)
    return out


#: cap on the candidate poses the continuous vertex polish costs (``polish_vertices``)
POLISH_TRIALS = 6000


#: the polish's first and last step [m]
POLISH_STEPS_M = (0.5, 0.004)


#: the polish adds a pose along edges longer than this before its second descent [m]
POLISH_INSERT_M = 1.5


@dataclass
class RefineStats:
    """What ``refine_route`` did.

    Attributes
    ----------
    cost_before, cost_after : float
        The route's cost (objective's unit).
    trials, accepted : int
        Moves tried and kept.
    seconds : float
    stopped_by : str
        ``"converged"``, ``"trials"`` or ``"time"``.
    polish_trials, polish_accepted, polish_removed : int
        The continuous polish's candidate poses costed, moves kept and vertices removed.
    """

    cost_before: float = math.inf
    cost_after: float = math.inf
    trials: int = 0
    accepted: int = 0
    seconds: float = 0.0
    stopped_by: str = "converged"
    polish_trials: int = 0
    polish_accepted: int = 0
    polish_removed: int = 0

    def to_dict(self) -> dict[str, Any]:
        """The statistics as a JSON-ready dict."""
        return dict(self.__dict__)


def refine_route(
    local: LocalPlanner, poses: Sequence[Pose3], *, max_trials: int = 1500, deadline: float | None = None, spacing_m: float = POLISH_INSERT_M,
    polish_trials: int = POLISH_TRIALS,
) -> tuple[list[Pose3], RefineStats]:
    """Local descent of the route's objective over its interior poses, then shortcutting.

    The planner's answer is a sample-based approximation; this moves each waypoint sideways,
    along its heading and in heading, keeping a move when the two edges it touches get
    cheaper and stay feasible, with the step halved when a sweep finds nothing. Costs are the
    local planner's, which agree with the exact model to ~1 % (same margin, same speed rule;
    docs/planner.md). Deterministic unless ``deadline`` stops it first. Never returns a
    dearer route.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal.
    max_trials : int
        Cap on the moves tried.
    deadline : float, optional
        A ``time.monotonic()`` value to stop at.
    spacing_m : float
        The polish adds poses near the ends of edges longer than this [m]
        (``polish_vertices``'s ``insert_m``).
    polish_trials : int
        Cap on the candidate poses of the final continuous polish (``polish_vertices``).

    Returns
    -------
    poses : list of (float, float, float)
    stats : RefineStats
    """
    t0 = time.monotonic()
    st = RefineStats()

    def cost(a: Pose3, b: Pose3) -> float:
        return local.connect(a, b).cost

    def total(pts: Sequence[Pose3]) -> float:
        return sum(cost(a, b) for a, b in zip(pts[:-1], pts[1:]))

    orig = list(poses)
    st.cost_before = total(orig)
    pts = shortcut_route(local, orig)
    free = local._tables.free_at
    # the few poses the shortcut kept, coarse steps in their own frame (moves of metres,
    # heading included), then the continuous polish (fine steps, headings re-aimed, poses
    # added near the ends of long edges so the route can bend where it had no waypoint)
    _descend(pts, st, cost, free, max_trials, deadline, 2.0, DESCENT_STEP_MIN_M)
    pts = shortcut_route(local, pts)
    if st.stopped_by != "time":  # its own trial budget
        pts = polish_vertices(local, pts, st, max_trials=polish_trials, deadline=deadline, insert_m=spacing_m)
    st.cost_after = total(pts)
    if not st.cost_after <= st.cost_before:
        pts, st.cost_after = orig, st.cost_before
    st.seconds = time.monotonic() - t0
    return pts, st


def polish_vertices(local: LocalPlanner, poses: Sequence[Pose3], st: RefineStats | None = None, *, max_trials: int = POLISH_TRIALS,
                    deadline: float | None = None, steps_m: tuple[float, float] = POLISH_STEPS_M, insert_m: float = POLISH_INSERT_M) -> list[Pose3]:
    """Continuous polish of a route's interior vertices with the local planner's costs.

    A route from a search has its vertices where the search put them (lattice points,
    samples) and its headings from a finite set. This compass search moves each interior
    vertex in 8 directions by a step halved from ``steps_m[0]`` to ``steps_m[1]``; each
    candidate position keeps the vertex's heading or is re-aimed along the bearing from the
    vertex before or to the vertex after (forward, and backward where reversing is allowed):
    a turn in place then sits at the vertex and the straights on either side take any
    heading, so the route is not bound to the search's directions. A vertex is dropped when
    one connection past it costs no more than its two edges; after the first descent a pose
    is added along every edge longer than ``insert_m`` (on the edge's own curve: the route
    is unchanged) and the descent runs once more from a quarter of the first step, so the
    route can bend round a corner or a hill where it had no vertex.

    Every candidate is costed by the local planner (its words, limits, clearance and speed
    rule; a candidate edge tries the words at the radius the edge uses now and the words
    without arcs, a subset, so its cost bounds the full connection's), so the route stays
    feasible and a move is kept only when the route gets cheaper. Deterministic unless
    ``deadline`` stops it.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal; the ends stay.
    st : RefineStats, optional
        Counts the trials (``polish_trials``, ``polish_accepted``, ``polish_removed``).
    max_trials : int
        Cap on the candidate poses costed.
    deadline : float, optional
        A ``time.monotonic()`` value to stop at.
    steps_m : (float, float)
        First and last step [m].
    insert_m : float
        Edges longer than this get a pose added before the second descent [m].

    Returns
    -------
    list of (float, float, float)
        The polished poses (never a dearer route than ``poses``).
    """
    st = st if st is not None else RefineStats()
    pts = list(poses)
    budget = [0]

    def out_of_budget() -> bool:
        return budget[0] >= max_trials or (deadline is not None and time.monotonic() >= deadline)

    _polish_pass(local, pts, st, budget, out_of_budget, steps_m[0], steps_m[1], drop=True)
    if not out_of_budget() and len(pts) > 2:
        # the added poses are collinear: dropped only after they had their chance to move
        before = list(pts)
        pts[:] = _poses_near_ends(local, pts, insert_m)
        _polish_pass(local, pts, st, budget, out_of_budget, steps_m[0] / 4, steps_m[1], drop=False)
        _polish_pass(local, pts, st, budget, out_of_budget, steps_m[1], steps_m[1], drop=True)
        if not route_cost(local, pts) < route_cost(local, before):
            pts[:] = before
    st.polish_trials += budget[0]
    if out_of_budget() and st.stopped_by == "converged":
        st.stopped_by = "trials" if budget[0] >= max_trials else "time"
    return pts


def _edge_words(local: LocalPlanner, a: Pose3, b: Pose3, like: Connection) -> list[Any]:
    """The candidate words a -> b at the radius ``like`` uses, and those without arcs."""
    r = like.word.radius_m if like.word is not None else math.inf
    return local.words(a, b, radii_m=(r,))


def _polish_pass(local: LocalPlanner, pts: list[Pose3], st: RefineStats, budget: list[int], out_of_budget: Callable[[], bool], step: float, step_min: float,
                 drop: bool) -> None:
    """One compass descent of ``polish_vertices`` over ``pts`` (in place); ``drop``: a
    vertex no move improves is dropped where the route is no dearer without it."""
    free = local._tables.free_at
    dirs = tuple((math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)) for k in range(8))
    # heading of a candidate: kept, or along the bearing from the vertex before / to the
    # vertex after (and those reversed where reversing is allowed)
    aims = [(0, 0.0)] + [(side, f) for side in (1, 2) for f in ((0.0, math.pi) if local.reverse else (0.0,))]

    def pose(a: Pose3, p: Pose3, b: Pose3, x: float, y: float, aim: tuple[int, float]) -> Pose3:
        side, f = aim
        if side == 0:
            return (x, y, p[2])
        h = math.atan2(y - a[1], x - a[0]) if side == 1 else math.atan2(b[1] - y, b[0] - x)
        return (x, y, math.remainder(h + f, 2 * math.pi))

    def costs(a: Pose3, b: Pose3, qs: list[Pose3], ca: Connection, cb: Connection) -> list[float]:
        budget[0] += len(qs)
        n = len(qs)
        cs = local.connect_many([(a, q, _edge_words(local, a, q, ca)) for q in qs] + [(q, b, _edge_words(local, q, b, cb)) for q in qs])
        return [cs[k].cost + cs[n + k].cost if cs[k].feasible and cs[n + k].feasible else math.inf for k in range(n)]

    while step >= step_min and not out_of_budget():
        improved = False
        i = 1
        while i < len(pts) - 1 and not out_of_budget():
            a, p, b = pts[i - 1], pts[i], pts[i + 1]
            ca, cb = local.connect(a, p), local.connect(p, b)
            base = ca.cost + cb.cost
            if not math.isfinite(base):
                i += 1
                continue
            moves = [(d, aim) for d in dirs for aim in aims if free(p[0] + step * d[0], p[1] + step * d[1])]
            cands = [pose(a, p, b, p[0] + step * d[0], p[1] + step * d[1], aim) for d, aim in moves]
            cs = costs(a, b, cands, ca, cb) if cands else []
            tol = 1e-9 * max(1.0, abs(base))
            # the cheapest candidate whose edges are clear at dense samples too (the costs
            # sample every ds; a move must not slip a corner between two samples)
            k = next((k for k in sorted(range(len(cs)), key=cs.__getitem__)[:4] if cs[k] < base - tol and _dense_clear(local, a, cands[k], b)), -1)
            if k >= 0:
                q, best = cands[k], cs[k]
                (dx, dy), aim = moves[k]
                far = 2 * step
                # keep going the same way with the step doubled while that pays
                while not out_of_budget() and free(p[0] + far * dx, p[1] + far * dy):
                    q2 = pose(a, p, b, p[0] + far * dx, p[1] + far * dy, aim)
                    c2 = costs(a, b, [q2], ca, cb)[0]
                    if not c2 < best - tol or not _dense_clear(local, a, q2, b):
                        break
                    q, best, far = q2, c2, 2 * far
                pts[i] = q
                st.polish_accepted += 1
                improved = True
            elif drop:
                # no move helps: drop the vertex if the route is no dearer without it
                # (collinear vertices differ by their chunking only)
                direct = local.connect(a, b)
                if direct.feasible and direct.cost <= base * (1 + 1e-9):
                    del pts[i]
                    st.polish_removed += 1
                    improved = True
                    continue
            i += 1
        if not improved:
            # no vertex moves alone: slide neighbouring pairs together (both edges of a
            # crossing move at once) before the step is halved
            for i in range(1, len(pts) - 2):
                if out_of_budget():
                    break
                improved |= _pair_move(local, pts, i, step, dirs, budget, st)
        if not improved:
            step /= 2


def _pair_move(local: LocalPlanner, pts: list[Pose3], i: int, step: float, dirs: Sequence[tuple[float, float]], budget: list[int], st: RefineStats) -> bool:
    """Translate vertices ``i`` and ``i + 1`` together by ``step`` in the cheapest of ``dirs``
    where that makes the route cheaper and stays clear (in place; True if moved)."""
    free = local._tables.free_at
    a, p, q, b = pts[i - 1], pts[i], pts[i + 1], pts[i + 2]
    c0, c1, c2 = local.connect(a, p), local.connect(p, q), local.connect(q, b)
    base = c0.cost + c1.cost + c2.cost
    if not math.isfinite(base):
        return False
    moved = [((p[0] + step * dx, p[1] + step * dy, p[2]), (q[0] + step * dx, q[1] + step * dy, q[2])) for dx, dy in dirs]
    moved = [m for m in moved if free(m[0][0], m[0][1]) and free(m[1][0], m[1][1])]
    if not moved:
        return False
    budget[0] += len(moved)
    n = len(moved)
    cs = local.connect_many([(a, m[0], _edge_words(local, a, m[0], c0)) for m in moved] + [(m[0], m[1], _edge_words(local, m[0], m[1], c1)) for m in moved]
                            + [(m[1], b, _edge_words(local, m[1], b, c2)) for m in moved])
    tot = [cs[k].cost + cs[n + k].cost + cs[2 * n + k].cost if cs[k].feasible and cs[n + k].feasible and cs[2 * n + k].feasible else math.inf for k in range(n)]
    for k in sorted(range(n), key=tot.__getitem__)[:4]:
        if not tot[k] < base - 1e-9 * max(1.0, abs(base)):
            break
        if _dense_clear(local, a, moved[k][0], moved[k][1]) and _dense_clear(local, moved[k][0], moved[k][1], b):
            pts[i], pts[i + 1] = moved[k]
            st.polish_accepted += 1
            return True
    return False


def _dense_clear(local: LocalPlanner, a: Pose3, q: Pose3, b: Pose3) -> bool:
    """Whether the route's connections a -> q -> b are clear of obstacles every
    ``CLEAR_DS_M`` along their pieces (on the conservative raster: the polish is fast)."""
    for u, w in ((a, q), (q, b)):
        x, y = path_points(local.connect(u, w).pieces(u))
        if not bool(np.all(local.model.raster.is_free(x, y))):
            return False
    return True


#: the coarse descent's last step [m] (the polish takes over below it)
DESCENT_STEP_MIN_M = 0.2


def _descend(pts: list[Pose3], st: RefineStats, cost: Callable[[Pose3, Pose3], float], free: Callable[[float, float], bool], max_trials: int, deadline: float | None, step0: float,
             step_min: float = 0.1) -> None:
    """Pattern search over the interior poses of ``pts`` (in place); steps ``step0`` [m]
    (and ``step0 / 5`` rad) halved down to ``step_min``."""
    step_xy, step_h = step0, step0 / 5
    while step_xy >= step_min:
        improved = False
        for i in range(1, len(pts) - 1):
            a, p, b = pts[i - 1], pts[i], pts[i + 1]
            best = cost(a, p) + cost(p, b)
            ch, sh = math.cos(p[2]), math.sin(p[2])
            for dl, dt, dh in ((step_xy, 0, 0), (-step_xy, 0, 0), (0, step_xy, 0), (0, -step_xy, 0), (0, 0, step_h), (0, 0, -step_h)):
                if st.trials >= max_trials or (deadline is not None and time.monotonic() >= deadline):
                    st.stopped_by = "trials" if st.trials >= max_trials else "time"
                    break
                q = (p[0] + dt * ch - dl * sh, p[1] + dt * sh + dl * ch, p[2] + dh)
                if not free(q[0], q[1]):
                    continue
                st.trials += 1
                c = cost(a, q) + cost(q, b)
                if c < best - 1e-9:
                    best, p = c, q
                    ch, sh = math.cos(p[2]), math.sin(p[2])
                    st.accepted += 1
                    improved = True
            pts[i] = p
            if st.stopped_by != "converged":
                break
        if st.stopped_by != "converged":
            break
        if not improved:
            step_xy, step_h = step_xy / 2, step_h / 2


__all__ = ["route_cost", "shortcut_route", "refine_route", "polish_vertices", "RefineStats", "POLISH_TRIALS", "POLISH_STEPS_M", "POLISH_INSERT_M"]
