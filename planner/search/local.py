"""The local planner: how two poses are connected, at what radius and speed, and what it
costs.

Between two poses it tries its candidate words (``LocalPlanner.words``: the shortest Dubins
word at each candidate turning radius, the map's ``radii_m`` or ``FREE_RADII_M``; with turns
in place turn-straight-turn and turn/Dubins mixtures; where reversing is allowed the Dubins
words driven backwards) and keeps the cheapest one that is feasible for the objective: clear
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
import time
from typing import Sequence

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.params import G

from .arcs_pieces import DEFAULT_CHUNK_M, DEFAULT_DS_M
from .arcs_rates import MIN_SPEED, TURN_RATE_MAX
from .arcs import ArcModel
from .dubins import shortest_radii
from .local_costing import Primitives, WordCosting
from .local_pruning import WordBound, evaluate_pruned, word_bound
from .local_tables import EdgeTables, drivable_radii
from .local_words import BLOCKED_END, Connection, WordTuple, wrap_angle
from ..world.maps_raster import sample_radius_m

OBJECTIVES = ("energy", "time", "weighted", "length")

Pose3 = tuple[float, float, float]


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
        turn_in_place: bool | None = None,
        reverse: bool | None = None,
        ds: float = DEFAULT_DS_M,
        chunk_m: float = DEFAULT_CHUNK_M,
        cache_size: int = 200_000,
    ) -> None:
        if objective not in OBJECTIVES:
            raise InputError(f"objective {objective!r} not in {OBJECTIVES}", param="objective")
        self.model = model
        self.objective = objective
        self.weight_w = float(weight_w)
        self.speed_mps = speed_mps
        vm = model.vehicle.v_max
        self.max_speed_mps = float(max_speed_mps if max_speed_mps is not None else (vm if math.isfinite(vm) else 2.0))
        given = tuple(radii_m if radii_m is not None else model.map.radii_m)
        #: the map chose its radii (else the planner picks each turn's radius on FREE_RADII_M)
        self.free_radii = not given
        radii = tuple(sorted(r for r in (given or (drivable_radii(model) if model.map.arcs else ())) if r > 0))
        tip = model.map.turn_in_place if turn_in_place is None else bool(turn_in_place)
        # OMPL's path length is the plain shortest Dubins curve at the smallest radius
        self.radii_m = radii[:1] if objective == "length" else radii
        self.turn_in_place = tip and objective != "length"
        self.reverse = (model.map.reverse if reverse is None else bool(reverse)) and objective != "length"
        if not self.radii_m and not self.turn_in_place:
            raise InputError(f"map {model.map.name!r}: no turning radius to plan with (radii_m has no radius > 0 and turns in place are off)", param="radii_m")
        self.ds = ds
        self.chunk_m = chunk_m
        self._cache: dict[tuple[float, ...], Connection] = {}
        self._cache_size = cache_size
        self.evaluations = 0  # connections computed (cache misses)
        self.evaluation_s = 0.0  # time spent computing them [s]
        self._tables = EdgeTables.build(model, self.radii_m, rate_top=max(self.max_speed_mps, self.speed_mps or 0.0, TURN_RATE_MAX))
        #: the most a sample along a driven piece must clear (``maps.sample_radius_m`` at the
        #: smallest radius; a straight's samples clear less): with the samples ``ds`` apart,
        #: the continuous piece then clears the robot's radius
        self.sample_radius_m = sample_radius_m(model.map.robot_radius_m, ds, min(self.radii_m, default=math.inf))
        self.costing = WordCosting(model, self._tables, self.radii_m, objective, self.weight_w, speed_mps, self.max_speed_mps, self.turn_in_place, self.reverse, ds, chunk_m,
                                   model.raster.clear_m.ravel())
        self.energy_per_m_lb, self.speed_ub = self._bounds()
        self._lines = self._energy_lines()
        self._flat = not model.map.has_elevation
        if self._flat:  # no climb: the best line is the one without a grade term
            self._lines = (max(self._lines, key=lambda l: l[0] if l[1] == 0.0 else -1.0),)
        #: some line prices turning (else the turn term is skipped: it would add 0)
        self._turn_priced = any(l[2] > 0.0 for l in self._lines)
        self._zcache: dict[tuple[float, float], float] = {}
        self._word_bound = self._pruning_bound()

    # ------------------------------------------------------------------ bounds
    def _bounds(self) -> tuple[float, float]:
        """Admissible per-metre lower bounds. Energy: the drawn power is at least the sum of
        both motors' powers, ``P_l + P_r >= (tau_l omega_l + tau_r omega_r)/eta`` (copper
        >= 0); the wheel work per metre is at least rolling resistance plus gravity,
        ``m g (c_rr cos p + sin p)`` (sliding friction only dissipates, and
        ``|omega_l| + |omega_r| >= 2 v / r``). Minimised over the map's terrains and the
        grades a route can drive (steeper cells are no-go: ``EdgeTables.drivable_grade``).
        Time: no chunk is faster than the speed cap (or the fixed speed)."""
        veh = self.model.vehicle
        crr = min(t.c_rr for t in self.model.map.terrains)
        # the steepest drivable slope [rad]: the map's, at most the tables' grade grid
        steepest_rad = min(self.model.map.max_slope, math.atan(self._tables.g_max))
        ps = np.linspace(-steepest_rad, 0.0, 201) if steepest_rad > 0 else np.array([0.0])
        work = veh.m * G * (crr * np.cos(ps) + np.sin(ps))
        # (c_rr cos p + sin p) is increasing on [-pi/2, atan(1/c_rr)]: minimum at -steepest_rad
        e_lb = max(0.0, float(np.min(work))) / veh.eta
        if veh.recover_regen:
            e_lb = min(e_lb, 0.0) if float(np.min(work)) < 0 else e_lb
        v_ub = self.speed_mps if self.speed_mps is not None else self.max_speed_mps
        return e_lb, v_ub

    #: slack on the climb term of the energy heuristic [grade]: the planner's samples see
    #: the raster's cell-centre grade rounded to the table grid (DG/2) at midpoints, so
    #: their sum of grade x length differs from the true height gain by up to ~this per m
    GRADE_SLACK = 0.01

    def _energy_lines(self) -> tuple[tuple[float, float, float], ...]:
        """Lines ``(A [J/m], B [J/m per unit grade], tau [J/rad])`` with
        ``e >= A + B g + tau |kappa|`` (``tau``: the turning price, at most a turn in place's
        least energy per radian; used only by ``energy_lower_bound(turns=True)``) for the energy
        per metre ``e`` of every (terrain, candidate curvature, grade) row of the edge
        tables at the speed the local planner would drive it (the highest feasible speed
        within the cap, or the fixed speed; ``e`` only grows at lower speeds, so any chunk
        speed is covered). Summed over a route of length ``L >= d`` that climbs ``dz``,
        the energy is at least ``max(0, A d + B dz)`` for each line with ``A >= 0``: the
        heuristic takes the best line (admissible and consistent, as is a max of such
        bounds). Unlike the rolling-plus-gravity bound it includes the copper loss and the
        friction the straight and the arcs really need at their fastest speeds."""
        tb = self._tables
        cid = (np.arange(len(tb.table)) // tb.n_grade) % tb.n_curv
        back = cid >= tb.rev0
        # driving rows only; backwards ones only where reversing is allowed
        mv = tb.moving_rows() & (~back if not self.reverse else True)
        lo, hi, al, cl, ar, cr = tb.table[mv].T
        if tb.e_grid is not None:
            # with effects: the least energy per metre at any feasible rate of the row (the
            # chunk's rate is one of them), a lower bound whatever the rate chosen
            # a chunk's energy interpolates between the grid rates around its rate: the grid
            # rates one step beyond the feasible ends count too
            g = tb.rate_grid
            step = g[1] / g[0]
            top = np.minimum(hi, self.max_speed_mps if self.speed_mps is None else self.speed_mps)
            allowed = (g[None, :] * step >= lo[:, None]) & (g[None, :] <= top[:, None] * step)
            ok = allowed.any(axis=1)
            e_rows = np.min(np.where(allowed, tb.e_grid[mv], np.inf), axis=1)
            v = np.ones(hi.shape)
        elif self.speed_mps is None:
            v = np.minimum(hi, self.max_speed_mps)
            ok = v >= np.maximum(lo, MIN_SPEED)
        else:
            v = np.full(hi.shape, self.speed_mps)
            ok = (lo <= v) & (v <= hi)
        v = np.where(ok, v, 1.0)
        if tb.e_grid is not None:
            e = np.where(ok, e_rows, 0.0)
        elif tb.recover:
            e = al + ar + (cl + cr) / v
        else:
            e = np.maximum(al + cl / v, 0.0) + np.maximum(ar + cr / v, 0.0)
        grades = np.linspace(-tb.g_max, tb.g_max, tb.n_grade) if tb.n_grade > 1 else np.zeros(1)
        # the climb is along the travel direction: backwards, minus the vehicle's grade
        g = (np.tile(grades, tb.n_terrain * tb.n_curv) * np.where(back, -1.0, 1.0))[mv][ok]
        e = e[ok]
        if e.size == 0:
            return ((0.0, 0.0, 0.0),)
        # each row's |curvature| [1/m] (backwards rows: their forward id's)
        kap = np.concatenate([[0.0], 1.0 / np.asarray(self.radii_m, float), 1.0 / np.asarray(self.radii_m, float)]) if self.radii_m else np.zeros(1)
        base = cid[mv][ok]
        kap_abs = kap[np.where(base >= tb.rev0, base - tb.rev0, base)]
        arc = kap_abs > 0
        e_tip = self._turn_energy_lb()
        veh = self.model.vehicle
        b_grav = veh.m * G / veh.eta  # the climb's work per metre per unit grade, at most
        out = []
        for B in np.linspace(0.0, 1.0, 11) * b_grav:
            r = e - B * g
            A_raw = float(np.min(r))
            # the turning price: every driving row costs at least A_raw + B g + tau |kappa|
            tau = float(np.min((r[arc] - A_raw) / kap_abs[arc])) if arc.any() else math.inf
            tau = min(tau, e_tip)
            tau = max(tau, 0.0) if math.isfinite(tau) else 0.0
            A = A_raw - B * self.GRADE_SLACK
            if A >= 0.0:
                out.append((A, float(B), tau))
        return tuple(out) or ((0.0, 0.0, 0.0),)

    def _turn_energy_lb(self) -> float:
        """The least energy per radian [J/rad] of a feasible turn in place (any terrain and
        grade of the tables, at its highest feasible yaw rate: its energy per radian falls
        with the rate, and the planner turns at the highest feasible one; with the robot's
        effects at any tabulated rate); ``inf`` without turns in place."""
        tb = self._tables
        if not self.turn_in_place:
            return math.inf
        c = (np.arange(len(tb.table)) // tb.n_grade) % tb.n_curv
        tip = (c == tb.tip_ccw) | (c == tb.tip_cw)
        lo, hi, al, cl, ar, cr = tb.table[tip].T
        ok = hi >= np.maximum(lo, MIN_SPEED)
        if not ok.any():
            return math.inf
        if tb.e_grid is not None:
            return float(np.min(tb.e_grid[tip][ok]))
        w = hi[ok]
        if tb.recover:
            e_rows = al[ok] + ar[ok] + (cl[ok] + cr[ok]) / w
        else:
            e_rows = np.maximum(al[ok] + cl[ok] / w, 0.0) + np.maximum(ar[ok] + cr[ok] / w, 0.0)
        return float(np.min(e_rows))

    def min_turn(self, a: Pose3, b: Pose3) -> float:
        """The least total turning [rad] of any route a -> b (heading change by arcs and turns
        in place, summed in absolute value).

        At least the heading difference. Driving forwards only, also: the route's chord is
        the integral of its unit heading vector, so somewhere the heading is within pi/2 of
        the bearing ``phi`` of b from a; the route turns at least from a's heading to such a
        heading and on to b's. The least such sum over the headings within pi/2 of ``phi``
        is at an end of that arc or at a break of the (piecewise linear) sum.

        Parameters
        ----------
        a, b : (float, float, float)
            Start and goal poses (x [m], y [m], heading [rad]).

        Returns
        -------
        float
        """
        pi, tau = math.pi, 2.0 * math.pi
        ta, tb = a[2], b[2]
        dth = abs((tb - ta + pi) % tau - pi)
        dx, dy = b[0] - a[0], b[1] - a[1]
        if self.reverse or dx * dx + dy * dy < 1e-18:
            return dth
        phi = math.atan2(dy, dx)
        half = 0.5 * pi
        best = math.inf
        for t in (phi - half, phi + half, ta, tb, ta + pi, tb + pi):
            if abs((t - phi + pi) % tau - pi) <= half + 1e-12:  # wrap_angle, inlined: a hot path
                v = abs((t - ta + pi) % tau - pi) + abs((tb - t + pi) % tau - pi)
                if v < best:
                    best = v
        return max(best, dth)

    def _z(self, x: float, y: float) -> float:
        key = (x, y)
        z = self._zcache.get(key)
        if z is None:
            if len(self._zcache) > 200_000:
                self._zcache.clear()
            z = float(self.model.map.elevation(np.array([x]), np.array([y]))[0])
            self._zcache[key] = z
        return z

    def energy_lower_bound(self, a: Pose3, b: Pose3, turns: bool = False) -> float:
        """Admissible lower bound of the energy of any route of connections a -> b.

        Parameters
        ----------
        a, b : (float, float, float)
            Start and goal poses (x [m], y [m], heading [rad]).
        turns : bool
            Also price the least turning the route needs (:meth:`min_turn`) at each line's
            turning price ``tau`` [J/rad] (every driving row costs at least
            ``A + B g + tau |kappa|`` per metre, a turn in place at least ``tau`` per
            radian). Tighter, but not consistent (the A* of the lattice keeps the plain
            bound); :meth:`bound` uses it.

        Returns
        -------
        float
            Energy [J] no route from ``a`` to ``b`` can undercut.
        """
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        turn = self.min_turn(a, b) if turns and self._turn_priced else 0.0
        if self._flat:
            A, _, tau = self._lines[0]
            return A * d + tau * turn
        dz = self._z(b[0], b[1]) - self._z(a[0], a[1])
        best = self.energy_per_m_lb * d
        for A, B, tau in self._lines:
            h = A * d + B * dz + tau * turn
            if h > best:
                best = h
        return best

    def heuristic(self, a: Pose3, b: Pose3) -> float:
        """Admissible lower bound of ``connect(a, b).cost`` (and of any route a -> b).

        Parameters
        ----------
        a, b : (float, float, float)
            Start and goal poses (x [m], y [m], heading [rad]).

        Returns
        -------
        float
            In the objective's unit (J, s, J + W s or m).
        """
        if self.objective == "energy":
            return self.energy_lower_bound(a, b)
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        if self.objective == "time":
            return d / self.speed_ub
        if self.objective == "weighted":
            return self.energy_lower_bound(a, b) + self.weight_w * d / self.speed_ub
        return d

    def bound(self, a: Pose3, b: Pose3) -> float:
        """Admissible lower bound of the cost of any route a -> b that prices the least
        turning too (``energy_lower_bound(turns=True)``; time: as :meth:`heuristic`).

        At least :meth:`heuristic` and never above the cost of a route a -> b, but not
        consistent (the turning bound of a -> c may exceed that of a -> b plus b -> c's):
        for OMPL's planners (``ompl_adapter.ArcObjective.motionCostHeuristic``), which need
        an admissible cost-to-come and cost-to-go, not for an A* that closes states.

        Parameters
        ----------
        a, b : (float, float, float)
            Start and goal poses (x [m], y [m], heading [rad]).

        Returns
        -------
        float
            In the objective's unit (J, s, J + W s or m).
        """
        if self.objective == "energy":
            return self.energy_lower_bound(a, b, turns=True)
        if self.objective == "weighted":
            return self.energy_lower_bound(a, b, turns=True) + self.weight_w * math.hypot(b[0] - a[0], b[1] - a[1]) / self.speed_ub
        return self.heuristic(a, b)

    # ------------------------------------------------------------------ connect
    def connect(self, a: Pose3, b: Pose3) -> Connection:
        """The cheapest feasible connection a -> b (cached).

        Parameters
        ----------
        a, b : (float, float, float)
            Start and goal poses (x [m], y [m], heading [rad]).

        Returns
        -------
        Connection
            ``feasible`` False (cost ``inf``, ``reason`` saying why) when no candidate word is.
        """
        key = (a[0], a[1], a[2], b[0], b[1], b[2])
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        if len(self._cache) >= self._cache_size:
            self._cache.clear()
        t0 = time.perf_counter()
        c = self._connect(a, b)
        self.evaluation_s += time.perf_counter() - t0
        self._cache[key] = c
        return c

    def words(self, a: Pose3, b: Pose3, radii_m: Sequence[float] | None = None) -> list[WordTuple]:
        """Candidate words a -> b as plain tuples ``(types, amounts, radius)``.

        See :class:`Word`: the shortest Dubins word at each radius; with turns in place also
        turn-straight-turn and, at each radius, a turn in place to the bearing of the line
        a -> b followed by the shortest Dubins word, and a Dubins word arriving along that
        bearing followed by a turn in place; where reversing is allowed the Dubins words
        driven backwards (and turn-reverse-turn).

        Parameters
        ----------
        a, b : (float, float, float)
            Start and goal poses (x [m], y [m], heading [rad]).
        radii_m : sequence of float, optional
            Only the words at these of the planner's radii (and those without arcs); default
            every radius.

        Returns
        -------
        list of (str, tuple of float, float)
        """
        out: list[WordTuple] = []
        radii = self.radii_m if radii_m is None else tuple(r for r in self.radii_m if r in radii_m)
        for r, (t, l0, l1, l2) in zip(radii, shortest_radii(a, b, radii)):
            out.append((t, (l0, l1, l2), r))
        if self.turn_in_place:
            d = math.hypot(b[0] - a[0], b[1] - a[1])
            if d < 1e-9:
                out.append(("T", (wrap_angle(b[2] - a[2]),), math.inf))
            else:
                phi = math.atan2(b[1] - a[1], b[0] - a[0])
                t0, t1 = wrap_angle(phi - a[2]), wrap_angle(b[2] - phi)
                out.append(("TST", (t0, d, t1), math.inf))
                for r, (t, l0, l1, l2), (u, m0, m1, m2) in zip(radii, shortest_radii((a[0], a[1], phi), b, radii), shortest_radii(a, (b[0], b[1], phi), radii)):
                    out.append(("T" + t, (t0, l0, l1, l2), r))
                    out.append((u + "T", (m0, m1, m2, t1), r))
                if self.reverse:  # face away from b, back up to it, turn
                    out.append(("TsT", (wrap_angle(phi + math.pi - a[2]), d, wrap_angle(b[2] - phi - math.pi)), math.inf))
        if self.reverse:
            # Dubins words driven backwards: forward words between the flipped poses
            fa, fb = (a[0], a[1], a[2] + math.pi), (b[0], b[1], b[2] + math.pi)
            for r, (t, l0, l1, l2) in zip(radii, shortest_radii(fa, fb, radii)):
                out.append((t.lower(), (l0, l1, l2), r))
        return out

    def _pruning_bound(self) -> WordBound | None:
        """The admissible bound of a word's cost that lets a connection skip words
        (``local_pruning``), or None where there is none: the time objective's (speed cap,
        fastest turn in place of the tables); the energy's on flat ground (the one line of
        ``_energy_lines``); no energy bound on graded ground (its lines hold for the route's
        height gain, not for a word's samples), with recovered energy or with the robot's
        effects (whose rate grid depends on the batch)."""
        tb = self._tables
        if tb.e_grid is not None or self.objective == "length":
            return None
        energy_line = (self._lines[0][0], self._lines[0][2]) if self._flat and not tb.recover else None
        c = (np.arange(len(tb.table)) // tb.n_grade) % tb.n_curv
        tip = (c == tb.tip_ccw) | (c == tb.tip_cw)
        yaw_ub = float(np.max(tb.table[tip, 1], initial=0.0)) if self.turn_in_place else math.inf
        return word_bound(self.objective, energy_line=energy_line, weight_w=self.weight_w, speed_ub_mps=self.speed_ub, yaw_rate_ub=yaw_ub if yaw_ub > 0 else math.inf)

    def _connect(self, a: Pose3, b: Pose3) -> Connection:
        """One connection: ``_evaluate`` over its words, after the end pose's cell: off the
        free cells every word is infeasible, for the reason ``_evaluate`` gives (OMPL asks
        for many such motions, and costing their words is most of a connection's time).
        Every word in one pass: alone, a second pass (``local_pruning``) costs more in
        numpy's fixed overhead than the words it skips."""
        self.evaluations += 1
        if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-6 and not self._tables.free_at(b[0], b[1]):
            return BLOCKED_END
        return self.costing.evaluate([(a, b, self.words(a, b))])[0]

    def connect_many(self, queries: Sequence[tuple[Pose3, Pose3, Sequence[WordTuple] | None]]) -> list[Connection]:
        """Several connections in one vectorised pass (the lattice's successors).

        Same costs as :meth:`connect` over the same words; not cached. Where a word bound
        holds (:meth:`_pruning_bound`) the words that cannot win are not costed
        (``local_pruning.evaluate_pruned``: the same answer, in two passes).

        Parameters
        ----------
        queries : sequence of (pose, pose, words or None)
            Start, goal and the candidate words (``None``: :meth:`words`).

        Returns
        -------
        list of Connection
            One per query, in order.
        """
        t0 = time.perf_counter()
        self.evaluations += len(queries)
        qs = [(a, b, self.words(a, b) if w is None else w) for a, b, w in queries]
        # pruned where every query moves (two equal poses cost differently alone and in a batch)
        if self._word_bound is not None and all(math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-6 for a, b, _ in qs):
            out = evaluate_pruned(self.costing, qs, self._word_bound)
        else:
            out = self.costing.evaluate(qs)
        self.evaluation_s += time.perf_counter() - t0
        return out

    def primitives(self, heading: float, queries: Sequence[tuple[Pose3, Sequence[WordTuple]]]) -> "Primitives":
        """Connections from the origin at ``heading`` prepared once, to be costed anywhere
        (:meth:`connect_primitives`): the geometry of a word does not depend on where it
        starts, only its terrain and grades do (the lattice's successors of one heading).

        Parameters
        ----------
        heading : float
            The start heading [rad].
        queries : sequence of (pose, words)
            Each connection's end relative to the start (x [m], y [m], heading [rad]) and its
            candidate words (as :meth:`words` gives them).

        Returns
        -------
        Primitives
        """
        return self.costing.primitives(heading, queries)

    def connect_primitives(self, prim: "Primitives", x: float, y: float) -> list[Connection]:
        """The connections of ``prim`` started at (x, y): the same costs as
        :meth:`connect_many` of the same words from there (to rounding); not cached.

        Parameters
        ----------
        prim : Primitives
            From :meth:`primitives`.
        x, y : float
            Start [m].

        Returns
        -------
        list of Connection
            One per query of ``prim``, in order.
        """
        t0 = time.perf_counter()
        self.evaluations += len(prim.counts)
        out = self.costing.primitives_at(prim, x, y)
        self.evaluation_s += time.perf_counter() - t0
        return out


__all__ = ["LocalPlanner", "OBJECTIVES"]
