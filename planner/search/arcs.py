"""The physics of curvature pieces (``arcs_pieces``) on a map: the terrain and grade under
each sample, the speed each piece is planned at, and the route's energy, time and per-motor
power by the model's fast path (for the planner's callbacks) or by the exact model (for the
report, ``arcs_exact``).

Geometry vs command. A piece's curvature is *geometric*: the path the vehicle's centre
follows on the ground. The wheels are commanded the differential-drive curvature
``alpha * kappa`` (chapter eq 3: the actual radius is ``alpha`` times the commanded one),
with the ``alpha`` of the terrain under each sample.

Speed. On a steady arc the wheel torques do not depend on the speed (friction is
rate-independent), so each motor's current is fixed and its power ``P = a v + c`` is affine
in the speed ``v``, with ``c = R_e i^2 >= 0`` (copper) and ``a v = tau omega/eta``
(mechanical). Every limit is then an affine inequality in ``v``: per-motor power (and, when
the vehicle recovers power, ``-P <= P_max``), voltage ``|K_T gear omega + R_e i| <= U_max``,
current (speed-independent: infeasible at any speed or never binding), wheel speed, and the
whole vehicle's ``sigma(P_l) + sigma(P_r) <= P_total_max``, which equals the three affine
inequalities ``P_l, P_r, P_l + P_r <= P_total_max`` because
``max(x, 0) + max(y, 0) = max(0, x, y, x + y)``. The feasible speeds of a sample are thus an
interval ``[lo, hi]`` (empty: infeasible at any speed).

Energy-optimal speed (derived, not assumed): the energy per metre of one motor is
``sigma(a v + c)/v = max(a + c/v, 0)`` (or ``a + c/v`` with recovery), non-increasing in
``v`` because ``c >= 0``. So the energy per metre of a piece is minimised by the highest
feasible speed, the same speed the time objective wants; the objectives differ in the
route and the radius they choose, not in the speed.
``tests/planner/search/test_arcs_local.py::test_energy_optimal_speed_is_the_fastest_feasible``
checks this against a brute-force minimisation with the exact model. The interval itself is
``skidsteer.model.limits.speed_interval``.

With the calibrated robot's effects (``ArcModel(..., robot=RobotModel)``) the torques are no
longer speed independent (a viscous loss grows with ``omega``) and the current has terms of
its own (a no-load current ``i_0`` is drawn per second, so time costs energy): each piece's
energy per metre ``e(v)`` is tabulated on a geometric grid of rates (``arcs_rates.rate_grid``),
from the model's steady operating points with every effect's hook
(``skidsteer.model.robot.steady_wheels``) and every limit checked on what the motors draw
(``limits.within_limits``), and each chunk is driven at the rate that minimises its cost
(``arcs_rates.choose_rates``: the least energy within the feasible rates for the energy
objective, refined between grid points by a parabola; the fastest for time). Without
effects nothing changes: the affine model above, and its closed-form speeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Sequence

import numpy as np

from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.fastpath import FastModel
from skidsteer.model.dynamics import Contact, gravity_torques
from skidsteer.model.kinematics import commanded_wheel_speeds, point_turn_wheel_speeds, wheel_speeds_from_curvature
from skidsteer.model.limits import Violation, check_limits, excess_pct, roles_from_speeds, speed_interval, within_limits
from skidsteer.model.params import Vehicle
from skidsteer.model.steady import steady_state, turn_in_place

from .arcs_exact import VERIFY_DPSI_RAD, VERIFY_DS_M, ExactEvaluation, RouteVerification
from .arcs_pieces import DEFAULT_CHUNK_M, Piece, Samples, sample_pieces
from .arcs_rates import MIN_SPEED, TURN_RATE_MAX, choose_rates, rate_grid
from ..world.maps_model import TerrainMap
from ..world.maps_raster import raster

if TYPE_CHECKING:
    from skidsteer.model.robot import RobotModel

DEFAULT_MARGIN = 0.02  # fraction of every limit kept in reserve (planner and final speeds alike)
_STATE_FIELDS = tuple(f.name for f in fields(PW.MotorState))


@dataclass(frozen=True)
class SampleLines:
    """Per-sample affine motor model at unit speed (``P = a v + c`` etc.).

    Attributes
    ----------
    terrain : ndarray of int (N,)
        Terrain index.
    pitch : ndarray (N,)
        Grade [rad].
    kappa_cmd : ndarray (N,)
        Commanded curvature ``alpha kappa`` [1/m].
    w1_l, w1_r : ndarray (N,)
        Wheel speed per unit linear speed [rad/m].
    tau_l, tau_r : ndarray (N,)
        Wheel torques [N m], speed independent.
    lo, hi : ndarray (N,)
        Feasible speeds [m/s] (``lo > hi``: infeasible at any speed).
    """

    terrain: np.ndarray
    pitch: np.ndarray
    kappa_cmd: np.ndarray
    w1_l: np.ndarray
    w1_r: np.ndarray
    tau_l: np.ndarray
    tau_r: np.ndarray
    lo: np.ndarray
    hi: np.ndarray




class ArcModel:
    """The vehicle on one map: fast per-sample motor model and exact re-evaluation.

    Parameters
    ----------
    vehicle : Vehicle
    tmap : TerrainMap
    margin : float
        Fraction of every limit kept in reserve, by the planner's tables and by the final
        speed assignment (``exact_speeds``) alike, so that the route is driven at the
        speeds its planned cost assumed (a different reserve there ranked routes
        differently from the exact model: docs/planner.md).
    robot : RobotModel, optional
        The calibrated robot (``skidsteer.model.robot``): its effects that draw power take
        part in every evaluation (tables, speeds, exact energy and limits); reporting-only
        effects are left out.
    """

    def __init__(self, vehicle: Vehicle, tmap: TerrainMap, margin: float = DEFAULT_MARGIN, robot: "RobotModel | None" = None) -> None:
        self.vehicle = vehicle
        self.map = tmap
        self.margin = margin
        self.robot = robot
        #: the effects in every evaluation (empty: the chapter's model)
        self.effects = tuple(robot.drawing_effects) if robot is not None else ()
        self.values = dict(robot.values) if robot is not None else {}
        self.law = robot.law if robot is not None else "exponential"
        self.fast = [FastModel.build(vehicle, t, check_points=0) for t in tmap.terrains]
        self.alpha = np.array([t.alpha for t in tmap.terrains])
        self.raster = raster(tmap)

    # ------------------------------------------------------------------ with effects
    def states(self, tid: np.ndarray, omega_l: np.ndarray, omega_r: np.ndarray, pitch: np.ndarray, exact: bool = False,
               resistance: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[PW.MotorState, PW.MotorState]:
        """Steady states of both motors with the model's effects (``robot.steady_wheels``).

        Parameters
        ----------
        tid : ndarray of int (N,)
            Terrain index on the map.
        omega_l, omega_r : ndarray (N,)
            Wheel speeds [rad/s].
        pitch : ndarray (N,)
            Grade along the heading [rad].
        exact : bool
            The chapter's resistance by its quadrature (else the fast path's table).
        resistance : (ndarray (N,), ndarray (N,)), optional
            The chapter's resistance at even loads already computed (at the base pitch:
            flat when a ``grade`` effect is in the model).

        Returns
        -------
        left, right : MotorState
            Arrays (N,).
        """
        from skidsteer.model.robot import steady_wheels

        n = len(omega_l)
        kinds = np.unique(tid)
        out = {side: {f: np.empty(n) for f in _STATE_FIELDS} for side in ("left", "right")} if len(kinds) > 1 else None
        for k in kinds:
            sel = np.flatnonzero(tid == k) if out is not None else slice(None)
            if resistance is not None:
                res = (lambda a, b, p, ld, s=sel: (resistance[0][s], resistance[1][s]))
            elif exact:
                res = None
            else:
                res = self.fast[k].resistance_loads
            L, R = steady_wheels(self.vehicle, self.map.terrains[k], omega_l[sel], omega_r[sel], pitch=pitch[sel], effects=self.effects,
                                 values=self.values, law=self.law, resistance=res)
            if out is None:  # one terrain: the states as they are
                return L, R
            for side, ms in (("left", L), ("right", R)):
                for f in _STATE_FIELDS:
                    out[side][f][sel] = getattr(ms, f)
        return PW.MotorState(**out["left"]), PW.MotorState(**out["right"])

    def _base_resistance(self, tid: np.ndarray, w1l: np.ndarray, w1r: np.ndarray, pitch: np.ndarray, exact: bool) -> tuple[np.ndarray, np.ndarray] | None:
        """The chapter's even-load resistance at unit rates (rate independent), or None when
        an effect changes the loads (then it depends on the effects' loads)."""
        from skidsteer.model.effect_api import has_hook
        from skidsteer.model.dynamics import resistance_torques
        from skidsteer.model.robot import _is_grade

        if not exact or any(has_hook(e, "loads") for e in self.effects):
            return None  # the fast path's table takes any load split at every call
        base = np.zeros_like(pitch) if any(_is_grade(e) for e in self.effects) else pitch
        tl, tr = np.empty(len(w1l)), np.empty(len(w1l))
        for k in np.unique(tid):
            sel = tid == k
            tl[sel], tr[sel] = resistance_torques(w1l[sel], w1r[sel], self.vehicle, self.map.terrains[k], contact=Contact(pitch=base[sel], law=self.law))
        return tl, tr

    def rate_table(self, tid: np.ndarray, w1l: np.ndarray, w1r: np.ndarray, pitch: np.ndarray, rates: np.ndarray, margin: float | None = None,
                   exact: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Energy per unit rate and feasibility of each sample at each rate, with the effects.

        Parameters
        ----------
        tid : ndarray of int (N,)
        w1l, w1r : ndarray (N,)
            Wheel speeds per unit rate (per m/s, or per rad/s turning in place).
        pitch : ndarray (N,)
        rates : ndarray (K,) or (N, K)
            Rates [m/s or rad/s], positive.
        margin : float, optional
            Reserve of every limit (default the model's).
        exact : bool
            The chapter's resistance by its quadrature.

        Returns
        -------
        e : ndarray (N, K)
            Energy drawn per unit [J/m or J/rad]: ``(sigma(P_l) + sigma(P_r)) / rate``.
        feasible : ndarray of bool (N, K)
            Every limit within ``1 - margin`` of itself, on what the motors draw.
        """
        m = self.margin if margin is None else margin
        N = len(w1l)
        R = np.broadcast_to(np.asarray(rates, float), (N, np.shape(rates)[-1]))
        K = R.shape[1]
        res = self._base_resistance(tid, w1l, w1r, pitch, exact)
        if res is not None:
            res = (np.repeat(res[0], K), np.repeat(res[1], K))
        L, Rs = self.states(np.repeat(tid, K), (w1l[:, None] * R).ravel(), (w1r[:, None] * R).ravel(), np.repeat(pitch, K), exact=exact, resistance=res)
        P = PW.total_power(L.P, Rs.P, self.vehicle)
        e = (P / R.ravel()).reshape(N, K)
        return e, within_limits(L, Rs, self.vehicle, 1.0 - m).reshape(N, K)

    def rate_bounds(self, tid: np.ndarray, w1l: np.ndarray, w1r: np.ndarray, pitch: np.ndarray, grid: np.ndarray, feasible: np.ndarray,
                    margin: float | None = None, exact: bool = False, steps: int = 10) -> tuple[np.ndarray, np.ndarray]:
        """The feasible rates ``[lo, hi]`` of each sample, from its feasibility on the grid
        refined by bisection at both ends.

        The feasible set is taken as one interval (the limits that bind grow with the
        rate at the top, and regenerated power or a low-speed current at the bottom).

        Parameters
        ----------
        tid, w1l, w1r, pitch : ndarray (N,)
            As :meth:`rate_table`.
        grid : ndarray (K,)
        feasible : ndarray of bool (N, K)
            From :meth:`rate_table` on ``grid``.
        margin : float, optional
        exact : bool
        steps : int
            Bisection steps (each halves the bracket of one grid step).

        Returns
        -------
        lo, hi : ndarray (N,)
            ``lo = 0`` when the lowest grid rate is feasible, ``hi = inf`` when the highest
            is; ``lo > hi`` where no grid rate is.
        """
        N, K = feasible.shape
        anyf = feasible.any(axis=1)
        kmax = K - 1 - np.argmax(feasible[:, ::-1], axis=1)
        kmin = np.argmax(feasible, axis=1)
        lo = np.where(kmin == 0, 0.0, grid[kmin])
        hi = np.where(kmax == K - 1, math.inf, grid[kmax])
        for end in ("hi", "lo"):
            sel = np.flatnonzero(anyf & ((kmax < K - 1) if end == "hi" else (kmin > 0)))
            if sel.size == 0:
                continue
            good = grid[kmax[sel]] if end == "hi" else grid[kmin[sel]]
            bad = grid[kmax[sel] + 1] if end == "hi" else grid[kmin[sel] - 1]
            for _ in range(steps):
                mid = np.sqrt(good * bad)
                _, f = self.rate_table(tid[sel], w1l[sel], w1r[sel], pitch[sel], mid[:, None], margin, exact)
                f = f[:, 0]
                good, bad = np.where(f, mid, good), np.where(f, bad, mid)
            if end == "hi":
                hi[sel] = good
            else:
                lo[sel] = good
        lo = np.where(anyf, lo, 1.0)
        hi = np.where(anyf, hi, -math.inf)
        return lo, hi

    # ------------------------------------------------------------------ fast path
    def lines(self, smp: Samples, margin: float | None = None, exact_map: bool = False, where: tuple[np.ndarray, np.ndarray] | None = None) -> SampleLines:
        """Affine motor model and feasible speeds of each sample, by the fast path (the model's
        tabulated friction, and the map's raster unless ``exact_map``).

        Parameters
        ----------
        smp : Samples
        margin : float, optional
            Fraction of every limit kept in reserve (default the model's).
        exact_map : bool
            Look terrain and grade up on the map itself, not its raster.
        where : (ndarray of int (N,), ndarray (N,)), optional
            Terrain index and pitch [rad] already looked up.

        Returns
        -------
        SampleLines
        """
        veh = self.vehicle
        m = self.margin if margin is None else margin
        if where is not None:  # (terrain index, pitch) already looked up
            tid, pitch = where
        else:
            src = self.map if exact_map else self.raster
            tid = src.terrain_index(smp.x, smp.y)
            pitch = src.pitch(smp.x, smp.y, smp.heading)
        kc = self.alpha[tid] * smp.curvature
        w1l, w1r = wheel_speeds_from_curvature(1.0, kc, veh.r, veh.B)  # per unit speed
        if len(self.fast) == 1:
            tl, tr = self.fast[0].resistance(w1l, w1r, pitch)
        else:
            tl = np.empty_like(w1l)
            tr = np.empty_like(w1r)
            for k in np.unique(tid):
                sel = tid == k
                tl[sel], tr[sel] = self.fast[k].resistance(w1l[sel], w1r[sel], pitch[sel])
        g, _ = gravity_torques(veh, pitch)
        tl = tl + g
        tr = tr + g
        lo, hi = speed_interval(veh, w1l, w1r, tl, tr, 1.0 - m)
        return SampleLines(tid, pitch, kc, w1l, w1r, tl, tr, lo, hi)

    # ------------------------------------------------------------------ exact model
    def _exact_states(self, smp: Samples, rate: np.ndarray, tid: np.ndarray, pitch: np.ndarray) -> tuple[PW.MotorState, PW.MotorState, list[Violation]]:
        """The exact model (``steady_state``, or ``turn_in_place`` where ``smp.dpsi != 0``)
        at every sample: moving samples at linear speed ``rate`` [m/s], turn-in-place
        samples at yaw rate ``rate`` [rad/s] (magnitude; the sign is the turn's). Returns
        the per-sample states of the left and right motors and the limits violated."""
        if self.effects:
            w1l, w1r = self._unit_wheel_speeds(smp, tid)
            left, right = self.states(tid, w1l * rate, w1r * rate, pitch, exact=True)
            viol = check_limits(left, right, self.vehicle, at=smp.s, roles=roles_from_speeds(left.omega, right.omega))
            return left, right, viol
        n = len(smp.x)
        out = {side: {f: np.empty(n) for f in _STATE_FIELDS} for side in ("left", "right")}
        viol: list[Violation] = []
        tip = smp.dpsi != 0
        for k in np.unique(tid):
            terr = self.map.terrains[k]
            for turning in (False, True):
                sel = np.flatnonzero((tid == k) & (tip == turning))
                if sel.size == 0:
                    continue
                if turning:
                    st = turn_in_place(self.vehicle, terr, np.sign(smp.dpsi[sel]) * rate[sel], pitch=pitch[sel])
                else:
                    # backwards: speed -v and the commanded radius of the vehicle's own
                    # frame, -1/(alpha kappa) for a curve of travel curvature kappa
                    sgn = np.where(smp.reverse[sel], -1.0, 1.0) if smp.reverse.size else 1.0
                    kap = smp.curvature[sel] * sgn
                    rc = np.where(kap == 0, math.inf, 1.0 / (terr.alpha * np.where(kap == 0, 1.0, kap)))
                    st = steady_state(self.vehicle, terr, sgn * rate[sel], rc, pitch=pitch[sel])
                for side, ms in (("left", st.left), ("right", st.right)):
                    for f in _STATE_FIELDS:
                        out[side][f][sel] = getattr(ms, f)
                viol += check_limits(st.left, st.right, self.vehicle, at=smp.s[sel], roles=roles_from_speeds(st.left.omega, st.right.omega))
        return PW.MotorState(**out["left"]), PW.MotorState(**out["right"]), viol

    def _unit_wheel_speeds(self, smp: Samples, tid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wheel speeds [rad/s] of every sample at unit rate (1 m/s moving, 1 rad/s
        turning in place), in the vehicle's frame (backwards: speed -1 on the commanded
        radius ``-1/(alpha kappa)``), as ``_exact_states`` commands them."""
        veh = self.vehicle
        alpha = self.alpha[tid]
        tip = smp.dpsi != 0
        sgn = np.where(smp.reverse, -1.0, 1.0) if smp.reverse.size else np.ones(len(smp.x))
        kap = smp.curvature * sgn
        rc = np.where(kap == 0, math.inf, 1.0 / (alpha * np.where(kap == 0, 1.0, kap)))
        wl, wr = commanded_wheel_speeds(sgn, rc, veh.r, veh.B)
        wl, wr = np.array(wl, float), np.array(wr, float)
        if tip.any():
            # turn in place: the command is alpha times the actual yaw rate (eq 3)
            tl, tr = point_turn_wheel_speeds(alpha[tip] * np.sign(smp.dpsi[tip]), veh.r, veh.B)
            wl[tip], wr[tip] = tl, tr
        return wl, wr

    def exact_speeds(self, pieces: Sequence[Piece], cap_mps: float, margin: float | None = None, ds: float = 0.05, chunk_m: float = DEFAULT_CHUNK_M,
                     objective: str = "time", weight_w: float = 0.0) -> np.ndarray:
        """Highest feasible speed of each chunk by the exact model.

        Torques from ``steady_state`` on the exact map, every ``ds`` metres, with ``margin`` of
        every limit in reserve (default: the planner's own, so that the final speeds are the ones
        the planner's cost assumed, up to the finer sampling), capped at ``cap_mps``; a turn in
        place's chunk gets its highest feasible yaw rate (magnitude; torques from
        ``turn_in_place``, not capped by ``cap_mps``).

        Parameters
        ----------
        pieces : sequence of Piece
        cap_mps : float
            Speed cap [m/s].
        margin : float, optional
        ds : float
            Sample spacing [m].
        chunk_m : float
            Longest chunk [m].
        objective : str
            With the robot's effects, each chunk's rate minimises this objective's cost
            (``arcs_rates.choose_rates``: the least energy for ``"energy"``, the fastest for
            ``"time"``); without effects the fastest feasible rate is optimal for every
            objective (module docstring) and this is not read.
        weight_w : float
            Price of a second [J/s] of the ``"weighted"`` objective.

        Returns
        -------
        ndarray (chunks,)
            Speed [m/s] (yaw rate [rad/s] for a turn in place); NaN where a chunk is infeasible
            at any speed.
        """
        # torques do not depend on the speed (nor on the yaw rate): unit rates give the
        # wheel speeds per unit rate and the torques
        return self._chunk_speeds(sample_pieces(pieces, ds=ds, chunk_m=chunk_m), cap_mps, margin, objective, weight_w)

    def dense_samples(self, pieces: Sequence[Piece], chunk_m: float = DEFAULT_CHUNK_M) -> Samples:
        """The route's verification points: every ``VERIFY_DS_M`` of the outer wheel's travel
        (or closer) along straights and arcs, both ends of each piece included, and every
        ``VERIFY_DPSI_RAD`` of heading through turns in place.

        Parameters
        ----------
        pieces : sequence of Piece
        chunk_m : float
            Longest chunk [m] (as the route's speeds were assigned).

        Returns
        -------
        Samples
        """
        # the wheels run at alpha kappa: the outer one travels (1 + alpha |kappa| B/2) times the centre
        off = float(np.max(self.alpha)) * self.vehicle.B / 2.0
        return sample_pieces(pieces, ds=VERIFY_DS_M, chunk_m=chunk_m, dpsi=VERIFY_DPSI_RAD, wheel_offset_m=off, endpoints=True)

    def dense_speeds(self, pieces: Sequence[Piece], cap_mps: float | Sequence[float], margin: float | None = None,
                     chunk_m: float = DEFAULT_CHUNK_M, objective: str = "time", weight_w: float = 0.0) -> np.ndarray:
        """Highest feasible speed of each chunk at the route's verification points.

        As :meth:`exact_speeds`, at the points of :meth:`dense_samples`, so that the speed
        (or yaw rate) chosen keeps every limit at every point the route is verified at.

        Parameters
        ----------
        pieces : sequence of Piece
        cap_mps : float or sequence of float
            Speed cap [m/s], one for all chunks or one per chunk (a turn in place's: its yaw
            rate cap [rad/s], ``inf`` for none).
        margin : float, optional
            Fraction of every limit kept in reserve (default the model's).
        chunk_m : float
        objective, weight_w
            As :meth:`exact_speeds` (read only with the robot's effects).

        Returns
        -------
        ndarray (chunks,)
            Speed [m/s] (yaw rate [rad/s]); NaN where a chunk is infeasible at any speed.
        """
        return self._chunk_speeds(self.dense_samples(pieces, chunk_m), cap_mps, margin, objective, weight_w)

    def _chunk_speeds(self, smp: Samples, cap_mps: float | Sequence[float], margin: float | None, objective: str = "time",
                      weight_w: float = 0.0) -> np.ndarray:
        margin = self.margin if margin is None else margin
        tid = self.map.terrain_index(smp.x, smp.y)
        pitch = self.map.pitch(smp.x, smp.y, smp.heading)
        cs = smp.chunk_starts
        cap = np.broadcast_to(np.asarray(cap_mps, float), cs.shape)
        cap = np.where(smp.dpsi[cs] != 0, np.where(np.ndim(cap_mps) == 0, math.inf, cap), cap)
        if self.effects:  # each chunk at its least-cost rate on the rate grid, limits on what the motors draw
            w1l, w1r = self._unit_wheel_speeds(smp, tid)
            finite = cap[np.isfinite(cap)]
            grid = rate_grid(max(float(np.max(finite)) if finite.size else 0.0, TURN_RATE_MAX))
            e, feas = self.rate_table(tid, w1l, w1r, pitch, grid, margin, exact=True)
            lo, hi = self.rate_bounds(tid, w1l, w1r, pitch, grid, feas, margin, exact=True)
            amount = np.where(smp.dpsi != 0, np.abs(smp.dpsi), smp.ds)
            v, ok = choose_rates(e, lo, hi, amount, cs, grid, cap, objective, weight_w)
            return np.where(ok, v, np.nan)
        # torques do not depend on the speed (nor on the yaw rate): unit rates give the
        # wheel speeds per unit rate and the torques
        left, right, _ = self._exact_states(smp, np.ones(len(smp.x)), tid, pitch)
        lo, hi = speed_interval(self.vehicle, left.omega, right.omega, left.tau, right.tau, 1.0 - margin)
        vlo = np.maximum.reduceat(lo, cs)
        vhi = np.minimum(np.minimum.reduceat(hi, cs), cap)
        return np.where(vhi >= np.maximum(vlo, MIN_SPEED), vhi, np.nan)

    def verify(self, pieces: Sequence[Piece], speeds: Sequence[float], chunk_m: float = DEFAULT_CHUNK_M) -> "RouteVerification":
        """Evaluate a route with the exact model at every verification point (:meth:`dense_samples`).

        Parameters
        ----------
        pieces : sequence of Piece
        speeds : sequence of float
            One per chunk [m/s] (a turn in place's: its yaw rate magnitude [rad/s]).
        chunk_m : float

        Returns
        -------
        RouteVerification
            The largest excess over each limit [%] (negative: headroom), also per chunk.
        """
        smp = self.dense_samples(pieces, chunk_m)
        n_chunks = len(smp.chunk_starts)
        if len(speeds) != n_chunks:
            raise InputError(f"{len(speeds)} speeds for {n_chunks} chunks", param="speeds")
        chunk_of = np.searchsorted(smp.chunk_starts, np.arange(len(smp.x)), side="right") - 1
        rate = np.asarray(speeds, float)[chunk_of]
        tid = self.map.terrain_index(smp.x, smp.y)
        pitch = self.map.pitch(smp.x, smp.y, smp.heading)
        left, right, _ = self._exact_states(smp, rate, tid, pitch)
        veh = self.vehicle
        rel = excess_pct(left, right, veh)
        worst = np.max(np.vstack(list(rel.values())), axis=0) if rel else np.full(len(smp.x), -100.0)
        tip = smp.dpsi != 0
        step = np.where(tip, 0.0, np.asarray([p.length_m for p in pieces])[smp.piece] / np.maximum(np.bincount(smp.piece, minlength=len(pieces))[smp.piece] - 1, 1))
        wheel = step * (1.0 + np.abs(smp.curvature) * float(np.max(self.alpha)) * veh.B / 2.0)
        dpsi = np.abs(smp.dpsi)
        return RouteVerification(
            points=int(len(smp.x)),
            spacing_m=float(np.max(wheel)) if wheel.size else 0.0,
            turn_spacing_rad=float(np.max(dpsi)) if dpsi.size else 0.0,
            max_excess_pct={q: float(np.max(v)) for q, v in rel.items()},
            chunk_excess_pct=np.maximum.reduceat(worst, smp.chunk_starts),
            peak_power_w={"left": float(np.max(left.P)), "right": float(np.max(right.P))},
            chunk_peak_power_w=(np.maximum.reduceat(np.asarray(left.P, float), smp.chunk_starts), np.maximum.reduceat(np.asarray(right.P, float), smp.chunk_starts)),
            s=smp.s, x=smp.x, y=smp.y, heading=smp.heading, pitch=pitch, terrain=tid, worst_pct=worst,
        )

    def exact(self, pieces: Sequence[Piece], speeds: Sequence[float], ds: float = 0.05, chunk_m: float = DEFAULT_CHUNK_M) -> "ExactEvaluation":
        """Re-evaluate a route with the exact model at the planned chunk speeds.

        ``steady_state`` (the shear-displacement integral, not the table; ``turn_in_place`` for
        turns in place), every ``ds`` metres (every ``TURN_DPSI_RAD`` of a turn in place).

        Parameters
        ----------
        pieces : sequence of Piece
        speeds : sequence of float
            One per chunk of ``sample_pieces(pieces, chunk_m=chunk_m)`` [m/s] (a turn in place's
            entry is its yaw rate magnitude [rad/s]).
        ds : float
            Sample spacing [m].
        chunk_m : float

        Returns
        -------
        ExactEvaluation
        """
        smp = sample_pieces(pieces, ds=ds, chunk_m=chunk_m)
        n_chunks = len(smp.chunk_starts)
        if len(speeds) != n_chunks:
            raise InputError(f"{len(speeds)} speeds for {n_chunks} chunks", param="speeds")
        chunk_of = np.searchsorted(smp.chunk_starts, np.arange(len(smp.x)), side="right") - 1
        rate = np.asarray(speeds, float)[chunk_of]
        tip = smp.dpsi != 0
        tid = self.map.terrain_index(smp.x, smp.y)
        pitch = self.map.pitch(smp.x, smp.y, smp.heading)
        left, right, viol = self._exact_states(smp, rate, tid, pitch)
        drawn = PW.total_power(left.P, right.P, self.vehicle)
        dt = np.where(tip, np.abs(smp.dpsi), smp.ds) / rate
        return ExactEvaluation(
            s=smp.s, x=smp.x, y=smp.y, heading=smp.heading, curvature=smp.curvature, speed=np.where(tip, 0.0, np.where(smp.reverse, -rate, rate)), terrain=tid, pitch=pitch,
            left=left, right=right,
            energy_j=float(np.sum(drawn * dt)), time_s=float(np.sum(dt)), length_m=float(np.sum(smp.ds)),
            chunk_energy_j=np.add.reduceat(drawn * dt, smp.chunk_starts), chunk_time_s=np.add.reduceat(dt, smp.chunk_starts),
            violations=tuple(viol), yaw_rate=np.where(tip, np.sign(smp.dpsi) * rate, 0.0),
        )


__all__ = ["ArcModel", "SampleLines", "DEFAULT_MARGIN"]
