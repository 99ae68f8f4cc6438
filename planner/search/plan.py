"""Plan a route on a terrain map for one objective (energy, time, weighted, or length) with
an OMPL planner, then rebuild it with the local planner and re-evaluate it with the exact
model.

``solve(...)`` returns a :class:`PlanResult` whose ``status`` is ``PlanStatus.OK`` (``"ok"``) or
``PlanStatus.NO_FEASIBLE_ROUTE`` (``"no feasible route"``) (never an exception for an unreachable goal: sampling planners cannot
prove infeasibility, so this means "none found within the budget"; the message says which
limit or obstacle blocked the last attempts where that is known).

Reproducibility: with a seed, two runs give the same route when they stop on the
iteration budget (``iterations``); ``stopped_by`` says whether the time budget stopped it
first (then the amount of work, and so the route, may differ).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

from skidsteer.model.errors import InputError
from skidsteer.model.params import Vehicle
from skidsteer.model.steady import steady_state
from skidsteer.model.status import PlanStatus

from .arcs_rates import MIN_SPEED
from .arcs import ArcModel
from ...model.limits import speed_interval
from .lattice import lattice_route
from .local import OBJECTIVES, LocalPlanner
from ..world.maps_model import Pose, TerrainMap
from ..world.maps import map_file
from .plan_ompl import DEFAULT_ITERATIONS, run_ompl
from .plan_parallel import LatticeRun, LatticeWorker, replay, sequential_reason
from .plan_refine import refine_route, route_cost, shortcut_route
from .plan_result import PlanResult
from .plan_verify import route_result

Pose3 = tuple[float, float, float]


_MODEL_CACHE: dict[tuple[Any, ...], ArcModel] = {}


def arc_model(vehicle: Vehicle, tmap: TerrainMap, robot: Any = None) -> ArcModel:
    """The (cached) fast model of this vehicle on this map's terrains.

    Parameters
    ----------
    vehicle : Vehicle
    tmap : TerrainMap
    robot : RobotModel, optional
        The calibrated robot whose effects every evaluation includes.

    Returns
    -------
    ArcModel
    """
    key = (vehicle, tmap.terrains, id(tmap), id(robot))
    m = _MODEL_CACHE.get(key)
    if m is None or m.map is not tmap:
        if len(_MODEL_CACHE) > 16:
            _MODEL_CACHE.clear()
        m = ArcModel(vehicle, tmap, robot=robot)
        _MODEL_CACHE[key] = m
    return m


@dataclass(frozen=True)
class PlanOptions:
    """The options of one plan (see :func:`solve`), validated when made.

    Attributes
    ----------
    objective : {"energy", "time", "weighted", "length"}
    planner : str
        An OMPL planner name (``ompl_adapter.PLANNERS``, spelt as ``planner_key`` accepts)
        or ``lattice``.
    weight_w : float
        Weighted objective: joules charged per second [J/s].
    speed_mps : float, optional
        Fixed planned speed [m/s]; ``None``: the fastest feasible speed per segment.
    time_s : float
        Wall-clock budget [s].
    iterations : int, optional
        Iteration budget (default ``DEFAULT_ITERATIONS[planner]``).
    seed : int
        OMPL's RNG seed.
    shortcut, refine_trials, refine_share, trace_dt, lattice_check, reverse, verify
        As in :func:`solve`.

    Raises
    ------
    InputError
        With ``param`` naming the option at fault.
    """

    objective: str = "energy"
    planner: str = "bitstar"
    weight_w: float = 20.0
    speed_mps: float | None = None
    time_s: float = 2.0
    iterations: int | None = None
    seed: int = 1
    shortcut: bool = True
    refine_trials: int = 1500
    refine_share: float = 0.25
    trace_dt: float | None = None
    lattice_check: bool = True
    reverse: bool | None = None
    verify: bool = True

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise InputError(f"objective {self.objective!r}: use one of {', '.join(o for o in OBJECTIVES)}", param="objective")
        key = self.key  # refuses an unknown planner
        if key == "aorrtc" and self.objective != "length":
            raise InputError(
                f"`planner` aorrtc cannot optimise `objective` {self.objective}: in ompl 2.0.1 AORRTC costs paths with the "
                "state space's distance (Dubins length) and ignores the optimisation objective; use bitstar, rrtstar or prmstar",
                param="planner",
            )
        if self.speed_mps is not None and not (self.speed_mps > 0 and math.isfinite(self.speed_mps)):
            raise InputError(f"speed_mps {self.speed_mps}: must be a positive speed in m/s", param="speed_mps")
        if not (self.time_s > 0 and math.isfinite(self.time_s)):
            raise InputError(f"time_s {self.time_s}: must be a positive number of seconds", param="time_s")

    @property
    def key(self) -> str:
        """The planner's normalised name (``"lattice"`` or a key of ``ompl_adapter.PLANNERS``)."""
        from .ompl_adapter import planner_key

        if self.planner.strip().lower() == "lattice":
            return "lattice"
        try:
            return planner_key(self.planner)
        except KeyError as e:
            raise InputError(f"{e.args[0]}, lattice", param="planner") from None

    def check_vehicle(self, vehicle: Vehicle) -> None:
        """Raise :class:`InputError` if the fixed speed exceeds the vehicle's ``v_max``.

        Parameters
        ----------
        vehicle : Vehicle
        """
        if self.speed_mps is not None and math.isfinite(vehicle.v_max) and self.speed_mps > vehicle.v_max:
            raise InputError(f"--speed {self.speed_mps} m/s exceeds the vehicle's v_max = {vehicle.v_max} m/s", param="speed_mps")


def solve(
    tmap: TerrainMap,
    vehicle: Vehicle,
    objective: str = "energy",
    *,
    planner: str = "bitstar",
    weight_w: float = 20.0,
    speed_mps: float | None = None,
    time_s: float = 2.0,
    iterations: int | None = None,
    seed: int = 1,
    start: Pose | Pose3 | None = None,
    goal: Pose | Pose3 | None = None,
    shortcut: bool = True,
    refine_trials: int = 1500,
    refine_share: float = 0.25,
    progress: Callable[[str], None] | None = None,
    trace_dt: float | None = None,
    lattice_check: bool = True,
    reverse: bool | None = None,
    verify: bool = True,
    robot: Any = None,
) -> PlanResult:
    """Plan one route.

    Parameters
    ----------
    tmap : TerrainMap
    vehicle : Vehicle
    objective : {"energy", "time", "weighted", "length"}
        ``length``: OMPL's ``PathLengthOptimizationObjective`` (shortest, smallest radius).
    planner : str
        An OMPL planner (``ompl_adapter.PLANNERS``) or ``lattice`` (``lattice.py``).
    weight_w : float
        Weighted objective: joules charged per second [J/s].
    speed_mps : float, optional
        Fixed planned speed [m/s]; default the fastest feasible speed per segment.
    time_s, iterations : float, int
        Budgets: wall clock [s] of the OMPL search and the refinement of its route together
        (not of the lattice check and the verification that follow), and the search's
        iterations (default ``DEFAULT_ITERATIONS[planner]``).
    seed : int
        OMPL's RNG seed.
    start, goal : Pose or (x, y, heading), optional
        Default: the map's.
    shortcut : bool
        Refine the planner's route: shortcutting for ``length``, else ``refine_route``.
    refine_trials, refine_share : int, float
        The refinement's trial cap and its share of ``time_s`` (the OMPL search gets the
        rest); ``stats["refine"]`` reports what it did.
    progress : callable, optional
        Called with one line of text at each stage.
    trace_dt : float, optional
        Record the planner's best cost every ``trace_dt`` seconds (``stats["cost_trace"]``,
        not for PRM*); used by ``benchmarks/bench_planner.py``.
    lattice_check : bool
        After an OMPL planner (energy, time, weighted): search the state lattice for a
        cheaper route (``_lattice_post_pass``; deterministic, not bounded by ``time_s``, run
        during the OMPL search where ``plan_parallel`` allows) and keep the cheaper. ``planner="lattice"``: the lattice alone (``time_s``, ``iterations``, ``seed`` do not apply).
    reverse : bool, optional
        Allow driving backwards (negative speed; default: the map's ``reverse`` key).
    verify : bool
        Verify the route densely (``route_result``); False to measure what that costs.
    robot : RobotModel, optional
        The calibrated robot: its effects that draw power are in every evaluation.

    Returns
    -------
    PlanResult
        ``status`` :class:`PlanStatus` ``OK`` or ``NO_FEASIBLE_ROUTE``.

    Raises
    ------
    InputError
        A bad option (``param`` names it), or a start or goal that is blocked or missing.
    """
    opts = PlanOptions(objective, planner, weight_w, speed_mps, time_s, iterations, seed, shortcut, refine_trials, refine_share, trace_dt, lattice_check, reverse, verify)
    opts.check_vehicle(vehicle)
    s0, g0 = query_poses(tmap, start, goal)
    return solve_with(tmap, vehicle, opts, s0, g0, progress, robot=robot)


def query_poses(tmap: TerrainMap, start: Pose | Pose3 | None, goal: Pose | Pose3 | None) -> tuple[Pose3, Pose3]:
    """The start and goal of a plan (default: the map's), each free on the map, not equal.

    Parameters
    ----------
    tmap : TerrainMap
    start, goal : Pose or (x, y, heading), optional
        x [m], y [m], heading [rad].

    Returns
    -------
    (float, float, float), (float, float, float)

    Raises
    ------
    InputError
        A pose missing (the map has none), blocked, or the goal equal to the start.
    """
    s0, g0 = (_pose3(p if p is not None else dflt, what, tmap) for p, dflt, what in ((start, tmap.start, "start"), (goal, tmap.goal, "goal")))
    for pose, what in ((s0, "start"), (g0, "goal")):
        why = tmap.blocked_by(pose[0], pose[1])
        if why is not None:
            raise InputError(f"{what} ({pose[0]:g}, {pose[1]:g}) is {why} on map {tmap.name!r}", param=what)
    if math.hypot(g0[0] - s0[0], g0[1] - s0[1]) < 1e-6 and abs(math.remainder(g0[2] - s0[2], 2 * math.pi)) < 1e-6:
        raise InputError(f"the goal {g0[0]:g}, {g0[1]:g}, {math.degrees(g0[2]):g} deg equals the start: nothing to plan", param="goal")
    return s0, g0


def solve_with(tmap: TerrainMap, vehicle: Vehicle, opts: PlanOptions, s0: Pose3, g0: Pose3, progress: Callable[[str], None] | None = None,
               robot: Any = None) -> PlanResult:
    """Plan one route with validated options between checked poses (see :func:`solve`).

    Parameters
    ----------
    tmap : TerrainMap
    vehicle : Vehicle
    opts : PlanOptions
    s0, g0 : (float, float, float)
        Start and goal (x [m], y [m], heading [rad]), free on the map.
    progress : callable, optional
    robot : RobotModel, optional
        The calibrated robot (see :func:`solve`).

    Returns
    -------
    PlanResult
    """
    local = LocalPlanner(arc_model(vehicle, tmap, robot), opts.objective, weight_w=opts.weight_w, speed_mps=opts.speed_mps, reverse=opts.reverse)
    limits = {"P_max": vehicle.P_max, "P_total_max": vehicle.total_power_limit, "U_max": vehicle.U_max, "i_max": vehicle.i_max}
    # the lattice check needs nothing of OMPL's route but its cost (which only prunes it):
    # it runs on the other core meanwhile where that is safe (plan_parallel)
    worker = _start_lattice_worker(local, opts, s0, g0) if _lattice_checked(opts) else None
    try:
        return _stages(tmap, local, opts, s0, g0, progress, worker, limits)
    finally:
        if worker is not None:
            worker.close()


def _stages(tmap: TerrainMap, local: LocalPlanner, opts: PlanOptions, s0: Pose3, g0: Pose3, progress: Callable[[str], None] | None,
            worker: LatticeWorker | None, limits: dict[str, float]) -> PlanResult:
    """:func:`solve_with`'s search, refinement, lattice check and verification (``worker``:
    the lattice check's process; None: the check runs here)."""
    objective, key = opts.objective, opts.key
    t0 = time.monotonic()
    poses, stats = _search(tmap, local, opts, s0, g0, progress, worker)
    stats["planning_s"] = time.monotonic() - t0
    common = dict(objective=objective, planner=key, map_name=tmap.name, map_file=map_file(tmap), start=s0, goal=g0, weight_w=opts.weight_w if objective == "weighted" else None,
                  speed_mps=opts.speed_mps, stats=stats, limits=limits)
    stats["route_from"] = key if poses is not None else None
    if opts.shortcut and poses is not None:
        if objective == "length":
            poses = shortcut_route(local, poses)
        else:
            # after OMPL: the remaining budget (and at most refine_trials trials) for a local descent
            poses, rs = refine_route(local, poses, max_trials=opts.refine_trials, deadline=None if key == "lattice" else t0 + opts.time_s)
            stats["refine"] = rs.to_dict()
    if _lattice_checked(opts):
        best = _judge_against_lattice(local, opts, s0, g0, poses, stats, common, progress, worker)
        if best is not None:
            return best
    stats["local_evaluations"] = local.evaluations
    stats["local_evaluation_s"] = local.evaluation_s
    if poses is None:
        why = _diagnose(local, s0, g0)
        return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message=f"no feasible route found within the budget ({stats['stopped_by']}); {why}", **common)
    return route_result(local, poses, common, progress, verify=opts.verify)


def _search(tmap: TerrainMap, local: LocalPlanner, opts: PlanOptions, s0: Pose3, g0: Pose3, progress: Callable[[str], None] | None,
            worker: LatticeWorker | None = None) -> tuple[list[Pose3] | None, dict[str, Any]]:
    """The planner's route (None: none found) and its statistics (``worker``: the lattice
    check's process, running meanwhile)."""
    key = opts.key
    if key == "lattice":
        if progress:
            progress(f"planning {opts.objective} route with the state lattice on {tmap.name}")
        lat = lattice_route(local, s0, g0, progress=progress)
        return lat.poses, {"lattice": lat.stats, "iterations": lat.stats["expansions"], "stopped_by": "goal" if lat.poses else lat.stats["stopped_by"]}
    iters = opts.iterations if opts.iterations is not None else DEFAULT_ITERATIONS[key]
    # the OMPL search gets (1 - refine_share) of the time budget, the route's local descent
    # the rest (its unused share is not given back: keeps the budget a budget)
    refine_s = opts.time_s * opts.refine_share if opts.shortcut and opts.objective != "length" else 0.0
    if progress:
        aside = "; the state lattice check meanwhile in a second process" if worker else ""
        progress(f"planning {opts.objective} route with {key} on {tmap.name} (budget {iters} iterations / {opts.time_s:g} s{aside})")
    return run_ompl(tmap, local, key, s0, g0, opts.time_s - refine_s, iters, opts.seed, opts.trace_dt)


def _judge_against_lattice(local: LocalPlanner, opts: PlanOptions, s0: Pose3, g0: Pose3, poses: list[Pose3] | None, stats: dict[str, Any],
                           common: dict[str, Any], progress: Callable[[str], None] | None, worker: LatticeWorker | None = None) -> PlanResult | None:
    """The cheaper by the exact model of the sampled route and the lattice check's route
    (None: the lattice found nothing cheaper, keep the sampled route)."""
    lat_poses = _lattice_post_pass(local, s0, g0, poses, opts.refine_trials, stats, progress, worker)
    if lat_poses is None:
        return None
    # judged by the exact model: the fast path's ~1 % error must not pick the route
    cands = [(opts.key, poses), ("lattice", lat_poses)] if poses is not None else [("lattice", lat_poses)]
    results = [(src, route_result(local, ps, common, progress, verify=opts.verify)) for src, ps in cands]
    judged = {src: _exact_objective(r, opts.objective, opts.weight_w) for src, r in results}
    stats["lattice_check"]["exact_cost"] = judged
    src, best = min(results, key=lambda sr: judged[sr[0]])
    stats["route_from"] = src
    stats["local_evaluations"] = local.evaluations
    stats["local_evaluation_s"] = local.evaluation_s
    return best


def _exact_objective(r: PlanResult, objective: str, weight_w: float) -> float:
    """A route's objective by its exact re-evaluation; infeasible or no route: inf."""
    if not r.ok or r.exact is None or not r.exact.feasible:
        return math.inf
    ex = r.exact
    return {"energy": ex.energy_j, "time": ex.time_s, "weighted": ex.energy_j + weight_w * ex.time_s}.get(objective, ex.length_m)


def _lattice_post_pass(local: LocalPlanner, s0: Pose3, g0: Pose3, poses: list[Pose3] | None, refine_trials: int, stats: dict[str, Any],
                       progress: Callable[[str], None] | None, worker: LatticeWorker | None = None) -> list[Pose3] | None:
    """The deterministic check of a sampled route: A* over the state lattice, pruned by the
    sampled route's cost (so it only searches for something cheaper; with a 15 % allowance
    for the fast path's error against the exact model, which then judges both), then the
    same local descent without a deadline. Returns the refined lattice route (None: the
    lattice has nothing cheaper); ``stats["lattice_check"]`` says what it did. Seeds that
    differ only by where their sampled search stopped end at the same lattice route
    unless they found one the exact model rates cheaper. With ``worker`` (the same stage run
    unbounded in a second process, ``plan_parallel``): its result where it gives this one's."""
    c_ompl = route_cost(local, poses) if poses is not None else math.inf
    if worker is not None:
        found = _from_worker(worker, local, c_ompl, stats, progress)
        if found is not False:
            return found  # type: ignore[return-value]
    elif progress:
        progress("checking the route against the state lattice (deterministic)")
    t = time.monotonic()
    lat = lattice_route(local, s0, g0, upper_bound=c_ompl * LATTICE_CHECK_ALLOWANCE)
    info: dict[str, Any] = {"sampled_cost": c_ompl, "lattice": lat.stats}
    out = None
    if lat.poses is not None:
        out, rs = refine_route(local, lat.poses, max_trials=2 * refine_trials)
        info["lattice_refined_cost"] = rs.cost_after
    info["seconds"] = time.monotonic() - t
    stats["lattice_check"] = info
    return out


def _lattice_checked(opts: PlanOptions) -> bool:
    """Whether the plan checks its sampled route against the state lattice."""
    return opts.shortcut and opts.objective != "length" and opts.key != "lattice" and opts.lattice_check


def _start_lattice_worker(local: LocalPlanner, opts: PlanOptions, s0: Pose3, g0: Pose3) -> LatticeWorker | None:
    """The lattice check's process, started now (before any OMPL object exists), or None
    where the check runs in this process (``plan_parallel.sequential_reason``)."""
    if sequential_reason() is not None:
        return None
    return LatticeWorker(local, s0, g0, opts.refine_trials)


def _from_worker(worker: LatticeWorker, local: LocalPlanner, c_ompl: float, stats: dict[str, Any],
                 progress: Callable[[str], None] | None) -> list[Pose3] | None | bool:
    """The lattice check from its process: the refined lattice route or None, as
    :func:`_lattice_post_pass` gives it; False where it has to run here after all (the
    process failed, or the sampled route's cost prunes the search beyond what its notes tell)."""
    if progress:
        progress("checking the route against the state lattice (deterministic; " + ("computed meanwhile in a second process)" if worker.done() else "waiting for its second process)"))
    run = worker.result()
    derived = run.stats_below(c_ompl * LATTICE_CHECK_ALLOWANCE) if isinstance(run, LatticeRun) else None
    if derived is None or not isinstance(run, LatticeRun):
        if progress:
            why = run if isinstance(run, str) else "the sampled route's cost prunes the lattice search"
            progress(f"{why}: checking the route against the state lattice in this process (deterministic)")
        return False
    replay(local, run)  # its connections through this process's cache and counters
    info: dict[str, Any] = {"sampled_cost": c_ompl, "lattice": derived}
    if run.refined is not None:
        info["lattice_refined_cost"] = run.refined_cost
    info["seconds"] = run.seconds
    stats["lattice_check"] = info
    return run.refined


#: the lattice check searches below this multiple of the sampled route's planner cost (a raw
#: lattice route costs up to ~50 % more than after its refinement: a dead-end corridor to back
#: out of, 163 -> 110 J; narrow 541 -> 487 J). A* stops at the lattice's optimum, so a wider
#: allowance costs search time only where the lattice has nothing below it
LATTICE_CHECK_ALLOWANCE = 1.6


def _pose3(p: Pose | Pose3 | None, what: str, tmap: TerrainMap) -> Pose3:
    if p is None:
        raise InputError(f"map {tmap.name!r} has no {what}; give --{what} x,y,heading_deg", param=what)
    if isinstance(p, Pose):
        return (p.x, p.y, p.heading)
    return (float(p[0]), float(p[1]), float(p[2]))


def _diagnose(local: LocalPlanner, s0: Pose3, g0: Pose3) -> str:
    c = local.connect(s0, g0)
    sp = "at the fastest feasible speed" if local.speed_mps is None else f"at {local.speed_mps:g} m/s"
    return f"the direct connection is infeasible ({c.reason or 'ok'}); every route tried {sp} was blocked or broke a motor limit; {turn_limits(local)}"


def turn_limits(local: LocalPlanner) -> str:
    """Which turns the vehicle can drive on the map's terrains (flat), and what blocks the rest.

    Turns in place at their top yaw rate, each arc radius at the planned speed (fixed, or
    the fastest feasible).

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).

    Returns
    -------
    str
        One clause per terrain and radius, joined by ``; ``.
    """
    veh, model = local.model.vehicle, local.model
    parts = []
    if not local.turn_in_place:
        parts.append("turns in place are off (turn_in_place = false)" if local.objective != "length" else "no turns in place for the length objective")
    if not local.reverse and local.objective != "length":
        parts.append("reversing is off (reverse = false; plan --reverse allows it)")
    for terr in model.map.terrains:
        for r in local.radii_m:
            rc = r / terr.alpha
            if local.speed_mps is None:
                unit = steady_state(veh, terr, 1.0, rc)
                lo, hi = speed_interval(veh, unit.left.omega, unit.right.omega, unit.left.tau, unit.right.tau, 1.0 - model.margin)
                ok = hi[0] >= max(lo[0], MIN_SPEED)
                parts.append(f"{terr.name} r = {r:g} m: drivable up to {min(hi[0], local.max_speed_mps):.2f} m/s" if ok else f"{terr.name} r = {r:g} m: infeasible at any speed")
                continue
            st = steady_state(veh, terr, local.speed_mps, rc)
            viol = st.violations(0)
            if viol:
                v = max(viol, key=lambda x: x.excess / max(abs(x.limit), 1e-9))
                parts.append(f"{terr.name} r = {r:g} m at {local.speed_mps:g} m/s: {v.motor}{'/' + v.role if v.role else ''} motor {v.quantity} {v.required:.3g} > {v.limit:.3g} {v.unit}")
            else:
                parts.append(f"{terr.name} r = {r:g} m at {local.speed_mps:g} m/s: within every limit")
    return "; ".join(parts)


__all__ = ["solve", "solve_with", "query_poses", "PlanOptions", "arc_model", "turn_limits"]
