"""Velocity profiles along a path with CasADi and Ipopt: minimum time, minimum energy,
a weighted sum, and minimum energy under a deadline.

Formulation (spatial, over arc length). The decision variables are the speeds ``v_i`` [m/s]
at ``N`` nodes ``s_i`` (``b_i = v_i^2`` is the usual TOPP variable; here ``v`` is used
directly because the motor power is linear in the wheel speeds). Between nodes the
acceleration is constant, ``a_k = (v_{k+1}^2 - v_k^2) / (2 ds_k)``, so the interval takes
``dt_k = 2 ds_k / (v_k + v_{k+1})`` and the wheel speeds change linearly in time:
``domega_k = (omega_{k+1} - omega_k) / dt_k`` (this includes the change of commanded
curvature along the path, not only the linear acceleration).

Every interval is evaluated at both of its ends (node k and node k+1, with the interval's
wheel accelerations), through the model: wheel speeds from the commanded curvature
(``kinematics.wheel_speeds_from_curvature``), torques ``M domega + tau_Res + G`` with the mass
matrix of eq (7), and current, voltage and power from ``skidsteer.model.power``, all with
CasADi inputs. The resistance torque of each node is computed once, numerically, with the
exact model: it depends on the commanded curvature and the direction of travel, not on the
speed (rate-independent friction), so it is a constant of the NLP, not an approximation.
On constant-curvature pieces the power is affine in the speed within an interval, so limits
met at both ends are met everywhere in between.

Constraints: each motor's power ``P <= P_max`` (left and right separately; ``|P| <= P_max``
for a drive that recovers power), ``|i| <= i_max``, ``|U| <= U_max`` (back-EMF included),
wheel speeds ``|omega| <= v_max / r``, acceleration bounds, start and end speeds, the whole
vehicle's ``sigma(P_l) + sigma(P_r) <= P_total_max``, and a deadline on the total time.

Energy: ``E = sum_k dt_k (sigma(P) at both ends) / 2`` per motor (trapezoid in time, exact
for the affine power of a constant-curvature interval that does not change sign). ``sigma``
is handled exactly by an epigraph: slacks ``0 <= e <= P_max``, ``e >= P``; minimising
``sum dt e`` drives ``e`` to ``max(P, 0)``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import kinematics as K
from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.limits import Violation

from .paths import Path, PathGrid

Objective = Literal["time", "energy", "weighted"]
OBJECTIVES = ("time", "energy", "weighted")


@dataclass(frozen=True)
class ProfileProblem:
    """One velocity-profile problem.

    Attributes
    ----------
    path : Path or PathGrid
        The path; a ``Path`` is sampled at ``nodes`` nodes (default from its length).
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

    path: Path | PathGrid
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

    def validated(self) -> "ProfileProblem":
        if self.objective not in OBJECTIVES:
            raise InputError(f"--objective {self.objective!r}: choose one of {', '.join(OBJECTIVES)}")
        for name, val in (("--v-start", self.v_start), ("--v-end", self.v_end)):
            if not (math.isfinite(val) and val >= 0):
                raise InputError(f"{name} {val}: must be a finite speed >= 0 m/s")
        for name, val in (("--accel-max", self.accel_max), ("--decel-max", self.decel_max), ("--v-cap", self.v_cap)):
            if math.isnan(val) or val <= 0:
                raise InputError(f"{name} {val}: must be > 0")
        if self.deadline_s is not None and not (math.isfinite(self.deadline_s) and self.deadline_s > 0):
            raise InputError(f"--deadline {self.deadline_s}: must be a positive number of seconds")
        if not (math.isfinite(self.time_cost_W) and self.time_cost_W >= 0):
            raise InputError(f"--time-cost {self.time_cost_W}: must be >= 0 W")
        if self.nodes is not None and (int(self.nodes) != self.nodes or self.nodes < 3):
            raise InputError(f"--nodes {self.nodes}: need an integer >= 3")
        return self

    def grid(self) -> PathGrid:
        if isinstance(self.path, PathGrid):
            return self.path
        return self.path.grid(self.nodes or self.path.default_nodes())

    def terrain(self, name: str) -> P.Terrain:
        if self.terrains and name in self.terrains:
            return self.terrains[name]
        return P.terrain(name)


@dataclass(frozen=True)
class NodeData:
    """Per-node constants of the NLP (arrays (N,), SI; ``ds`` (N-1,))."""

    s: np.ndarray
    ds: np.ndarray
    curvature: np.ndarray  # geometric [1/m]
    curvature_cmd: np.ndarray  # commanded, alpha * curvature [1/m]
    pitch: np.ndarray
    terrain: tuple[str, ...]
    res_l: np.ndarray  # resistance + gravity torque at the wheel for forward travel [N m]
    res_r: np.ndarray
    m_a: np.ndarray  # mass-matrix diagonal [kg m^2]
    m_b: np.ndarray  # off-diagonal
    v_wheel_cap: np.ndarray  # linear speed at which a wheel reaches omega_max [m/s]


def node_data(problem: ProfileProblem, grid: PathGrid | None = None) -> NodeData:
    """Evaluate the model once per node (exact resistance torques, mass matrix)."""
    g = grid or problem.grid()
    veh = problem.vehicle
    n = g.n
    alpha = np.empty(n)
    res_l, res_r = np.empty(n), np.empty(n)
    m_a, m_b = np.empty(n), np.empty(n)
    names = np.array(g.terrain)
    for name in dict.fromkeys(g.terrain):
        tr = problem.terrain(name)
        sel = names == name
        alpha[sel] = tr.alpha
        kc = tr.alpha * g.curvature[sel]
        # unit forward speed: the resistance is the same at every speed > 0 (rate independence)
        wl, wr = K.wheel_speeds_from_curvature(np.ones(kc.size), kc, veh.r, veh.B)
        rl, rr = D.resistance_torques(wl, wr, veh, tr, pitch=g.pitch[sel], law=problem.law)  # type: ignore[arg-type]
        gl, gr = D.gravity_torques(veh, g.pitch[sel])
        res_l[sel], res_r[sel] = rl + gl, rr + gr
        M = D.mass_matrix(veh, tr.alpha)
        m_a[sel], m_b[sel] = M[0, 0], M[0, 1]
    kc = alpha * g.curvature
    wl1, wr1 = K.wheel_speeds_from_curvature(np.ones(n), kc, veh.r, veh.B)
    with np.errstate(divide="ignore"):
        cap = veh.omega_max / np.maximum(np.abs(wl1), np.abs(wr1))
    return NodeData(g.s, np.diff(g.s), g.curvature, kc, g.pitch, g.terrain, res_l, res_r, m_a, m_b, cap)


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


_CACHE: dict[tuple, _NLP] = {}

_IPOPT_BASE = {
    "print_level": 0,
    "sb": "yes",
    "max_iter": 3000,
    "tol": 1e-8,
    "acceptable_tol": 1e-6,
    "mu_strategy": "adaptive",
    "adaptive_mu_globalization": "never-monotone-mode",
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


def _build(n: int, slacks: bool, regen: bool, vehicle: P.Vehicle, warm: bool, deadline: bool) -> _NLP:
    import casadi as ca

    # rows for infinite limits are left out (they only cost Ipopt time)
    key = (n, slacks, regen, warm, deadline, vehicle)
    if key in _CACHE:
        return _CACHE[key]
    t0 = time.perf_counter()
    m = n - 1  # intervals
    v = ca.SX.sym("v", n)
    ne = 2 * m  # evaluations: 2k at node k, 2k+1 at node k+1 (both with interval k)
    e_l = ca.SX.sym("e_l", ne) if slacks else None
    e_r = ca.SX.sym("e_r", ne) if slacks else None
    kc = ca.SX.sym("kc", n)
    res_l, res_r = ca.SX.sym("res_l", n), ca.SX.sym("res_r", n)
    m_a, m_b = ca.SX.sym("m_a", n), ca.SX.sym("m_b", n)
    ds = ca.SX.sym("ds", m)
    w = ca.SX.sym("w", 4)  # weight of T, weight of E, T_ref, E_ref
    p = ca.vertcat(kc, res_l, res_r, m_a, m_b, ds, w)

    v0, v1 = v[:-1], v[1:]
    # node wheel speeds by the model's kinematics (commanded curvature)
    wl, wr = K.wheel_speeds_from_curvature(v, kc, vehicle.r, vehicle.B)
    vsum = v0 + v1
    dt = 2 * ds / vsum
    # wheel accelerations of each interval: (omega_{k+1} - omega_k) / dt_k
    dwl = (wl[1:] - wl[:-1]) * vsum / (2 * ds)
    dwr = (wr[1:] - wr[:-1]) * vsum / (2 * ds)
    acc = (v1 * v1 - v0 * v0) / (2 * ds)

    def at_ends(x_node):  # (n,) node values -> (2m,) values at the evaluations
        return ca.vec(ca.horzcat(x_node[:-1], x_node[1:]).T)

    def rep(x_int):  # (m,) interval values -> (2m,)
        return ca.vec(ca.horzcat(x_int, x_int).T)

    Wl, Wr = at_ends(wl), at_ends(wr)
    Al, Ar = rep(dwl), rep(dwr)
    Ma, Mb = at_ends(m_a), at_ends(m_b)
    tau_l = Ma * Al + Mb * Ar + at_ends(res_l)
    tau_r = Mb * Al + Ma * Ar + at_ends(res_r)
    st_l = PW.motor_state(tau_l, Wl, vehicle)
    st_r = PW.motor_state(tau_r, Wr, vehicle)
    T = ca.sum1(dt)
    DT = rep(dt)
    if regen:
        E = ca.sum1(DT * (st_l.P + st_r.P)) / 2
    elif slacks:
        E = ca.sum1(DT * (e_l + e_r)) / 2
    else:
        E = ca.sum1(DT * (PW.sigma(st_l.P) + PW.sigma(st_r.P))) / 2  # reported only, never optimised
    J = w[0] * T / w[2] + w[1] * E / w[3]

    g_parts: list[Any] = []
    blocks: list[tuple[str, str, int, int]] = []
    row = 0

    def add(q: str, motor: str, expr: Any) -> None:
        nonlocal row
        g_parts.append(expr)
        blocks.append((q, motor, row, expr.shape[0]))
        row += expr.shape[0]

    add("acceleration", "both", acc)
    if deadline:
        add("time", "both", T)
    if math.isfinite(vehicle.i_max):
        add("current", "left", st_l.i)
        add("current", "right", st_r.i)
    if math.isfinite(vehicle.U_max):
        add("voltage", "left", st_l.U)
        add("voltage", "right", st_r.U)
    if slacks:
        add("power-epigraph", "left", st_l.P - e_l)
        add("power-epigraph", "right", st_r.P - e_r)
        if vehicle.total_power_limit < 2 * vehicle.P_max:
            add("total-power", "both", e_l + e_r)
    else:
        add("power", "left", st_l.P)
        add("power", "right", st_r.P)
        if regen and math.isfinite(vehicle.total_power_limit):
            add("total-power", "both", st_l.P + st_r.P)
    x = ca.vertcat(v, e_l, e_r) if slacks else v
    g = ca.vertcat(*g_parts)
    opts = {"ipopt": dict(_IPOPT_BASE, **(_IPOPT_WARM if warm else {})), "print_time": False, "error_on_fail": False}
    solver = ca.nlpsol("profile", "ipopt", {"x": x, "p": p, "f": J, "g": g}, opts)
    outputs = ca.Function(
        "profile_out",
        [x, p],
        [T, E, dt, acc, Wl, Wr, Al, Ar, tau_l, tau_r, st_l.i, st_r.i, st_l.U, st_r.U, st_l.P, st_r.P, st_l.P_e, st_r.P_e, g],
        ["x", "p"],
        ["T", "E", "dt", "acc", "wl", "wr", "dwl", "dwr", "tau_l", "tau_r", "i_l", "i_r", "u_l", "u_r", "P_l", "P_r", "Pe_l", "Pe_r", "g"],
    )
    nlp = _NLP(n, slacks, regen, solver, outputs, blocks, int(x.shape[0]), int(g.shape[0]), time.perf_counter() - t0)
    _CACHE[key] = nlp
    return nlp


def _bounds(nlp: _NLP, nd: NodeData, pb: ProfileProblem, deadline: float | None) -> tuple[np.ndarray, ...]:
    veh = pb.vehicle
    n = nlp.n
    inf = math.inf
    vub = np.minimum(nd.v_wheel_cap, pb.v_cap)
    vlb = np.full(n, 1e-4)  # interior nodes move (a stop inside the path is never optimal)
    vlb[0] = vub[0] = pb.v_start
    vlb[-1] = vub[-1] = pb.v_end
    lbx, ubx = [vlb], [vub]
    if nlp.slacks:
        ne = 2 * (n - 1)
        lbx += [np.zeros(2 * ne)]
        ubx += [np.full(2 * ne, veh.P_max)]
    lbg, ubg = [], []
    for q, _motor, _start, length in nlp.blocks:
        lo, hi = {
            "acceleration": (-pb.decel_max, pb.accel_max),
            "time": (-inf, inf if deadline is None else deadline),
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
    return np.concatenate([nd.curvature_cmd, nd.res_l, nd.res_r, nd.m_a, nd.m_b, nd.ds, np.asarray(weights, float)])


# ---------------------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class ActiveRange:
    """A limit that is active (met with equality) over a range of arc length."""

    constraint: str  # power, current, voltage, speed, acceleration, deceleration, total-power, time
    motor: str  # left / right / both
    role: str | None  # inner / outer
    s_from: float
    s_to: float
    samples: int

    def to_dict(self) -> dict[str, Any]:
        return {"constraint": self.constraint, "motor": self.motor, "role": self.role, "from_s_m": self.s_from, "to_s_m": self.s_to, "samples": self.samples}


@dataclass(frozen=True)
class ProfileResult:
    """A solved (or failed) profile.

    Node arrays have shape (N,), interval arrays (N-1,), evaluation arrays (2(N-1),):
    evaluation 2k is node k and 2k+1 node k+1, both with interval k's acceleration.

    Attributes
    ----------
    status : str
        ``optimal``, ``acceptable``, ``infeasible`` or ``failed: <Ipopt status>``.
    success : bool
    objective : str
    total_time_s, total_energy_J : float
    s, v, t : ndarray (N,)
        Arc length [m], speed [m/s], time [s] at the nodes.
    a : ndarray (N-1,)
        Linear acceleration of each interval [m/s^2].
    eval_s, eval_node : ndarray (2(N-1),)
    omega_l, omega_r, tau_l, tau_r, i_l, i_r, u_l, u_r, P_l, P_r : ndarray (2(N-1),)
        Per-motor wheel speed [rad/s], torque [N m], current [A], voltage [V], power [W].
    active : tuple of ActiveRange
    violations : tuple of Violation
        For an infeasible problem: what makes it infeasible and where (``at`` = arc length).
    message : str
    solve_time_s : float
        Wall time of the Ipopt call(s) [s] (for energy/weighted objectives including the
        minimum-time solve that checks the deadline and scales the objective;
        ``main_solve_time_s`` without it); ``iterations`` the iteration count.
    """

    status: str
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

    def __getattr__(self, name: str) -> Any:  # omega_l, tau_l, P_l, ... from ``arrays``
        arrays = object.__getattribute__(self, "arrays")
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def n(self) -> int:
        return int(self.s.size)

    def wheel_speeds(self) -> tuple[np.ndarray, np.ndarray]:
        """Node wheel speeds [rad/s] (N,)."""
        wl, wr = K.wheel_speeds_from_curvature(self.v, self.nodes.curvature_cmd, self.problem.vehicle.r, self.problem.vehicle.B)
        return np.asarray(wl), np.asarray(wr)

    def to_dict(self, samples: bool = True) -> dict[str, Any]:
        d: dict[str, Any] = {
            "kind": "skidsteer-profile",
            "status": self.status,
            "success": self.success,
            "objective": self.objective,
            "total_time_s": self.total_time_s,
            "total_energy_J": self.total_energy_J,
            "deadline_s": self.deadline_s,
            "min_time_s": self.min_time_s,
            "nodes": self.n or len(self.nodes.s),
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "iterations": self.iterations,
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
        if isinstance(self.problem.path, Path):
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
            d["samples"] = {"s_m": self.eval_s, "node": self.eval_node} | {
                k: self.arrays[k] for k in ("omega_l", "omega_r", "tau_l", "tau_r", "i_l", "i_r", "u_l", "u_r", "P_l", "P_r")
            }
        return d


def _sigma(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


def _ranges(mask: np.ndarray, s: np.ndarray) -> list[tuple[float, float, int]]:
    out = []
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return out
    splits = np.flatnonzero(np.diff(idx) > 2) + 1  # evaluations come in pairs per interval
    for run in np.split(idx, splits):
        out.append((float(s[run[0]]), float(s[run[-1]]), int(run.size)))
    return out


def _active(arr: Mapping[str, np.ndarray], nd: NodeData, pb: ProfileProblem, v: np.ndarray, eval_s: np.ndarray, rtol: float = 1e-4) -> tuple[ActiveRange, ...]:
    veh = pb.vehicle
    out: list[ActiveRange] = []
    roles = {}
    wl, wr = arr["omega_l"], arr["omega_r"]
    roles["left"] = np.where(np.abs(wr) > np.abs(wl), "inner", np.where(np.abs(wr) < np.abs(wl), "outer", ""))
    roles["right"] = np.where(np.abs(wr) > np.abs(wl), "outer", np.where(np.abs(wr) < np.abs(wl), "inner", ""))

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
    tot = _sigma(arr["P_l"]) + _sigma(arr["P_r"])
    if veh.total_power_limit < 2 * veh.P_max:
        for a, b, c in _ranges(near(tot, veh.total_power_limit), eval_s):
            out.append(ActiveRange("total-power", "both", None, a, b, c))
    acc = arr["acc"]
    s_int = np.repeat(np.arange(acc.size), 2)
    for q, lim, sign in (("acceleration", pb.accel_max, 1.0), ("deceleration", pb.decel_max, -1.0)):
        m = near(sign * acc, lim)
        for a, b, c in _ranges(np.repeat(m, 2), eval_s):
            out.append(ActiveRange(q, "both", None, a, b, c // 2))
    if math.isfinite(pb.v_cap):
        for a, b, c in _ranges(np.repeat(near(v, pb.v_cap), 1), nd.s):
            out.append(ActiveRange("v-cap", "both", None, a, b, c))
    del s_int
    return tuple(out)


def _energy_parts(arr: Mapping[str, np.ndarray], nd: NodeData, veh: P.Vehicle, node: np.ndarray) -> dict[str, float]:
    """Where the drawn energy goes [J]: copper losses, work against resistance, inertia
    (kinetic energy put in), grade, and power generated but discarded (sigma)."""
    DT = np.repeat(arr["dt"], 2) / 2.0  # trapezoid weights of the evaluations
    out = {"drawn": 0.0, "copper": 0.0, "resistance": 0.0, "inertia": 0.0, "discarded_generation": 0.0}
    for side, res, M1, M2 in (("l", nd.res_l, nd.m_a, nd.m_b), ("r", nd.res_r, nd.m_b, nd.m_a)):
        w = arr[f"omega_{side}"]
        Pm = arr[f"P_{side}"] - arr[f"Pe_{side}"]
        tau_res = res[node]
        inert = arr[f"tau_{side}"] - tau_res
        out["drawn"] += float(np.sum(DT * (arr[f"P_{side}"] if veh.recover_regen else _sigma(arr[f"P_{side}"]))))
        out["copper"] += float(np.sum(DT * arr[f"Pe_{side}"]))
        out["resistance"] += float(np.sum(DT * PW.mechanical_power(tau_res, w, veh)))
        out["inertia"] += float(np.sum(DT * PW.mechanical_power(inert, w, veh)))
        if not veh.recover_regen:
            out["discarded_generation"] += float(np.sum(DT * (_sigma(arr[f"P_{side}"]) - arr[f"P_{side}"])))
        del Pm, M1, M2
    return out


def _finish(nlp: _NLP, x: np.ndarray, p: np.ndarray, nd: NodeData, pb: ProfileProblem, status: str, success: bool, **kw: Any) -> ProfileResult:
    out = nlp.outputs(x=x, p=p)
    arr = {k: np.asarray(out[k]).ravel() for k in out.keys()}
    n = nlp.n
    v = np.asarray(x[:n]).ravel()
    node = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1).ravel()
    eval_s = nd.s[node]
    t = np.concatenate([[0.0], np.cumsum(arr["dt"])])
    named = {
        "omega_l": arr["wl"], "omega_r": arr["wr"], "dwl": arr["dwl"], "dwr": arr["dwr"],
        "tau_l": arr["tau_l"], "tau_r": arr["tau_r"], "i_l": arr["i_l"], "i_r": arr["i_r"],
        "u_l": arr["u_l"], "u_r": arr["u_r"], "P_l": arr["P_l"], "P_r": arr["P_r"],
        "Pe_l": arr["Pe_l"], "Pe_r": arr["Pe_r"], "dt": arr["dt"], "acc": arr["acc"],
    }
    parts = _energy_parts(named, nd, pb.vehicle, node)
    E = parts["drawn"]
    active = _active(named, nd, pb, v, eval_s) if success else ()
    return ProfileResult(
        status=status, success=success, objective=pb.objective, problem=pb, nodes=nd,
        total_time_s=float(arr["T"][0]), total_energy_J=E, s=nd.s, v=v, t=t, a=arr["acc"],
        eval_s=eval_s, eval_node=node, arrays=named, active=active, energy_parts=parts, **kw,
    )


# ---------------------------------------------------------------------------------------
# diagnosis


def _static_violations(nd: NodeData, pb: ProfileProblem) -> list[Violation]:
    """Limits broken at a node even as the speed goes to zero (current, copper power,
    ``R_e i`` voltage): the path cannot be followed at any speed there."""
    veh = pb.vehicle
    out = []
    for motor, res in (("left", nd.res_l), ("right", nd.res_r)):
        i = np.abs(PW.current(res, veh))
        P0 = PW.motor_power(res, 0.0 * res, veh)
        U0 = np.abs(PW.voltage(res, 0.0 * res, veh))
        for q, x, lim, unit in (("current", i, veh.i_max, "A"), ("power", P0, veh.P_max, "W"), ("voltage", U0, veh.U_max, "V")):
            if math.isfinite(lim) and np.any(x > lim):
                k = int(np.argmax(x))
                out.append(Violation(motor, q, float(x[k]), float(lim), float(nd.s[k]), None, unit))
    return out


def _steady_caps(nd: NodeData, pb: ProfileProblem) -> tuple[np.ndarray, list[str]]:
    """Highest steady speed at each node (no acceleration) and the limit that sets it.

    At a fixed curvature the torque is fixed, so power and voltage are affine in the speed:
    ``q(v) = q(0) + (q(1) - q(0)) v`` (vectorised form of ``check._affine_set``'s upper end).
    """
    veh = pb.vehicle
    cap = np.minimum(nd.v_wheel_cap, pb.v_cap)
    why = np.array(["wheel speed"] * cap.size, dtype=object)
    for motor, res, sgn in (("left", nd.res_l, -1.0), ("right", nd.res_r, 1.0)):
        w1 = (1.0 + sgn * nd.curvature_cmd * veh.B / 2.0) / veh.r  # wheel speed at 1 m/s
        for q, q0, q1, hi in (
            ("power", PW.motor_power(res, 0 * w1, veh), PW.motor_power(res, w1, veh), veh.P_max),
            ("voltage", PW.voltage(res, 0 * w1, veh), PW.voltage(res, w1, veh), veh.U_max),
            ("voltage", -PW.voltage(res, 0 * w1, veh), -PW.voltage(res, w1, veh), veh.U_max),
        ):
            if not math.isfinite(hi):
                continue
            slope = q1 - q0
            with np.errstate(divide="ignore", invalid="ignore"):
                b = np.where(slope > 0, (hi - q0) / np.where(slope > 0, slope, 1.0), np.where(q0 <= hi, np.inf, 0.0))
            lower = b < cap
            cap = np.where(lower, b, cap)
            why[lower] = f"{motor} {q}"
    return np.maximum(cap, 0.0), list(why)


def _initial_guess(nd: NodeData, pb: ProfileProblem) -> np.ndarray:
    cap, _ = _steady_caps(nd, pb)
    v = 0.9 * np.maximum(cap, 1e-3)
    acc = min(pb.accel_max, 0.5)
    dec = min(pb.decel_max, 0.5)
    v[0], v[-1] = pb.v_start, pb.v_end
    for k in range(1, v.size):  # forward pass
        v[k] = min(v[k], math.sqrt(v[k - 1] ** 2 + 2 * acc * nd.ds[k - 1]))
    for k in range(v.size - 2, -1, -1):  # backward pass
        v[k] = min(v[k], math.sqrt(v[k + 1] ** 2 + 2 * dec * nd.ds[k]))
    v[0], v[-1] = pb.v_start, pb.v_end
    v[1:-1] = np.maximum(v[1:-1], 2e-3)
    return v


def _diagnose(nlp: _NLP, x: np.ndarray, p: np.ndarray, nd: NodeData, pb: ProfileProblem, lbg: np.ndarray, ubg: np.ndarray) -> list[Violation]:
    """The constraint violated most (relative to its limit) at Ipopt's last iterate."""
    g = np.asarray(nlp.outputs(x=x, p=p)["g"]).ravel()
    n = nlp.n
    node = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1).ravel()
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
            else:
                at = float(nd.s[node[k]])
                name = "power" if q == "power-epigraph" else q
                if q == "power-epigraph":
                    req = float(gv[k]) + pb.vehicle.P_max
                    lim = pb.vehicle.P_max
            best = (rel[k], Violation(motor, name, req, lim, at, None, ""))
    return [best[1]] if best else []


# ---------------------------------------------------------------------------------------
# solving


def _solve_once(pb: ProfileProblem, nd: NodeData, objective: str, deadline: float | None, warm: ProfileResult | None, refs: tuple[float, float]) -> ProfileResult:
    veh = pb.vehicle
    uses_energy = objective in ("energy", "weighted")
    slacks = (not veh.recover_regen) and (uses_energy or veh.total_power_limit < 2 * veh.P_max)
    n = nd.s.size
    key = (n, slacks, veh.recover_regen, deadline is not None)
    use_warm = warm is not None and warm.warm.get("key") == key
    nlp = _build(n, slacks, veh.recover_regen, veh, warm=use_warm, deadline=deadline is not None)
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
        v0 = _initial_guess(nd, pb)
        if slacks:
            pre = nlp.outputs(x=np.concatenate([v0, np.zeros(nlp.n_x - n)]), p=p)
            el = np.clip(np.asarray(pre["P_l"]).ravel(), 0, veh.P_max)
            er = np.clip(np.asarray(pre["P_r"]).ravel(), 0, veh.P_max)
            args["x0"] = np.concatenate([v0, el, er])
        else:
            args["x0"] = v0
    t0 = time.perf_counter()
    sol = nlp.solver(**args)
    solve_s = time.perf_counter() - t0
    stats = nlp.solver.stats()
    rs = str(stats.get("return_status", "unknown"))
    x = np.asarray(sol["x"]).ravel()
    warm_data = {"key": key, "x": x, "lam_x": np.asarray(sol["lam_x"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel()}
    common = dict(solve_time_s=solve_s, build_time_s=nlp.build_s, iterations=int(stats.get("iter_count", 0)), warm=warm_data, deadline_s=deadline)
    if rs in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        status = "optimal" if rs == "Solve_Succeeded" else "acceptable"
        return _finish(nlp, x, p, nd, pb, status, True, message=rs, **common)
    viol = _diagnose(nlp, x, p, nd, pb, lbg, ubg)
    if rs in ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility"):
        msg = "infeasible: " + (_describe(viol[0]) if viol else "Ipopt found no feasible point") + f" (Ipopt: {rs})"
        return replace(_finish(nlp, x, p, nd, pb, "infeasible", False, message=msg, **common), violations=tuple(viol))
    msg = f"solver did not converge (Ipopt: {rs})" + (f"; worst constraint at the last iterate: {_describe(viol[0])}" if viol else "")
    return replace(_finish(nlp, x, p, nd, pb, f"failed: {rs}", False, message=msg, **common), violations=tuple(viol))


def _describe(v: Violation) -> str:
    unit = {"power": "W", "current": "A", "voltage": "V", "acceleration": "m/s^2", "deceleration": "m/s^2", "time": "s", "total-power": "W", "speed": "m/s"}.get(v.quantity, "")
    who = "" if v.motor == "both" else f"{v.motor} motor "
    return f"{who}{v.quantity} needs {v.required:.4g} {unit} > limit {v.limit:.4g} {unit} at s = {v.at:.3f} m"


def _infeasible(pb: ProfileProblem, nd: NodeData, viol: list[Violation], why: str) -> ProfileResult:
    return ProfileResult(status="infeasible", success=False, objective=pb.objective, problem=pb, nodes=nd,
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


def solve_profile(problem: ProfileProblem, *, warm: ProfileResult | None = None, with_min_time: bool = False) -> ProfileResult:
    """Solve a velocity-profile problem.

    Returns a :class:`ProfileResult` whose ``status`` says what happened; an infeasible
    problem names the limit and the place (no exception). A deadline shorter than the
    minimum time raises :class:`InputError` with the minimum time.

    ``warm``: a previous result on a path with the same node count, whose solution and
    multipliers start Ipopt (``warm_start_init_point``).

    ``with_min_time``: also solve for the minimum time first and report it (``min_time_s``)
    beside an energy or weighted profile. A deadline always does, to check it.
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
            raise InputError(f"--deadline {pb.deadline_s:g} s is shorter than the minimum time {min_time:.4f} s along this path")
    if pb.objective == "time":
        res = t_min_res or _solve_once(pb, nd, "time", None, warm, refs)
        if res.success:
            res = replace(res, min_time_s=res.total_time_s, deadline_s=pb.deadline_s)
        return res
    res = _solve_once(pb, nd, pb.objective, pb.deadline_s, warm, refs)
    extra = t_min_res.solve_time_s if t_min_res is not None else 0.0
    warm_data = dict(res.warm, pre=t_min_res)  # lets a later warm start skip the cold pre-solve
    return replace(res, min_time_s=min_time, solve_time_s=res.solve_time_s + extra, main_solve_time_s=res.solve_time_s,
                   iterations=res.iterations + (t_min_res.iterations if t_min_res else 0), warm=warm_data)


def _references(nd: NodeData, pb: ProfileProblem) -> tuple[float, float]:
    """Rough time [s] and energy [J] scales for the objective (from the initial guess)."""
    v = _initial_guess(nd, pb)
    T = float(np.sum(2 * nd.ds / np.maximum(v[:-1] + v[1:], 1e-3)))
    e_per_m = float(np.mean(np.abs(nd.res_l) + np.abs(nd.res_r))) / pb.vehicle.r / pb.vehicle.eta
    return max(T, 1e-3), max(e_per_m * float(nd.s[-1]), 1e-3)


def solve_min_energy_at_time(problem: ProfileProblem, deadline_s: float, *, warm: ProfileResult | None = None) -> ProfileResult:
    """Minimum energy with total time <= ``deadline_s`` (no minimum-time pre-solve: the
    caller, e.g. the Pareto sweep, has checked the deadline)."""
    pb = replace(problem, objective="energy", deadline_s=deadline_s).validated()
    nd = node_data(pb)
    pre = _prechecks(pb, nd)
    if pre is not None:
        return pre
    refs = (deadline_s, _references(nd, pb)[1])
    return _solve_once(pb, nd, "energy", deadline_s, warm, refs)


__all__ = [
    "OBJECTIVES",
    "ProfileProblem",
    "ProfileResult",
    "ActiveRange",
    "NodeData",
    "node_data",
    "solve_profile",
    "solve_min_energy_at_time",
]
