"""The velocity profile's NLP (CasADi, Ipopt): its assembly from one interval's model, its
bounds and its parameters.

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
(``feasibility_trajectory.path_wheel_accelerations``), through the model: wheel speeds from the commanded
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

import math
import threading
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import kinematics as K
from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.feasibility_trajectory import path_wheel_accelerations
from skidsteer.model.limits import Limits, limits_of

from .profile_problem import NodeData, ProfileProblem, _stop_nodes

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
    rows = [("acceleration", "both", acc)] + _limit_rows(limits_of(vehicle), slacks, (st_l, st_r), (e_l, e_r))
    blocks, at = [], 0
    for q, motor, expr in rows:
        blocks.append((q, motor, int(expr.shape[0]), at))
        at += int(expr.shape[0])
    g = ca.vertcat(*(r[2] for r in rows))
    lam_f, lam_k, lam_T = ca.SX.sym("lam_f"), ca.SX.sym("lam_k", at), ca.SX.sym("lam_T")

    jg, jr, jc = _nonzeros(ca.jacobian(g, z))
    jt, _, tc = _nonzeros(ca.jacobian(dt, z))
    hs, hr, hc = _nonzeros(ca.triu(ca.hessian(lam_f * f + ca.dot(lam_k, g) + lam_T * dt, z)[0]))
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


def _nonzeros(M: Any) -> tuple[Any, np.ndarray, np.ndarray]:
    """The nonzeros of a CasADi matrix and their (row, column)."""
    import casadi as ca

    sp = M.sparsity()
    r, c = sp.get_triplet()
    return ca.vertcat(*M.nonzeros()) if sp.nnz() else ca.SX(0, 1), np.asarray(r, np.intp), np.asarray(c, np.intp)


def _limit_rows(lims: Limits, slacks: bool, states: tuple[Any, Any], slack: tuple[Any, Any]) -> list[tuple[str, str, Any]]:
    """Each limit's NLP rows on one interval (CasADi), motor by motor: with the epigraph
    slacks, each motor's power enters as ``P - e <= 0`` with ``0 <= e <= P_max``."""
    rows = []
    for x in lims.nlp_order:
        for motor, st, e in zip(("left", "right"), states, slack):
            if slacks and x is lims.power:
                rows.append(("power-epigraph", motor, st.P - e))
            elif (expr := x.nlp_row(st)) is not None:
                rows.append((x.quantity, motor, expr))
    total = lims.total.nlp_row(*states, *slack)
    return rows + ([("total-power", "both", total)] if total is not None else [])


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


@dataclass(frozen=True)
class _Layout:
    """Where each interval's local rows and variables sit in the NLP of ``m`` intervals."""

    m: int
    blocks: list[tuple[str, str, int, int]]  # (quantity, motor, start row, length) of g
    g_row: np.ndarray  # (local rows, m): global row of each local row of each interval
    t_row: int | None  # the deadline's row
    n_g: int
    z_var: np.ndarray  # (n_z, m): global variable of each local variable of each interval
    n_x: int

    @property
    def order(self) -> np.ndarray:
        """The entry of ``[vec(G); T]`` (local rows interval by interval, then the deadline's
        sum of times) of each global row."""
        flat = self.g_row.ravel(order="F")
        order = np.full(self.n_g, flat.size, np.intp)  # the deadline's row: the entry after the local rows
        order[flat] = np.arange(flat.size)
        return order

    def g_of(self, G: Any, DT: Any) -> Any:
        """The constraints from the intervals' rows ``G`` and times ``DT`` (CasADi)."""
        import casadi as ca

        gv = ca.vertcat(ca.vec(G), ca.sum2(DT)) if self.t_row is not None else ca.vec(G)
        return gv[self.order.tolist()]

    def jacobian(self, it: _Interval, JN: Any, JT: Any) -> Any:
        """The constraints' Jacobian: every local nonzero to its (row, variable)."""
        import casadi as ca

        jr, jc = it.jac_rc
        rows_j = self.g_row[jr, :].ravel(order="F")  # per interval, its nonzeros in local order
        cols_j = self.z_var[jc, :].ravel(order="F")
        if self.t_row is not None:
            rows_j = np.concatenate([rows_j, np.full(it.dt_c.size * self.m, self.t_row)])
            cols_j = np.concatenate([cols_j, self.z_var[it.dt_c, :].ravel(order="F")])
        jsp, jwhere = _ccs(self.n_g, self.n_x, rows_j, cols_j)
        jn = ca.vertcat(ca.vec(JN), ca.vec(JT)) if self.t_row is not None else ca.vec(JN)
        return ca.MX(jsp, ca.mtimes(_gather(jsp.nnz(), jwhere), jn))

    def hessian(self, it: _Interval, Z: Any, PK: Any, w: Any, lam_f: Any, lam_g: Any) -> Any:
        """The Lagrangian's Hessian (upper triangle): local nonzeros summed into their places."""
        import casadi as ca

        lam_k = ca.reshape(lam_g[self.g_row.ravel(order="F").tolist()], it.n_rows, self.m)
        lam_T = lam_g[self.t_row] if self.t_row is not None else ca.MX(0)
        HN = it.hess.map(self.m, "serial")(Z, PK, w, lam_f, lam_k, lam_T)
        hr, hc = it.hess_rc
        a, b = self.z_var[hr, :].ravel(order="F"), self.z_var[hc, :].ravel(order="F")
        hsp, hwhere = _ccs(self.n_x, self.n_x, np.minimum(a, b), np.maximum(a, b))
        return ca.MX(hsp, ca.mtimes(_gather(hsp.nnz(), hwhere), ca.vec(HN)))


def _layout(it: _Interval, n: int, slacks: bool, deadline: bool) -> _Layout:
    """Global rows: each local block becomes a block of width * m rows (interval by interval,
    the order of NodeData's evaluation points), the deadline's row after the accelerations;
    global variables: the speeds, then the left and the right slacks."""
    m, ne = n - 1, 3 * (n - 1)
    blocks: list[tuple[str, str, int, int]] = []
    g_row = np.empty((it.n_rows, m), np.intp)
    row, t_row = 0, None
    for q, motor, width, at in it.blocks:
        blocks.append((q, motor, row, width * m))
        g_row[at:at + width] = row + np.arange(width * m).reshape(m, width).T
        row += width * m
        if q == "acceleration" and deadline:
            blocks.append(("time", "both", row, 1))
            t_row, row = row, row + 1
    k = np.arange(m)
    z_var = np.vstack([k, k + 1] + ([n + 3 * k + j for j in range(3)] + [n + ne + 3 * k + j for j in range(3)] if slacks else []))
    return _Layout(m, blocks, g_row, t_row, row, z_var, n + (2 * ne if slacks else 0))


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
    lay = _layout(it, n, slacks, deadline)
    x = ca.MX.sym("x", lay.n_x)
    p = ca.MX.sym("p", 6 * ne + m + 4)  # kc, dkc, res_l, res_r, m_a, m_b (ne each), ds (m), w (4): ``_params``
    Z = ca.vertcat(ca.reshape(x[:m], 1, m), ca.reshape(x[1:n], 1, m),
                   *([ca.reshape(x[n:n + ne], 3, m), ca.reshape(x[n + ne:], 3, m)] if slacks else []))
    PK = ca.vertcat(*(ca.reshape(p[i * ne:(i + 1) * ne], 3, m) for i in range(6)), ca.reshape(p[6 * ne:6 * ne + m], 1, m))
    w = p[6 * ne + m:]
    G, DT = it.g.map(m, "serial")(Z, PK)
    g = lay.g_of(G, DT)
    f = ca.sum2(it.f.map(m, "serial")(Z, PK, w))
    # gradient: each local entry added to its variable
    Fg_all, GR = it.grad.map(m, "serial")(Z, PK, w)
    grad = ca.mtimes(_gather(lay.n_x, lay.z_var.ravel(order="F")), ca.vec(GR))
    Gj, DTj, JN, JT = it.jac.map(m, "serial")(Z, PK)
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", lay.n_g)
    n_x, n_g = lay.n_x, lay.n_g
    opts = {"ipopt": dict(_IPOPT_BASE, **(_IPOPT_WARM if warm else {})), "print_time": False, "error_on_fail": False,
            "grad_f": ca.Function("nlp_grad_f", [x, p], [ca.sum2(Fg_all), grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("nlp_jac_g", [x, p], [lay.g_of(Gj, DTj), lay.jacobian(it, JN, JT)], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [lay.hessian(it, Z, PK, w, lam_f, lam_g)], ["x", "p", "lam_f", "lam_g"],
                                    ["triu_hess_gamma_x_x"])}
    keep = None
    if threading.current_thread() is not threading.main_thread():  # Ctrl-C reaches the main thread only: it cancels this one
        keep = opts["iteration_callback"] = _cancel_callback(n_x, n_g, 6 * ne + m + 4)
    solver = ca.nlpsol("profile", "ipopt", {"x": x, "p": p, "f": f, "g": g}, opts)
    o = dict(zip(_OUT, (ca.vec(y) for y in it.out.map(m, "serial")(Z, PK))))
    T, E = ca.sum1(o["dt"]), ca.sum1(o["E"])
    out_names = ["T", "E", "dt", "acc", "v_eval", "wl", "wr", "dwl", "dwr", "tau_l", "tau_r", "i_l", "i_r", "u_l", "u_r", "P_l", "P_r", "Pe_l", "Pe_r", "wt", "g"]
    outputs = ca.Function("profile_out", [x, p], [T, E] + [o[k] for k in out_names[2:-1]] + [g], ["x", "p"], out_names)
    nlp = _NLP(n, slacks, regen, solver, outputs, lay.blocks, n_x, n_g, time.perf_counter() - t0, keep)
    _CACHE[key] = nlp
    return nlp


def _bounds(nlp: _NLP, nd: NodeData, pb: ProfileProblem, deadline: float | None) -> tuple[np.ndarray, ...]:
    lims = limits_of(pb.vehicle)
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
        ubx += [np.full(2 * ne, lims.power.limit)]
    lbg, ubg = [], []
    bounds = {"acceleration": (-pb.decel_max, pb.accel_max), "time": (-inf, inf if deadline is None else deadline), "power-epigraph": (-inf, 0.0),
              **{x.quantity: x.bounds() for x in (*lims.per_motor, lims.total)}}
    for q, _motor, _start, length in nlp.blocks:
        lo, hi = bounds[q]
        lbg.append(np.full(length, lo))
        ubg.append(np.full(length, hi))
    return np.concatenate(lbx), np.concatenate(ubx), np.concatenate(lbg), np.concatenate(ubg)


def _params(nd: NodeData, weights: Sequence[float]) -> np.ndarray:
    return np.concatenate([nd.e_kc, nd.e_dkc, nd.e_res_l, nd.e_res_r, nd.e_ma, nd.e_mb, nd.ds, np.asarray(weights, float)])
