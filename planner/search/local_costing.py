"""The vectorised costing of candidate words (the local planner's inner loop): the pieces of
every word of a batch, their midpoint samples and chunks, each sample's row of the edge
tables, each chunk's speed, and per query the cheapest feasible word as a
:class:`Connection`. A word's geometry does not depend on where it starts, so the lattice's
successors of one heading are prepared once (:class:`Primitives`) and costed anywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from skidsteer.model.kinematics import arc_pose

from .arcs_rates import MIN_SPEED, choose_rates, interp_rate
from .arcs_pieces import TURN_DPSI_RAD
from .arcs import ArcModel
from .local_tables import EdgeTables
from .local_words import BLOCKED_REASON, Connection, Word, WordTuple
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
    n: np.ndarray  # samples of the piece
    nc: np.ndarray  # chunks of the piece
    need_own: np.ndarray  # the clearance its samples need [m] (``WordCosting._piece_needs``) ...
    need_first: np.ndarray  # ... at its first sample
    need_last: np.ndarray  # ... at its last sample


#: values per piece in ``WordCosting._word_pieces``'s flat rows
_NF = 12


@dataclass(frozen=True)
class _Constants:
    """What a :class:`WordCosting` looks up per piece: the index of each radius, and per
    curvature class (0 straight or a turn in place, ``1 + i`` an arc at ``radii_m[i]``) its
    |curvature| [1/m] and the clearance a sample on it needs [m] (``sample_radius_m``)."""

    ridx: dict[float, int]
    kap: np.ndarray
    need: np.ndarray
    terrain_row: np.ndarray  # per raster cell: its terrain's first row of the tables, ``k n_curv n_grade``
    table_t: np.ndarray  # the tables' ``table`` transposed, contiguous: (6, rows)

    @classmethod
    def of(cls, robot_radius_m: float, ds: float, radii_m: Sequence[float], tables: EdgeTables) -> "_Constants":
        """The constants of one planner's radii, sample spacing, robot and tables."""
        # |curvature| as the pieces hold it (|+-1/r| times 1.0 driving; 0 straight)
        kap = np.array([0.0] + [abs(1.0 / r) * 1.0 for r in radii_m])
        with np.errstate(divide="ignore"):
            need = np.asarray(sample_radius_m(robot_radius_m, ds, 1.0 / kap), float).reshape(-1)
        return cls({r: i for i, r in enumerate(radii_m)}, kap, need, tables.terrain * (tables.n_curv * tables.n_grade), np.ascontiguousarray(tables.table.T))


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
    need: np.ndarray  # the clearance a driven sample must have [m] (``WordCosting._piece_needs``)
    # position-free, so computed once per batch (a primitive's are shared by every start):
    cos_h: np.ndarray | None  # cos and sin of ``heading`` (None without grades)
    sin_h: np.ndarray | None
    row0: np.ndarray  # the curvature id of the sample's piece times the tables' grades (its first row)
    word: np.ndarray  # the word of the sample's piece
    any_turn: bool  # some sample is on a turn in place
    tip_first: np.ndarray  # per turn in place: its first sample (all its samples are at one point) ...
    tip_n: np.ndarray  # ... and its samples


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
    _consts: _Constants = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_consts", _Constants.of(self.model.map.robot_radius_m, self.ds, self.radii_m, self.tables))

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
        sm = prim.samples
        tb = self.tables
        # each end's cell (``EdgeTables.free_at``, for all ends at once)
        i = np.floor((x + prim.ends[:, 0] - tb.x0) * tb.inv_res)
        j = np.floor((y + prim.ends[:, 1] - tb.y0) * tb.inv_res)
        inside = (i >= 0) & (i < tb.nx) & (j >= 0) & (j < tb.ny)
        free_end = inside & tb.free[np.where(inside, j * tb.nx + i, 0).astype(np.intp)]
        return self._score(prim.counts, prim.words, prim.query_of, prim.pieces, sm, free_end, (sm.x + x, sm.y + y))

    def _score(self, counts: Sequence[int], words: Sequence[WordTuple], query_of: np.ndarray, pc: "_Pieces", sm: "_EdgeSamples", free_end: np.ndarray,
               xy: tuple[np.ndarray, np.ndarray] | None = None) -> list[Connection]:
        """The cheapest feasible word of each query from the samples of every word (at the
        points ``xy``, default the samples' own)."""
        row, free = self._table_rows(sm, *(xy or (sm.x, sm.y)))
        if self.tables.e_grid is not None:
            v_c, ok_c, e = self._effect_chunks(row, sm)
            v = v_c[sm.chunk]
        else:
            # the columns gathered contiguous (a sample's row of the transposed table)
            lo, hi, al, cl, ar, cr = np.take(self._consts.table_t, row, axis=1)
            v_c, ok_c = self._chunk_speeds(lo, hi, sm.starts, sm.turn)
            v = v_c[sm.chunk]
            if self.tables.recover:
                e = sm.ds * (al + ar + (cl + cr) / v)
            else:
                e = sm.ds * (np.maximum(al + cl / v, 0.0) + np.maximum(ar + cr / v, 0.0))
        nw = len(words)
        cand = sm.word
        E = np.bincount(cand, weights=e, minlength=nw)
        T = np.bincount(cand, weights=sm.ds / v, minlength=nw)
        # some sample blocked, some chunk infeasible (marked where they occur: few do)
        blocked = np.zeros(nw, bool)
        blocked[cand[~free]] = True
        chunk_word = cand[sm.starts]
        bad_chunk = np.zeros(nw, bool)
        bad_chunk[chunk_word[~ok_c]] = True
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
        c0 = np.searchsorted(chunk_word, best, side="left").tolist()
        c1 = np.searchsorted(chunk_word, best, side="right").tolist()
        v_list = v_c.tolist()
        cost_b, e_b, t_b, l_b = (a[best].tolist() for a in (cost, E, T, pc.word_length))
        out = []
        for q, (ok, w) in enumerate(zip(any_ok.tolist(), best.tolist())):
            if not ok:
                reason = BLOCKED_REASON if all_blocked[q] or not free_end[q] else "a motor limit is exceeded at every candidate radius"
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
        :func:`~skidsteer.model.kinematics.arc_pose` (on floats: a few pieces per word, cheaper than numpy calls), with
        their sample and chunk counts and the clearance their samples need
        (:meth:`_piece_needs`)."""
        tb = self.tables
        c = self._consts
        ridx = c.ridx
        nr = len(self.radii_m)
        ds, chunk_m, ceil = self.ds, self.chunk_m, math.ceil
        # one row per piece: start in the direction of travel, heading change per unit
        # amount, translation per unit amount (0 turning in place), amount [m or rad],
        # curvature id, word, backwards, samples, chunks, curvature class (0 straight or a
        # turn in place, 1 + i an arc at radii_m[i]); flat, _NF per piece
        rows: list[float] = []
        lengths = []
        start_of = [q[0] for q in queries]
        qo = np.asarray(query_of).tolist()
        for w, (types, amts, r) in enumerate(words):
            x, y, h = start_of[qo[w]]
            driven = 0.0
            for t, L in zip(types, amts):
                if t == "T":
                    if abs(L) > 1e-9:
                        A = abs(L)
                        n = ceil(A / TURN_DPSI_RAD - 1e-9)
                        rows += (x, y, h, 1.0 if L > 0 else -1.0, 0.0, A, tb.tip_ccw if L > 0 else tb.tip_cw, w, 0, n if n > 1 else 1, 1, 0)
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
                    cls = 0 if T_ == "S" else 1 + ridx[r]
                    cid = 0 if T_ == "S" else cls if T_ == "L" else nr + cls
                    n = ceil(L / ds - 1e-9)
                    n = n if n > 1 else 1
                    m = ceil(L / chunk_m - 1e-9)
                    m = 1 if m < 1 else m if m < n else n
                    rows += (x, y, h, k, 1.0, L, cid + tb.rev0 if back else cid, w, back, n, m, cls)
                x, y, h = arc_pose(x, y, h, L, k * L)  # the one pose update (floats: its math path)
                if back:
                    h = h - math.pi
            lengths.append(driven)
        # the ids, flags and counts are small integers: exact as floats
        px, py, ph, pk, pm, pL, pc, pw, pb, pn, pnc, pcls = np.array(rows, float).reshape(-1, _NF).T
        pw, pn = pw.astype(np.intp), pn.astype(np.intp)
        return _Pieces(px, py, ph, pk, pm, pL, pc.astype(np.intp), pb.astype(bool), pw, np.array(lengths), pn, pnc.astype(np.intp), *self._piece_needs(pcls.astype(np.intp), pw, pn))

    def _piece_needs(self, cls: np.ndarray, word: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per piece, the clearance its samples need [m] inside, at its first and at its last
        sample: ``sample_radius_m`` at its curvature; at a junction with the piece before or
        after of the same word (the path between the two samples runs on both) at the
        dearer curvature of the two; a piece of one sample takes both of its junctions."""
        c = self._consts
        own = c.need[cls]
        if cls.size < 2:
            return own, own, own
        kap = c.kap[cls]
        same = word[1:] == word[:-1]
        # at the junction of pieces i and i + 1: the class of the larger curvature
        joint = np.where(same, c.need[np.where(kap[1:] > kap[:-1], cls[1:], cls[:-1])], 0.0)
        r_prev, r_next = own.copy(), own.copy()
        r_prev[1:] = np.where(same, joint, own[1:])
        r_next[:-1] = np.where(same, joint, own[:-1])
        return own, r_prev, np.maximum(np.where(n == 1, r_prev, own), r_next)

    def _sample(self, pc: "_Pieces") -> "_EdgeSamples":
        """Midpoint samples of the pieces (every ``ds`` metres, a turn in place every
        ``TURN_DPSI_RAD``, as the exact evaluation does) and their chunks (at most
        ``chunk_m`` long; a turn in place is one chunk: one yaw rate)."""
        n, nc = pc.n, pc.nc
        first = np.concatenate(([0], np.cumsum(n)[:-1]))
        N = int(first[-1] + n[-1])
        # per piece, spread over its samples in one call: start, heading, translation and
        # turn per unit amount, sample spacing, chunk length
        back_pi = np.where(pc.back, math.pi, 0.0) if self.reverse else np.zeros(n.shape)
        px, py, ph, pm, pk, h, clen, pbk, pfirst, pcid, pword, pnc1, pchunk0, pturn = np.repeat(np.array(
            [pc.x, pc.y, pc.heading, pc.moving, pc.turn_per, pc.length / n, pc.length / nc, back_pi,
             first, pc.cid, pc.word, nc - 1, np.concatenate(([0], np.cumsum(nc)[:-1])), pc.moving != 1.0]), n, axis=1)
        loc = (np.arange(N) - pfirst + 0.5) * h
        x, y, hh = arc_pose(px, py, ph, pm * loc, pk * loc)
        if self.reverse:  # the grade is along the vehicle's heading, not the travel direction
            hh = hh - pbk
        # chunk of each sample: equal geometric shares of its piece (as arcs.sample_pieces)
        c_of = np.minimum((loc / clen).astype(np.intp), pnc1.astype(np.intp))
        chunk = pchunk0.astype(np.intp) + c_of
        starts = np.concatenate(([0], np.cumsum(np.bincount(chunk))[:-1]))
        turn = pturn == 1.0
        pid = np.repeat(np.arange(n.size), n)
        # the clearance each sample needs: its piece's, the first and last its neighbours'
        need = np.repeat(pc.need_own, n)
        need[first] = pc.need_first
        need[first + n - 1] = pc.need_last
        graded = self.tables.n_grade > 1
        tips = pc.moving != 1.0
        return _EdgeSamples(x, y, hh, h, pid, chunk, starts, turn, need, np.cos(hh) if graded else None, np.sin(hh) if graded else None,
                            pcid.astype(np.intp) * self.tables.n_grade, pword.astype(np.intp), bool(tips.any()), first[tips], n[tips])

    def _table_rows(self, sm: "_EdgeSamples", x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each sample's row of the edge tables (terrain, curvature, grade along the
        heading) and whether its raster cell is free, the samples at ``x, y`` [m]."""
        tb = self.tables
        fi = (x - tb.x0) * tb.inv_res
        fj = (y - tb.y0) * tb.inv_res
        inside = (fi >= 0) & (fi < tb.nx) & (fj >= 0) & (fj < tb.ny)
        cell = np.where(inside, fj.astype(np.intp) * tb.nx + fi.astype(np.intp), 0)
        # a driven sample clears the radius that makes the path to its neighbours clear
        # (the sagitta of the dearest curvature between them); a turn in place stays at its point
        free = self.clear[cell] > sm.need
        if sm.any_turn:
            free = np.where(sm.turn, tb.free[cell], free)
        free &= inside
        # (cid + terrain n_curv) n_grade, in integers: the curvature's part per sample, the
        # terrain's per cell
        row = sm.row0
        if tb.n_terrain > 1:
            row = row + self._consts.terrain_row[cell]
        if tb.n_grade > 1:
            gx, gy = tb.gx[cell], tb.gy[cell]
            if self.turn_in_place and sm.any_turn:
                # a turn in place stays at one point, and its top yaw rate is steep in the
                # grade: the map's exact gradient there, not the raster cell centre's (once
                # per turn: its samples share the point)
                ex_gx, ex_gy = self.model.map.gradient(x[sm.tip_first], y[sm.tip_first])
                gx[sm.turn], gy[sm.turn] = np.repeat(ex_gx, sm.tip_n), np.repeat(ex_gy, sm.tip_n)
            g = gx * sm.cos_h + gy * sm.sin_h
            row = row + np.minimum(np.maximum(np.rint((g + tb.g_max) * tb.inv_dg).astype(np.intp), 0), tb.n_grade - 1)
        return row, free

    def _effect_chunks(self, row: np.ndarray, sm: "_EdgeSamples") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """With the robot's effects: each chunk's rate (``arcs.choose_rates`` on the rows'
        tabulated energy per unit; a fixed ``speed_mps`` where given, turns in place at
        their own best rate), whether it is feasible, and each sample's energy [J]."""
        tb = self.tables
        lo, hi = self._consts.table_t[0][row], self._consts.table_t[1][row]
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

    def _chunk_speeds(self, lo: np.ndarray, hi: np.ndarray, starts: np.ndarray, turn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The speed of each chunk (its highest feasible speed within the cap, or the fixed
        speed; a turn in place: its highest feasible yaw rate [rad/s]) from its samples'
        feasible speeds ``lo, hi``, and whether it is feasible (infeasible chunks get speed
        1, so their cost stays finite)."""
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
