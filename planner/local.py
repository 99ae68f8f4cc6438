"""The local planner: how two poses are connected, at what radius and speed, and what it
costs.

Between two poses it tries the shortest Dubins word at each candidate turning radius of
the map (``radii_m``) and keeps the cheapest one that is feasible for the objective: clear
of obstacles and no-go areas, and with every chunk (at most ``chunk_m`` long) plannable at
some speed within every limit of both motors (see ``arcs``). So a connection can use a
turning radius larger than the minimum where the minimum is infeasible or dearer (high
friction terrain, high planned speed); with ``objective="length"`` it is the plain
shortest Dubins curve at the smallest radius, the curve OMPL's ``DubinsStateSpace`` uses.

Speed policy: with ``speed_mps=None`` each chunk is planned at the highest feasible speed
(capped by ``max_speed_mps``), which is both the time-optimal and the energy-optimal speed
of the steady model (derivation in ``arcs``); with a fixed ``speed_mps`` every chunk is
planned at that speed and a chunk that cannot be driven at it makes the connection
infeasible (the chapter's 0.7 m/s at r_c = 1.2 m on vinyl, for one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from skidsteer.model.params import G

from .arcs import DEFAULT_CHUNK_M, DEFAULT_DS_M, MIN_SPEED, ArcModel, Piece, sample_pieces
from .dubins import DubinsWord, propagate, shortest_word

OBJECTIVES = ("energy", "time", "weighted", "length")

Pose3 = tuple[float, float, float]


@dataclass(frozen=True)
class Connection:
    """The local planner's answer for one ordered pair of poses.

    ``cost`` is in the objective's unit (J, s, J + W*s, or m); ``inf`` when infeasible,
    with ``reason`` naming why the last candidate failed.
    """

    feasible: bool
    cost: float
    energy_j: float = math.inf
    time_s: float = math.inf
    length_m: float = math.inf
    word: DubinsWord | None = None
    speeds: tuple[float, ...] = ()
    reason: str = ""

    def pieces(self, start: Pose3) -> list[Piece]:
        if self.word is None:
            return []
        out = []
        pose = start
        for kap, L in zip(self.word.curvatures(), self.word.lengths_m):
            if L > 1e-9:
                out.append(Piece(pose, kap, L))
            pose = propagate(pose, kap, L)
        return out


INFEASIBLE = Connection(False, math.inf, reason="no candidate")


class LocalPlanner:
    """Connects poses for one objective on one map (pure Python, no OMPL objects).

    Parameters
    ----------
    model : ArcModel
    objective : {"energy", "time", "weighted", "length"}
    weight_w : float
        For ``weighted``: the price of one second in joules [J/s]; cost = E + W T.
    speed_mps : float, optional
        Fixed planned speed; ``None`` plans each chunk at its highest feasible speed.
    max_speed_mps : float, optional
        Speed cap when ``speed_mps`` is None (default: the vehicle's ``v_max``).
    """

    def __init__(
        self,
        model: ArcModel,
        objective: str = "energy",
        *,
        weight_w: float = 20.0,
        speed_mps: float | None = None,
        max_speed_mps: float | None = None,
        radii_m: Sequence[float] | None = None,
        ds: float = DEFAULT_DS_M,
        chunk_m: float = DEFAULT_CHUNK_M,
        cache_size: int = 200_000,
    ) -> None:
        if objective not in OBJECTIVES:
            raise ValueError(f"objective {objective!r} not in {OBJECTIVES}")
        self.model = model
        self.objective = objective
        self.weight_w = float(weight_w)
        self.speed_mps = speed_mps
        vm = model.vehicle.v_max
        self.max_speed_mps = float(max_speed_mps if max_speed_mps is not None else (vm if math.isfinite(vm) else 2.0))
        radii = tuple(sorted(radii_m if radii_m is not None else model.map.radii_m))
        self.radii_m = radii[:1] if objective == "length" else radii
        self.ds = ds
        self.chunk_m = chunk_m
        self._cache: dict[tuple[float, ...], Connection] = {}
        self._cache_size = cache_size
        self.evaluations = 0
        self.energy_per_m_lb, self.speed_ub = self._bounds()

    # ------------------------------------------------------------------ bounds
    def _bounds(self) -> tuple[float, float]:
        """Admissible per-metre lower bounds. Energy: the drawn power is at least the sum of
        both motors' powers, ``P_l + P_r >= (tau_l omega_l + tau_r omega_r)/eta`` (copper
        >= 0); the wheel work per metre is at least rolling resistance plus gravity,
        ``m g (c_rr cos p + sin p)`` (sliding friction only dissipates, and
        ``|omega_l| + |omega_r| >= 2 v / r``). Minimised over the map's terrains and grades.
        Time: no chunk is faster than the speed cap (or the fixed speed)."""
        veh = self.model.vehicle
        crr = min(t.c_rr for t in self.model.map.terrains)
        pmax = self.model.map.max_slope
        ps = np.linspace(-pmax, 0.0, 201) if pmax > 0 else np.array([0.0])
        work = veh.m * G * (crr * np.cos(ps) + np.sin(ps))
        # (c_rr cos p + sin p) is increasing on [-pi/2, atan(1/c_rr)]: minimum at -pmax
        e_lb = max(0.0, float(np.min(work))) / veh.eta
        if veh.recover_regen:
            e_lb = min(e_lb, 0.0) if float(np.min(work)) < 0 else e_lb
        v_ub = self.speed_mps if self.speed_mps is not None else self.max_speed_mps
        return e_lb, v_ub

    def heuristic(self, a: Pose3, b: Pose3) -> float:
        """Admissible lower bound of ``connect(a, b).cost`` (and of any route a -> b)."""
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        if self.objective == "energy":
            return self.energy_per_m_lb * d
        if self.objective == "time":
            return d / self.speed_ub
        if self.objective == "weighted":
            return (self.energy_per_m_lb + self.weight_w / self.speed_ub) * d
        return d

    # ------------------------------------------------------------------ connect
    def connect(self, a: Pose3, b: Pose3) -> Connection:
        key = (a[0], a[1], a[2], b[0], b[1], b[2])
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        if len(self._cache) >= self._cache_size:
            self._cache.clear()
        c = self._connect(a, b)
        self._cache[key] = c
        return c

    def _connect(self, a: Pose3, b: Pose3) -> Connection:
        self.evaluations += 1
        words = [shortest_word(a, b, r) for r in self.radii_m]
        pieces: list[Piece] = []
        owner: list[int] = []
        for k, w in enumerate(words):
            pieces_k = Connection(True, 0.0, word=w).pieces(a)
            pieces += pieces_k
            owner += [k] * len(pieces_k)
        if not pieces:  # identical poses
            ok = bool(self.model.map.is_free(np.array([a[0]]), np.array([a[1]]))[0])
            return Connection(ok, 0.0 if ok else math.inf, 0.0, 0.0, 0.0, words[0], (), "" if ok else "blocked")
        smp = sample_pieces(pieces, self.ds, self.chunk_m)
        free, tid, pitch = self.model.raster.lookup(smp.x, smp.y, smp.heading)
        free_end = bool(self.model.raster.is_free(np.array([b[0]]), np.array([b[1]]))[0])
        ln = self.model.lines(smp, where=(tid, pitch))
        cs = smp.chunk_starts
        lo = np.maximum.reduceat(ln.lo, cs)
        hi = np.minimum.reduceat(ln.hi, cs)
        if self.speed_mps is None:
            v_chunk = np.minimum(hi, self.max_speed_mps)
            ok_chunk = (v_chunk >= np.maximum(lo, MIN_SPEED))
        else:
            v_chunk = np.full(hi.shape, self.speed_mps)
            ok_chunk = (lo <= self.speed_mps) & (self.speed_mps <= hi)
        v_chunk = np.where(ok_chunk, v_chunk, 1.0)
        chunk_of = np.searchsorted(cs, np.arange(len(smp.x)), side="right") - 1
        e, t = self.model.energy_time(ln, v_chunk[chunk_of], smp.ds)
        cand_of_piece = np.asarray(owner, dtype=np.intp)
        cand_of_sample = cand_of_piece[smp.piece]
        cand_of_chunk = cand_of_piece[smp.chunk_piece]
        n = len(words)
        E = np.bincount(cand_of_sample, weights=e, minlength=n)
        T = np.bincount(cand_of_sample, weights=t, minlength=n)
        L = np.array([w.length_m for w in words])
        blocked = np.bincount(cand_of_sample, weights=~free, minlength=n) > 0
        bad_chunk = np.bincount(cand_of_chunk, weights=~ok_chunk, minlength=n) > 0
        if self.objective == "energy":
            cost = E
        elif self.objective == "time":
            cost = T
        elif self.objective == "weighted":
            cost = E + self.weight_w * T
        else:
            cost = L
        feasible = ~blocked & ~bad_chunk & free_end
        if not feasible.any():
            reason = "blocked by an obstacle or the map edge" if blocked.all() or not free_end else "a motor limit is exceeded at every candidate radius"
            return Connection(False, math.inf, reason=reason)
        k = int(np.argmin(np.where(feasible, cost, np.inf)))
        speeds = tuple(float(v) for v, c in zip(v_chunk, cand_of_chunk) if c == k)
        return Connection(True, float(cost[k]), float(E[k]), float(T[k]), float(L[k]), words[k], speeds)


__all__ = ["LocalPlanner", "Connection", "OBJECTIVES", "INFEASIBLE"]
