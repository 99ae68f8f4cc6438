"""The vectorised costing of candidate words (the local planner's inner loop): the pieces of
every word of a batch, their midpoint samples and chunks, each sample's row of the edge
tables, each chunk's speed, and per query the cheapest feasible word as a
:class:`Connection`. A word's geometry does not depend on where it starts, so the lattice's
successors of one heading are prepared once (:class:`Primitives`) and costed anywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from skidsteer.model.kinematics import arc_pose

from .arcs_rates import MIN_SPEED, choose_rates, interp_rate
from .arcs_pieces import TURN_DPSI_RAD
from .arcs import ArcModel
from .local_tables import EdgeTables
from .local_words import Connection, Word, WordTuple
from ..world.maps_raster import sample_radius_m

Pose3 = tuple[float, float, float]


@dataclass(frozen=True)
class _Pieces:
    """The pieces of a batch of candidate words, flat arrays of shape (P,), word-major."""

    x: np.ndarray  # start in the direction of travel [m]
    y: np.ndarray
    heading: np.ndarray  # [rad] (backwards: the vehicle's heading + pi)
    turn_per: np.ndarray  # heading change per unit amount: curvature [1/m], +-1 turning in place
    moving: np.ndarray  # 1.0 driving, 0.0 turning in place
    length: np.ndarray  # amount: length [m], or |angle| [rad] of a turn in place
    cid: np.ndarray  # curvature id into the edge tables
    back: np.ndarray  # driven backwards
    word: np.ndarray  # index of the word
    word_length: np.ndarray  # (W,) distance driven by each word [m]


@dataclass(frozen=True)
class Primitives:
    """Connections prepared from the origin, to be costed from any start.

    Made by ``LocalPlanner.primitives`` (their words, pieces and samples), costed by
    ``LocalPlanner.connect_primitives``.

    Attributes
    ----------
    counts : list of int
        Candidate words per connection.
    words : list of (str, tuple of float, float)
    query_of : array
        The connection of each word.
    pieces : _Pieces
    samples : _EdgeSamples
        Relative to the origin.
    ends : array, shape (Q, 2)
        Each connection's end relative to its start [m].
    """

    counts: list[int]
    words: list[WordTuple]
    query_of: np.ndarray
    pieces: "_Pieces"
    samples: "_EdgeSamples"
    ends: np.ndarray


@dataclass(frozen=True)
class _EdgeSamples:
    """Midpoint samples of a batch of pieces, arrays of shape (N,) (``starts``: (C,))."""

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray  # the vehicle's heading [rad] (the grade is taken along it)
    ds: np.ndarray  # length (or angle) each sample stands for [m or rad]
    piece: np.ndarray  # index of the piece
    chunk: np.ndarray  # index of the chunk
    starts: np.ndarray  # first sample of each chunk
    turn: np.ndarray  # the sample is on a turn in place
    need: np.ndarray  # the clearance a driven sample must have [m] (``WordCosting._sample_radii``)
    # position-free, so computed once per batch (a primitive's are shared by every start):
    cos_h: np.ndarray  # cos and sin of ``heading``
    sin_h: np.ndarray
    cid: np.ndarray  # the curvature id of the sample's piece
    word: np.ndarray  # the word of the sample's piece
    any_turn: bool  # some sample is on a turn in place


@dataclass(frozen=True)
class WordCosting:
    """How one local planner costs a batch of candidate words on its edge tables.

    Attributes
    ----------
    model : ArcModel
    tables : EdgeTables
    radii_m : tuple of float
        The candidate turning radii [m].
    objective : {"energy", "time", "weighted", "length"}
    weight_w : float
        For ``weighted``: the price of one second [J/s].
    speed_mps : float or None
        The fixed planned speed [m/s] (None: each chunk's highest feasible speed).
    max_speed_mps : float
        The speed cap [m/s].
    turn_in_place, reverse : bool
        Turns in place and driving backwards allowed.
    ds, chunk_m : float
        Sample spacing and longest chunk [m].
    clear : array
        The raster's clearance of each cell, flattened [m].
    """

    model: ArcModel
    tables: EdgeTables
    radii_m: tuple[float, ...]
    objective: str
    weight_w: float
    speed_mps: float | None
    max_speed_mps: float
    turn_in_place: bool
    reverse: bool
    ds: float
    chunk_m: float
    clear: np.ndarray

    def evaluate(self, queries: Sequence[tuple[Pose3, Pose3, Sequence[WordTuple]]]) -> list[Connection]:
        """Cost every candidate word of every query in one vectorised pass and keep the
        cheapest feasible word of each query."""
        words = [w for _, _, ws in queries for w in ws]
        query_of = np.repeat(np.arange(len(queries)), [len(ws) for _, _, ws in queries])
        pc = self._word_pieces(queries, words, query_of)
        if pc.length.size == 0:  # identical poses only
            return [self._no_motion(a, ws) for a, _, ws in queries]
        sm = self._sample(pc)
        free_end = np.array([self.tables.free_at(b[0], b[1]) for _, b, _ in queries], bool)
        return self._score([len(ws) for _, _, ws in queries], words, query_of, pc, sm, free_end)

    def primitives(self, heading: float, queries: Sequence[tuple[Pose3, Sequence[WordTuple]]]) -> Primitives:
        """Connections from the origin at ``heading`` prepared once (``LocalPlanner.primitives``).

        Parameters
        ----------
        heading : float
            The start heading [rad].
        queries : sequence of (pose, words)
            Each connection's end relative to the start (x [m], y [m], heading [rad]) and its
            candidate words.

        Returns
        -------
        Primitives
        """
        a = (0.0, 0.0, heading)
        qs = [(a, b, list(ws)) for b, ws in queries]
        words = [w for _, _, ws in qs for w in ws]
        query_of = np.repeat(np.arange(len(qs)), [len(ws) for _, _, ws in qs])
        pc = self._word_pieces(qs, words, query_of)
        if pc.length.size == 0:
            raise ValueError("primitives need motion")
        return Primitives([len(ws) for _, _, ws in qs], words, query_of, pc, self._sample(pc), np.array([b[:2] for b, _ in queries], float).reshape(-1, 2))

    def primitives_at(self, prim: Primitives, x: float, y: float) -> list[Connection]:
        """The connections of ``prim`` started at (x, y) (``LocalPlanner.connect_primitives``).

        Parameters
        ----------
        prim : Primitives
        x, y : float
            Start [m].

        Returns
        -------
        list of Connection
            One per query of ``prim``, in order.
        """
        sm = replace(prim.samples, x=prim.samples.x + x, y=prim.samples.y + y)
        free_end = np.array([self.tables.free_at(x + ex, y + ey) for ex, ey in prim.ends], bool)
        return self._score(prim.counts, prim.words, prim.query_of, prim.pieces, sm, free_end)

    def _score(self, counts: Sequence[int], words: Sequence[WordTuple], query_of: np.ndarray, pc: "_Pieces", sm: "_EdgeSamples", free_end: np.ndarray) -> list[Connection]:
        """The cheapest feasible word of each query from the samples of every word."""
        row, free = self._table_rows(sm, pc)
        if self.tables.e_grid is not None:
            v_c, ok_c, e = self._effect_chunks(row, sm)
            v = v_c[sm.chunk]
        else:
            v_c, ok_c = self._chunk_speeds(row, sm.starts, sm.turn)
            v = v_c[sm.chunk]
            _, _, al, cl, ar, cr = self.tables.table[row].T
            if self.tables.recover:
                e = sm.ds * (al + ar + (cl + cr) / v)
            else:
                e = sm.ds * (np.maximum(al + cl / v, 0.0) + np.maximum(ar + cr / v, 0.0))
        nw = len(words)
        cand = sm.word
        E = np.bincount(cand, weights=e, minlength=nw)
        T = np.bincount(cand, weights=sm.ds / v, minlength=nw)
        blocked = np.bincount(cand, weights=~free, minlength=nw) > 0
        bad_chunk = np.bincount(cand[sm.starts], weights=~ok_c, minlength=nw) > 0
        if self.objective == "energy":
            cost = E
        elif self.objective == "time":
            cost = T
        elif self.objective == "weighted":
            cost = E + self.weight_w * T
        else:
            cost = pc.word_length
        feasible = ~blocked & ~bad_chunk & free_end[query_of]
        nq = len(counts)
        any_ok = np.bincount(query_of, weights=feasible, minlength=nq) > 0
        all_blocked = np.bincount(query_of, weights=~blocked, minlength=nq) == 0
        # each query's cheapest feasible word, the first of equals (as argmin): words sorted
        # by query, then cost, then index; the first of each query's run
        order = np.lexsort((np.arange(nw), np.where(feasible, cost, np.inf), query_of))
        first = np.concatenate(([0], np.cumsum(counts)[:-1])).astype(np.intp)
        best = order[np.minimum(first, max(nw - 1, 0))] if nw else first
        # a word's chunks are contiguous (pieces word-major, samples piece-major)
        chunk_word = cand[sm.starts]
        c0 = np.searchsorted(chunk_word, best, side="left").tolist()
        c1 = np.searchsorted(chunk_word, best, side="right").tolist()
        v_list = v_c.tolist()
        cost_b, e_b, t_b, l_b = (a[best].tolist() for a in (cost, E, T, pc.word_length))
        out = []
        for q, (ok, w) in enumerate(zip(any_ok.tolist(), best.tolist())):
            if not ok:
                reason = "blocked by an obstacle or the map edge" if all_blocked[q] or not free_end[q] else "a motor limit is exceeded at every candidate radius"
                out.append(Connection(False, math.inf, reason=reason))
            else:
                types, amts, r = words[w]
                out.append(Connection(True, cost_b[q], e_b[q], t_b[q], l_b[q], Word(types, amts, r), tuple(v_list[c0[q]:c1[q]])))
        return out

    def _no_motion(self, a: Pose3, ws: Sequence[WordTuple]) -> Connection:
        """The connection of two identical poses: free where the point is free."""
        ok = bool(self.model.raster.is_free(np.array([a[0]]), np.array([a[1]]))[0]) and bool(ws)
        types, amts, r = ws[0] if ws else ("S", (0.0,), math.inf)
        return Connection(ok, 0.0 if ok else math.inf, 0.0, 0.0, 0.0, Word(types, amts, r), (), "" if ok else "blocked")

    def _word_pieces(self, queries: Sequence[tuple[Pose3, Pose3, Sequence[WordTuple]]], words: Sequence[WordTuple], query_of: np.ndarray) -> "_Pieces":
        """The pieces of every word, each propagated from the end of the one before by
        :func:`arc_pose` (on floats: a few pieces per word, cheaper than numpy calls)."""
        tb = self.tables
        nr = len(self.radii_m)
        ridx = {r: i for i, r in enumerate(self.radii_m)}
        # one row per piece: start in the direction of travel, heading change per unit
        # amount, translation per unit amount (0 turning in place), amount [m or rad],
        # curvature id, word, backwards
        rows: list[tuple[float, ...]] = []
        lengths = []
        for w, (types, amts, r) in enumerate(words):
            x, y, h = queries[query_of[w]][0]
            driven = 0.0
            for t, L in zip(types, amts):
                if t == "T":
                    if abs(L) > 1e-9:
                        rows.append((x, y, h, 1.0 if L > 0 else -1.0, 0.0, abs(L), tb.tip_ccw if L > 0 else tb.tip_cw, w, 0))
                        h = h + L
                    continue
                driven += L
                # lower case: backwards, geometry in the direction of travel (heading + pi)
                back = t.islower()
                T_ = t.upper()
                k = 1.0 / r if T_ == "L" else -1.0 / r if T_ == "R" else 0.0
                if back:
                    h = h + math.pi
                if L > 1e-9:
                    cid = 0 if T_ == "S" else 1 + ridx[r] if T_ == "L" else 1 + nr + ridx[r]
                    rows.append((x, y, h, k, 1.0, L, cid + tb.rev0 if back else cid, w, back))
                # arc_pose on floats, inlined (same arithmetic): a dozen words per motion
                turn = k * L
                half = 0.5 * turn
                chord = L * (1.0 - half * half / 6.0 if -1e-4 < half < 1e-4 else math.sin(half) / half)
                mid = h + half
                x, y, h = x + chord * math.cos(mid), y + chord * math.sin(mid), h + turn
                if back:
                    h = h - math.pi
            lengths.append(driven)
        # the ids and flags are small integers: exact as floats
        px, py, ph, pk, pm, pL, pc, pw, pb = np.array(rows, float).reshape(-1, 9).T
        return _Pieces(px, py, ph, pk, pm, pL, pc.astype(np.intp), pb.astype(bool), pw.astype(np.intp), np.array(lengths))

    def _sample(self, pc: "_Pieces") -> "_EdgeSamples":
        """Midpoint samples of the pieces (every ``ds`` metres, a turn in place every
        ``TURN_DPSI_RAD``, as the exact evaluation does) and their chunks (at most
        ``chunk_m`` long; a turn in place is one chunk: one yaw rate)."""
        mv = pc.moving == 1.0
        n = np.maximum(1, np.ceil(pc.length / np.where(mv, self.ds, TURN_DPSI_RAD) - 1e-9)).astype(np.intp)
        nc = np.where(mv, np.minimum(np.maximum(1, np.ceil(pc.length / self.chunk_m - 1e-9)).astype(np.intp), n), 1)
        pid = np.repeat(np.arange(n.size), n)
        first = np.concatenate(([0], np.cumsum(n)[:-1]))
        h = (pc.length / n)[pid]
        loc = (np.arange(pid.size) - first[pid] + 0.5) * h
        x, y, hh = arc_pose(pc.x[pid], pc.y[pid], pc.heading[pid], pc.moving[pid] * loc, pc.turn_per[pid] * loc)
        if self.reverse:  # the grade is along the vehicle's heading, not the travel direction
            hh = hh - np.where(pc.back[pid], math.pi, 0.0)
        # chunk of each sample: equal geometric shares of its piece (as arcs.sample_pieces)
        c_of = np.minimum((loc / (pc.length / nc)[pid]).astype(np.intp), nc[pid] - 1)
        chunk = np.concatenate(([0], np.cumsum(nc)[:-1]))[pid] + c_of
        starts = np.concatenate(([0], np.cumsum(np.bincount(chunk))[:-1]))
        turn = ~mv[pid]
        return _EdgeSamples(x, y, hh, h, pid, chunk, starts, turn, self._sample_radii(pid, pc), np.cos(hh), np.sin(hh), pc.cid[pid], pc.word[pid], bool(turn.any()))

    def _sample_radii(self, pid: np.ndarray, pc: "_Pieces") -> np.ndarray:
        """The clearance each sample must have [m]: ``sample_radius_m`` at its piece's
        curvature, at a piece's first and last sample the larger of its and the
        neighbouring piece's (the path between them runs on both)."""
        kap = np.abs(pc.turn_per) * pc.moving
        same_prev = np.concatenate(([False], pc.word[1:] == pc.word[:-1]))
        same_next = np.concatenate((pc.word[:-1] == pc.word[1:], [False]))
        # the neighbouring piece's curvature (where it is of the same word; position-free:
        # computed once per batch of pieces, shared by every start of a primitive)
        k_prev = np.maximum(kap, np.where(same_prev, np.concatenate((kap[-1:], kap[:-1])), 0.0))
        k_next = np.maximum(kap, np.where(same_next, np.concatenate((kap[1:], kap[:1])), 0.0))
        first = np.concatenate(([True], pid[1:] != pid[:-1]))
        last = np.concatenate((pid[:-1] != pid[1:], [True]))
        with np.errstate(divide="ignore"):  # per piece (the radius grows with the curvature), in one call
            own, r_prev, r_next = np.split(sample_radius_m(self.model.map.robot_radius_m, self.ds, 1.0 / np.concatenate((kap, k_prev, k_next))), 3)
        out = np.where(first, r_prev[pid], own[pid])
        return np.where(last, np.maximum(out, r_next[pid]), out)

    def _table_rows(self, sm: "_EdgeSamples", pc: "_Pieces") -> tuple[np.ndarray, np.ndarray]:
        """Each sample's row of the edge tables (terrain, curvature, grade along the
        heading) and whether its raster cell is free."""
        tb = self.tables
        fi = (sm.x - tb.x0) * tb.inv_res
        fj = (sm.y - tb.y0) * tb.inv_res
        inside = (fi >= 0) & (fi < tb.nx) & (fj >= 0) & (fj < tb.ny)
        cell = np.where(inside, fj.astype(np.intp) * tb.nx + fi.astype(np.intp), 0)
        # a driven sample clears the radius that makes the path to its neighbours clear
        # (the sagitta of the dearest curvature between them); a turn in place stays at its point
        free = np.where(sm.turn, tb.free[cell], self.clear[cell] > sm.need) & inside
        row = sm.cid
        if tb.n_terrain > 1:
            row = row + tb.terrain[cell] * tb.n_curv
        row = row * tb.n_grade
        if tb.n_grade > 1:
            gx, gy = tb.gx[cell], tb.gy[cell]
            if self.turn_in_place and sm.any_turn:
                # a turn in place stays at one point, and its top yaw rate is steep in the
                # grade: the map's exact gradient there, not the raster cell centre's
                ex_gx, ex_gy = self.model.map.gradient(sm.x[sm.turn], sm.y[sm.turn])
                gx, gy = gx.copy(), gy.copy()
                gx[sm.turn], gy[sm.turn] = ex_gx, ex_gy
            g = gx * sm.cos_h + gy * sm.sin_h
            row = row + np.minimum(np.maximum(np.rint((g + tb.g_max) * tb.inv_dg).astype(np.intp), 0), tb.n_grade - 1)
        return row, free

    def _effect_chunks(self, row: np.ndarray, sm: "_EdgeSamples") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """With the robot's effects: each chunk's rate (``arcs.choose_rates`` on the rows'
        tabulated energy per unit; a fixed ``speed_mps`` where given, turns in place at
        their own best rate), whether it is feasible, and each sample's energy [J]."""
        tb = self.tables
        lo, hi = tb.table[row, 0], tb.table[row, 1]
        # only the grid rates up to the first one above every sample's top rate are read
        top = float(np.max(np.minimum(hi, np.where(sm.turn, math.inf, self.max_speed_mps)), initial=0.0))
        top = max(top, self.speed_mps or 0.0)
        kk = min(len(tb.rate_grid), max(3, int(np.searchsorted(tb.rate_grid, top, side="right")) + 1))
        grid = tb.rate_grid[:kk]
        eg = tb.e_grid[row, :kk]
        turn_c = sm.turn[sm.starts]
        cap = np.where(turn_c, math.inf, self.max_speed_mps)
        objective = self.objective if self.objective != "length" else "time"
        v_c, ok_c = choose_rates(eg, lo, hi, sm.ds, sm.starts, grid, cap, objective, self.weight_w)
        if self.speed_mps is not None:
            lo_c = np.maximum.reduceat(lo, sm.starts)
            hi_c = np.minimum.reduceat(hi, sm.starts)
            fixed_ok = (lo_c <= self.speed_mps) & (self.speed_mps <= hi_c)
            v_c = np.where(turn_c, v_c, np.where(fixed_ok, self.speed_mps, 1.0))
            ok_c = np.where(turn_c, ok_c, fixed_ok)
        e = sm.ds * interp_rate(eg, grid, v_c[sm.chunk])
        return v_c, ok_c, e

    def _chunk_speeds(self, row: np.ndarray, starts: np.ndarray, turn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The speed of each chunk (its highest feasible speed within the cap, or the fixed
        speed; a turn in place: its highest feasible yaw rate [rad/s]) and whether it is
        feasible (infeasible chunks get speed 1, so their cost stays finite)."""
        lo, hi = self.tables.table[row, 0], self.tables.table[row, 1]
        lo_c = np.maximum.reduceat(lo, starts)
        hi_c = np.minimum.reduceat(hi, starts)
        if self.speed_mps is None:
            v_c = np.minimum(hi_c, self.max_speed_mps)
            ok_c = v_c >= np.maximum(lo_c, MIN_SPEED)
        else:
            v_c = np.full(hi_c.shape, self.speed_mps)
            ok_c = (lo_c <= self.speed_mps) & (self.speed_mps <= hi_c)
        if self.turn_in_place:
            # a turn in place at its highest feasible yaw rate (both objectives' choice, as
            # for the speed: its energy per radian a + c/w falls with w)
            tip_c = turn[starts]
            v_c = np.where(tip_c, hi_c, v_c)
            ok_c = np.where(tip_c, hi_c >= np.maximum(lo_c, MIN_SPEED), ok_c)
        return np.where(ok_c, v_c, 1.0), ok_c


__all__ = ["WordCosting", "Primitives"]
