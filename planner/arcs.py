"""Curvature pieces and their physics: straight and circular pieces of known signed
curvature, sampled along their length, with the terrain and grade under each sample; the
speed each piece is planned at; and the route's energy, time and per-motor power by the
model's fast path (for the planner's callbacks) or by the exact model (for the report).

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
route and the radius they choose, not in the speed. ``tests/planner/test_arcs.py`` checks
this against a brute-force minimisation with the exact model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from skidsteer.model import power as PW
from skidsteer.model.fastpath import FastModel
from skidsteer.model.kinematics import arc_pose
from skidsteer.model.limits import Violation, check_limits, roles_from_speeds
from skidsteer.model.dynamics import gravity_torques
from skidsteer.model.params import Vehicle
from skidsteer.model.steady import steady_state, turn_in_place

from .maps import TerrainMap, raster

DEFAULT_DS_M = 0.2  # sample spacing along pieces inside the planner [m] (the report uses 0.05)
DEFAULT_CHUNK_M = 1.0  # longest stretch planned at one speed [m]
DEFAULT_MARGIN = 0.02  # fraction of every limit kept in reserve (planner and final speeds alike)
MIN_SPEED = 0.05  # slowest speed a piece may be planned at [m/s]


@dataclass(frozen=True)
class Piece:
    """A constant-curvature piece: start pose (x [m], y [m], heading [rad]), signed
    geometric curvature [1/m] (left positive, 0 straight) and length [m]; or a turn in
    place (``length_m == 0``, ``curvature == 0``) by the signed angle ``angle_rad``
    (CCW positive)."""

    start: tuple[float, float, float]
    curvature: float
    length_m: float
    angle_rad: float = 0.0
    #: driven backwards (negative speed): the centre follows the curve of ``curvature``
    #: (signed in the direction of travel) with the vehicle's heading opposite to it
    reverse: bool = False

    @property
    def travel_start(self) -> tuple[float, float, float]:
        """Start pose in the direction of travel (heading + pi when reversing)."""
        x, y, h = self.start
        return (x, y, h + math.pi) if self.reverse else self.start

    @property
    def turn_in_place(self) -> bool:
        return self.length_m == 0.0 and self.angle_rad != 0.0

    @property
    def kind(self) -> str:
        """``"straight"``, ``"arc"`` or ``"turn-in-place"`` (the segment JSON's ``kind``)."""
        return "turn-in-place" if self.turn_in_place else "straight" if self.curvature == 0 else "arc"

    @property
    def radius_m(self) -> float:
        """Signed geometric radius [m] (``inf`` straight, 0 for a turn in place)."""
        if self.turn_in_place:
            return 0.0
        return math.inf if self.curvature == 0 else 1.0 / self.curvature

    def end(self) -> tuple[float, float, float]:
        from .dubins import propagate

        x, y, h = propagate(self.travel_start, self.curvature, self.length_m)
        return x, y, h + self.angle_rad - (math.pi if self.reverse else 0.0)


@dataclass
class Samples:
    """Midpoint samples of pieces, arrays of shape (N,)."""

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray  # geometric [1/m]
    ds: np.ndarray  # length each sample stands for [m]
    s: np.ndarray  # arc length of the sample from the start of the first piece [m]
    piece: np.ndarray  # index of the piece
    chunk_starts: np.ndarray  # index of the first sample of each chunk
    chunk_piece: np.ndarray  # piece of each chunk
    end_x: np.ndarray = field(default_factory=lambda: np.zeros(0))  # piece end points
    end_y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dpsi: np.ndarray = field(default_factory=lambda: np.zeros(0))  # turn-in-place angle per sample [rad] (0 moving)
    reverse: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))  # driven backwards


#: largest heading step between the samples of a turn in place [rad] (its grade along the
#: heading changes as it turns)
TURN_DPSI_RAD = 0.1


def sample_pieces(pieces: Sequence[Piece], ds: float = DEFAULT_DS_M, chunk_m: float = DEFAULT_CHUNK_M, dpsi: float = TURN_DPSI_RAD) -> Samples:
    """Sample pieces at the midpoints of equal sub-intervals no longer than ``ds`` [m]
    (a turn in place: ``dpsi`` [rad] of heading, ``ds = 0``); group consecutive samples
    of one piece into chunks no longer than ``chunk_m`` (a turn in place is one chunk:
    one yaw rate) (vectorised: this runs inside OMPL callbacks)."""
    P = len(pieces)
    x0 = np.fromiter((p.start[0] for p in pieces), float, P)
    y0 = np.fromiter((p.start[1] for p in pieces), float, P)
    rev = np.fromiter((p.reverse for p in pieces), bool, P)
    # geometry in the direction of travel; the heading of the samples is the vehicle's
    h0 = np.fromiter((p.travel_start[2] for p in pieces), float, P)
    kap = np.fromiter((p.curvature for p in pieces), float, P)
    L = np.fromiter((p.length_m for p in pieces), float, P)
    ang = np.fromiter((p.angle_rad if p.turn_in_place else 0.0 for p in pieces), float, P)
    tip = ang != 0.0
    n = np.where(tip, np.maximum(1, np.ceil(np.abs(ang) / dpsi - 1e-9)), np.maximum(1, np.ceil(L / ds - 1e-9))).astype(np.intp)
    nc = np.where(tip, 1, np.minimum(np.maximum(1, np.ceil(L / chunk_m - 1e-9)).astype(np.intp), n))
    offsets = np.concatenate([[0], np.cumsum(n)[:-1]])
    pid = np.repeat(np.arange(P), n)
    idx = np.arange(int(n.sum())) - offsets[pid]
    h = (L / n)[pid]
    loc = (idx + 0.5) * h
    k = kap[pid]
    dps = (ang / n)[pid]
    x, y, hh = arc_pose(x0[pid], y0[pid], h0[pid], loc, k * loc + (idx + 0.5) * dps)
    s = (np.concatenate([[0.0], np.cumsum(L)[:-1]]))[pid] + loc
    # chunk of each sample within its piece: equal shares of the piece's samples
    # geometric chunk boundaries (k L/nc), so any sampling assigns a point to the same chunk
    cidx = np.minimum((loc / np.where(tip, 1.0, L / nc)[pid]).astype(np.intp), nc[pid] - 1)
    key = np.concatenate([[-1], pid * (int(nc.max()) + 1) + cidx])
    starts = np.flatnonzero(np.diff(key) != 0)
    ex, ey, _ = arc_pose(x0, y0, h0, L, kap * L)
    return Samples(x, y, hh - np.where(rev[pid], math.pi, 0.0), k, h, s, pid, starts.astype(np.intp), pid[starts], ex, ey, dps, rev[pid])


@dataclass(frozen=True)
class SampleLines:
    """Per-sample affine motor model ``P = a v + c`` etc. at unit speed (arrays (N,))."""

    terrain: np.ndarray  # terrain index
    pitch: np.ndarray  # [rad]
    kappa_cmd: np.ndarray  # commanded curvature alpha*kappa [1/m]
    w1_l: np.ndarray  # wheel speed per unit linear speed [rad/m]
    w1_r: np.ndarray
    tau_l: np.ndarray  # wheel torques [N m], speed independent
    tau_r: np.ndarray
    lo: np.ndarray  # feasible speeds [m/s] (lo > hi: infeasible at any speed)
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
    """

    def __init__(self, vehicle: Vehicle, tmap: TerrainMap, margin: float = DEFAULT_MARGIN) -> None:
        self.vehicle = vehicle
        self.map = tmap
        self.margin = margin
        self.fast = [FastModel.build(vehicle, t, check_points=0) for t in tmap.terrains]
        self.alpha = np.array([t.alpha for t in tmap.terrains])
        self.raster = raster(tmap)

    # ------------------------------------------------------------------ fast path
    def lines(self, smp: Samples, margin: float | None = None, exact_map: bool = False, where: tuple[np.ndarray, np.ndarray] | None = None) -> SampleLines:
        """Affine motor model and feasible speeds of each sample, by the fast path (the
        model's tabulated friction, and the map's raster unless ``exact_map``)."""
        veh = self.vehicle
        m = self.margin if margin is None else margin
        if where is not None:  # (terrain index, pitch) already looked up
            tid, pitch = where
        else:
            src = self.map if exact_map else self.raster
            tid = src.terrain_index(smp.x, smp.y)
            pitch = src.pitch(smp.x, smp.y, smp.heading)
        kc = self.alpha[tid] * smp.curvature
        w1l = (1.0 - kc * veh.B / 2.0) / veh.r
        w1r = (1.0 + kc * veh.B / 2.0) / veh.r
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

    def energy_time(self, ln: SampleLines, v: np.ndarray, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Energy [J] (with sigma unless the vehicle recovers power) and time [s] of each
        sample at speeds ``v`` [m/s], by the fast affine model."""
        veh = self.vehicle
        P = PW.total_power(PW.motor_power(ln.tau_l, ln.w1_l * v, veh), PW.motor_power(ln.tau_r, ln.w1_r * v, veh), veh)
        t = ds / v
        return P * t, t

    # ------------------------------------------------------------------ exact model
    def _exact_states(self, smp: Samples, rate: np.ndarray, tid: np.ndarray, pitch: np.ndarray) -> tuple[dict[str, np.ndarray], list[Violation]]:
        """The exact model (``steady_state``, or ``turn_in_place`` where ``smp.dpsi != 0``)
        at every sample: moving samples at linear speed ``rate`` [m/s], turn-in-place
        samples at yaw rate ``rate`` [rad/s] (magnitude; the sign is the turn's). Returns
        per-sample arrays ``P_l, P_r, i_l, i_r, u_l, u_r, omega_l, omega_r, tau_l, tau_r``
        and the limits violated."""
        n = len(smp.x)
        out = {k: np.empty(n) for k in ("P_l", "P_r", "i_l", "i_r", "u_l", "u_r", "omega_l", "omega_r", "tau_l", "tau_r")}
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
                for side, ms in (("l", st.left), ("r", st.right)):
                    out[f"P_{side}"][sel], out[f"i_{side}"][sel], out[f"u_{side}"][sel] = ms.P, ms.i, ms.U
                    out[f"omega_{side}"][sel], out[f"tau_{side}"][sel] = ms.omega, ms.tau
                viol += check_limits(st.left, st.right, self.vehicle, at=smp.s[sel], roles=roles_from_speeds(st.left.omega, st.right.omega))
        return out, viol

    def exact_speeds(self, pieces: Sequence[Piece], cap_mps: float, margin: float | None = None, ds: float = 0.05, chunk_m: float = DEFAULT_CHUNK_M) -> np.ndarray:
        """Highest feasible speed of each chunk by the exact model (torques from
        ``steady_state``, exact map), every ``ds`` metres, with ``margin`` of every limit in
        reserve (default: the planner's own ``self.margin``, so that the final speeds are
        the ones the planner's cost assumed, up to the finer sampling), capped at
        ``cap_mps``; a turn in place's chunk gets its highest feasible yaw rate [rad/s]
        (magnitude; torques from ``turn_in_place``, not capped by ``cap_mps``). NaN where a
        chunk is infeasible at any speed."""
        margin = self.margin if margin is None else margin
        smp = sample_pieces(pieces, ds=ds, chunk_m=chunk_m)
        tid = self.map.terrain_index(smp.x, smp.y)
        pitch = self.map.pitch(smp.x, smp.y, smp.heading)
        # torques do not depend on the speed (nor on the yaw rate): unit rates give the
        # wheel speeds per unit rate and the torques
        st, _ = self._exact_states(smp, np.ones(len(smp.x)), tid, pitch)
        lo, hi = speed_interval(self.vehicle, st["omega_l"], st["omega_r"], st["tau_l"], st["tau_r"], 1.0 - margin)
        cs = smp.chunk_starts
        vlo = np.maximum.reduceat(lo, cs)
        cap = np.where(smp.dpsi[cs] != 0, math.inf, cap_mps)
        vhi = np.minimum(np.minimum.reduceat(hi, cs), cap)
        return np.where(vhi >= np.maximum(vlo, MIN_SPEED), vhi, np.nan)

    def exact(self, pieces: Sequence[Piece], speeds: Sequence[float], ds: float = 0.05, chunk_m: float = DEFAULT_CHUNK_M) -> "ExactEvaluation":
        """Re-evaluate a route with the exact model (``steady_state``: the shear-displacement
        integral, not the table; ``turn_in_place`` for turns in place), every ``ds``
        metres (every ``TURN_DPSI_RAD`` of a turn in place), at the planned chunk speeds.

        ``speeds`` has one entry per chunk of ``sample_pieces(pieces, chunk_m=chunk_m)``
        (a turn in place's entry is its yaw rate magnitude [rad/s]).
        """
        smp = sample_pieces(pieces, ds=ds, chunk_m=chunk_m)
        n_chunks = len(smp.chunk_starts)
        if len(speeds) != n_chunks:
            raise ValueError(f"{len(speeds)} speeds for {n_chunks} chunks")
        chunk_of = np.searchsorted(smp.chunk_starts, np.arange(len(smp.x)), side="right") - 1
        rate = np.asarray(speeds, float)[chunk_of]
        tip = smp.dpsi != 0
        tid = self.map.terrain_index(smp.x, smp.y)
        pitch = self.map.pitch(smp.x, smp.y, smp.heading)
        st, viol = self._exact_states(smp, rate, tid, pitch)
        drawn = PW.total_power(st["P_l"], st["P_r"], self.vehicle)
        dt = np.where(tip, np.abs(smp.dpsi), smp.ds) / rate
        return ExactEvaluation(
            s=smp.s, x=smp.x, y=smp.y, heading=smp.heading, curvature=smp.curvature, speed=np.where(tip, 0.0, np.where(smp.reverse, -rate, rate)), terrain=tid, pitch=pitch,
            P_l=st["P_l"], P_r=st["P_r"], i_l=st["i_l"], i_r=st["i_r"], u_l=st["u_l"], u_r=st["u_r"], omega_l=st["omega_l"], omega_r=st["omega_r"],
            energy_j=float(np.sum(drawn * dt)), time_s=float(np.sum(dt)), length_m=float(np.sum(smp.ds)),
            chunk_energy_j=np.add.reduceat(drawn * dt, smp.chunk_starts), chunk_time_s=np.add.reduceat(dt, smp.chunk_starts),
            violations=tuple(viol), yaw_rate=np.where(tip, np.sign(smp.dpsi) * rate, 0.0),
        )


def speed_interval(veh: Vehicle, w1l: np.ndarray, w1r: np.ndarray, tl: np.ndarray, tr: np.ndarray, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Feasible speeds [lo, hi] [m/s] per sample from the affine motor model (see module
    docstring); limits multiplied by ``scale`` (< 1 keeps a reserve). lo > hi: infeasible at
    any speed."""
    # every limit is affine in the speed v: the model's power, voltage and current at the
    # unit-speed wheel speeds w1 give the coefficients (torques do not depend on speed)
    il, ir = PW.current(tl, veh), PW.current(tr, veh)
    lo = np.zeros_like(w1l)
    hi = np.full_like(w1l, np.inf)

    def affine(a: np.ndarray, c: np.ndarray, lim: float) -> None:
        # a v + c <= lim, v >= 0
        nonlocal lo, hi
        if not math.isfinite(lim):
            return
        room = lim - c
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = room / a
        hi = np.where(a > 0, np.minimum(hi, bound), hi)
        lo = np.where(a < 0, np.maximum(lo, bound), lo)
        hi = np.where((a == 0) & (room < 0), -np.inf, hi)

    P_lim = veh.P_max * scale
    al, ar = PW.mechanical_power(tl, w1l, veh), PW.mechanical_power(tr, w1r, veh)  # per m/s
    cl, cr = PW.electrical_power(tl, veh), PW.electrical_power(tr, veh)
    affine(al, cl, P_lim)
    affine(ar, cr, P_lim)
    if veh.recover_regen:
        affine(-al, -cl, P_lim)
        affine(-ar, -cr, P_lim)
    U = veh.U_max * scale
    for w1, tau in ((w1l, tl), (w1r, tr)):
        emf, drop = PW.back_emf(w1, veh), PW.voltage(tau, 0.0, veh)  # U = emf v + R_e i
        affine(emf, drop, U)
        affine(-emf, -drop, U)
    I = veh.i_max * scale
    if math.isfinite(I):
        hi = np.where((np.abs(il) > I) | (np.abs(ir) > I), -np.inf, hi)
    W = veh.omega_max * scale
    if math.isfinite(W):
        hi = np.minimum(hi, W / np.maximum(np.maximum(np.abs(w1l), np.abs(w1r)), 1e-300))
    T = veh.total_power_limit * scale
    if veh.recover_regen:
        affine(al + ar, cl + cr, T)
    else:
        affine(al, cl, T)
        affine(ar, cr, T)
        affine(al + ar, cl + cr, T)
    return lo, hi


@dataclass(frozen=True)
class ExactEvaluation:
    """A route re-evaluated with the exact model at samples every ``ds`` metres.

    Arrays (N,) per sample, SI units; ``P_l``/``P_r`` the power each drive supplies
    (negative when generating), ``energy_j`` drawn from the battery (sigma unless the
    vehicle recovers power), ``violations`` every limit exceeded (empty: feasible).
    """

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    speed: np.ndarray
    terrain: np.ndarray
    pitch: np.ndarray
    P_l: np.ndarray
    P_r: np.ndarray
    i_l: np.ndarray
    i_r: np.ndarray
    u_l: np.ndarray
    u_r: np.ndarray
    omega_l: np.ndarray
    omega_r: np.ndarray
    energy_j: float
    time_s: float
    length_m: float
    chunk_energy_j: np.ndarray
    chunk_time_s: np.ndarray
    violations: tuple[Violation, ...]
    yaw_rate: np.ndarray = field(default_factory=lambda: np.zeros(0))  # turn-in-place yaw rate [rad/s] (0 moving)

    @property
    def feasible(self) -> bool:
        return not self.violations

    @property
    def peak_power_w(self) -> dict[str, float]:
        return {"left": float(np.max(self.P_l)), "right": float(np.max(self.P_r))}


__all__ = ["Piece", "Samples", "sample_pieces", "ArcModel", "SampleLines", "speed_interval", "ExactEvaluation", "DEFAULT_DS_M", "DEFAULT_CHUNK_M", "MIN_SPEED", "TURN_DPSI_RAD"]
_: Any = None
