"""A fast path for callers that evaluate millions of operating points (the planner).

Why a one-dimensional table is exact in structure: the shear displacement (14)-(18) depends
on the wheel speeds only through the rotation since entry, ``phi = phidot*s/(r|omega|)``, and
the sliding direction only through the sign of ``phidot`` (see ``friction``), so scaling both
wheel speeds by ``lambda > 0`` leaves the sliding friction unchanged: it is a function of the
direction ``theta = atan2(omega_r, omega_l)`` of the wheel-speed vector alone (equivalently
of the commanded curvature and the direction of travel). Normal load scales it by
``cos(pitch)``; rolling resistance is ``c_rr m g cos(pitch)/2 sign(omega)`` per side, exact.

``FastModel.build`` tabulates the sliding friction of each side over ``theta`` in
(-pi, pi] with piecewise cubic Hermite interpolation (PCHIP) on graded nodes between the
special directions (straight, wheel at rest, point turn), where the law may have kinks or
jumps, and measures its own error against the exact model on points between the nodes.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .dynamics import Contact, EVEN_LOADS, gravity_torques, patch_area, resistance_torques
from .kinematics import wheel_speeds_from_curvature
from .power import MotorState, back_emf, motor_state, torque_from_current
from .friction import DEFAULT_QUADRATURE, FrictionLaw, Quadrature, sliding_friction_side
from .params import G, Terrain, Vehicle
from .pchip import pchip_pieces

# Directions of the wheel-speed vector where the friction law has kinks or jumps:
# right wheel at rest (0, pi), left wheel at rest (+-pi/2), straight (pi/4, -3pi/4),
# point turns (3pi/4, -pi/4).
_BREAKS = np.linspace(-math.pi, math.pi, 9)


@dataclass(frozen=True)
class ArcPower:
    """Steady per-motor quantities on an arc, numpy arrays of one shape (SI, wheel side).

    Attributes
    ----------
    left, right : MotorState
        Wheel speed [rad/s], torque [N m], current [A], voltage [V], power [W] (and its
        parts) of each side.
    """

    left: MotorState
    right: MotorState


@dataclass(frozen=True)
class FastModel:
    """Tabulated resistance torques of one vehicle on one terrain.

    Use ``FastModel.build(vehicle, terrain)``; then ``resistance`` (vectorised), ``arc``
    (vectorised steady arcs) or ``arc_scalar`` (one arc, plain floats, a few us).

    Attributes
    ----------
    vehicle, terrain : Vehicle, Terrain
    law : str
        Friction law tabulated.
    breaks : ndarray (K+1,)
        Polynomial breakpoints in the wheel-speed direction theta [rad].
    coef_l, coef_r : ndarray (4, K)
        Cubic coefficients of each side's friction torque [N m] at even loads.
    rolling_torque : float
        ``r c_rr m g / 2`` [N m] at zero pitch.
    coef_patch : ndarray (4, 4, K)
        Friction torque ``r F`` per unit normal pressure [N m / Pa] of the front-left,
        rear-left, front-right and rear-right patch (friction is linear in each patch's
        pressure, so any load split is exact from these).
    max_rel_error, max_abs_error : float
        The error measured at build time against the exact model (relative; [N m]).
    """

    vehicle: Vehicle
    terrain: Terrain
    law: str
    breaks: np.ndarray  # (K+1,) polynomial breakpoints in theta
    coef_l: np.ndarray  # (4, K) cubic coefficients of the left side's friction torque [N m], even loads
    coef_r: np.ndarray
    rolling_torque: float  # r c_rr m g / 2 [N m] at zero pitch
    # (4 patches, 4, K): friction torque r*F per unit normal pressure [N m / Pa] of the
    # front-left, rear-left, front-right and rear-right patch. Friction is linear in each
    # patch's pressure, so any load split (a CG offset, load transfer) is exact from these.
    coef_patch: np.ndarray = field(default_factory=lambda: np.zeros((4, 4, 0)), repr=False)
    max_rel_error: float = math.nan
    max_abs_error: float = math.nan
    _py: tuple = field(default=(), repr=False, compare=False)

    # ------------------------------------------------------------------ build
    @classmethod
    def build(
        cls,
        vehicle: Vehicle,
        terrain: Terrain,
        *,
        law: FrictionLaw = "exponential",
        nodes_per_interval: int = 384,
        quadrature: Quadrature = DEFAULT_QUADRATURE,
        check_points: int = 4000,
    ) -> "FastModel":
        """Tabulate the sliding friction of each side over the wheel-speed direction.

        Parameters
        ----------
        vehicle, terrain : Vehicle, Terrain
        law : str
            Friction law.
        nodes_per_interval : int
            Table nodes between two special directions.
        quadrature : Quadrature
            Of the exact friction integral tabulated.
        check_points : int
            Random points at which the table's error is measured (0: not measured).

        Returns
        -------
        FastModel
        """
        th_nodes = []
        for a, b in zip(_BREAKS[:-1], _BREAKS[1:]):
            # cosine grading: dense near the special directions at the interval ends
            u = (1 - np.cos(np.linspace(0.0, math.pi, nodes_per_interval))) / 2
            th_nodes.append(a + (b - a) * u)
        # one-sided evaluation at each end: nudge the end nodes inside their interval so a
        # jump at a break (Coulomb at straight motion) is represented on both sides
        eps = 1e-9
        pieces: list[list[tuple[np.ndarray, np.ndarray]]] = [[], [], [], []]  # (breaks, coefficients) per patch
        for th in th_nodes:
            th = th.copy()
            th[0] += eps
            th[-1] -= eps
            for k, F in enumerate(cls._patch_friction(vehicle, terrain, th, law, quadrature)):
                pieces[k].append(pchip_pieces(th, F))
        # one global table: the pieces of all intervals, ends stretched to -pi and pi
        x_all = np.append(np.concatenate([x[:-1] for x, _ in pieces[0]]), math.pi)
        x_all[0] = -math.pi
        cp = np.stack([np.concatenate([c for _, c in pk], axis=1) for pk in pieces])
        # the first piece now starts eps earlier: re-expand its polynomial about -pi
        for k in range(4):
            cp[k][:, 0] = _shift_cubic(cp[k][:, 0], -eps)
        p_even = 0.25 * vehicle.m * G / patch_area(vehicle)
        cl = p_even * (cp[0] + cp[1])  # cubic pieces add exactly
        cr = p_even * (cp[2] + cp[3])
        rolling = vehicle.r * terrain.c_rr * vehicle.m * G / 2.0
        fm = cls(vehicle, terrain, law, x_all, cl, cr, rolling, cp)
        fm = fm._with_python_tables()
        if check_points:
            rel, ab = fm.measure_error(check_points, quadrature=quadrature)
            fm = _replace(fm, max_rel_error=rel, max_abs_error=ab)
        return fm

    @staticmethod
    def _patch_friction(vehicle: Vehicle, terrain: Terrain, theta: np.ndarray, law: str, quadrature: Quadrature):
        """r*F_f per unit pressure [N m/Pa] of each patch (FL, RL, FR, RR) at unit
        wheel-speed direction theta."""
        wl, wr = np.cos(theta), np.sin(theta)
        geo = dict(r=vehicle.r, B=vehicle.B, b=vehicle.b, L=vehicle.L, C=vehicle.C, alpha=terrain.alpha, mu=terrain.mu, K=terrain.K, law=law, quadrature=quadrature)
        out = []
        for side in (-1, 1):
            for pf, pr in ((1.0, 0.0), (0.0, 1.0)):
                out.append(vehicle.r * sliding_friction_side(wl, wr, side, p_front=pf, p_rear=pr, **geo))
        return out

    def _with_python_tables(self) -> "FastModel":
        v = self.vehicle
        # The motor model and gravity are linear: their coefficients come from the model's
        # own functions once, so the scalar path below is plain float arithmetic.
        consts = (
            v.B / 2.0,
            1.0 / v.r,
            self.rolling_torque,
            float(gravity_torques(v, math.pi / 2)[0]),  # r m g / 2: gravity torque per unit sin(pitch)
            1.0 / float(torque_from_current(1.0, v)),  # amperes per N m at the wheel
            float(back_emf(1.0, v)),  # volts per rad/s
            v.R_e,
        )
        py = (
            self.breaks.tolist(),
            [tuple(col) for col in self.coef_l.T.tolist()],
            [tuple(col) for col in self.coef_r.T.tolist()],
            [tuple(col) for col in self.coef_patch.transpose(2, 0, 1).reshape(self.coef_patch.shape[2], 16).tolist()],
            consts,
        )
        return _replace(self, _py=py)

    # ------------------------------------------------------------------ evaluate
    def friction_torques(self, omega_l: Any, omega_r: Any) -> tuple[np.ndarray, np.ndarray]:
        """Sliding-friction torques ``r F_f`` at zero pitch, vectorised.

        Parameters
        ----------
        omega_l, omega_r : array_like (N,)
            Wheel speeds [rad/s].

        Returns
        -------
        tau_l, tau_r : ndarray (N,)
            [N m]; zero for straight motion.
        """
        wl = np.asarray(omega_l, float)
        wr = np.asarray(omega_r, float)
        th = np.arctan2(wr, wl)
        k = np.clip(np.searchsorted(self.breaks, th, side="right") - 1, 0, self.coef_l.shape[1] - 1)
        d = th - self.breaks[k]
        cl, cr = self.coef_l[:, k], self.coef_r[:, k]
        Fl = ((cl[0] * d + cl[1]) * d + cl[2]) * d + cl[3]
        Fr = ((cr[0] * d + cr[1]) * d + cr[2]) * d + cr[3]
        # straight motion (including rest): no sliding, no sliding friction, whatever the law
        # (the table's pieces meet there and, for Coulomb, jump)
        straight = wl == wr
        return np.where(straight, 0.0, Fl), np.where(straight, 0.0, Fr)

    def resistance(self, omega_l: Any, omega_r: Any, pitch: Any = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Resistance torques, as ``dynamics.resistance_torques``, from the table.

        Parameters
        ----------
        omega_l, omega_r : array_like (N,)
            Wheel speeds [rad/s].
        pitch : array_like (N,) or float
            Grade [rad].

        Returns
        -------
        tau_l_Res, tau_r_Res : ndarray (N,)
            [N m].
        """
        wl = np.asarray(omega_l, float)
        wr = np.asarray(omega_r, float)
        Fl, Fr = self.friction_torques(wl, wr)
        cp = np.cos(np.asarray(pitch, float))
        return cp * (Fl + self.rolling_torque * np.sign(wl)), cp * (Fr + self.rolling_torque * np.sign(wr))

    def resistance_loads(self, omega_l: Any, omega_r: Any, pitch: Any = 0.0, loads: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Resistance torques with any normal-load split, from the per-patch tables.

        As ``dynamics.resistance_torques(..., Contact(pitch, loads=loads))``: friction is linear in each
        patch's pressure, so ``coef_patch`` gives it exactly for any split; the rolling
        resistance takes each side's share of the weight.

        Parameters
        ----------
        omega_l, omega_r : array_like (N,)
            Wheel speeds [rad/s].
        pitch : array_like (N,) or float
            Grade [rad] (normal loads times its cosine).
        loads : Loads, optional
            Fractions of the weight on the four patches (default even).

        Returns
        -------
        tau_l_Res, tau_r_Res : ndarray (N,)
            [N m].
        """
        from .dynamics import EVEN_LOADS, patch_area

        if loads is None or loads is EVEN_LOADS:
            return self.resistance(omega_l, omega_r, pitch)
        wl = np.asarray(omega_l, float)
        wr = np.asarray(omega_r, float)
        th = np.arctan2(wr, wl)
        cp_ = self.coef_patch
        k = np.clip(np.searchsorted(self.breaks, th, side="right") - 1, 0, cp_.shape[2] - 1)
        d = th - self.breaks[k]
        per = [((cp_[q, 0, k] * d + cp_[q, 1, k]) * d + cp_[q, 2, k]) * d + cp_[q, 3, k] for q in range(4)]
        v = self.vehicle
        w = v.m * G * np.cos(np.asarray(pitch, float))
        p = w / patch_area(v)
        fl, rl, fr, rr = (np.asarray(getattr(loads, n), float) for n in ("front_left", "rear_left", "front_right", "rear_right"))
        straight = wl == wr
        Fl = np.where(straight, 0.0, per[0] * fl * p + per[1] * rl * p)
        Fr = np.where(straight, 0.0, per[2] * fr * p + per[3] * rr * p)
        roll = v.r * self.terrain.c_rr * w
        return Fl + roll * (fl + rl) * np.sign(wl), Fr + roll * (fr + rr) * np.sign(wr)

    def arc(self, speed: Any, curvature: Any, pitch: Any = 0.0) -> ArcPower:
        """Steady arcs at a commanded speed and commanded curvature, vectorised.

        Parameters
        ----------
        speed : array_like
            Commanded speed [m/s].
        curvature : array_like
            Commanded curvature 1/r_c [1/m].
        pitch : array_like
            Grade [rad]; the three broadcast.

        Returns
        -------
        ArcPower
        """
        v = self.vehicle
        speed, curvature, pitch = np.broadcast_arrays(*(np.asarray(a, float) for a in (speed, curvature, pitch)))
        wl, wr = wheel_speeds_from_curvature(speed, curvature, v.r, v.B)
        tl, tr = self.resistance(wl, wr, pitch)
        g, _ = gravity_torques(v, pitch)
        return ArcPower(motor_state(tl + g, wl, v), motor_state(tr + g, wr, v))

    def patch_scalar(self, omega_l: float, omega_r: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Friction torque per unit pressure of the four patches and its derivative with respect
        to the wheel-speed direction theta, plain floats. Zero for straight motion (no sliding).

        Parameters
        ----------
        omega_l, omega_r : float
            Wheel speeds [rad/s].

        Returns
        -------
        values : tuple of 4 float
            Front-left, rear-left, front-right, rear-right [N m/Pa].
        slopes : tuple of 4 float
            Their derivatives with respect to theta [N m/Pa per rad].
        """
        if omega_l == omega_r:
            return (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)
        brk, cp = self._py[0], self._py[3]
        th = math.atan2(omega_r, omega_l)
        k = min(max(bisect_right(brk, th) - 1, 0), len(cp) - 1)
        d = th - brk[k]
        # each patch's cubic (Horner) and its derivative, written out: the simulator calls
        # this at every step, and the generator expressions cost as much as the arithmetic
        c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14, c15 = cp[k]
        vals = (((c0 * d + c1) * d + c2) * d + c3, ((c4 * d + c5) * d + c6) * d + c7,
                ((c8 * d + c9) * d + c10) * d + c11, ((c12 * d + c13) * d + c14) * d + c15)
        slopes = ((3.0 * c0 * d + 2.0 * c1) * d + c2, (3.0 * c4 * d + 2.0 * c5) * d + c6,
                  (3.0 * c8 * d + 2.0 * c9) * d + c10, (3.0 * c12 * d + 2.0 * c13) * d + c14)
        return vals, slopes

    def arc_scalar(self, speed: float, curvature: float, pitch: float = 0.0) -> tuple[float, float, float, float, float, float]:
        """One steady arc, plain floats; a few microseconds.

        Parameters
        ----------
        speed : float
            Commanded speed [m/s].
        curvature : float
            Commanded curvature [1/m].
        pitch : float
            Grade [rad].

        Returns
        -------
        P_l, P_r, i_l, i_r, u_l, u_r : float
            Power [W], current [A] and voltage [V] of each motor.
        """
        brk, cl, cr, _, (hb, inv_r, rt, grav, amp, emf, Re) = self._py
        wl = speed * (1.0 - curvature * hb) * inv_r
        wr = speed * (1.0 + curvature * hb) * inv_r
        if wl == wr:  # straight motion (or rest): no sliding friction
            Fl = Fr = 0.0
        else:
            th = math.atan2(wr, wl)
            k = bisect_right(brk, th) - 1
            k = 0 if k < 0 else len(cl) - 1 if k >= len(cl) else k
            d = th - brk[k]
            a0, a1, a2, a3 = cl[k]
            Fl = ((a0 * d + a1) * d + a2) * d + a3
            a0, a1, a2, a3 = cr[k]
            Fr = ((a0 * d + a1) * d + a2) * d + a3
        cp = math.cos(pitch)
        g = grav * math.sin(pitch)
        tl = cp * (Fl + (rt if wl > 0 else -rt if wl < 0 else 0.0)) + g
        tr = cp * (Fr + (rt if wr > 0 else -rt if wr < 0 else 0.0)) + g
        il, ir = tl * amp, tr * amp  # eq (37)
        ul, ur = emf * wl + Re * il, emf * wr + Re * ir  # eq (27)
        return ul * il, ur * ir, il, ir, ul, ur  # eqs (33), (40)

    # ------------------------------------------------------------------ accuracy
    def measure_error(self, n: int = 4000, seed: int = 12345, quadrature: Quadrature = DEFAULT_QUADRATURE, pitch_max: float = 0.3) -> tuple[float, float]:
        """Max relative and absolute error of the resistance torques against the exact model over
        random operating points of the envelope (all directions of travel and turning,
        ``|pitch| <= pitch_max``).

        The relative error is taken against ``max(|tau_exact|, 1 % of the largest |tau| seen)``
        so that zero crossings of the inner wheel's torque do not divide by zero.

        Parameters
        ----------
        n : int
            Random points.
        seed : int
        quadrature : Quadrature
            Of the exact model.
        pitch_max : float
            [rad].

        Returns
        -------
        rel : float
            Max relative error.
        abs : float
            Max absolute error [N m].
        """
        rng = np.random.default_rng(seed)
        th = rng.uniform(-math.pi, math.pi, n)
        lam = rng.uniform(0.05, max(self.vehicle.omega_max, 1.0) if math.isfinite(self.vehicle.omega_max) else 10.0, n)
        pitch = rng.uniform(-pitch_max, pitch_max, n)
        wl, wr = lam * np.cos(th), lam * np.sin(th)
        exact = resistance_torques(wl, wr, self.vehicle, self.terrain, contact=Contact(pitch=pitch, law=self.law, loads=EVEN_LOADS, quadrature=quadrature))  # type: ignore[arg-type]
        fast = self.resistance(wl, wr, pitch)
        scale = 0.01 * max(np.max(np.abs(exact[0])), np.max(np.abs(exact[1])))
        rel = max(float(np.max(np.abs(f - e) / np.maximum(np.abs(e), scale))) for f, e in zip(fast, exact))
        ab = max(float(np.max(np.abs(f - e))) for f, e in zip(fast, exact))
        return rel, ab


def _shift_cubic(c: np.ndarray, h: float) -> np.ndarray:
    """Coefficients of p(d + h) for p(d) = c0 d^3 + c1 d^2 + c2 d + c3."""
    c0, c1, c2, c3 = c
    return np.array([c0, 3 * c0 * h + c1, 3 * c0 * h * h + 2 * c1 * h + c2, ((c0 * h + c1) * h + c2) * h + c3])


def _replace(fm: FastModel, **kw: Any) -> FastModel:
    from dataclasses import replace

    return replace(fm, **kw)


__all__ = ["FastModel", "ArcPower"]
