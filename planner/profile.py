"""Velocity profiles along a path with CasADi and Ipopt: minimum time, minimum energy,
a weighted sum, and minimum energy under a deadline.

Formulation (spatial, over arc length). The decision variables are the speeds ``v_i`` [m/s]
at ``N`` nodes ``s_i``: equally spaced nodes plus one at every curvature knot of the path and
every terrain/grade zone end, so that between two nodes the path's curvature is linear and
its terrain one. The profile is executed with constant acceleration per interval,
``a_k = (v_{k+1}^2 - v_k^2) / (2 ds_k)`` (``v^2`` linear in ``s``), so the interval takes
``dt_k = 2 ds_k / (v_k + v_{k+1})``.

Every interval is evaluated at its start, middle and end as the robot drives it: the
path's own commanded curvature ``kc`` and its slope ``d kc/ds`` there, the grade there (the
map's, when the path carries it), the speed ``sqrt(v^2)`` there, and the wheel accelerations
``d omega/dt = a omega(1, kc) + v^2 (d kc/ds) d omega/d kc``
(``feasibility.path_wheel_accelerations``), through the model: wheel speeds from the commanded
curvature (``kinematics.wheel_speeds_from_curvature``), torques ``M domega + tau_Res + G``
(``dynamics.inverse_dynamics``, the mass matrix of eq 7 as parameters), and current, voltage and power from
``skidsteer.model.power``, all with CasADi inputs. The resistance torque of each
evaluation point is computed once, numerically, with the exact model: it depends on the
commanded curvature, the grade and the direction of travel, not on the speed
(rate-independent friction), so it is a constant of the NLP, not an approximation.

Between the evaluation points the limits are not guaranteed by construction (power is not
affine in ``s`` where the curvature or the grade changes), so every solution is evaluated
every 5 mm with the exact model (``check.evaluate_path_motion``) and, where a limit is
exceeded by more than ``VERIFY_TOL_PCT`` (0.5 %), nodes are added and the problem solved
again from the previous speeds (``solve_profile(..., verify_refine=True)``).

Constraints: each motor's power ``P <= P_max`` (left and right separately; ``|P| <= P_max``
for a drive that recovers power), ``|i| <= i_max``, ``|U| <= U_max`` (back-EMF included),
wheel speeds ``|omega| <= v_max / r`` (at the nodes), acceleration bounds, start and end speeds, the whole
vehicle's ``sigma(P_l) + sigma(P_r) <= P_total_max``, and a deadline on the total time.

Energy: trapezoid in time over the two halves of each interval (``ds/(v_0 + v_m)`` and
``ds/(v_m + v_1)``: the exact times at constant acceleration), exact for the power of a
constant-curvature interval that does not change sign, per motor. ``sigma``
is handled exactly by an epigraph: slacks ``0 <= e <= P_max``, ``e >= P``; minimising
``sum dt e`` drives ``e`` to ``max(P, 0)``.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from dataclasses import dataclass, field, replace
from typing import Any, Iterator, Literal, Mapping, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import kinematics as K
from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility import path_wheel_accelerations
from skidsteer.model.limits import Violation, roles_from_speeds, speed_interval
from skidsteer.model.status import PlanStatus, ProfileStatus

from .ground_path import GroundPath, PathGrid

Objective = Literal["time", "energy", "weighted"]
OBJECTIVES = ("time", "energy", "weighted")


@dataclass(frozen=True)
class ProfileProblem:
    """One velocity-profile problem.

    Attributes
    ----------
    path : GroundPath or PathGrid
        The path; a ``GroundPath`` is sampled at ``nodes`` nodes (default from its length).
    vehicle : Vehicle
    terrains : mapping str -> Terrain, optional
        Terrain of each name used by the path (default: the embedded terrains by name).
    objective : "time", "energy" or "weighted"
        ``weighted`` minimises ``E + time_cost_W * T``.
    deadline_s : float, optional
        Upper bound on the total time [s] (minimum energy under a deadline).
    time_cost_W : float
        Price of time [J/s = W] of the weighted objective.
    v_start, v_end : float
        Speeds at the ends [m/s].
    accel_max, decel_max : float
        Bounds on the linear acceleration and deceleration [m/s^2] (``inf``: none).
    v_cap : float
        An extra cap on the linear speed [m/s] (``inf``: only the wheel-speed limit).
    """

    path: GroundPath | PathGrid
    vehicle: P.Vehicle
    terrains: Mapping[str, P.Terrain] | None = None
    objective: Objective = "time"
    nodes: int | None = None
    deadline_s: float | None = None
    time_cost_W: float = 10.0
    v_start: float = 0.0
    v_end: float = 0.0
    accel_max: float = math.inf
    decel_max: float = math.inf
    v_cap: float = math.inf
    law: str = "exponential"
    extra_nodes: tuple[float, ...] = ()  # arc lengths [m] added as nodes (refinement)
    #: a calibrated robot's effects in the objective and the limits (``model.robot.with_effects``:
    #: torques and electrical hooks; effects that change the loads are refused), their values,
    #: and the terrain their hooks see (the calibrated one)
    effects: tuple[Any, ...] = ()
    effect_values: Mapping[str, float] | None = None
    effect_terrain: P.Terrain | None = None

    def validated(self) -> "ProfileProblem":
        """The problem itself, after checking its settings.

        Returns
        -------
        ProfileProblem

        Raises
        ------
        InputError
            A setting out of range (``param`` names it).
        """
        if self.objective not in OBJECTIVES:
            raise InputError(f"objective {self.objective!r}: choose one of {', '.join(OBJECTIVES)}", param="objective")
        for name, val in (("v_start", self.v_start), ("v_end", self.v_end)):
            if not (math.isfinite(val) and val >= 0):
                raise InputError(f"{name} {val}: must be a finite speed >= 0 m/s", param=name)
        for name, val in (("accel_max", self.accel_max), ("decel_max", self.decel_max), ("v_cap", self.v_cap)):
            if math.isnan(val) or val <= 0:
                raise InputError(f"{name} {val}: must be > 0", param=name)
        if self.deadline_s is not None and not (math.isfinite(self.deadline_s) and self.deadline_s > 0):
            raise InputError(f"deadline_s {self.deadline_s}: must be a positive number of seconds", param="deadline_s")
        if not (math.isfinite(self.time_cost_W) and self.time_cost_W >= 0):
            raise InputError(f"time_cost_W {self.time_cost_W}: must be >= 0 W", param="time_cost_W")
        if self.nodes is not None and (int(self.nodes) != self.nodes or self.nodes < 3):
            raise InputError(f"nodes {self.nodes}: need an integer >= 3", param="nodes")
        if self.effects:
            from skidsteer.model.robot import refuse_loads, require_casadi

            refuse_loads(self.effects, "the profile's NLP")
            require_casadi(self.effects, self.vehicle, self.fx_terrain(), self.effect_values, where="profile")
        return self

    def fx_terrain(self) -> P.Terrain:
        """The terrain the effects' hooks see (``effect_terrain``, else the path's first)."""
        if self.effect_terrain is not None:
            return self.effect_terrain
        names = list(self.terrains or {}) or ["vinyl"]
        return self.terrain(names[0])

    def grid(self) -> PathGrid:
        """The nodes of the NLP.

        Returns
        -------
        PathGrid
            The path's grid: ``nodes`` equally spaced nodes plus the knots, zone ends and
            ``extra_nodes`` (a ``PathGrid`` given as the path is returned as it is).
        """
        if isinstance(self.path, PathGrid):
            return self.path
        return self.path.grid(self.nodes or self.path.default_nodes(), self.extra_nodes)

    def terrain(self, name: str) -> P.Terrain:
        """The terrain of a name on the path.

        Parameters
        ----------
        name : str

        Returns
        -------
        Terrain
            From ``terrains``, else the embedded terrain of that name.
        """
        if self.terrains and name in self.terrains:
            return self.terrains[name]
        return P.terrain(name, vehicle=self.vehicle)


@dataclass(frozen=True)
class NodeData:
    """Constants of the NLP (SI).

    Attributes
    ----------
    s : ndarray (N,)
        Node arc lengths [m].
    ds : ndarray (N-1,)
        Interval lengths [m].
    curvature, curvature_cmd : ndarray (N,)
        Geometric curvature and commanded curvature ``alpha kappa`` with the node's terrain
        [1/m].
    pitch : ndarray (N,)
        Grade [rad].
    terrain : tuple of str (N,)
    res_l, res_r : ndarray (N,)
        Resistance + gravity torque at the wheel for forward travel [N m] (speed independent).
    m_a, m_b : ndarray (N,)
        Mass-matrix diagonal and off-diagonal entries [kg m^2].
    v_wheel_cap : ndarray (N,)
        Linear speed at which a wheel reaches ``omega_max`` on either side of the node [m/s].
    e_s, e_kc, e_dkc, e_pitch : ndarray (3(N-1),)
        The evaluation points, in the order (start, middle, end) of each interval, all with
        the interval's terrain: arc length [m], commanded curvature [1/m], its slope along
        the path [1/m^2], grade [rad].
    e_terrain : tuple of str (3(N-1),)
    e_res_l, e_res_r, e_ma, e_mb, e_cap : ndarray (3(N-1),)
        Resistance + gravity [N m], mass matrix [kg m^2] and wheel-speed cap [m/s] there.
    """

    s: np.ndarray
    ds: np.ndarray
    curvature: np.ndarray
    curvature_cmd: np.ndarray
    pitch: np.ndarray
    terrain: tuple[str, ...]
    res_l: np.ndarray
    res_r: np.ndarray
    m_a: np.ndarray
    m_b: np.ndarray
    v_wheel_cap: np.ndarray
    e_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_kc: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_dkc: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_pitch: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_terrain: tuple[str, ...] = ()
    e_res_l: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_res_r: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_ma: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_mb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_cap: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _interleave(*cols: np.ndarray) -> np.ndarray:
    return np.stack(cols, axis=1).ravel()


def _unit_resistance(pb: ProfileProblem, names: Sequence[str], kc: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, ...]:
    """Resistance + gravity torques at unit forward speed, mass-matrix entries and the
    wheel-speed cap for each (terrain, commanded curvature, pitch) (exact model)."""
    veh = pb.vehicle
    res_l, res_r, m_a, m_b = (np.empty(kc.size) for _ in range(4))
    arr = np.array(names, dtype=object)
    for name in dict.fromkeys(names):
        tr = pb.terrain(name)
        sel = arr == name
        # unit forward speed: the resistance is the same at every speed > 0 (rate independence)
        wl, wr = K.wheel_speeds_from_curvature(np.ones(int(sel.sum())), kc[sel], veh.r, veh.B)
        rl, rr = D.resistance_torques(wl, wr, veh, tr, contact=D.Contact(pitch=pitch[sel], law=pb.law))  # type: ignore[arg-type]
        gl, gr = D.gravity_torques(veh, pitch[sel])
        res_l[sel], res_r[sel] = rl + gl, rr + gr
        M = D.mass_matrix(veh, tr.alpha)
        m_a[sel], m_b[sel] = M[0, 0], M[0, 1]
    wl1, wr1 = K.wheel_speeds_from_curvature(np.ones(kc.size), kc, veh.r, veh.B)
    with np.errstate(divide="ignore"):
        cap = veh.omega_max / np.maximum(np.abs(wl1), np.abs(wr1))
    return res_l, res_r, m_a, m_b, cap


def node_data(problem: ProfileProblem, grid: PathGrid | None = None) -> NodeData:
    """Evaluate the model once per evaluation point (exact resistance torques, mass matrix).

    The evaluation points are both ends and the middle of every node interval, on the
    path's own curvature and grade.

    Parameters
    ----------
    problem : ProfileProblem
        The problem (path, vehicle, terrains, friction law).
    grid : PathGrid, optional
        The nodes; default ``problem.grid()``.

    Returns
    -------
    NodeData

    Raises
    ------
    InputError
        Fewer than 3 nodes, or node arc lengths that do not increase.
    """
    g = grid or problem.grid()
    n = g.n
    if n < 3:
        raise InputError(f"{getattr(problem.path, 'source', 'path')}: the path gives {n} nodes; need at least 3")
    s = g.s
    ds = np.diff(s)
    if not np.all(ds > 0):
        raise InputError(f"{getattr(problem.path, 'source', 'path')}: node arc lengths do not increase")
    e_s = _interleave(s[:-1], 0.5 * (s[:-1] + s[1:]), s[1:])
    mid = np.repeat(0.5 * (s[:-1] + s[1:]), 3)
    dsr = np.repeat(ds, 3)
    path = problem.path
    if isinstance(path, GroundPath):
        probe = e_s + 1e-9 * dsr * np.sign(mid - e_s)  # each end on its interval's side
        e_terr = path.terrain_at(mid)
        kap = path.curvature(probe)
        dkap = path.curvature_slope(e_s, toward=mid)
        e_pitch = path.pitch(probe)
    else:  # a bare grid: linear curvature and grade between nodes, the start node's terrain
        i0 = np.repeat(np.arange(n - 1), 3)
        u = np.tile([0.0, 0.5, 1.0], n - 1)
        kap = (1 - u) * g.curvature[i0] + u * g.curvature[i0 + 1]
        dkap = np.repeat(np.diff(g.curvature) / ds, 3)
        e_pitch = (1 - u) * g.pitch[i0] + u * g.pitch[i0 + 1]
        e_terr = tuple(g.terrain[i] for i in i0)
    alphas = {t: problem.terrain(t).alpha for t in dict.fromkeys(tuple(e_terr) + tuple(g.terrain))}  # one file read per name
    alpha = np.array([alphas[t] for t in e_terr])
    e_kc, e_dkc = alpha * kap, alpha * dkap
    e_res_l, e_res_r, e_ma, e_mb, e_cap = _unit_resistance(problem, e_terr, e_kc, e_pitch)
    n_alpha = np.array([alphas[t] for t in g.terrain])
    kc = n_alpha * g.curvature
    res_l, res_r, m_a, m_b, _ = _unit_resistance(problem, g.terrain, kc, g.pitch)
    cap = np.full(n, np.inf)
    cap[:-1] = np.minimum(cap[:-1], e_cap[0::3])
    cap[1:] = np.minimum(cap[1:], e_cap[2::3])
    return NodeData(s, ds, g.curvature, kc, g.pitch, g.terrain, res_l, res_r, m_a, m_b, cap,
                    e_s, e_kc, e_dkc, e_pitch, tuple(e_terr), e_res_l, e_res_r, e_ma, e_mb, e_cap)


# ---------------------------------------------------------------------------------------
# the NLP


@dataclass
class _NLP:
    n: int
    slacks: bool
    regen: bool
    solver: Any
    outputs: Any  # casadi Function (x, p) -> named outputs
    blocks: list[tuple[str, str, int, int]]  # (quantity, motor, start row, length) of g
    n_x: int
    n_g: int
    build_s: float
    keep: Any = None  # the iteration callback (CasADi holds no reference of its own)


_CACHE: dict[tuple, _NLP] = {}
#: set to stop every solve running outside the main thread at its next Ipopt iteration
#: (``profile_routes`` on Ctrl-C; the main thread's solves stop by the signal itself)
_CANCEL = threading.Event()


def _cancel_callback(n_x: int, n_g: int, n_p: int) -> Any:
    """An Ipopt iteration callback that stops the solve when :data:`_CANCEL` is set."""
    import casadi as ca

    sizes = {"f": 1, "x": n_x, "lam_x": n_x, "g": n_g, "lam_g": n_g, "lam_p": n_p}

    class Cancel(ca.Callback):  # type: ignore[misc]
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("profile_cancel", {})

        def get_n_in(self) -> int:
            return ca.nlpsol_n_out()

        def get_n_out(self) -> int:
            return 1

        def get_name_in(self, i: int) -> str:
            return ca.nlpsol_out(i)

        def get_name_out(self, i: int) -> str:
            return "stop"

        def get_sparsity_in(self, i: int) -> Any:
            k = sizes.get(ca.nlpsol_out(i))
            return ca.Sparsity.dense(k) if k else ca.Sparsity(0, 0)

        def eval(self, arg: Any) -> list[int]:
            return [1 if _CANCEL.is_set() else 0]  # 1: Ipopt stops (User_Requested_Stop)

    return Cancel()

_IPOPT_BASE = {
    "print_level": 0,
    "sb": "yes",
    "max_iter": 3000,
    "tol": 1e-8,
    "acceptable_tol": 1e-6,
    "mu_strategy": "adaptive",
    "adaptive_mu_globalization": "never-monotone-mode",
    "max_cpu_time": 60.0,  # a degenerate problem ends with a status, not a hang
    # the KKT rows are the model's own, well scaled: MUMPS's scaling passes cost ~25 % of the solve
    "mumps_permuting_scaling": 0,
    "mumps_scaling": 0,
}
_IPOPT_WARM = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-6,
}


@dataclass(frozen=True)
class _Interval:
    """The model on one node interval, built once per (vehicle, formulation) and mapped over
    every interval of a problem of any size: the local functions and their derivatives (SX)."""

    n_z: int  # local variables: v_k, v_k+1 (and the interval's six slacks)
    blocks: tuple[tuple[str, str, int, int], ...]  # (quantity, motor, width 1 or 3, local start row)
    n_rows: int  # local constraint rows
    f: Any  # (z, pk, w) -> f_k
    g: Any  # (z, pk) -> (g_k, dt_k)
    grad: Any  # (z, pk, w) -> (f_k, df_k/dz)
    jac: Any  # (z, pk) -> (g_k, dt_k, nonzeros of dg_k/dz, nonzeros of ddt_k/dz)
    jac_rc: tuple[np.ndarray, np.ndarray]  # (local row, local variable) of each nonzero of dg_k/dz
    dt_c: np.ndarray  # local variable of each nonzero of ddt_k/dz
    hess: Any  # (z, pk, w, lam_f, lam_k, lam_T) -> nonzeros of the upper triangle of the local Hessian
    hess_rc: tuple[np.ndarray, np.ndarray]
    out: Any  # (z, pk) -> the reported quantities (``_OUT``)


#: the quantities of each interval that a solved profile reports, in the order of ``_Interval.out``
_OUT = ("dt", "E", "acc", "v_eval", "wl", "wr", "dwl", "dwr", "tau_l", "tau_r", "i_l", "i_r", "u_l", "u_r", "P_l", "P_r", "Pe_l", "Pe_r", "wt")
_N_PK = 19  # constants of an interval: kc, dkc, res_l, res_r, m_a, m_b at its three evaluation points, and ds
_INTERVALS: dict[tuple, _Interval] = {}


def _interval(slacks: bool, regen: bool, vehicle: P.Vehicle, fx: tuple[Any, ...]) -> _Interval:
    """The model on one interval (cached): its speeds ``v_k, v_k+1``, slacks and constants
    (``_N_PK``) in, objective, constraint rows and derivatives out."""
    import casadi as ca

    # per thread: CasADi functions and solvers keep their work memory; two threads must not share one
    key = (threading.get_ident(), slacks, regen, vehicle, tuple(id(e) for e in fx[0]) if fx else (), fx[1] if fx else (), fx[2] if fx else None)
    if key in _INTERVALS:
        return _INTERVALS[key]
    z = ca.SX.sym("z", 8 if slacks else 2)
    v0, v1 = z[0], z[1]
    e_l, e_r = (z[2:5], z[5:8]) if slacks else (None, None)
    pk = ca.SX.sym("pk", _N_PK)
    kc, dkc, res_l, res_r, m_a, m_b = (pk[3 * i:3 * i + 3] for i in range(6))
    ds = pk[18]
    w = ca.SX.sym("w", 4)  # weight of T, weight of E, T_ref, E_ref
    b0, b1 = v0 * v0, v1 * v1
    bm = (b0 + b1) / 2
    vm = ca.sqrt(bm)  # the speed at the middle of the interval (v^2 linear in s)
    acc = (b1 - b0) / (2 * ds)
    dt1, dt2 = ds / (v0 + vm), ds / (vm + v1)  # the two halves, exact for constant acceleration
    dt = dt1 + dt2
    V = ca.vertcat(v0, vm, v1)  # start, middle, end
    Bq = ca.vertcat(b0, bm, b1)
    A = ca.vertcat(acc, acc, acc)
    Wt = ca.vertcat(dt1 / 2, dt / 2, dt2 / 2)  # trapezoid weights in time over the two halves
    wl, wr = K.wheel_speeds_from_curvature(V, kc, vehicle.r, vehicle.B)
    dwl, dwr = path_wheel_accelerations(A, Bq, kc, dkc, vehicle.r, vehicle.B)
    # res_l/res_r already hold gravity (NodeData): no pitch here
    tau_l, tau_r = D.inverse_dynamics(wl, wr, dwl, dwr, vehicle, resistance=(res_l, res_r), mass=(m_a, m_b))
    if fx:  # the calibrated robot's torques and electrical hooks, as CasADi expressions
        from skidsteer.model.robot import with_effects

        st_l, st_r = with_effects(vehicle, fx[2], wl, wr, dwl, dwr, 0.0 * wl, tau_l, tau_r, fx[0], dict(fx[1]))
        tau_l, tau_r = st_l.tau, st_r.tau
    else:
        st_l = PW.motor_state(tau_l, wl, vehicle)
        st_r = PW.motor_state(tau_r, wr, vehicle)
    if regen:
        E = ca.dot(Wt, st_l.P + st_r.P)
    elif slacks:
        E = ca.dot(Wt, e_l + e_r)
    else:
        E = ca.dot(Wt, PW.sigma(st_l.P) + PW.sigma(st_r.P))  # reported only, never optimised
    # without slacks or recovery the objective is the time alone (``E`` is reported, never
    # optimised): it stays out of the objective's derivatives
    f = w[0] * dt / w[2] + (w[1] * E / w[3] if slacks or regen else 0.0)
    # the constraint rows of the interval, block by block (rows for infinite limits are left
    # out: they only cost Ipopt time); wheel speeds are bounded at the nodes (variable
    # bounds), between them the dense verification checks them and refines
    rows: list[tuple[str, str, Any]] = [("acceleration", "both", acc)]
    if math.isfinite(vehicle.i_max):
        rows += [("current", "left", st_l.i), ("current", "right", st_r.i)]
    if math.isfinite(vehicle.U_max):
        rows += [("voltage", "left", st_l.U), ("voltage", "right", st_r.U)]
    if slacks:
        rows += [("power-epigraph", "left", st_l.P - e_l), ("power-epigraph", "right", st_r.P - e_r)]
        if vehicle.total_power_limit < 2 * vehicle.P_max:
            rows.append(("total-power", "both", e_l + e_r))
    else:
        rows += [("power", "left", st_l.P), ("power", "right", st_r.P)]
        if regen and math.isfinite(vehicle.total_power_limit):
            rows.append(("total-power", "both", st_l.P + st_r.P))
    blocks, at = [], 0
    for q, motor, expr in rows:
        blocks.append((q, motor, int(expr.shape[0]), at))
        at += int(expr.shape[0])
    g = ca.vertcat(*(r[2] for r in rows))
    lam_f, lam_k, lam_T = ca.SX.sym("lam_f"), ca.SX.sym("lam_k", at), ca.SX.sym("lam_T")

    def nonzeros(M: Any) -> tuple[Any, np.ndarray, np.ndarray]:
        sp = M.sparsity()
        r, c = sp.get_triplet()
        return ca.vertcat(*M.nonzeros()) if sp.nnz() else ca.SX(0, 1), np.asarray(r, np.intp), np.asarray(c, np.intp)

    jg, jr, jc = nonzeros(ca.jacobian(g, z))
    jt, _, tc = nonzeros(ca.jacobian(dt, z))
    hs, hr, hc = nonzeros(ca.triu(ca.hessian(lam_f * f + ca.dot(lam_k, g) + lam_T * dt, z)[0]))
    outs = {"dt": dt, "E": E, "acc": acc, "v_eval": V, "wl": wl, "wr": wr, "dwl": dwl, "dwr": dwr, "tau_l": tau_l, "tau_r": tau_r,
            "i_l": st_l.i, "i_r": st_r.i, "u_l": st_l.U, "u_r": st_r.U, "P_l": st_l.P, "P_r": st_r.P, "Pe_l": st_l.P_e, "Pe_r": st_r.P_e, "wt": Wt}
    it = _Interval(
        n_z=int(z.shape[0]), blocks=tuple(blocks), n_rows=at,
        f=ca.Function("interval_f", [z, pk, w], [f]),
        g=ca.Function("interval_g", [z, pk], [g, dt]),
        grad=ca.Function("interval_grad", [z, pk, w], [f, ca.gradient(f, z)]),
        jac=ca.Function("interval_jac", [z, pk], [g, dt, jg, jt]), jac_rc=(jr, jc), dt_c=tc,
        hess=ca.Function("interval_hess", [z, pk, w, lam_f, lam_k, lam_T], [hs]), hess_rc=(hr, hc),
        out=ca.Function("interval_out", [z, pk], [outs[k] for k in _OUT]),
    )
    if len(_INTERVALS) > 16:
        _INTERVALS.clear()
    _INTERVALS[key] = it
    return it


def _ccs(nrow: int, ncol: int, r: np.ndarray, c: np.ndarray) -> tuple[Any, np.ndarray]:
    """The sparsity of the entries ``(r, c)`` (repeats summed) and, for each entry, the index
    of its nonzero in CasADi's column-major order."""
    import casadi as ca

    lin = c.astype(np.int64) * nrow + r
    uniq, where = np.unique(lin, return_inverse=True)  # sorted column-major
    sp = ca.Sparsity.triplet(nrow, ncol, (uniq % nrow).astype(int).tolist(), (uniq // nrow).astype(int).tolist())
    return sp, where


def _gather(n_out: int, where: np.ndarray) -> Any:
    """The constant sparse matrix that sums local nonzeros into their global places."""
    import casadi as ca

    cols = np.arange(where.size)
    return ca.DM(ca.Sparsity.triplet(n_out, where.size, where.astype(int).tolist(), cols.tolist()), 1.0)


def _build(n: int, slacks: bool, regen: bool, vehicle: P.Vehicle, warm: bool, deadline: bool, fx: tuple[Any, ...] = ()) -> _NLP:
    """The NLP of ``n`` nodes (cached): the interval model (``_interval``, built once) mapped
    over the ``n - 1`` intervals, with its derivatives assembled from the intervals' own (so
    the build takes milliseconds at any node count and Ipopt evaluates compiled SX)."""
    import casadi as ca

    # fx: (effects, values items, terrain) of a calibrated robot, or ()
    # per thread (a solver used by two threads at once crashes), per size and formulation
    key = (threading.get_ident(), n, slacks, regen, warm, deadline, vehicle, tuple(id(e) for e in fx[0]) if fx else (), fx[1] if fx else (),
           fx[2] if fx else None)
    if key in _CACHE:
        return _CACHE[key]
    if len(_CACHE) > 32:  # refinement makes many sizes: keep the cache bounded
        _CACHE.clear()
    t0 = time.perf_counter()
    it = _interval(slacks, regen, vehicle, fx)
    m = n - 1  # intervals
    ne = 3 * m  # evaluations: 3k start, 3k+1 middle, 3k+2 end of interval k
    n_x = n + (2 * ne if slacks else 0)
    # global rows: each local block becomes a block of width * m rows (interval by interval,
    # the order of NodeData's evaluation points); the deadline's row after the accelerations
    blocks: list[tuple[str, str, int, int]] = []
    g_row = np.empty((it.n_rows, m), np.intp)  # global row of each local row of each interval
    row = 0
    for q, motor, width, at in it.blocks:
        blocks.append((q, motor, row, width * m))
        g_row[at:at + width] = row + np.arange(width * m).reshape(m, width).T
        row += width * m
        if q == "acceleration" and deadline:
            blocks.append(("time", "both", row, 1))
            t_row, row = row, row + 1
    n_g = row
    # global variable of each local variable of each interval
    k = np.arange(m)
    z_var = [k, k + 1] + ([n + 3 * k + j for j in range(3)] + [n + ne + 3 * k + j for j in range(3)] if slacks else [])
    z_var = np.vstack(z_var)  # (n_z, m)

    x = ca.MX.sym("x", n_x)
    p = ca.MX.sym("p", 6 * ne + m + 4)  # kc, dkc, res_l, res_r, m_a, m_b (ne each), ds (m), w (4): ``_params``
    Z = ca.vertcat(ca.reshape(x[:m], 1, m), ca.reshape(x[1:n], 1, m),
                   *([ca.reshape(x[n:n + ne], 3, m), ca.reshape(x[n + ne:], 3, m)] if slacks else []))
    PK = ca.vertcat(*(ca.reshape(p[i * ne:(i + 1) * ne], 3, m) for i in range(6)), ca.reshape(p[6 * ne:6 * ne + m], 1, m))
    w = p[6 * ne + m:]

    # constraints: local rows (interval by interval) to their global places, the deadline's
    # row the sum of the intervals' times
    flat_rows = g_row.ravel(order="F")
    order = np.full(n_g, flat_rows.size, np.intp)  # the deadline's row: the entry after the local rows
    order[flat_rows] = np.arange(flat_rows.size)

    def g_of(G: Any, DT: Any) -> Any:
        gv = ca.vertcat(ca.vec(G), ca.sum2(DT)) if deadline else ca.vec(G)
        return gv[order.tolist()]

    G, DT = it.g.map(m, "serial")(Z, PK)
    g = g_of(G, DT)
    F_all = it.f.map(m, "serial")(Z, PK, w)
    f = ca.sum2(F_all)
    # gradient: each local entry added to its variable
    Fg_all, GR = it.grad.map(m, "serial")(Z, PK, w)
    grad = ca.mtimes(_gather(n_x, z_var.ravel(order="F")), ca.vec(GR))
    # Jacobian of the constraints: every local nonzero to its (row, variable)
    jr, jc = it.jac_rc
    rows_j = g_row[jr, :].ravel(order="F")  # per interval, its nonzeros in local order
    cols_j = z_var[jc, :].ravel(order="F")
    if deadline:
        rows_j = np.concatenate([rows_j, np.full(it.dt_c.size * m, t_row)])
        cols_j = np.concatenate([cols_j, z_var[it.dt_c, :].ravel(order="F")])
    jsp, jwhere = _ccs(n_g, n_x, rows_j, cols_j)
    Gj, DTj, JN, JT = it.jac.map(m, "serial")(Z, PK)
    jn = ca.vertcat(ca.vec(JN), ca.vec(JT)) if deadline else ca.vec(JN)
    jac = ca.MX(jsp, ca.mtimes(_gather(jsp.nnz(), jwhere), jn))
    # Hessian of the Lagrangian (upper triangle): local nonzeros summed into their places
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
    lam_k = ca.reshape(lam_g[flat_rows.tolist()], it.n_rows, m)
    lam_T = lam_g[t_row] if deadline else ca.MX(0)
    HN = it.hess.map(m, "serial")(Z, PK, w, lam_f, lam_k, lam_T)
    hr, hc = it.hess_rc
    a, b = z_var[hr, :].ravel(order="F"), z_var[hc, :].ravel(order="F")
    hsp, hwhere = _ccs(n_x, n_x, np.minimum(a, b), np.maximum(a, b))
    hess = ca.MX(hsp, ca.mtimes(_gather(hsp.nnz(), hwhere), ca.vec(HN)))

    opts = {"ipopt": dict(_IPOPT_BASE, **(_IPOPT_WARM if warm else {})), "print_time": False, "error_on_fail": False,
            "grad_f": ca.Function("nlp_grad_f", [x, p], [ca.sum2(Fg_all), grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("nlp_jac_g", [x, p], [g_of(Gj, DTj), jac], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])}
    keep = None
    if threading.current_thread() is not threading.main_thread():  # Ctrl-C reaches the main thread only: it cancels this one
        keep = opts["iteration_callback"] = _cancel_callback(n_x, n_g, 6 * ne + m + 4)
    solver = ca.nlpsol("profile", "ipopt", {"x": x, "p": p, "f": f, "g": g}, opts)
    o = dict(zip(_OUT, (ca.vec(y) for y in it.out.map(m, "serial")(Z, PK))))
    T, E = ca.sum1(o["dt"]), ca.sum1(o["E"])
    out_names = ["T", "E", "dt", "acc", "v_eval", "wl", "wr", "dwl", "dwr", "tau_l", "tau_r", "i_l", "i_r", "u_l", "u_r", "P_l", "P_r", "Pe_l", "Pe_r", "wt", "g"]
    outputs = ca.Function("profile_out", [x, p], [T, E] + [o[k] for k in out_names[2:-1]] + [g], ["x", "p"], out_names)
    nlp = _NLP(n, slacks, regen, solver, outputs, blocks, n_x, n_g, time.perf_counter() - t0, keep)
    _CACHE[key] = nlp
    return nlp


def _stop_nodes(pb: ProfileProblem, nd: NodeData) -> np.ndarray:
    """Indices of the nodes where the path stops (turns in place, reversing)."""
    stops = getattr(pb.path, "stops", ())
    if not stops:
        return np.zeros(0, np.intp)
    idx = np.array([int(np.argmin(np.abs(nd.s - x))) for x in stops], np.intp)
    return idx[(idx > 0) & (idx < nd.s.size - 1)]


def _bounds(nlp: _NLP, nd: NodeData, pb: ProfileProblem, deadline: float | None) -> tuple[np.ndarray, ...]:
    veh = pb.vehicle
    n = nlp.n
    inf = math.inf
    vub = np.minimum(nd.v_wheel_cap, pb.v_cap)
    vlb = np.full(n, 1e-4)  # interior nodes move (a stop inside the path is never optimal)
    vlb[0] = vub[0] = pb.v_start
    vlb[-1] = vub[-1] = pb.v_end
    stop = _stop_nodes(pb, nd)
    vlb[stop] = vub[stop] = 0.0  # ... unless the path itself stops there
    lbx, ubx = [vlb], [vub]
    if nlp.slacks:
        ne = 3 * (n - 1)
        lbx += [np.zeros(2 * ne)]
        ubx += [np.full(2 * ne, veh.P_max)]
    lbg, ubg = [], []
    for q, _motor, _start, length in nlp.blocks:
        lo, hi = {
            "acceleration": (-pb.decel_max, pb.accel_max),
            "time": (-inf, inf if deadline is None else deadline),
            "speed": (-veh.omega_max, veh.omega_max),
            "current": (-veh.i_max, veh.i_max),
            "voltage": (-veh.U_max, veh.U_max),
            "power-epigraph": (-inf, 0.0),
            "power": (-veh.P_max if veh.recover_regen else -inf, veh.P_max),
            "total-power": (-inf, veh.total_power_limit),
        }[q]
        lbg.append(np.full(length, lo))
        ubg.append(np.full(length, hi))
    return np.concatenate(lbx), np.concatenate(ubx), np.concatenate(lbg), np.concatenate(ubg)


def _params(nd: NodeData, weights: Sequence[float]) -> np.ndarray:
    return np.concatenate([nd.e_kc, nd.e_dkc, nd.e_res_l, nd.e_res_r, nd.e_ma, nd.e_mb, nd.ds, np.asarray(weights, float)])


# ---------------------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class ActiveRange:
    """A limit that is active (met with equality) over a range of arc length.

    Attributes
    ----------
    constraint : str
        ``power``, ``current``, ``voltage``, ``speed``, ``acceleration``, ``deceleration``,
        ``total-power``, ``v-cap`` or ``time``.
    motor : str
        ``left``, ``right`` or ``both``.
    role : str or None
        ``inner``/``outer``.
    s_from, s_to : float
        The range [m].
    samples : int
        Evaluation points in it.
    """

    constraint: str
    motor: str
    role: str | None
    s_from: float
    s_to: float
    samples: int

    def to_dict(self) -> dict[str, Any]:
        """The profile JSON's ``active`` object.

        Returns
        -------
        dict
        """
        return {"constraint": self.constraint, "motor": self.motor, "role": self.role, "from_s_m": self.s_from, "to_s_m": self.s_to, "samples": self.samples}


@dataclass(frozen=True)
class ProfileResult:
    """A solved (or failed) profile.

    Node arrays have shape (N,), interval arrays (N-1,), evaluation arrays (3(N-1),):
    evaluations 3k, 3k+1, 3k+2 are the start, middle and end of interval k, all with the
    interval's acceleration and the path's own curvature there.

    Attributes
    ----------
    status : ProfileStatus
        ``OPTIMAL``, ``ACCEPTABLE``, ``INFEASIBLE`` or ``FAILED`` (Ipopt's reason in
        ``solver_status``; ``status_text``, the JSON ``status``, is ``"failed: <reason>"``).
    success : bool
    objective : str
    total_time_s, total_energy_J : float
    s, v, t : ndarray (N,)
        Arc length [m], speed [m/s], time [s] at the nodes.
    a : ndarray (N-1,)
        Linear acceleration of each interval [m/s^2].
    eval_s, eval_node : ndarray (3(N-1),)
    omega_l, omega_r, tau_l, tau_r, i_l, i_r, u_l, u_r, P_l, P_r : ndarray (3(N-1),)
        Per-motor wheel speed [rad/s], torque [N m], current [A], voltage [V], power [W].
    active : tuple of ActiveRange
    violations : tuple of Violation
        For an infeasible problem: what makes it infeasible and where (``at`` = arc length).
    message : str
    solve_time_s : float
        Wall time of the Ipopt call(s) [s] (for energy/weighted objectives including the
        minimum-time solve that checks the deadline and scales the objective;
        ``main_solve_time_s`` without it; with refinement, every re-solve);
        ``iterations`` the iteration count.
    verification : PathMotionCheck, optional
        The dense re-evaluation of the profile on its path (``verified`` in the JSON);
        ``refinements`` how many times nodes were added where a limit was exceeded.
    """

    status: ProfileStatus
    success: bool
    objective: str
    problem: ProfileProblem = field(repr=False)
    nodes: NodeData = field(repr=False)
    total_time_s: float = math.nan
    total_energy_J: float = math.nan
    s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    v: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    t: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    a: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    eval_s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    eval_node: np.ndarray = field(default_factory=lambda: np.zeros(0, int), repr=False)
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict, repr=False)
    active: tuple[ActiveRange, ...] = ()
    violations: tuple[Violation, ...] = ()
    message: str = ""
    solve_time_s: float = 0.0
    main_solve_time_s: float | None = None  # the objective's own solve, without the minimum-time pre-solve
    build_time_s: float = 0.0
    iterations: int = 0
    deadline_s: float | None = None
    min_time_s: float | None = None
    energy_parts: Mapping[str, float] = field(default_factory=dict)
    warm: Mapping[str, np.ndarray] = field(default_factory=dict, repr=False)
    verification: Any = field(default=None, repr=False)
    refinements: int = 0
    verify_time_s: float = 0.0
    solver_status: str = ""  # Ipopt's return status ("solver error" when CasADi refused the problem)

    @property
    def status_text(self) -> str:
        """The JSON ``status``: the status's value, ``"failed: <Ipopt reason>"`` for a failure."""
        if self.status == ProfileStatus.FAILED:
            return f"failed: {self.solver_status or 'unknown'}"
        return str(self.status)

    def __getattr__(self, name: str) -> Any:  # omega_l, tau_l, P_l, ... from ``arrays``
        arrays = object.__getattribute__(self, "arrays")
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def _side(self, k: str) -> PW.MotorState:
        a = self.arrays
        w = a[f"omega_{k}"]
        return PW.MotorState(tau=a[f"tau_{k}"], omega=w, i=a[f"i_{k}"], U=a[f"u_{k}"], E=PW.back_emf(w, self.problem.vehicle),
                             P=a[f"P_{k}"], P_m=a[f"P_{k}"] - a[f"Pe_{k}"], P_e=a[f"Pe_{k}"])

    @property
    def left(self) -> PW.MotorState:
        """The left motor at the evaluation points, arrays (3(N-1),) (a solved profile)."""
        return self._side("l")

    @property
    def right(self) -> PW.MotorState:
        """The right motor at the evaluation points, arrays (3(N-1),) (a solved profile)."""
        return self._side("r")

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.s.size)

    def wheel_speeds(self) -> tuple[np.ndarray, np.ndarray]:
        """Node wheel speeds.

        Returns
        -------
        omega_l, omega_r : ndarray (N,)
            [rad/s].
        """
        wl, wr = K.wheel_speeds_from_curvature(self.v, self.nodes.curvature_cmd, self.problem.vehicle.r, self.problem.vehicle.B)
        return np.asarray(wl), np.asarray(wr)

    def interval_energy(self) -> np.ndarray:
        """Energy drawn in each interval (the NLP's quadrature).

        Returns
        -------
        ndarray (N-1,)
            [J].
        """
        veh = self.problem.vehicle
        drawn = PW.total_power(self.arrays["P_l"], self.arrays["P_r"], veh)
        return np.add.reduceat(self.arrays["wt"] * drawn, np.arange(0, drawn.size, 3))

    @property
    def energy_j(self) -> float:
        """``total_energy_J`` [J]."""
        return self.total_energy_J

    @property
    def time_s(self) -> float:
        """``total_time_s`` [s]."""
        return self.total_time_s

    def to_dict(self, samples: bool = True) -> dict[str, Any]:
        """The ``profile --json`` object.

        Parameters
        ----------
        samples : bool
            With the per-evaluation arrays.

        Returns
        -------
        dict
        """
        d: dict[str, Any] = {
            "kind": "skidsteer-profile",
            "status": self.status_text,
            "success": self.success,
            "objective": self.objective,
            "total_time_s": self.total_time_s,
            "total_energy_J": self.total_energy_J,
            "time_s": self.total_time_s,
            "energy_j": self.total_energy_J,
            "deadline_s": self.deadline_s,
            "min_time_s": self.min_time_s,
            "nodes": self.n or len(self.nodes.s),
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "verify_time_s": self.verify_time_s,
            "iterations": self.iterations,
            "refinements": self.refinements,
            "message": self.message,
            "active": [a.to_dict() for a in self.active],
            "violations": [dict(v.to_dict(), at_s_m=v.at) for v in self.violations],
            "energy_parts_J": dict(self.energy_parts),
            "settings": {
                "v_start_mps": self.problem.v_start,
                "v_end_mps": self.problem.v_end,
                "accel_max_mps2": self.problem.accel_max,
                "decel_max_mps2": self.problem.decel_max,
                "v_cap_mps": self.problem.v_cap,
                "time_cost_W": self.problem.time_cost_W,
                "friction": self.problem.law,
            },
            "vehicle": P.parameters_dict(self.problem.vehicle, self.problem.terrain(self.nodes.terrain[0])),
        }
        if self.verification is not None:
            d["verified"] = self.verification.verified()
        if isinstance(self.problem.path, GroundPath):
            d["path"] = self.problem.path.to_dict()
        nd = self.nodes
        d["profile"] = {
            "s_m": nd.s,
            "t_s": self.t,
            "v_mps": self.v,
            "curvature_per_m": nd.curvature,
            "curvature_cmd_per_m": nd.curvature_cmd,
            "pitch_rad": nd.pitch,
            "terrain": list(nd.terrain),
            "a_out_mps2": np.append(self.a, math.nan) if self.a.size else [],
        }
        if samples and self.arrays:
            d["samples"] = {"s_m": self.eval_s, "node": self.eval_node, "where": ["start", "middle", "end"] * (self.eval_s.size // 3)} | {
                k: self.arrays[k] for k in ("omega_l", "omega_r", "tau_l", "tau_r", "i_l", "i_r", "u_l", "u_r", "P_l", "P_r")
            }
        return d


def _ranges(mask: np.ndarray, s: np.ndarray) -> list[tuple[float, float, int]]:
    out = []
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return out
    splits = np.flatnonzero(np.diff(idx) > 3) + 1  # evaluations come in threes per interval
    for run in np.split(idx, splits):
        out.append((float(s[run[0]]), float(s[run[-1]]), int(run.size)))
    return out


def _active(arr: Mapping[str, np.ndarray], nd: NodeData, pb: ProfileProblem, v: np.ndarray, eval_s: np.ndarray, rtol: float = 1e-4) -> tuple[ActiveRange, ...]:
    veh = pb.vehicle
    out: list[ActiveRange] = []
    roles = dict(zip(("left", "right"), roles_from_speeds(arr["omega_l"], arr["omega_r"])))

    def near(x: np.ndarray, lim: float) -> np.ndarray:
        return (np.abs(x - lim) <= rtol * max(abs(lim), 1.0)) if math.isfinite(lim) else np.zeros(x.shape, bool)

    for motor, side in (("left", "l"), ("right", "r")):
        for q, x, lim in (
            ("power", arr[f"P_{side}"], veh.P_max),
            ("current", np.abs(arr[f"i_{side}"]), veh.i_max),
            ("voltage", np.abs(arr[f"u_{side}"]), veh.U_max),
            ("speed", np.abs(arr[f"omega_{side}"]), veh.omega_max),
        ):
            mask = near(x, lim)
            for a, b, c in _ranges(mask, eval_s):
                rs = roles[motor][mask]
                role = str(rs[0]) if rs.size and rs[0] else None
                out.append(ActiveRange(q, motor, role, a, b, c))
    tot = PW.total_power(arr["P_l"], arr["P_r"], veh)  # what the NLP's total-power rows bound
    if veh.total_power_limit < 2 * veh.P_max:
        for a, b, c in _ranges(near(tot, veh.total_power_limit), eval_s):
            out.append(ActiveRange("total-power", "both", None, a, b, c))
    acc = arr["acc"]
    for q, lim, sign in (("acceleration", pb.accel_max, 1.0), ("deceleration", pb.decel_max, -1.0)):
        m = near(sign * acc, lim)
        for a, b, c in _ranges(np.repeat(m, 3), eval_s):
            out.append(ActiveRange(q, "both", None, a, b, c // 3))
    if math.isfinite(pb.v_cap):
        for a, b, c in _ranges(near(v, pb.v_cap), nd.s):
            out.append(ActiveRange("v-cap", "both", None, a, b, c))
    return tuple(out)


def _energy_parts(arr: Mapping[str, np.ndarray], nd: NodeData, veh: P.Vehicle) -> dict[str, float]:
    """Where the drawn energy goes [J]: copper losses, work against resistance, inertia
    (kinetic energy put in), grade, and power generated but discarded (sigma)."""
    W = arr["wt"]  # time weights of the evaluations
    out = {"drawn": 0.0, "copper": 0.0, "resistance": 0.0, "inertia": 0.0, "discarded_generation": 0.0}
    for side, res in (("l", nd.e_res_l), ("r", nd.e_res_r)):
        w = arr[f"omega_{side}"]
        inert = arr[f"tau_{side}"] - res
        out["drawn"] += float(np.sum(W * PW.drawn_power(arr[f"P_{side}"], veh)))
        out["copper"] += float(np.sum(W * arr[f"Pe_{side}"]))
        out["resistance"] += float(np.sum(W * PW.mechanical_power(res, w, veh)))
        out["inertia"] += float(np.sum(W * PW.mechanical_power(inert, w, veh)))
        if not veh.recover_regen:
            out["discarded_generation"] += float(np.sum(W * (PW.sigma(arr[f"P_{side}"]) - arr[f"P_{side}"])))
    return out


def _finish(nlp: _NLP, x: np.ndarray, p: np.ndarray, nd: NodeData, pb: ProfileProblem, status: ProfileStatus, success: bool, **kw: Any) -> ProfileResult:
    out = nlp.outputs(x=x, p=p)
    arr = {k: np.asarray(out[k]).ravel() for k in out.keys()}
    n = nlp.n
    v = np.asarray(x[:n]).ravel()
    node = _interleave(np.arange(n - 1), np.arange(n - 1), np.arange(1, n))
    t = np.concatenate([[0.0], np.cumsum(arr["dt"])])
    named = {
        "omega_l": arr["wl"], "omega_r": arr["wr"], "dwl": arr["dwl"], "dwr": arr["dwr"],
        "tau_l": arr["tau_l"], "tau_r": arr["tau_r"], "i_l": arr["i_l"], "i_r": arr["i_r"],
        "u_l": arr["u_l"], "u_r": arr["u_r"], "P_l": arr["P_l"], "P_r": arr["P_r"],
        "Pe_l": arr["Pe_l"], "Pe_r": arr["Pe_r"], "dt": arr["dt"], "acc": arr["acc"], "wt": arr["wt"], "v_eval": arr["v_eval"],
    }
    parts = _energy_parts(named, nd, pb.vehicle)
    E = parts["drawn"]
    active = _active(named, nd, pb, v, nd.e_s) if success else ()
    return ProfileResult(
        status=status, success=success, objective=pb.objective, problem=pb, nodes=nd,
        total_time_s=float(arr["T"][0]), total_energy_J=E, s=nd.s, v=v, t=t, a=arr["acc"],
        eval_s=nd.e_s, eval_node=node, arrays=named, active=active, energy_parts=parts, **kw,
    )


# ---------------------------------------------------------------------------------------
# diagnosis


def _static_violations(nd: NodeData, pb: ProfileProblem) -> list[Violation]:
    """Limits broken at an evaluation point even as the speed goes to zero (current, copper
    power, ``R_e i`` voltage): the path cannot be followed at any speed there."""
    veh = pb.vehicle
    out = []
    for motor, res in (("left", nd.e_res_l), ("right", nd.e_res_r)):
        i = np.abs(PW.current(res, veh))
        P0 = PW.motor_power(res, 0.0 * res, veh)
        U0 = np.abs(PW.voltage(res, 0.0 * res, veh))
        for q, x, lim, unit in (("current", i, veh.i_max, "A"), ("power", P0, veh.P_max, "W"), ("voltage", U0, veh.U_max, "V")):
            if math.isfinite(lim) and np.any(x > lim):
                k = int(np.argmax(x))
                out.append(Violation(motor, q, float(x[k]), float(lim), float(nd.e_s[k]), None, unit))
    return out


def _eval_steady_caps(nd: NodeData, pb: ProfileProblem) -> tuple[np.ndarray, np.ndarray]:
    """Highest steady speed at each evaluation point (no acceleration) and the limit that
    sets it: the upper end of ``limits.speed_interval`` at the point's (speed-independent)
    torques, capped by the wheel-speed cap and ``v_cap``."""
    veh = pb.vehicle
    cap = np.minimum(nd.e_cap, pb.v_cap)
    why = np.array(["wheel speed"] * cap.size, dtype=object)
    w1l, w1r = K.wheel_speeds_from_curvature(np.ones(cap.size), nd.e_kc, veh.r, veh.B)  # wheel speeds at 1 m/s
    _, hi, _, hi_by = speed_interval(veh, w1l, w1r, nd.e_res_l, nd.e_res_r, explain=True)
    lower = hi < cap
    cap = np.where(lower, hi, cap)
    why[lower] = hi_by[lower]
    return np.maximum(cap, 0.0), why


def _steady_caps(nd: NodeData, pb: ProfileProblem, middles: bool = False) -> tuple[np.ndarray, list[str]]:
    """Highest steady speed at each node (both sides of it; with ``middles`` also the middles
    of the intervals next to it) and the limit that sets it."""
    ce, we = _eval_steady_caps(nd, pb)
    n = nd.s.size
    cap = np.full(n, np.inf)
    why = np.array(["wheel speed"] * n, dtype=object)
    k = np.arange(n - 1)
    cands = [(k, 3 * k), (k + 1, 3 * k + 2)]  # each node's side of the intervals around it
    if middles:
        cands += [(k, 3 * k + 1), (k + 1, 3 * k + 1)]
    for nodes, idx in cands:
        c = ce[idx]
        lower = c < cap[nodes]
        cap[nodes] = np.where(lower, c, cap[nodes])
        why[nodes[lower]] = we[idx][lower]
    return cap, list(why)


def _initial_guess(nd: NodeData, pb: ProfileProblem) -> np.ndarray:
    cap, _ = _steady_caps(nd, pb, middles=True)
    v = 0.9 * np.maximum(cap, 1e-3)
    acc = min(pb.accel_max, 0.5)
    dec = min(pb.decel_max, 0.5)
    v[0], v[-1] = pb.v_start, pb.v_end
    stop = _stop_nodes(pb, nd)
    v[stop] = 0.0
    for k in range(1, v.size):  # forward pass
        v[k] = min(v[k], math.sqrt(v[k - 1] ** 2 + 2 * acc * nd.ds[k - 1]))
    for k in range(v.size - 2, -1, -1):  # backward pass
        v[k] = min(v[k], math.sqrt(v[k + 1] ** 2 + 2 * dec * nd.ds[k]))
    v[0], v[-1] = pb.v_start, pb.v_end
    v[1:-1] = np.maximum(v[1:-1], 2e-3)
    v[stop] = 0.0
    return v


def _diagnose(nlp: _NLP, x: np.ndarray, p: np.ndarray, nd: NodeData, pb: ProfileProblem, lbg: np.ndarray, ubg: np.ndarray) -> list[Violation]:
    """The constraint violated most (relative to its limit) at Ipopt's last iterate."""
    g = np.asarray(nlp.outputs(x=x, p=p)["g"]).ravel()
    best = None
    for q, motor, start, length in nlp.blocks:
        sl = slice(start, start + length)
        gv, lo, hi = g[sl], lbg[sl], ubg[sl]
        over = np.maximum(gv - hi, lo - gv)
        scale = np.maximum(np.where(np.isfinite(hi), np.abs(hi), np.abs(lo)), 1.0)
        rel = np.where(np.isfinite(over), over / np.where(np.isfinite(scale), scale, 1.0), 0.0)
        k = int(np.argmax(rel))
        if rel[k] > 1e-6 and (best is None or rel[k] > best[0]):
            req = float(gv[k])
            lim = float(hi[k] if gv[k] > hi[k] else lo[k])
            if q == "acceleration":
                at = float(nd.s[k])
                name = "acceleration" if gv[k] > 0 else "deceleration"
                req, lim = abs(req), abs(lim)
            elif q == "time":
                at, name = float(nd.s[-1]), "time"
            elif q == "speed":  # the middles of the intervals
                at, name = float(nd.e_s[3 * k + 1]), "speed"
            else:
                at = float(nd.e_s[k])
                name = "power" if q == "power-epigraph" else q
                if q == "power-epigraph":
                    req = float(gv[k]) + pb.vehicle.P_max
                    lim = pb.vehicle.P_max
            best = (rel[k], Violation(motor, name, req, lim, at, None, ""))
    return [best[1]] if best else []


# ---------------------------------------------------------------------------------------
# solving


def _solve_once(pb: ProfileProblem, nd: NodeData, objective: str, deadline: float | None, warm: ProfileResult | None, refs: tuple[float, float],
                v0_guess: np.ndarray | None = None) -> ProfileResult:
    veh = pb.vehicle
    uses_energy = objective in ("energy", "weighted")
    slacks = (not veh.recover_regen) and (uses_energy or veh.total_power_limit < 2 * veh.P_max)
    n = nd.s.size
    key = (n, slacks, veh.recover_regen, deadline is not None)
    use_warm = warm is not None and warm.warm.get("key") == key
    fx = (tuple(pb.effects), tuple(sorted(dict(pb.effect_values or {}).items())), pb.fx_terrain()) if pb.effects else ()
    nlp = _build(n, slacks, veh.recover_regen, veh, warm=use_warm, deadline=deadline is not None, fx=fx)
    if objective == "time":
        weights = (1.0, 0.0, refs[0], refs[1])
    elif objective == "energy":
        weights = (0.0, 1.0, refs[0], refs[1])
    else:
        # E + c T, scaled by E_ref: w_T / T_ref = c / E_ref
        weights = (pb.time_cost_W * refs[0] / refs[1], 1.0, refs[0], refs[1])
    p = _params(nd, weights)
    lbx, ubx, lbg, ubg = _bounds(nlp, nd, pb, deadline)
    args: dict[str, Any] = {"p": p, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
    if use_warm:
        args["x0"] = warm.warm["x"]
        args["lam_x0"] = warm.warm["lam_x"]
        args["lam_g0"] = warm.warm["lam_g"]
    else:
        v0 = _initial_guess(nd, pb) if v0_guess is None else np.clip(v0_guess, lbx[:n], ubx[:n])
        if slacks:
            pre = nlp.outputs(x=np.concatenate([v0, np.zeros(nlp.n_x - n)]), p=p)
            el = np.clip(np.asarray(pre["P_l"]).ravel(), 0, veh.P_max)
            er = np.clip(np.asarray(pre["P_r"]).ravel(), 0, veh.P_max)
            args["x0"] = np.concatenate([v0, el, er])
        else:
            args["x0"] = v0
    t0 = time.perf_counter()
    try:
        with interruptible():
            sol = nlp.solver(**args)
    except RuntimeError as e:  # CasADi refuses the problem (e.g. "Ill-posed problem detected")
        why = str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__
        return ProfileResult(status=ProfileStatus.FAILED, success=False, objective=pb.objective, problem=pb, nodes=nd, solver_status="solver error",
                             message=f"the solver refused the problem ({why[:200]}); is the path degenerate?", deadline_s=deadline)
    solve_s = time.perf_counter() - t0
    if _CANCEL.is_set() and threading.current_thread() is not threading.main_thread():
        raise KeyboardInterrupt  # cancelled (``profile_routes``): unwind this thread's work
    stats = nlp.solver.stats()
    rs = str(stats.get("return_status", "unknown"))
    x = np.asarray(sol["x"]).ravel()
    warm_data = {"key": key, "x": x, "lam_x": np.asarray(sol["lam_x"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel()}
    if not np.all(np.isfinite(x)):
        rs = "Invalid_Number_Detected" if rs in ("Solve_Succeeded", "Solved_To_Acceptable_Level") else rs
    common = dict(solve_time_s=solve_s, build_time_s=nlp.build_s, iterations=int(stats.get("iter_count", 0)), warm=warm_data, deadline_s=deadline,
                  solver_status=rs)
    if rs in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        status = ProfileStatus.OPTIMAL if rs == "Solve_Succeeded" else ProfileStatus.ACCEPTABLE
        return _finish(nlp, x, p, nd, pb, status, True, message=rs, **common)
    viol = _diagnose(nlp, x, p, nd, pb, lbg, ubg) if np.all(np.isfinite(x)) else []
    if rs in ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility"):
        msg = "infeasible: " + (_describe(viol[0]) if viol else "Ipopt found no feasible point") + f" (Ipopt: {rs})"
        return replace(_finish(nlp, x, p, nd, pb, ProfileStatus.INFEASIBLE, False, message=msg, **common), violations=tuple(viol))
    msg = f"solver did not converge (Ipopt: {rs})" + (f"; worst constraint at the last iterate: {_describe(viol[0])}" if viol else "")
    return replace(_finish(nlp, x, p, nd, pb, ProfileStatus.FAILED, False, message=msg, **common), violations=tuple(viol))


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Let Ctrl-C stop an Ipopt solve at its next iteration and raise ``KeyboardInterrupt``.

    CasADi checks Python's signals at every Ipopt iteration: a pending ``KeyboardInterrupt``
    ends the solve at once, but it is swallowed (the solve returns
    ``NonIpopt_Exception_Thrown`` after a warning on stderr). Inside this block, in the main
    thread with Python's default SIGINT handler, a Ctrl-C is recorded by a handler of our own,
    CasADi's warning dropped, and the interrupt raised again once the solver has returned, so
    the command stops within one iteration and exits 130 like any interrupted command.
    Elsewhere (a worker thread, a handler of the caller's) the block does nothing.

    Yields
    ------
    None

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C during the block.
    """
    import io
    import signal
    import sys
    import threading

    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return
    hit: list[bool] = []

    def handler(signum: int, frame: Any) -> None:
        hit.append(True)
        raise KeyboardInterrupt  # seen by CasADi's check: it stops Ipopt

    err, buf = sys.stderr, io.StringIO()
    old = signal.signal(signal.SIGINT, handler)
    try:
        with contextlib.redirect_stderr(buf):  # CasADi's warnings, shown after the solve unless interrupted
            yield
    finally:
        signal.signal(signal.SIGINT, old)
        if not hit and buf.getvalue():
            err.write(buf.getvalue())
    if hit:
        raise KeyboardInterrupt


def _describe(v: Violation) -> str:
    unit = {"power": "W", "current": "A", "voltage": "V", "acceleration": "m/s^2", "deceleration": "m/s^2", "time": "s", "total-power": "W", "speed": "rad/s"}.get(v.quantity, "")
    who = "" if v.motor == "both" else f"{v.motor} motor "
    return f"{who}{v.quantity} needs {v.required:.4g} {unit} > limit {v.limit:.4g} {unit} at s = {v.at:.3f} m"


def _infeasible(pb: ProfileProblem, nd: NodeData, viol: list[Violation], why: str) -> ProfileResult:
    return ProfileResult(status=ProfileStatus.INFEASIBLE, success=False, objective=pb.objective, problem=pb, nodes=nd,
                         violations=tuple(viol), message=f"infeasible: {why}", deadline_s=pb.deadline_s)


def _prechecks(pb: ProfileProblem, nd: NodeData) -> ProfileResult | None:
    static = _static_violations(nd, pb)
    if static:
        return _infeasible(pb, nd, static, "the path cannot be followed at any speed: " + "; ".join(_describe(v) for v in static))
    cap, why = _steady_caps(nd, pb)
    for name, k, v in (("start", 0, pb.v_start), ("end", -1, pb.v_end)):
        if v > cap[k] * (1 + 1e-9):
            vi = Violation("both", "speed", float(v), float(cap[k]), float(nd.s[k]), None, "m/s")
            return _infeasible(pb, nd, [vi], f"the {name} speed {v:g} m/s exceeds the highest feasible steady speed {cap[k]:.4g} m/s there (set by {why[k]}) at s = {nd.s[k]:.3f} m")
    return None


# ---------------------------------------------------------------------------------------
# verification between the nodes, and refinement

VERIFY_TOL_PCT = 0.5  # largest excess of any limit the dense verification accepts [%]
MAX_REFINEMENTS = 6
ENERGY_TOL = 0.01  # largest relative difference of the NLP's energy from the dense evaluation's


def _terrain_map(pb: ProfileProblem, names: Sequence[str]) -> dict[str, P.Terrain]:
    return {n: pb.terrain(n) for n in dict.fromkeys(names)}


def verify(res: ProfileResult, spacing_m: float | None = None) -> Any:
    """The profile on its path, evaluated densely with the exact model.

    Parameters
    ----------
    res : ProfileResult
    spacing_m : float, optional
        Largest distance between evaluated points [m] (default 5 mm).

    Returns
    -------
    PathMotionCheck or None
        ``check.evaluate_path_motion``'s result; ``None`` for a failed profile or one on a
        bare grid (no continuous path to evaluate).
    """
    from skidsteer.model.feasibility import DENSE_SPACING_M

    from . import check as CK

    pb = res.problem
    if not isinstance(pb.path, GroundPath) or not res.success:
        return None
    return CK.evaluate_path_motion(pb.vehicle, _terrain_map(pb, pb.path.zone_terrain), pb.path, res.s, res.v,
                                   spacing_m=spacing_m or DENSE_SPACING_M, law=pb.law, source=pb.path.source or "profile",
                                   effects=pb.effects, effect_values=pb.effect_values, effect_terrain=pb.fx_terrain() if pb.effects else None)


def _refine(pb: ProfileProblem, res: ProfileResult, objective: str, deadline: float | None, refs: tuple[float, float],
            tol_pct: float, spacing_m: float | None, max_rounds: int) -> ProfileResult:
    """Verify densely; where an interval exceeds a limit by more than ``tol_pct``, add its
    middle as a node and solve again from the previous speeds, until none does."""
    t0 = time.perf_counter()
    chk = verify(res, spacing_m)
    if chk is None:
        return res
    total_solve, total_iter, rounds = res.solve_time_s, res.iterations, 0
    cur = res
    while rounds < max_rounds:
        load = chk.relative_load(pb.vehicle)
        per = np.full(cur.n - 1, -np.inf)
        np.maximum.at(per, chk.interval, load)
        bad = per > 1 + tol_pct / 100.0
        # and where the NLP's energy quadrature (three points per interval) is off the dense
        # one by more than its share of ENERGY_TOL of the total
        err = np.abs(cur.interval_energy() - chk.interval_energy_j)
        if np.sum(err) > ENERGY_TOL * abs(chk.energy_j):
            bad |= err > ENERGY_TOL * abs(chk.energy_j) / err.size
        bad = np.flatnonzero(bad)
        if bad.size == 0:
            break
        rounds += 1
        extra = tuple(float(x) for x in 0.5 * (cur.s[bad] + cur.s[bad + 1]))
        pb = replace(pb, extra_nodes=tuple(pb.extra_nodes) + extra)
        nd = node_data(pb)
        guess = np.sqrt(np.interp(nd.s, cur.s, cur.v**2))
        nxt = _solve_once(pb, nd, objective, deadline, None, refs, v0_guess=guess)
        total_solve += nxt.solve_time_s
        total_iter += nxt.iterations
        if not nxt.success:
            nxt = replace(nxt, message=f"{nxt.message} (after {rounds} refinement(s) of the nodes where the dense check found a limit exceeded)")
            return replace(nxt, solve_time_s=total_solve, iterations=total_iter, refinements=rounds, verify_time_s=time.perf_counter() - t0 - (total_solve - res.solve_time_s))
        cur = nxt
        chk = verify(cur, spacing_m)
    worst = max((v for v in chk.max_excess_pct.values() if v is not None), default=-100.0)
    msg = cur.message
    if worst > tol_pct:
        msg += f"; dense check: a limit is exceeded by {worst:.2f} % (> {tol_pct:g} %) after {rounds} refinement(s)"
    if abs(cur.total_energy_J / chk.energy_j - 1) > ENERGY_TOL if chk.energy_j else False:
        msg += f"; dense check: energy {chk.energy_j:.3f} J differs from the optimiser's {cur.total_energy_J:.3f} J by more than {100 * ENERGY_TOL:g} %"
    spent = time.perf_counter() - t0 - (total_solve - res.solve_time_s)
    return replace(cur, verification=chk, refinements=rounds, solve_time_s=total_solve, iterations=total_iter, message=msg, verify_time_s=spent)


def solve_profile(problem: ProfileProblem, *, warm: ProfileResult | None = None, with_min_time: bool = False,
                  verify_refine: bool = True, tol_pct: float = VERIFY_TOL_PCT, spacing_m: float | None = None,
                  max_refinements: int = MAX_REFINEMENTS) -> ProfileResult:
    """Solve a velocity-profile problem.

    An infeasible problem names the limit and the place (a result, no exception).

    Parameters
    ----------
    problem : ProfileProblem
    warm : ProfileResult, optional
        A previous result on a path with the same node count, whose solution and multipliers
        start Ipopt (``warm_start_init_point``).
    with_min_time : bool
        Also solve for the minimum time first and report it (``min_time_s``) beside an
        energy or weighted profile. A deadline always does, to check it.
    verify_refine : bool
        Evaluate the solution densely (every ``spacing_m``, default 5 mm) on its path with
        the exact model and, where a limit is exceeded by more than ``tol_pct`` percent
        between nodes, add nodes there and solve again (at most ``max_refinements`` times);
        the result carries the dense check (``verification``, ``verified`` in JSON).
    tol_pct : float
        [%].
    spacing_m : float, optional
        [m].
    max_refinements : int

    Returns
    -------
    ProfileResult
        ``status`` says what happened.

    Raises
    ------
    InputError
        A deadline shorter than the minimum time (the message gives the minimum time).
    """
    pb = problem.validated()
    nd = node_data(pb)
    pre = _prechecks(pb, nd)
    if pre is not None:
        return pre
    refs = _references(nd, pb)
    min_time = None
    t_min_res = None
    # A minimum-time pre-solve is needed only to check a deadline; the energy and weighted
    # objectives scale themselves from the initial guess (``_references``) and solve cold in
    # one go (half the time of pre-solve + solve).
    if pb.deadline_s is not None or (with_min_time and pb.objective != "time"):
        pre_warm = None
        if warm is not None:
            pre_warm = warm if warm.objective == "time" else warm.warm.get("pre")
        t_min_res = _solve_once(pb, nd, "time", None, pre_warm, refs)
        if not t_min_res.success:
            return replace(t_min_res, objective=pb.objective)
        min_time = t_min_res.total_time_s
        refs = (t_min_res.total_time_s, t_min_res.total_energy_J)
        if pb.deadline_s is not None and pb.deadline_s < min_time * (1 - 1e-9):
            raise InputError(f"deadline_s {pb.deadline_s:g} s is shorter than the minimum time {min_time:.4f} s along this path", param="deadline_s")
    if pb.objective == "time":
        res = t_min_res or _solve_once(pb, nd, "time", None, warm, refs)
        if res.success:
            res = replace(res, min_time_s=res.total_time_s, deadline_s=pb.deadline_s)
            if verify_refine:
                res = _refine(pb, res, "time", None, refs, tol_pct, spacing_m, max_refinements)
                if res.success:
                    res = replace(res, min_time_s=res.total_time_s)
        return res
    res = _solve_once(pb, nd, pb.objective, pb.deadline_s, warm, refs)
    extra = t_min_res.solve_time_s if t_min_res is not None else 0.0
    warm_data = dict(res.warm, pre=t_min_res)  # lets a later warm start skip the cold pre-solve
    res = replace(res, min_time_s=min_time, solve_time_s=res.solve_time_s + extra, main_solve_time_s=res.solve_time_s,
                  iterations=res.iterations + (t_min_res.iterations if t_min_res else 0), warm=warm_data)
    if res.success and verify_refine:
        res = _refine(pb, res, pb.objective, pb.deadline_s, refs, tol_pct, spacing_m, max_refinements)
        if res.refinements:
            res = replace(res, warm=dict(res.warm, pre=t_min_res))
    return res


def _references(nd: NodeData, pb: ProfileProblem) -> tuple[float, float]:
    """Rough time [s] and energy [J] scales for the objective (from the initial guess)."""
    v = _initial_guess(nd, pb)
    T = float(np.sum(2 * nd.ds / np.maximum(v[:-1] + v[1:], 1e-3)))
    e_per_m = float(np.mean(np.abs(nd.res_l) + np.abs(nd.res_r))) / pb.vehicle.r / pb.vehicle.eta
    return max(T, 1e-3), max(e_per_m * float(nd.s[-1]), 1e-3)


def solve_min_energy_at_time(problem: ProfileProblem, deadline_s: float, *, warm: ProfileResult | None = None, verify_refine: bool = True) -> ProfileResult:
    """Minimum energy with total time <= ``deadline_s``, without the minimum-time pre-solve.

    The caller (e.g. the Pareto sweep) has checked that the deadline can be met.

    Parameters
    ----------
    problem : ProfileProblem
        The problem; its objective and deadline are replaced.
    deadline_s : float
        Upper bound on the total time [s].
    warm : ProfileResult, optional
        Warm start.
    verify_refine : bool
        Verify densely and refine, as ``solve_profile``.

    Returns
    -------
    ProfileResult
    """
    pb = replace(problem, objective="energy", deadline_s=deadline_s).validated()
    nd = node_data(pb)
    pre = _prechecks(pb, nd)
    if pre is not None:
        return pre
    refs = (deadline_s, _references(nd, pb)[1])
    res = _solve_once(pb, nd, "energy", deadline_s, warm, refs)
    if res.success and verify_refine:
        res = _refine(pb, res, "energy", deadline_s, refs, VERIFY_TOL_PCT, None, MAX_REFINEMENTS)
    return res


# ---------------------------------------------------------------------------------------
# routes of the planner as drivable trajectories


def path_of_plan(data: Mapping[str, Any], *, tmap: Any = None, source: str = "plan", transition_m: float | None = None) -> GroundPath:
    """The path of a plan, with the map's grade and terrain along it when ``tmap`` is given.

    Parameters
    ----------
    data : mapping
        ``skidsteer plan --json`` or ``PlanResult.to_dict``.
    tmap : TerrainMap, optional
    source : str
        Named in errors.
    transition_m : float, optional
        Length of the curvature transitions between segments [m].

    Returns
    -------
    GroundPath
    """
    from . import ground_path as gp
    from .ground_path_plan import from_plan

    path = from_plan(data, source=source, transition_m=gp.DEFAULT_TRANSITION_M if transition_m is None else transition_m)
    return gp.with_map(path, tmap) if tmap is not None else path


def plan_scenario_route(name: str, vehicle: P.Vehicle | None = None, *, tmap: Any = None, seed: int = 1, progress: Any = None) -> tuple[Any, Any]:
    """Plan the energy-optimal route on map ``name`` with ``skidsteer plan NAME``'s defaults.

    Parameters
    ----------
    name : str
        A scenario map (name or TOML file).
    vehicle : Vehicle, optional
        The vehicle as the caller has it (``--vehicle``, ``--params`` applied); default the map's.
    tmap : TerrainMap, optional
        The map as the caller has it (a parameter file's terrain values applied); default
        ``load_map(name)``.
    seed : int
        The planner's seed.
    progress : callable, optional
        Called with a line of text as the planner proceeds.

    Returns
    -------
    (Route, TerrainMap)

    Raises
    ------
    InputError
        An unknown map, or no route found.
    """
    from .maps import load_map
    from .plan import solve
    from .route import Route

    tmap = tmap if tmap is not None else load_map(name)
    veh = vehicle if vehicle is not None else P.vehicle(tmap.vehicle_name)
    r = solve(tmap, veh, "energy", seed=seed, progress=progress)
    if not r.ok:
        raise InputError(f"scenario {name}: `skidsteer plan` found no route: {r.message}")
    return Route.from_result(r), tmap


@dataclass(frozen=True)
class RouteProfile:
    """A route driven: each run profiled from rest to rest, each turn in place evaluated at its yaw rate.

    Attributes
    ----------
    route : Route
    objective : str
    legs : tuple of ProfileResult or TurnEvaluation
        In the order driven (runs: ``ProfileResult``; turns in place: ``TurnEvaluation``).
    reverse : tuple of bool
        Per leg: a reversed run (its motors' figures swapped back to the vehicle's sides).
    status : str
        ``ok``, or the status of the first run that failed.
    message : str
    """

    route: Any
    objective: str
    legs: tuple[Any, ...]
    reverse: tuple[bool, ...]
    status: str = ProfileStatus.OK
    message: str = ""

    @property
    def success(self) -> bool:
        """Every run was profiled."""
        return self.status == ProfileStatus.OK

    @property
    def status_text(self) -> str:
        """The JSON ``status``."""
        return str(self.status)

    @property
    def runs(self) -> tuple[ProfileResult, ...]:
        """The runs' profiles, in order."""
        return tuple(x for x in self.legs if isinstance(x, ProfileResult))

    @property
    def turns(self) -> tuple[Any, ...]:
        """The turns in place's evaluations, in order."""
        return tuple(x for x in self.legs if not isinstance(x, ProfileResult))

    @property
    def energy_j(self) -> float:
        """Energy of the whole route [J]: the runs' profiles plus the turns in place."""
        return float(sum(x.total_energy_J if isinstance(x, ProfileResult) else x.energy_j for x in self.legs))

    @property
    def time_s(self) -> float:
        """Time of the whole route [s]."""
        return float(sum(x.total_time_s if isinstance(x, ProfileResult) else x.time_s for x in self.legs))

    @property
    def min_time_s(self) -> float | None:
        """The runs' minimum times plus the turns' times [s] (None when a run has none)."""
        mins = [r.min_time_s for r in self.runs]
        if any(m is None for m in mins):
            return None
        return float(sum(mins) + sum(t.time_s for t in self.turns))  # type: ignore[arg-type]

    @property
    def peak_power_w(self) -> dict[str, float | None]:
        """Largest power of each motor over the route, by the dense checks [W]."""
        from .route import driven_legs

        peak = {"left": -math.inf, "right": -math.inf}
        for dl in driven_legs(self.route, self.legs):
            x, rev = dl.result, dl.reverse
            if not dl.is_turn:
                chk = x.verification
                pl = float(np.max(chk.left.P)) if chk is not None else float(np.max(x.P_l))
                pr_ = float(np.max(chk.right.P)) if chk is not None else float(np.max(x.P_r))
                if rev:  # driven backwards: the profile's left motor is the vehicle's right
                    pl, pr_ = pr_, pl
            else:
                pl, pr_ = x.peak_power_w["left"], x.peak_power_w["right"]
            peak["left"], peak["right"] = max(peak["left"], pl), max(peak["right"], pr_)
        return {k: (v if math.isfinite(v) else None) for k, v in peak.items()}

    def verified(self) -> dict[str, Any]:
        """How the whole route was verified: ``points``, ``spacing_m``, ``turn_spacing_rad``,
        ``max_excess_pct`` over every run and turn in place, ``energy_j``, ``time_s``."""
        from .route_turns import merge_excess

        excess: dict[str, float] = {}
        points, spacing, turn = 0, 0.0, 0.0
        for x in self.legs:
            if isinstance(x, ProfileResult):
                if x.verification is not None:
                    points += x.verification.points
                    spacing = max(spacing, x.verification.spacing_m)
                    merge_excess(excess, x.verification.max_excess_pct)
            else:
                points += x.points
                turn = max(turn, x.turn_spacing_rad)
                merge_excess(excess, x.max_excess_pct)
        return {"points": points, "spacing_m": spacing, "turn_spacing_rad": turn, "max_excess_pct": excess, "energy_j": self.energy_j, "time_s": self.time_s}

    def text(self) -> str:
        """The readable report (``profile PLAN.json``'s text).

        Returns
        -------
        str
        """
        lines = [f"objective: {self.objective}   status: {self.status}"]
        if not self.success:
            return "\n".join(lines + [self.message])
        r = self.route
        lines.append(f"route: {r.scenario or 'plan'}  length {r.length_m:.3f} m, {len(self.runs)} run(s) from rest to rest, {len(self.turns)} turn(s) in place")
        lines.append(f"total time   {self.time_s:.4f} s" + (f"   (minimum time {self.min_time_s:.4f} s)" if self.min_time_s and self.objective != "time" else ""))
        lines.append(f"total energy {self.energy_j:.3f} J   ({self.energy_j / max(r.length_m, 1e-12):.2f} J/m)")
        pk = {k: ("-" if v is None else f"{v:.2f}") for k, v in self.peak_power_w.items()}
        lim = self.runs[0].problem.vehicle.P_max if self.runs else math.nan
        lines.append(f"peak power   left {pk['left']} W, right {pk['right']} W (limit {lim:g} W each)")
        ver = self.verified()
        ex = ", ".join(f"{k} {v:+.2f} %" for k, v in ver["max_excess_pct"].items() if k in ("power", "voltage", "current"))
        lines.append(f"verified     {ver['points']} points (runs every {1e3 * ver['spacing_m']:.1f} mm, turns every {ver['turn_spacing_rad']:.3f} rad) "
                     f"with the exact model: largest excess over each limit {ex}")
        from .route import driven_legs

        k = 0
        for dl in driven_legs(self.route, self.legs):
            leg, rev = dl.result, dl.reverse
            if not dl.is_turn:
                lines.append(f"  run {k}{' (reverse)' if rev else ''}: {leg.s[-1]:.3f} m, {leg.total_time_s:.3f} s, {leg.total_energy_J:.2f} J")
                k += 1
            else:
                lines.append(f"  turn in place: {math.degrees(leg.heading[-1] - leg.heading[0]):+.1f} deg, {leg.time_s:.3f} s, {leg.energy_j:.2f} J, "
                             f"peak {max(leg.peak_power_w.values()):.2f} W")
        return "\n".join(lines)

    def to_dict(self, samples: bool = False, legs: bool = True) -> dict[str, Any]:
        """The route profile's JSON (``profile PLAN.json --json``; ``plan --compare``'s ``profiled``).

        Parameters
        ----------
        samples : bool
            Each run's profile with its per-evaluation arrays.
        legs : bool
            With ``legs``: each run's profile object (``ProfileResult.to_dict``) and each
            turn in place's figures, in order.

        Returns
        -------
        dict
            ``kind`` ``"route-profile"``, ``status``, ``objective``, ``time_s``, ``energy_j``
            (and ``total_time_s``, ``total_energy_J``), ``peak_power_w``, ``runs`` and
            ``turns_in_place`` (counts), ``max_excess_pct``, ``verified``, ``note``.
        """
        if not self.success:
            return {"kind": "route-profile", "status": self.status, "success": False, "objective": self.objective, "message": self.message}
        ver = self.verified()
        nturn = len(self.turns)
        d: dict[str, Any] = {
            "kind": "route-profile", "status": self.status, "success": True, "objective": self.objective,
            "time_s": self.time_s, "energy_j": self.energy_j, "total_time_s": self.time_s, "total_energy_J": self.energy_j,
            "min_time_s": self.min_time_s, "peak_power_w": self.peak_power_w, "runs": len(self.runs), "turns_in_place": nturn,
            "max_excess_pct": ver["max_excess_pct"], "verified": ver, "message": self.message,
            "note": f"minimum-{self.objective} speed profile from rest to rest"
            + (" (stopping at each turn in place, evaluated at its planned yaw rate)" if nturn else "")
            + ", on the map's grade, verified every 5 mm (turns every 0.01 rad) with the exact model",
        }
        if legs:
            from .route import driven_legs

            out = []
            for dl in driven_legs(self.route, self.legs):
                x, rev = dl.result, dl.reverse
                if not dl.is_turn:
                    out.append({"kind": "run", "reverse": rev, "length_m": float(x.s[-1]), "energy_j": x.total_energy_J, "time_s": x.total_time_s,
                                "profile": x.to_dict(samples=samples)})
                else:
                    out.append({"kind": "turn-in-place", "yaw_rate_rps": x.yaw_rate_rps, "energy_j": x.energy_j, "time_s": x.time_s, "peak_power_w": x.peak_power_w,
                                "points": x.points, "turn_spacing_rad": x.turn_spacing_rad, "max_excess_pct": x.max_excess_pct,
                                "violations": [v.to_dict() | {"at_heading_change_rad": v.at} for v in x.violations]})
            d["legs"] = out
        return d


def profile_route(route: Any, vehicle: P.Vehicle, *, tmap: Any = None, objective: str = "time", terrains: Mapping[str, P.Terrain] | None = None,
                  settings: Mapping[str, Any] | None = None, deadline_s: float | None = None, with_min_time: bool = False,
                  transition_m: float | None = None, robot: Any = None) -> RouteProfile:
    """A planned route as a drivable trajectory: each run's speed profile from rest to rest, verified densely.

    A turn in place (length 0) and a change between forward and reverse are stops: the route
    is split there. Each run is profiled on its own ground track (``RouteRun.path``: a
    reversed run as forward travel along the same track, the model being front-back
    symmetric), on the map's grade, and verified densely with the exact model; each turn in
    place is evaluated at its planned yaw rate every 0.01 rad of heading with the map's grade
    along the heading (``route_turns.evaluate_turn``), or, where that rate breaks a limit by more
    than ``VERIFY_TOL_PCT`` (a model other than the plan's), at the fastest rate that keeps
    them (``route_turns.fastest_turn_rate``). The totals are those of the whole route.

    Parameters
    ----------
    route : Route
        The route (``Route.from_result`` or ``Route.from_dict``).
    vehicle : Vehicle
        The vehicle model.
    tmap : TerrainMap, optional
        The map (grade and terrains).
    objective : str
        ``time``, ``energy`` or ``weighted`` (each run: ``energy + time_cost_W * time``;
        the sum over runs is then the route's weighted cost).
    terrains : mapping str -> Terrain, optional
        Default: the map's.
    settings : mapping, optional
        Further ``ProfileProblem`` fields for every run (``nodes``, ``time_cost_W``,
        ``accel_max``, ``decel_max``, ``v_cap``, ``law``); ``v_start`` applies to the first
        run, ``v_end`` to the last.
    deadline_s : float, optional
        Upper bound on the route's time [s], with ``objective="energy"``: a route of one run
        only (the turns' time is taken from it).
    with_min_time : bool
        Also report each run's minimum time.
    transition_m : float, optional
        Curvature ramp between a run's pieces [m].
    robot : RobotModel, optional
        The calibrated robot: each turn in place is evaluated with it (every effect that
        draws power, as ``check`` and the planner have it; the runs take its smooth effects
        through ``settings``).

    Returns
    -------
    RouteProfile

    Raises
    ------
    InputError
        A deadline on a route of several runs, or shorter than the minimum time.
    """
    from .route import RouteRun
    from .route_map import route_terrains
    from .route_turns import evaluate_turn, fastest_turn_rate

    legs = route.legs()
    runs = [x for x in legs if isinstance(x, RouteRun)]
    terr = route_terrains(tmap, terrains, [s.terrain for s in route.segments])
    st = dict(settings or {})
    v0, v1 = st.pop("v_start", 0.0), st.pop("v_end", 0.0)
    law = st.get("law", "exponential")
    obj = objective if objective in OBJECTIVES else "energy"
    out: list[Any] = []
    rev: list[bool] = []
    turned: dict[int, Any] = {}
    for i, x in enumerate(legs):
        if not isinstance(x, RouteRun):
            ev = evaluate_turn(x, vehicle, terr, tmap, law=law, robot=robot)
            if max(ev.max_excess_pct.values(), default=-100.0) > VERIFY_TOL_PCT:
                # over a limit at its planned yaw rate (another model than the plan's): the
                # fastest rate that holds them, as the profile of a run would slow down
                w = fastest_turn_rate(x, vehicle, terr, tmap, law=law, robot=robot)
                if not math.isfinite(w):
                    return RouteProfile(route, obj, (), (), ProfileStatus.INFEASIBLE, f"the turn in place at ({x.start[0]:.2f}, {x.start[1]:.2f}) "
                                        f"of {math.degrees(x.angle_rad):+.1f} deg is infeasible at any yaw rate")
                ev = evaluate_turn(replace(x, yaw_rate_rps=math.copysign(w, x.angle_rad)), vehicle, terr, tmap, law=law, robot=robot)
            turned[i] = ev
    turn_time = float(sum(ev.time_s for ev in turned.values()))
    if deadline_s is not None and len(runs) != 1:
        raise InputError(f"deadline {deadline_s:g} s on a route of {len(runs)} runs (it stops at turns in place and changes of direction): "
                         "a deadline applies to a route of one run; profile without --deadline, or each run's plan", param="deadline_s")
    if deadline_s is not None and deadline_s <= turn_time:
        raise InputError(f"deadline {deadline_s:g} s: the route's turns in place alone take {turn_time:.3f} s", param="deadline_s")
    k = 0
    for i, x in enumerate(legs):
        if isinstance(x, RouteRun):
            path = x.path(tmap, transition_m=transition_m, source=f"route run {k}")
            pb = ProfileProblem(path, vehicle, terrains=terr, objective=obj, deadline_s=None if deadline_s is None else deadline_s - turn_time,  # type: ignore[arg-type]
                                v_start=v0 if x is runs[0] else 0.0, v_end=v1 if x is runs[-1] else 0.0, **st)
            res = solve_profile(pb, with_min_time=with_min_time)
            if not res.success:
                return RouteProfile(route, obj, tuple(out), tuple(rev), res.status_text, f"run {k} ({path.length:.2f} m from ({x.segments[0].start[0]:.2f}, "
                                    f"{x.segments[0].start[1]:.2f})): {res.message}")
            out.append(res)
            rev.append(x.reverse)
            k += 1
        else:
            out.append(turned[i])
            rev.append(False)
    return RouteProfile(route, obj, tuple(out), tuple(rev))


def profile_routes(report: dict[str, Any], vehicle: P.Vehicle, tmap: Any, progress: Any = None, robot: Any = None) -> None:
    """``plan --compare``: add ``"profiled"`` to each route of ``report["routes"]``, in place.

    Minimum time for the time route, minimum energy for the others, rest to rest; the
    profiled differences go to ``report["difference"]``. Two routes are profiled at once
    (the second in a thread of its own; the results are those of one after the other).

    Parameters
    ----------
    report : dict
        The plan report (changed in place).
    vehicle : Vehicle
    tmap : TerrainMap
    progress : callable (str), optional
    robot : RobotModel, optional
        The calibrated robot the routes were planned with: each run optimised with its
        smooth effects, each turn evaluated with every effect.

    Returns
    -------
    None
    """
    from .calibrated_map import robot_profile_settings
    from .route import Route

    routes = report.get("routes") or {}
    jobs = [(name, rep) for name, rep in routes.items() if isinstance(rep, dict) and rep.get("status") == PlanStatus.OK]

    def one(name: str, rep: dict[str, Any]) -> None:
        try:
            prof = profile_route(Route.from_dict(rep, source=f"the {name} route"), vehicle, tmap=tmap, objective="time" if name == "time" else "energy",
                                 settings=robot_profile_settings(robot), robot=robot)
            rep["profiled"] = prof.to_dict(legs=False)
        except InputError as e:  # a segment kind the profile cannot read: say so, keep the plan
            rep["profiled"] = {"status": ProfileStatus.NOT_PROFILED, "message": str(e)}

    for name, _rep in jobs:
        if progress:
            progress(f"profiling the {name} route (minimum {'time' if name == 'time' else 'energy'}, rest to rest)")
    if len(jobs) == 2 and threading.current_thread() is threading.main_thread():
        # the second route in a thread of its own beside this one: CasADi releases the GIL
        # while Ipopt works and each thread has its own solvers, so on two cores the two
        # profiles take about as long as the longer one; the results are the same
        errors: list[BaseException] = []

        def work() -> None:
            try:
                one(*jobs[1])
            except BaseException as e:  # noqa: BLE001  (re-raised below, in this thread)
                errors.append(e)

        worker = threading.Thread(target=work, name=f"profile the {jobs[1][0]} route", daemon=True)
        worker.start()
        try:
            one(*jobs[0])
            worker.join()
        except BaseException:  # Ctrl-C (or an error) here: stop the other solve at its next iteration
            _CANCEL.set()
            worker.join()
            _CANCEL.clear()
            raise
        if errors:
            raise errors[0]
    else:
        for job in jobs:
            one(*job)
    e, t = (routes.get("energy") or {}).get("profiled", {}), (routes.get("time") or {}).get("profiled", {})
    if e.get("status") == ProfileStatus.OK and t.get("status") == ProfileStatus.OK and isinstance(report.get("difference"), dict):
        report["difference"]["profiled"] = {"energy_saved_j": t["energy_j"] - e["energy_j"],
                                            "energy_saved_pct": 100.0 * (t["energy_j"] - e["energy_j"]) / t["energy_j"],
                                            "time_saved_s": e["time_s"] - t["time_s"]}


def profiled_text(prof: Mapping[str, Any]) -> str:
    """One text line for a route's ``profiled`` figures.

    Parameters
    ----------
    prof : mapping
        ``profile_route``'s result.

    Returns
    -------
    str
    """
    if prof.get("status") != ProfileStatus.OK:
        return f"  profiled: {prof.get('status')}: {prof.get('message', '')}"
    pk = {k: ("-" if v is None else f"{v:.1f}") for k, v in prof["peak_power_w"].items()}
    return (f"  profiled (minimum {prof['objective']}, rest to rest): time {prof['time_s']:.2f} s, energy {prof['energy_j']:.1f} J, "
            f"peak power left {pk['left']} W, right {pk['right']} W")


__all__ = [
    "OBJECTIVES",
    "path_of_plan",
    "plan_scenario_route",
    "RouteProfile",
    "profile_route",
    "profile_routes",
    "profiled_text",
    "VERIFY_TOL_PCT",
    "ProfileProblem",
    "ProfileResult",
    "ActiveRange",
    "NodeData",
    "node_data",
    "solve_profile",
    "solve_min_energy_at_time",
    "verify",
]
