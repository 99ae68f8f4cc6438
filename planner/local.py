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
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from skidsteer.model import power as PW
from skidsteer.model.dynamics import gravity_torques
from skidsteer.model.errors import InputError
from skidsteer.model.limits import traction_grade
from skidsteer.model.kinematics import arc_pose, wheel_speeds_from_curvature
from skidsteer.model.params import G
from skidsteer.model.steady import turn_in_place_wheel_speeds

from .arcs import DEFAULT_CHUNK_M, DEFAULT_DS_M, MIN_SPEED, TURN_DPSI_RAD, TURN_RATE_MAX, ArcModel, Piece, choose_rates, interp_rate, rate_grid, speed_interval
from .dubins import shortest
from .maps_raster import sample_radius_m

OBJECTIVES = ("energy", "time", "weighted", "length")

Pose3 = tuple[float, float, float]
#: a candidate word as a plain tuple ``(types, amounts, radius_m)`` (see :class:`Word`)
WordTuple = tuple[str, tuple[float, ...], float]


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi): the shorter way round for a turn in place.

    Parameters
    ----------
    a : float
        Angle [rad].

    Returns
    -------
    float
        ``a`` plus a multiple of 2 pi, in [-pi, pi) [rad].
    """
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Word:
    """A local planner word: its pieces' types and amounts at one turning radius.

    ``L``/``R`` arcs and ``S`` straights at ``radius_m``, ``T`` turns in place; lower case
    ``l``/``s``/``r`` driven backwards, the curvature signed in the direction of travel.
    Dubins words are ``LSL`` etc.; ``TST`` is turn-straight-turn; ``TLSR``/``LSRT`` turn in
    place to or from the bearing of the line between the poses and join it with a Dubins
    word; ``lsr`` etc. is a Dubins word driven backwards, ``TsT`` turn-reverse-turn.

    Attributes
    ----------
    types : str
    amounts : tuple of float
        Per piece: length [m] of an arc or a straight, signed angle [rad] (CCW positive) of a
        turn in place.
    radius_m : float
        Turning radius of the arcs [m] (``inf`` for words without arcs).
    """

    types: str
    amounts: tuple[float, ...]
    radius_m: float

    @property
    def length_m(self) -> float:
        """Distance driven [m] (turns in place: 0)."""
        return sum(a for t, a in zip(self.types, self.amounts) if t != "T")

    @property
    def lengths_m(self) -> tuple[float, ...]:
        """Distance driven by each piece [m] (turns in place: 0)."""
        return tuple(0.0 if t == "T" else a for t, a in zip(self.types, self.amounts))

    def pieces(self, start: Pose3) -> list[Piece]:
        """The word's pieces driven from ``start``.

        Parameters
        ----------
        start : (float, float, float)
            Start pose (x [m], y [m], heading [rad]).

        Returns
        -------
        list of Piece
            One piece per arc, straight or turn in place (pieces shorter than 1e-9 left out),
            each starting where the one before ends.
        """
        out = []
        pose = start
        for t, amt in zip(self.types, self.amounts):
            if t == "T":
                if abs(amt) > 1e-9:
                    out.append(Piece(pose, 0.0, 0.0, amt))
                    pose = (pose[0], pose[1], pose[2] + amt)
                continue
            back = t.islower()
            T_ = t.upper()
            kap = 1.0 / self.radius_m if T_ == "L" else -1.0 / self.radius_m if T_ == "R" else 0.0
            p = Piece(pose, kap, amt, reverse=back)
            if amt > 1e-9:
                out.append(p)
            pose = p.end()
        return out


@dataclass(frozen=True)
class Connection:
    """The local planner's answer for one ordered pair of poses.

    Attributes
    ----------
    feasible : bool
    cost : float
        In the objective's unit (J, s, J + W*s, or m); ``inf`` when infeasible.
    energy_j, time_s, length_m : float
        By the fast path [J, s, m].
    word : Word or None
        The cheapest feasible word.
    speeds : tuple of float
        One per chunk [m/s] (a turn in place's: its yaw rate magnitude [rad/s]).
    reason : str
        Why the last candidate failed (infeasible connections).
    """

    feasible: bool
    cost: float
    energy_j: float = math.inf
    time_s: float = math.inf
    length_m: float = math.inf
    word: Word | None = None
    speeds: tuple[float, ...] = ()
    reason: str = ""

    def pieces(self, start: Pose3) -> list[Piece]:
        """The connection's pieces from ``start`` (none when infeasible).

        Parameters
        ----------
        start : (float, float, float)
            The pose the connection starts at (x [m], y [m], heading [rad]).

        Returns
        -------
        list of Piece
        """
        if self.word is None:
            return []
        return self.word.pieces(start)


INFEASIBLE = Connection(False, math.inf, reason="no candidate")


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
        #: the most a sample along a driven piece must clear (``maps_raster.sample_radius_m`` at the
        #: smallest radius; a straight's samples clear less): with the samples ``ds`` apart,
        #: the continuous piece then clears the robot's radius
        self.sample_radius_m = sample_radius_m(model.map.robot_radius_m, ds, min(self.radii_m, default=math.inf))
        self._clear = model.raster.clear_m.ravel()
        self.energy_per_m_lb, self.speed_ub = self._bounds()
        self._lines = self._energy_lines()
        self._flat = not model.map.has_elevation
        if self._flat:  # no climb: the best line is the one without a grade term
            self._lines = (max(self._lines, key=lambda l: l[0] if l[1] == 0.0 else -1.0),)
        #: some line prices turning (else the turn term is skipped: it would add 0)
        self._turn_priced = any(l[2] > 0.0 for l in self._lines)
        self._zcache: dict[tuple[float, float], float] = {}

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
        pmax = min(self.model.map.max_slope, math.atan(self._tables.g_max))
        ps = np.linspace(-pmax, 0.0, 201) if pmax > 0 else np.array([0.0])
        work = veh.m * G * (crr * np.cos(ps) + np.sin(ps))
        # (c_rr cos p + sin p) is increasing on [-pi/2, atan(1/c_rr)]: minimum at -pmax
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
        for r in radii:
            t, l0, l1, l2 = shortest(a, b, r)
            out.append((t, (l0, l1, l2), r))
        if self.turn_in_place:
            d = math.hypot(b[0] - a[0], b[1] - a[1])
            if d < 1e-9:
                out.append(("T", (wrap_angle(b[2] - a[2]),), math.inf))
            else:
                phi = math.atan2(b[1] - a[1], b[0] - a[0])
                t0, t1 = wrap_angle(phi - a[2]), wrap_angle(b[2] - phi)
                out.append(("TST", (t0, d, t1), math.inf))
                for r in radii:
                    t, l0, l1, l2 = shortest((a[0], a[1], phi), b, r)
                    out.append(("T" + t, (t0, l0, l1, l2), r))
                    t, l0, l1, l2 = shortest(a, (b[0], b[1], phi), r)
                    out.append((t + "T", (l0, l1, l2, t1), r))
                if self.reverse:  # face away from b, back up to it, turn
                    out.append(("TsT", (wrap_angle(phi + math.pi - a[2]), d, wrap_angle(b[2] - phi - math.pi)), math.inf))
        if self.reverse:
            # Dubins words driven backwards: forward words between the flipped poses
            fa, fb = (a[0], a[1], a[2] + math.pi), (b[0], b[1], b[2] + math.pi)
            for r in radii:
                t, l0, l1, l2 = shortest(fa, fb, r)
                out.append((t.lower(), (l0, l1, l2), r))
        return out

    def _connect(self, a: Pose3, b: Pose3) -> Connection:
        """One connection: ``_evaluate`` over its words, after the end pose's cell: off the
        free cells every word is infeasible, for the reason ``_evaluate`` gives (OMPL asks
        for many such motions, and costing their words is most of a connection's time)."""
        self.evaluations += 1
        words = self.words(a, b)
        if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-6 and not self._tables.free_at(b[0], b[1]):
            return Connection(False, math.inf, reason="blocked by an obstacle or the map edge")
        return self._evaluate([(a, b, words)])[0]

    def connect_many(self, queries: Sequence[tuple[Pose3, Pose3, Sequence[WordTuple] | None]]) -> list[Connection]:
        """Several connections in one vectorised pass (the lattice's successors).

        Same costs as :meth:`connect` over the same words; not cached.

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
        out = self._evaluate([(a, b, self.words(a, b) if w is None else w) for a, b, w in queries])
        self.evaluation_s += time.perf_counter() - t0
        return out

    def _evaluate(self, queries: Sequence[tuple[Pose3, Pose3, Sequence[WordTuple]]]) -> list[Connection]:
        """Cost every candidate word of every query in one vectorised pass and keep the
        cheapest feasible word of each query."""
        words = [w for _, _, ws in queries for w in ws]
        query_of = np.repeat(np.arange(len(queries)), [len(ws) for _, _, ws in queries])
        pc = self._word_pieces(queries, words, query_of)
        if pc.length.size == 0:  # identical poses only
            return [self._no_motion(a, ws) for a, _, ws in queries]
        sm = self._sample(pc)
        free_end = np.array([self._tables.free_at(b[0], b[1]) for _, b, _ in queries], bool)
        return self._score([len(ws) for _, _, ws in queries], words, query_of, pc, sm, free_end)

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
        a = (0.0, 0.0, heading)
        qs = [(a, b, list(ws)) for b, ws in queries]
        words = [w for _, _, ws in qs for w in ws]
        query_of = np.repeat(np.arange(len(qs)), [len(ws) for _, _, ws in qs])
        pc = self._word_pieces(qs, words, query_of)
        if pc.length.size == 0:
            raise ValueError("primitives need motion")
        return Primitives([len(ws) for _, _, ws in qs], words, query_of, pc, self._sample(pc), np.array([b[:2] for b, _ in queries], float).reshape(-1, 2))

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
        sm = prim.samples
        sm = _EdgeSamples(sm.x + x, sm.y + y, sm.heading, sm.ds, sm.piece, sm.chunk, sm.starts, sm.turn)
        free_end = np.array([self._tables.free_at(x + ex, y + ey) for ex, ey in prim.ends], bool)
        out = self._score(prim.counts, prim.words, prim.query_of, prim.pieces, sm, free_end)
        self.evaluation_s += time.perf_counter() - t0
        return out

    def _score(self, counts: Sequence[int], words: Sequence[WordTuple], query_of: np.ndarray, pc: "_Pieces", sm: "_EdgeSamples", free_end: np.ndarray) -> list[Connection]:
        """The cheapest feasible word of each query from the samples of every word."""
        row, free = self._table_rows(sm, pc)
        if self._tables.e_grid is not None:
            v_c, ok_c, e = self._effect_chunks(row, sm)
            v = v_c[sm.chunk]
        else:
            v_c, ok_c = self._chunk_speeds(row, sm.starts, sm.turn)
            v = v_c[sm.chunk]
            _, _, al, cl, ar, cr = self._tables.table[row].T
            if self._tables.recover:
                e = sm.ds * (al + ar + (cl + cr) / v)
            else:
                e = sm.ds * (np.maximum(al + cl / v, 0.0) + np.maximum(ar + cr / v, 0.0))
        nw = len(words)
        cand = pc.word[sm.piece]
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
        chunk_word = cand[sm.starts]
        out = []
        lo_w = 0
        for q in range(len(counts)):
            hi_w = lo_w + counts[q]
            sl = slice(lo_w, hi_w)
            if not feasible[sl].any():
                reason = "blocked by an obstacle or the map edge" if blocked[sl].all() or not free_end[q] else "a motor limit is exceeded at every candidate radius"
                out.append(Connection(False, math.inf, reason=reason))
            else:
                w = lo_w + int(np.argmin(np.where(feasible[sl], cost[sl], np.inf)))
                types, amts, r = words[w]
                speeds = tuple(v_c[chunk_word == w].tolist())
                out.append(Connection(True, float(cost[w]), float(E[w]), float(T[w]), float(pc.word_length[w]), Word(types, amts, r), speeds))
            lo_w = hi_w
        return out

    def _no_motion(self, a: Pose3, ws: Sequence[WordTuple]) -> Connection:
        """The connection of two identical poses: free where the point is free."""
        ok = bool(self.model.raster.is_free(np.array([a[0]]), np.array([a[1]]))[0]) and bool(ws)
        types, amts, r = ws[0] if ws else ("S", (0.0,), math.inf)
        return Connection(ok, 0.0 if ok else math.inf, 0.0, 0.0, 0.0, Word(types, amts, r), (), "" if ok else "blocked")

    def _word_pieces(self, queries: Sequence[tuple[Pose3, Pose3, Sequence[WordTuple]]], words: Sequence[WordTuple], query_of: np.ndarray) -> "_Pieces":
        """The pieces of every word, each propagated from the end of the one before by
        :func:`arc_pose` (on floats: a few pieces per word, cheaper than numpy calls)."""
        tb = self._tables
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
        return _EdgeSamples(x, y, hh, h, pid, chunk, starts, ~mv[pid])

    def _sample_radii(self, sm: "_EdgeSamples", pc: "_Pieces") -> np.ndarray:
        """The clearance each sample must have [m]: ``sample_radius_m`` at its piece's
        curvature, at a piece's first and last sample the larger of its and the
        neighbouring piece's (the path between them runs on both)."""
        kap = np.abs(pc.turn_per) * pc.moving
        same_prev = np.concatenate(([False], pc.word[1:] == pc.word[:-1]))
        same_next = np.concatenate((pc.word[:-1] == pc.word[1:], [False]))
        k_prev = np.maximum(kap, np.where(same_prev, np.roll(kap, 1), 0.0))
        k_next = np.maximum(kap, np.where(same_next, np.roll(kap, -1), 0.0))
        pid = sm.piece
        first = np.concatenate(([True], pid[1:] != pid[:-1]))
        last = np.concatenate((pid[:-1] != pid[1:], [True]))
        with np.errstate(divide="ignore"):  # per piece (the radius grows with the curvature)
            own, r_prev, r_next = (sample_radius_m(self.model.map.robot_radius_m, self.ds, 1.0 / k) for k in (kap, k_prev, k_next))
        out = np.where(first, r_prev[pid], own[pid])
        return np.where(last, np.maximum(out, r_next[pid]), out)

    def _table_rows(self, sm: "_EdgeSamples", pc: "_Pieces") -> tuple[np.ndarray, np.ndarray]:
        """Each sample's row of the edge tables (terrain, curvature, grade along the
        heading) and whether its raster cell is free."""
        tb = self._tables
        fi = (sm.x - tb.x0) * tb.inv_res
        fj = (sm.y - tb.y0) * tb.inv_res
        inside = (fi >= 0) & (fi < tb.nx) & (fj >= 0) & (fj < tb.ny)
        cell = np.where(inside, fj.astype(np.intp) * tb.nx + fi.astype(np.intp), 0)
        # a driven sample clears the radius that makes the path to its neighbours clear
        # (the sagitta of the dearest curvature between them); a turn in place stays at its point
        free = np.where(sm.turn, tb.free[cell], self._clear[cell] > self._sample_radii(sm, pc)) & inside
        row = pc.cid[sm.piece]
        if tb.n_terrain > 1:
            row = row + tb.terrain[cell] * tb.n_curv
        row = row * tb.n_grade
        if tb.n_grade > 1:
            gx, gy = tb.gx[cell], tb.gy[cell]
            if self.turn_in_place and sm.turn.any():
                # a turn in place stays at one point, and its top yaw rate is steep in the
                # grade: the map's exact gradient there, not the raster cell centre's
                ex_gx, ex_gy = self.model.map.gradient(sm.x[sm.turn], sm.y[sm.turn])
                gx, gy = gx.copy(), gy.copy()
                gx[sm.turn], gy[sm.turn] = ex_gx, ex_gy
            g = gx * np.cos(sm.heading) + gy * np.sin(sm.heading)
            row = row + np.minimum(np.maximum(np.rint((g + tb.g_max) * tb.inv_dg).astype(np.intp), 0), tb.n_grade - 1)
        return row, free

    def _effect_chunks(self, row: np.ndarray, sm: "_EdgeSamples") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """With the robot's effects: each chunk's rate (``arcs.choose_rates`` on the rows'
        tabulated energy per unit; a fixed ``speed_mps`` where given, turns in place at
        their own best rate), whether it is feasible, and each sample's energy [J]."""
        tb = self._tables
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
        lo, hi = self._tables.table[row, 0], self._tables.table[row, 1]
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


@dataclass(frozen=True)
class EdgeTables:
    """Everything the local planner's inner loop looks up, as flat numpy arrays.

    The steady torques on a piece depend only on the terrain, the piece's curvature (one of
    the map's candidate radii, left or right, or straight: a finite set) and the grade, and
    enter every limit and the energy affinely in the speed (see ``arcs``). So, per terrain
    ``k``, curvature id ``c`` (0 straight, ``1 + i`` left at ``radii[i]``, ``1 + n + i``
    right; ``tip_ccw``/``tip_cw`` a turn in place per unit yaw rate; ``rev0 + c`` the same
    curvature driven backwards) and grade ``g`` on a grid of spacing <= ``DG`` (the map's
    steepest grade at most), ``table[(k * n_curv + c) * n_grade + j]`` holds ``lo, hi``
    (feasible speeds [m/s], margin applied), and ``a_l, c_l, a_r, c_r`` with each motor's
    power ``P = a v + c`` [W] (``a`` in J/m, ``c`` in W). Built once per ``LocalPlanner``
    with the model's fast path (``FastModel.resistance``, ``speed_interval``); the grade is
    rounded to the grid (error <= DG/2 = 0.00025 in grade, ~0.004 N m of gravity torque; a
    turn in place's top yaw rate is steep in the grade: ~0.5 % per 0.00025 on asphalt).

    Attributes
    ----------
    table : array, shape (n_terrain * n_curv * n_grade, 6)
    n_terrain, n_curv, n_grade : int
    g_max, inv_dg : float
        Steepest grade of the grid [-] and 1 / its spacing.
    x0, y0, inv_res : float
        The raster's corner [m] and 1 / its cell size [1/m].
    nx, ny : int
    free, terrain, gx, gy : array, shape (ny * nx,)
        The raster's cells, flattened.
    recover : bool
        The vehicle recovers regenerated power.
    tip_ccw, tip_cw, rev0 : int
        Curvature ids of the turns in place and of the first backwards row.
    """

    table: np.ndarray  # (n_terrain * n_curv * n_grade, 6)
    n_terrain: int
    n_curv: int
    n_grade: int
    g_max: float
    inv_dg: float
    x0: float
    y0: float
    inv_res: float
    nx: int
    ny: int
    free: np.ndarray  # (ny * nx,) bool
    terrain: np.ndarray  # (ny * nx,) intp
    gx: np.ndarray  # (ny * nx,) dz/dx
    gy: np.ndarray
    recover: bool
    #: curvature ids of a turn in place CCW and CW: their rows are per unit *yaw rate*
    #: (``lo, hi`` [rad/s], ``a`` [J/rad], ``c`` [W]); the last two ids of ``n_curv``
    tip_ccw: int = -1
    tip_cw: int = -1
    #: curvature id of the first backwards row (straight backwards; + forward id)
    rev0: int = -1
    #: with the robot's effects: the rates [m/s or rad/s] of ``e_grid`` (geometric) ...
    rate_grid: np.ndarray | None = None
    #: ... and each row's energy per unit [J/m or J/rad] at them, from the steady states
    #: with every effect (``ArcModel.rate_table``); ``lo, hi`` then come from the same
    #: states (``ArcModel.rate_bounds``) and the ``a, c`` columns are not used
    e_grid: np.ndarray | None = None

    DG = 0.0005

    def free_at(self, x: float, y: float) -> bool:
        """Whether the raster cell under a point is free.

        Parameters
        ----------
        x, y : float
            Point [m].

        Returns
        -------
        bool
            False outside the raster.
        """
        i = math.floor((x - self.x0) * self.inv_res)
        j = math.floor((y - self.y0) * self.inv_res)
        return 0 <= i < self.nx and 0 <= j < self.ny and bool(self.free[j * self.nx + i])

    #: most grade rows of a table (per terrain and curvature): a vehicle that could drive
    #: grades beyond ``N_GRADE_MAX * DG / 2`` gets a coarser grade spacing, not a larger table
    N_GRADE_MAX = 20_001
    #: pitch samples [rad] of the search for the steepest drivable grade
    N_PITCH_SCAN = 801

    @staticmethod
    def _rows(model: ArcModel, kap: np.ndarray, pitch: np.ndarray, grid: np.ndarray | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per terrain, the rows ``lo, hi, a_l, c_l, a_r, c_r`` of every curvature id (outer)
        at every pitch (inner); with a rate ``grid`` (the robot's effects) ``lo, hi`` from the
        rate table, the affine columns zero, and per terrain the energy rows on the grid."""
        veh = model.vehicle
        out = []
        e_out: list[np.ndarray] = []
        for k, fm in enumerate(model.fast):
            kc = model.alpha[k] * kap
            # turn in place at unit yaw rate, CCW then CW (curvature ids len(kap), +1);
            # then backwards (ids rev0 + forward id): speed -v on travel curvature kappa is
            # the vehicle's commanded curvature -alpha kappa at speed -v
            tl1, tr1 = turn_in_place_wheel_speeds(veh, model.map.terrains[k], np.array([1.0, -1.0]))
            fl, fr = wheel_speeds_from_curvature(1.0, kc, veh.r, veh.B)
            bl, br = wheel_speeds_from_curvature(-1.0, -kc, veh.r, veh.B)
            w1l = np.repeat(np.concatenate([fl, tl1, bl]), len(pitch))
            w1r = np.repeat(np.concatenate([fr, tr1, br]), len(pitch))
            p = np.tile(pitch, 2 * len(kap) + 2)
            tl, tr = fm.resistance(w1l, w1r, p)
            grav, _ = gravity_torques(veh, p)
            tl, tr = tl + grav, tr + grav
            if grid is not None:  # the effects: tabulated on rates, the limits on what is drawn
                tid = np.full(w1l.shape, k, np.intp)
                e, feas = model.rate_table(tid, w1l, w1r, p, grid)
                lo, hi = model.rate_bounds(tid, w1l, w1r, p, grid, feas)
                e_out.append(e)
                out.append(np.column_stack([lo, hi] + [np.zeros(lo.shape)] * 4))
                continue
            lo, hi = speed_interval(veh, w1l, w1r, tl, tr, 1.0 - model.margin)
            # power = a v + c per motor: mechanical part per m/s of speed, copper part
            out.append(np.column_stack([lo, hi, PW.mechanical_power(tl, w1l, veh), PW.electrical_power(tl, veh), PW.mechanical_power(tr, w1r, veh), PW.electrical_power(tr, veh)]))
        return out, e_out

    @classmethod
    def drivable_grade(cls, model: ArcModel, kap: np.ndarray) -> float:
        """The steepest grade [-] (uphill or downhill) the tables must hold, at most the map's.

        A grade is drivable when it is within the traction limit of some terrain of the map,
        ``tan p <= mu + c_rr`` (``model.limits.traction_grade``, the rule ``check`` applies to
        the terrain under each point), and some piece
        (any terrain, curvature, direction, or a turn in place) is drivable there at some
        speed within every motor limit. The result is the steepest drivable grade plus one
        scan step: the tables' edge rows, which then stand for every steeper grade, are
        no-go. So no table grows with the map's slopes (a 50 m step in a DEM).

        Parameters
        ----------
        model : ArcModel
        kap : array
            The travel curvatures [1/m] of the table (straight, left, right).

        Returns
        -------
        float
        """
        p_map = float(model.map.max_slope) if model.map.has_elevation else 0.0
        if p_map <= 0.0:
            return 0.0
        g_traction = max(traction_grade(t) for t in model.map.terrains)  # the one traction rule (check applies it per terrain)
        p_lim = min(p_map, math.atan(g_traction))
        pitch = np.linspace(-p_lim, p_lim, cls.N_PITCH_SCAN)
        ok = np.zeros(len(pitch), bool)
        # the chapter's model bounds the table (the effects' rate tables over every scanned
        # grade would cost more than the table itself)
        for r in cls._rows(model, kap, pitch)[0]:
            lo, hi = r[:, 0], r[:, 1]
            ok |= (hi >= np.maximum(lo, MIN_SPEED)).reshape(-1, len(pitch)).any(axis=0)
        if not ok.any():
            return 0.0
        step = float(pitch[1] - pitch[0])
        return math.tan(min(float(np.max(np.abs(pitch[ok]))) + step, p_map))

    @classmethod
    def build(cls, model: ArcModel, radii_m: Sequence[float], rate_top: float = TURN_RATE_MAX) -> "EdgeTables":
        """The tables of a model's map for the candidate radii.

        The grade grid spans the drivable grades only (:meth:`drivable_grade`); a sample on a
        steeper cell takes the grid's edge row, which is then marked infeasible. Its size is
        bounded (``N_GRADE_MAX``) whatever the map's slopes.

        Parameters
        ----------
        model : ArcModel
        radii_m : sequence of float
            Candidate turning radii [m] (geometric, positive).
        rate_top : float
            With the robot's effects: the highest rate tabulated [m/s and rad/s] (the speed
            cap or more).

        Returns
        -------
        EdgeTables
        """
        veh = model.vehicle
        kap = np.array([0.0] + [1.0 / r for r in radii_m] + [-1.0 / r for r in radii_m])
        g_map = math.tan(model.map.max_slope) if model.map.has_elevation else 0.0
        g_max = min(cls.drivable_grade(model, kap), g_map) if g_map > 0 else 0.0
        truncated = g_max < g_map
        n_grade = 1 if g_max == 0 else min(2 * math.ceil(g_max / cls.DG) + 1, cls.N_GRADE_MAX)
        if truncated and n_grade == 1:  # nothing drivable on any slope: flat rows only, the grid's one row no-go
            n_grade, g_max = 3, cls.DG
        grades = np.linspace(-g_max, g_max, n_grade)
        grid = rate_grid(rate_top) if model.effects else None
        rows, e_rows = cls._rows(model, kap, np.arctan(grades), grid)
        if truncated:  # the edge rows stand for every steeper grade: no-go
            for r in rows:
                edge = r.reshape(-1, n_grade, 6)
                edge[:, [0, -1], 0] = np.inf
                edge[:, [0, -1], 1] = -np.inf
        rs = model.raster
        ny, nx = rs.free.shape
        return cls(
            np.vstack(rows), len(model.fast), 2 * len(kap) + 2, n_grade, g_max, (n_grade - 1) / (2 * g_max) if n_grade > 1 else 0.0,
            rs.x0, rs.y0, 1.0 / rs.res_m, nx, ny, rs.free.ravel().copy(), rs.terrain.ravel().astype(np.intp), rs.gx.ravel().copy(), rs.gy.ravel().copy(),
            bool(veh.recover_regen), len(kap), len(kap) + 1, len(kap) + 2, grid, np.vstack(e_rows) if e_rows else None,
        )

    def moving_rows(self) -> np.ndarray:
        """Mask of the table rows of driving pieces (not turns in place)."""
        c = (np.arange(len(self.table)) // self.n_grade) % self.n_curv
        return (c != self.tip_ccw) & (c != self.tip_cw)


#: actual turning radii [m] the planner chooses from when a map lists no ``radii_m``
#: (geometric steps over the range a skid-steered vehicle drives, from far below B/2 to
#: nearly straight; ``drivable_radii`` keeps those drivable on some terrain of the map)
FREE_RADII_M = (0.1, 0.15, 0.25, 0.4, 0.6, 1.0, 1.6, 2.5, 4.0)


def drivable_radii(model: ArcModel, candidates: Sequence[float] = FREE_RADII_M) -> tuple[float, ...]:
    """The candidate radii drivable on flat ground of at least one of the map's terrains.

    Drivable: at some speed within every limit (margin kept), by the fast path.

    Parameters
    ----------
    model : ArcModel
    candidates : sequence of float
        Geometric turning radii [m].

    Returns
    -------
    tuple of float
        The drivable candidates, in their order.
    """
    veh = model.vehicle
    kap = np.array([1.0 / r for r in candidates])
    ok = np.zeros(len(kap), bool)
    for k, fm in enumerate(model.fast):
        w1l, w1r = wheel_speeds_from_curvature(1.0, model.alpha[k] * kap, veh.r, veh.B)
        tl, tr = fm.resistance(w1l, w1r, np.zeros(len(kap)))
        lo, hi = speed_interval(veh, w1l, w1r, tl, tr, 1.0 - model.margin)
        ok |= hi >= np.maximum(lo, MIN_SPEED)
    return tuple(r for r, o in zip(candidates, ok) if o)


__all__ = ["LocalPlanner", "Connection", "Word", "Primitives", "EdgeTables", "OBJECTIVES", "INFEASIBLE", "FREE_RADII_M", "drivable_radii", "wrap_angle"]
