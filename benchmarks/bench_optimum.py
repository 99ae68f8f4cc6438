"""An independent reference optimum for the energy routes, and the planner measured against it.

The reference (``reference_optimum``) shares only the planner's steady-state accounting
(``LocalPlanner``'s costs of single straights and turns in place: the same tables, 2 %
power reserve and speed rule) and its final dense exact evaluation; its search and its
polish are its own:

1. **Dense-heading graph.** Nodes on a square grid of ``res_m`` (anchored at the start);
   headings = every primitive grid vector ``(dx, dy)`` (``gcd = 1``) no longer than
   ``reach`` cells (reach 8: 120 headings, 3 deg apart on average, 1.1-8.1 deg). States
   (node, heading); moves: one grid vector straight ahead (and back where the map allows
   reversing), a turn in place to the next heading either way; the start
   turns in place to every heading, nodes within ``goal_reach_m`` of the goal join it by
   turn-straight-turn. Dijkstra (``scipy.sparse.csgraph``) over these moves.
2. **Continuous polish.** The graph route as a polyline (its vertices where it turns or
   changes between forward and backward), then a compass search over every interior
   vertex's position in 8 directions from 1 m down to 2 mm, neighbouring pairs slid
   together where no vertex moves alone, vertex deletion, and vertex insertion at the middle
   of legs longer than 1.5 m (so the route can bend round a hill); every move clear of
   obstacles every 1 cm;
   each leg is a straight at the bearing between its vertices, the vertices turn in
   place: the heading of every leg is continuous, not from a set.
3. **Exact.** The polished route goes through the planner's ``route_result`` (every limit
   verified densely, the exact model's energy), as the planner's own routes do.

It has no arcs: where an arc is cheaper than the polyline (a hill's flank) the planner can
come out below it (ratio < 1); its polish is a local descent from its graph route, so it is
an upper bound of the optimum (the dead-end corridor: the planner's route is 2.7 % cheaper).

Maps: ``outdoor`` and the four of ``tests/data/optimum_maps`` (a maze of rectangles, an
oblique grass band in asphalt, a 2 m hill on the straight line, a dead-end corridor to back
out of; written for this benchmark, not the issue's kept-aside maps).

Reported per map: the reference's energy, the planner's (``plan`` defaults: BIT* 2 s plus
the lattice check) for seeds 1..``--seeds``, planner / reference, the seeds' spread
(max - min) / min, every route's dense worst excess over a limit and peak motor power,
and the lattice pass's time (``stats["lattice_check"]["seconds"]``, outside ``--time``).

``--before DIR`` plans the same maps and seeds with the code of another checkout (today's
main: ``mkdir DIR && git archive main | tar -x -C DIR``) in a subprocess, in the same run.

Usage: python benchmarks/bench_optimum.py [--json] [--maps outdoor,maze,band,hill,reverse]
       [--seeds 3] [--res 0.5] [--reach 8] [--before DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if "--plans-only" not in sys.argv:  # the --before subprocess plans with the checkout on its PYTHONPATH
    import _checkout  # noqa: F401  (this checkout, not an installed copy)

MAP_DIR = Path(__file__).resolve().parents[1] / "tests" / "data" / "optimum_maps"
MAPS = ("outdoor", "maze", "band", "hill", "reverse")

Pose3 = tuple[float, float, float]


def load(name: str) -> Any:
    """A benchmark map by short name (``outdoor`` is the shipped scenario)."""
    from skidsteer.planner.world.maps import load_map

    p = MAP_DIR / f"{name}.toml"
    return load_map(p if p.exists() else name)


def _wrap(a: np.ndarray | float) -> Any:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def headings(reach: int) -> list[tuple[int, int]]:
    """The primitive grid vectors no longer than ``reach`` cells, CCW from +x."""
    out = [(dx, dy) for dx in range(-reach, reach + 1) for dy in range(-reach, reach + 1) if (dx or dy) and math.gcd(dx, dy) == 1 and dx * dx + dy * dy <= reach * reach]
    return sorted(out, key=lambda v: math.atan2(v[1], v[0]) % (2 * math.pi))


def _costs(local: Any, queries: Sequence[tuple[Pose3, str, tuple[float, ...]]], batch: int = 20000) -> np.ndarray:
    """Cost [J] of each (pose, word types, amounts) by the planner's accounting (inf: infeasible)."""
    out = np.full(len(queries), math.inf)
    for k in range(0, len(queries), batch):
        part = queries[k : k + batch]
        cs = local.connect_many([(a, a, [(t, amt, math.inf)]) for a, t, amt in part])
        out[k : k + len(part)] = [c.cost if c.feasible else math.inf for c in cs]
    return out


def _word(h_in: float, a: np.ndarray, b: np.ndarray, back: bool, tail: float) -> tuple[str, tuple[float, ...], float]:
    d = float(math.hypot(b[0] - a[0], b[1] - a[1]))
    h = math.atan2(b[1] - a[1], b[0] - a[0]) + (math.pi if back else 0.0)
    return ("TsT" if back else "TST", (float(_wrap(h - h_in)), d, tail), h)


class _Polyline:
    """A route of straight legs between vertices with turns in place at them."""

    def __init__(self, local: Any, s0: Pose3, g0: Pose3, pts: list[np.ndarray], back: list[bool]) -> None:
        self.local, self.s0, self.g0, self.pts, self.back = local, s0, g0, pts, back

    def leg_costs(self, pts: list[np.ndarray], back: list[bool], legs: Sequence[int]) -> np.ndarray:
        """Cost of the given legs (each with the turn at its first vertex; the last with the goal's turn)."""
        n = len(pts) - 1
        qs = []
        for i in legs:
            if i == 0:
                h_in = self.s0[2]
            else:
                _, _, h_in = _word(0.0, pts[i - 1], pts[i], back[i - 1], 0.0)
            t, amt, h = _word(h_in, pts[i], pts[i + 1], back[i], 0.0)
            if i == n - 1:
                amt = (amt[0], amt[1], float(_wrap(self.g0[2] - h)))
            if amt[1] < 1e-6:
                return np.full(len(legs), math.inf)
            qs.append(((float(pts[i][0]), float(pts[i][1]), h_in), t, amt))
        return _costs(self.local, qs)

    def total(self, pts: list[np.ndarray] | None = None, back: list[bool] | None = None) -> float:
        pts = self.pts if pts is None else pts
        back = self.back if back is None else back
        return float(np.sum(self.leg_costs(pts, back, range(len(pts) - 1))))

    def poses(self) -> list[Pose3]:
        """The planner's poses: each vertex at the heading of the leg leaving it."""
        out: list[Pose3] = [self.s0]
        for i in range(1, len(self.pts) - 1):
            _, _, h = _word(0.0, self.pts[i], self.pts[i + 1], self.back[i], 0.0)
            out.append((float(self.pts[i][0]), float(self.pts[i][1]), h))
        return out + [self.g0]


def _clear(local: Any, pts: Sequence[np.ndarray], ds: float = 0.01) -> bool:
    """The straight legs between ``pts`` clear of obstacles every ``ds`` [m] (the costs
    sample every 0.2 m: a polished vertex must not slip a corner between two samples)."""
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(2, math.ceil(float(np.hypot(*(b - a))) / ds) + 1)
        t = np.linspace(0.0, 1.0, n)
        if not bool(np.all(local.model.raster.is_free(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))):
            return False
    return True


def _polish(pl: _Polyline, step0: float = 1.0, step_min: float = 0.002, insert_m: float = 1.5, max_vertices: int = 40) -> int:
    """Compass search over the interior vertices (in place); returns the trials made."""
    dirs = [(math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)) for k in range(8)]
    trials = 0
    for rnd in range(3):
        step = step0
        while step >= step_min:
            improved = False
            i = 1
            while i < len(pl.pts) - 1:
                legs = [j for j in (i - 1, i, i + 1) if 0 <= j < len(pl.pts) - 1]
                base = float(np.sum(pl.leg_costs(pl.pts, pl.back, legs)))
                best, best_p = base, None
                for dx, dy in dirs:
                    q = pl.pts[i] + step * np.array([dx, dy])
                    trial = pl.pts[:i] + [q] + pl.pts[i + 1 :]
                    trials += 1
                    c = float(np.sum(pl.leg_costs(trial, pl.back, legs)))
                    if c < best - 1e-9:
                        best, best_p = c, q
                if best_p is not None and _clear(pl.local, [pl.pts[i - 1], best_p, pl.pts[i + 1]]):
                    pl.pts[i] = best_p
                    improved = True
                # delete the vertex when that is cheaper (legs of the same direction only)
                if pl.back[i - 1] == pl.back[i] and len(pl.pts) > 2:
                    trial, tb = pl.pts[:i] + pl.pts[i + 1 :], pl.back[:i] + pl.back[i + 1 :]
                    legs2 = [j for j in (i - 2, i - 1, i) if 0 <= j < len(trial) - 1]
                    now = float(np.sum(pl.leg_costs(pl.pts, pl.back, [j for j in (i - 2, i - 1, i, i + 1) if 0 <= j < len(pl.pts) - 1])))
                    if float(np.sum(pl.leg_costs(trial, tb, legs2))) <= now * (1 + 1e-9) and _clear(pl.local, [pl.pts[i - 1], pl.pts[i + 1]]):
                        pl.pts, pl.back = trial, tb
                        improved = True
                        continue
                i += 1
            if not improved:
                # slide neighbouring vertices together (a crossing's two ends, a corridor's exit)
                for i in range(1, len(pl.pts) - 2):
                    legs = [j for j in (i - 1, i, i + 1) if 0 <= j < len(pl.pts) - 1] + ([i + 2] if i + 2 < len(pl.pts) - 1 else [])
                    base = float(np.sum(pl.leg_costs(pl.pts, pl.back, legs)))
                    for dx, dy in dirs:
                        d = step * np.array([dx, dy])
                        trial = pl.pts[:i] + [pl.pts[i] + d, pl.pts[i + 1] + d] + pl.pts[i + 2 :]
                        trials += 1
                        if float(np.sum(pl.leg_costs(trial, pl.back, legs))) < base - 1e-9 and _clear(pl.local, trial[i - 1 : i + 3]):
                            pl.pts = trial
                            improved = True
                            break
            if not improved:
                step /= 2
        if rnd == 2 or len(pl.pts) >= max_vertices:
            break
        # insert the middles of long legs and polish again (curves round a hill)
        pts, back = [pl.pts[0]], []
        for i in range(len(pl.pts) - 1):
            a, b = pl.pts[i], pl.pts[i + 1]
            if float(np.hypot(*(b - a))) > insert_m and len(pts) + (len(pl.pts) - i) < max_vertices:
                pts.append((a + b) / 2)
                back.append(pl.back[i])
            pts.append(b)
            back.append(pl.back[i])
        if len(pts) == len(pl.pts):
            break
        pl.pts, pl.back = pts, back
        step0 = 0.25
    return trials


class _Grid:
    """The reference's graph: grid nodes (x, y) anchored at the start, times the headings of
    the primitive grid vectors; state ``node * D + heading``, plus the start ``S`` and the
    goal ``G``."""

    def __init__(self, tmap: Any, s0: Pose3, res_m: float, reach: int) -> None:
        x0, y0, x1, y1 = tmap.bounds
        i0, i1 = math.ceil((x0 - s0[0]) / res_m), math.floor((x1 - s0[0]) / res_m)
        j0, j1 = math.ceil((y0 - s0[1]) / res_m), math.floor((y1 - s0[1]) / res_m)
        self.res_m = res_m
        self.nx, self.ny = i1 - i0 + 1, j1 - j0 + 1
        self.X = s0[0] + res_m * (i0 + np.arange(self.nx))
        self.Y = s0[1] + res_m * (j0 + np.arange(self.ny))
        XX, YY = np.meshgrid(self.X, self.Y)
        self.free = np.asarray(tmap.is_free(XX.ravel(), YY.ravel()), bool)
        self.N = self.nx * self.ny
        self.vecs = headings(reach)
        self.D = len(self.vecs)
        self.th = np.array([math.atan2(dy, dx) for dx, dy in self.vecs])
        self.start_node = (0 - j0) * self.nx + (0 - i0)
        self.S, self.G = self.N * self.D, self.N * self.D + 1
        self.nodes = np.flatnonzero(self.free)
        self.ii, self.jj = self.nodes % self.nx, self.nodes // self.nx

    def pose(self, u: int, d: int) -> Pose3:
        """Node ``u`` at heading ``d``."""
        return (float(self.X[u % self.nx]), float(self.Y[u // self.nx]), float(self.th[d]))

    def xy(self, state: int) -> np.ndarray:
        """The position of a graph state."""
        u = state // self.D
        return np.array([self.X[u % self.nx], self.Y[u // self.nx]])


def _graph_edges(local: Any, g: _Grid, s0: Pose3, g0: Pose3, goal_reach_m: float) -> Any:
    """The moves as a sparse matrix of costs [J]: a grid vector straight ahead (and back where
    reversing is allowed), a turn in place to the next heading either way, the start's turn
    to every heading, and the goal's joins from nodes within ``goal_reach_m``."""
    from scipy.sparse import csr_matrix

    D, nodes = g.D, g.nodes
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    vals: list[np.ndarray] = []

    def add(r: np.ndarray, c: np.ndarray, v: np.ndarray) -> None:
        ok = np.isfinite(v)
        rows.append(r[ok]); cols.append(c[ok]); vals.append(v[ok] + 1e-9)  # noqa: E702

    for d, (dx, dy) in enumerate(g.vecs):
        L = g.res_m * math.hypot(dx, dy)
        for sgn, t in ((1, "S"), (-1, "s")) if local.reverse else ((1, "S"),):
            ti, tj = g.ii + sgn * dx, g.jj + sgn * dy
            ok = (ti >= 0) & (ti < g.nx) & (tj >= 0) & (tj < g.ny)
            src, dst = nodes[ok], (tj * g.nx + ti)[ok]
            ok2 = g.free[dst]
            src, dst = src[ok2], dst[ok2]
            add(src * D + d, dst * D + d, _costs(local, [(g.pose(u, d), t, (L,)) for u in src]))
        for sg in (-1, 1):
            d2 = (d + sg) % D
            ang = float(_wrap(g.th[d2] - g.th[d]))
            add(nodes * D + d, nodes * D + d2, _costs(local, [(g.pose(u, d), "T", (ang,)) for u in nodes]))
    # the start turns to every heading; nodes near the goal join it (turn, straight or back, turn)
    c = _costs(local, [(s0, "T", (float(_wrap(g.th[d] - s0[2])),)) for d in range(D)])
    add(np.full(D, g.S), g.start_node * D + np.arange(D), c)
    near = nodes[np.hypot(g.X[g.ii] - g0[0], g.Y[g.jj] - g0[1]) <= goal_reach_m]
    qs, src = [], []
    for u in near:
        a = np.array([g.X[u % g.nx], g.Y[u // g.nx]])
        for d in range(D):
            for back in (False, True) if local.reverse else (False,):
                if np.hypot(*(np.array(g0[:2]) - a)) < 1e-9:
                    t, amt = "T", (float(_wrap(g0[2] - g.th[d])),)
                else:
                    t, amt, h = _word(float(g.th[d]), a, np.array(g0[:2]), back, 0.0)
                    amt = (amt[0], amt[1], float(_wrap(g0[2] - h)))
                qs.append(((float(a[0]), float(a[1]), float(g.th[d])), t, amt))
                src.append(u * D + d)
    add(np.array(src, np.intp), np.full(len(src), g.G), _costs(local, qs))
    n = g.N * D + 2
    return csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def _polyline_of(g: _Grid, path: list[int], s0: Pose3, g0: Pose3) -> tuple[list[np.ndarray], list[bool]]:
    """The graph route's vertices where its position sequence changes direction or between
    forward and back, from the start to the goal, and whether each leg is driven back."""
    pos = [g.xy(s) for s in path]
    pts = [np.array(s0[:2])]
    back: list[bool] = []
    for k in range(1, len(pos)):
        if np.allclose(pos[k], pos[k - 1]):
            continue
        dvec = pos[k] - pos[k - 1]
        h_k = g.th[path[k] % g.D]
        bk = bool(np.dot(dvec, [math.cos(h_k), math.sin(h_k)]) < 0)
        if len(pts) >= 2:
            prev = pts[-1] - pts[-2]
            if back[-1] == bk and abs(prev[0] * dvec[1] - prev[1] * dvec[0]) < 1e-9 and np.dot(prev, dvec) > 0:
                pts[-1] = pos[k]
                continue
        pts.append(pos[k])
        back.append(bk)
    gp = np.array(g0[:2])
    if np.hypot(*(pts[-1] - gp)) < 1e-9:
        pts[-1] = gp
    else:
        pts.append(gp)
        back.append(False)
    return pts, back


def reference_optimum(tmap: Any, veh: Any, *, res_m: float = 0.5, reach: int = 8, goal_reach_m: float = 3.0) -> dict[str, Any]:
    """The reference energy route of ``tmap`` (see the module docstring).

    Parameters
    ----------
    tmap : TerrainMap
    veh : Vehicle
    res_m : float
        Grid spacing of the graph [m].
    reach : int
        Longest grid vector [cells]; sets the number of headings.
    goal_reach_m : float
        Nodes within this distance join the goal directly [m].

    Returns
    -------
    dict
        ``energy_j`` (exact, densely verified), ``graph_j``, ``polished_j`` (the planner's
        accounting), ``headings``, ``vertices``, ``poses``, ``seconds``, ``verified``.
    """
    from scipy.sparse.csgraph import dijkstra

    from skidsteer.planner.search.local import LocalPlanner
    from skidsteer.planner.search.plan import arc_model
    from skidsteer.planner.search.plan_verify import route_result

    t0 = time.monotonic()
    local = LocalPlanner(arc_model(veh, tmap), "energy")
    s0 = (tmap.start.x, tmap.start.y, tmap.start.heading)
    g0 = (tmap.goal.x, tmap.goal.y, tmap.goal.heading)
    g = _Grid(tmap, s0, res_m, reach)
    dist, pred = dijkstra(_graph_edges(local, g, s0, g0, goal_reach_m), indices=g.S, return_predecessors=True)
    if not math.isfinite(dist[g.G]):
        return {"energy_j": math.inf, "seconds": time.monotonic() - t0, "headings": g.D}
    path = [g.G]
    while path[-1] != g.S:
        path.append(int(pred[path[-1]]))
    pl = _Polyline(local, s0, g0, *_polyline_of(g, path[::-1][1:-1], s0, g0))
    graph_j = pl.total()
    if not math.isfinite(graph_j):  # the goal's join was backwards: take it from the graph
        pl.back[-1] = True
        graph_j = pl.total()
    trials = _polish(pl)
    polished_j = pl.total()
    common = dict(objective="energy", planner="reference", map_name=tmap.name, start=s0, goal=g0, stats={}, limits={"P_max": veh.P_max})
    r = route_result(local, pl.poses(), common)
    return {
        "energy_j": r.exact.energy_j if r.ok and r.exact is not None else math.inf,
        "graph_j": float(dist[g.G]),
        "polyline_j": graph_j,
        "polished_j": polished_j,
        "headings": g.D,
        "vertices": len(pl.pts),
        "trials": trials,
        "poses": [[round(v, 4) for v in p] for p in pl.poses()],
        "verified_peak_w": r.verified["peak_power_w"] if r.verified else None,
        "seconds": time.monotonic() - t0,
    }


def plan_energy(tmap: Any, veh: Any, seed: int) -> dict[str, Any]:
    """The planner's energy route (``plan``'s defaults) with its figures."""
    from skidsteer.planner.search.plan import solve

    t = time.monotonic()
    r = solve(tmap, veh, "energy", seed=seed)
    lc = r.stats.get("lattice_check", {})
    ver = r.verified or {}
    return {
        "seed": seed,
        "ok": r.ok,
        "energy_j": r.exact.energy_j if r.ok and r.exact is not None else math.inf,
        "route_from": r.stats.get("route_from"),
        "max_excess_pct": max(ver.get("max_excess_pct", {}).values(), default=math.nan),
        "peak_power_w": max(ver.get("peak_power_w", {}).values(), default=math.nan),
        "lattice_pass_s": lc.get("seconds", math.nan),
        "wall_s": time.monotonic() - t,
        "headings_deg": sorted({round(math.degrees(s.start[2]), 1) for s in r.segments if s.kind != "turn-in-place"}),
    }


def _plans_of(checkout: str, name: str, seeds: int) -> list[dict[str, Any]]:
    """``plan_energy`` of seeds 1..``seeds`` on map ``name`` with the code of another checkout."""
    import os
    import subprocess

    env = dict(os.environ, PYTHONPATH=str(Path(checkout).resolve()))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--plans-only", "--maps", name, "--seeds", str(seeds)]
    out = subprocess.run(cmd, env=env, cwd=checkout, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])[name]


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table (or JSON)."""
    from skidsteer.model import vehicle

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default=",".join(MAPS))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--res", type=float, default=0.5)
    ap.add_argument("--reach", type=int, default=8)
    ap.add_argument("--before", metavar="DIR", help="also plan with the checkout in DIR (e.g. `git archive main | tar -x -C DIR`), in a subprocess")
    ap.add_argument("--plans-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.plans_only:  # the --before subprocess: this checkout's plans as JSON
        out = {}
        for name in a.maps.split(","):
            m = load(name)
            out[name] = [plan_energy(m, vehicle(m.vehicle_name), s) for s in range(1, a.seeds + 1)]
        print(json.dumps(out, default=float))
        return 0
    rows = []
    for name in a.maps.split(","):
        m = load(name)
        v = vehicle(m.vehicle_name)
        ref = reference_optimum(m, v, res_m=a.res, reach=a.reach)
        runs = {"after": [plan_energy(m, v, s) for s in range(1, a.seeds + 1)]}
        if a.before:
            runs["before"] = _plans_of(a.before, name, a.seeds)
        row: dict[str, Any] = {"map": name, "reference": ref}
        for label, plans in runs.items():
            es = [p["energy_j"] for p in plans]
            row[label] = {"plans": plans, "ratio": [e / ref["energy_j"] for e in es], "spread": (max(es) - min(es)) / min(es)}
        rows.append(row)
        if not a.json:
            print(f"{name:8s} reference {ref['energy_j']:8.2f} J ({ref['headings']} headings, {ref['vertices']} vertices, {ref['seconds']:.0f} s)", flush=True)
            for label in sorted(runs, reverse=True):
                r = row[label]
                es = [p["energy_j"] for p in r["plans"]]
                print(
                    f"    {label:6s} planner {' / '.join(f'{e:.2f}' for e in es)} J  ratio {' / '.join(f'{x:.4f}' for x in r['ratio'])}  spread {100 * r['spread']:.2f} %  "
                    f"excess {max(p['max_excess_pct'] for p in r['plans']):.2f} %  peak {max(p['peak_power_w'] for p in r['plans']):.2f} W  "
                    f"lattice pass {' / '.join(format(p['lattice_pass_s'], '.1f') for p in r['plans'])} s",
                    flush=True,
                )
    if a.json:
        print(json.dumps(rows, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
