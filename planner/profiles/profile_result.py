"""A solved velocity profile: ``ProfileResult`` (status, totals, node and evaluation arrays,
active limits, where the energy goes) and its JSON, read from the NLP's solution."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from skidsteer.model import kinematics as K
from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.limits import Violation, limits_of, roles_from_speeds
from skidsteer.model.status import ProfileStatus

from ..routes.ground_path import GroundPath
from .profile_nlp import _NLP
from .profile_problem import NodeData, ProfileProblem, _interleave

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

    @property
    def left(self) -> PW.MotorState:
        """The left motor at the evaluation points, arrays (3(N-1),) (a solved profile)."""
        return _motor_state(self.arrays, "l", self.problem.vehicle)

    @property
    def right(self) -> PW.MotorState:
        """The right motor at the evaluation points, arrays (3(N-1),) (a solved profile)."""
        return _motor_state(self.arrays, "r", self.problem.vehicle)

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
                "time_cost_W": self.problem.weight_w,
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


def _motor_state(a: Mapping[str, np.ndarray], k: str, vehicle: P.Vehicle) -> PW.MotorState:
    """One motor's state (``k``: ``"l"``, ``"r"``) from a profile's evaluation arrays."""
    w = a[f"omega_{k}"]
    return PW.MotorState(tau=a[f"tau_{k}"], omega=w, i=a[f"i_{k}"], U=a[f"u_{k}"], E=PW.back_emf(w, vehicle),
                         P=a[f"P_{k}"], P_m=a[f"P_{k}"] - a[f"Pe_{k}"], P_e=a[f"Pe_{k}"])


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
    lims = limits_of(pb.vehicle)
    out: list[ActiveRange] = []
    roles = dict(zip(("left", "right"), roles_from_speeds(arr["omega_l"], arr["omega_r"])))

    def near(x: np.ndarray, lim: float) -> np.ndarray:
        return (np.abs(x - lim) <= rtol * max(abs(lim), 1.0)) if math.isfinite(lim) else np.zeros(x.shape, bool)

    for motor, side in (("left", "l"), ("right", "r")):
        st = _motor_state(arr, side, pb.vehicle)
        for x in lims.per_motor:
            mask = near(x.required(st), x.limit)
            for a, b, c in _ranges(mask, eval_s):
                rs = roles[motor][mask]
                role = str(rs[0]) if rs.size and rs[0] else None
                out.append(ActiveRange(x.quantity, motor, role, a, b, c))
    if lims.total.binding:  # what the NLP's total-power rows bound
        for a, b, c in _ranges(near(lims.total.required(arr["P_l"], arr["P_r"]), lims.total.limit), eval_s):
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


__all__ = ["ActiveRange", "ProfileResult"]
