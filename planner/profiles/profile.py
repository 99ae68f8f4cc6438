"""Velocity profiles along a path with CasADi and Ipopt: minimum time, minimum energy, a
weighted sum, and minimum energy under a deadline (``solve_profile``); what makes a problem
infeasible, the initial guess, and the dense verification of every solution with the exact
model, adding nodes where a limit is exceeded between them (``verify``, refinement). The NLP
itself is ``profile_nlp``; the problem ``profile_problem``; the result ``profile_result``.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from dataclasses import replace
from typing import Any, Iterator, Sequence

import numpy as np

from skidsteer.model import kinematics as K
from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility_trajectory import DENSE_SPACING_M
from skidsteer.model.limits import Violation, limits_of, speed_interval
from skidsteer.model.status import ProfileStatus

from ..checks.check import evaluate_path_motion
from ..routes.ground_path import GroundPath
from .profile_nlp import _CANCEL, _NLP, _bounds, _build, _params
from .profile_problem import NodeData, ProfileProblem, _stop_nodes, node_data
from .profile_result import ProfileResult, _finish

def _static_violations(nd: NodeData, pb: ProfileProblem) -> list[Violation]:
    """Limits broken at an evaluation point even as the speed goes to zero (current, copper
    power, ``R_e i`` voltage): the path cannot be followed at any speed there."""
    return limits_of(pb.vehicle).at_rest((nd.e_res_l, nd.e_res_r), pb.vehicle, nd.e_s)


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
            else:
                at = float(nd.e_s[k])
                name = "power" if q == "power-epigraph" else q
                if q == "power-epigraph":  # P - e with e <= P_max
                    lim = limits_of(pb.vehicle).power.limit
                    req = float(gv[k]) + lim
            best = (rel[k], Violation(motor, name, req, lim, at, None, ""))
    return [best[1]] if best else []


# ---------------------------------------------------------------------------------------
# solving


def _solve_once(pb: ProfileProblem, nd: NodeData, objective: str, deadline: float | None, warm: ProfileResult | None, refs: tuple[float, float],
                v0_guess: np.ndarray | None = None) -> ProfileResult:
    veh = pb.vehicle
    lims = limits_of(veh)
    # epigraph slacks for sigma(P): in the energy, and in the total-power limit when it binds
    slacks = (not lims.power.recover) and (objective in ("energy", "weighted") or lims.total.binding)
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
        weights = (pb.weight_w * refs[0] / refs[1], 1.0, refs[0], refs[1])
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
            el = np.clip(np.asarray(pre["P_l"]).ravel(), 0, lims.power.limit)
            er = np.clip(np.asarray(pre["P_r"]).ravel(), 0, lims.power.limit)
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
    pb = res.problem
    if not isinstance(pb.path, GroundPath) or not res.success:
        return None
    return evaluate_path_motion(pb.vehicle, _terrain_map(pb, pb.path.zone_terrain), pb.path, res.s, res.v,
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


__all__ = ["VERIFY_TOL_PCT", "solve_profile", "solve_min_energy_at_time", "verify"]
