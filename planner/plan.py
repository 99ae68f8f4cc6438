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

import contextlib
import heapq
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.params import Vehicle
from skidsteer.model.status import PlanStatus

from .arcs import MIN_SPEED, ArcModel, ExactEvaluation, Piece, RouteVerification, sample_pieces, speed_interval

#: a route whose dense verification exceeds a limit by more than this is repaired or refused [%]
VERIFY_TOL_PCT = 0.5
from .local import OBJECTIVES, Connection, LocalPlanner
from .lattice import lattice_route
from .maps import map_file
from .maps_model import Pose, TerrainMap

Pose3 = tuple[float, float, float]

#: default iteration budget per planner (checks of the termination condition), sized to
#: finish in about a second on one core for the embedded maps
DEFAULT_ITERATIONS = {"rrtstar": 1500, "bitstar": 4000, "prmstar": 400, "aorrtc": 3000}


@dataclass(frozen=True)
class Segment:
    """One stretch of the route planned at one speed (SI units).

    Attributes
    ----------
    start : (float, float, float)
        x [m], y [m], heading [rad].
    length_m : float
    radius_m : float
        Signed geometric radius [m] (``inf`` straight, positive left).
    commanded_radius_m : float
        The differential-drive radius sent to the wheels [m] (radius/alpha of the terrain at
        the segment's start).
    speed_mps : float
    terrain : str
    pitch_rad : float
    energy_j, time_s : float
        From the exact model [J, s].
    peak_power_w : dict of str to float
        From the exact model [W].
    kind : str
        ``"straight"``, ``"arc"`` or ``"turn-in-place"``.
    angle_rad, yaw_rate_rps : float
        A turn in place's signed heading change [rad] and actual yaw rate [rad/s].
    """

    start: Pose3
    length_m: float
    radius_m: float
    commanded_radius_m: float
    speed_mps: float
    terrain: str
    pitch_rad: float
    energy_j: float
    time_s: float
    peak_power_w: dict[str, float]
    kind: str = "straight"  # "straight", "arc" or "turn-in-place"
    angle_rad: float = 0.0  # turn in place: signed heading change (CCW +) [rad]
    yaw_rate_rps: float = 0.0  # turn in place: signed actual yaw rate [rad/s]

    def to_dict(self) -> dict[str, Any]:
        """The segment as its JSON object (``kind`` first; a turn in place adds its angle and yaw rate)."""
        d: dict[str, Any] = {"kind": self.kind}
        if self.kind == "turn-in-place":
            d |= {"angle_rad": self.angle_rad, "yaw_rate_rps": self.yaw_rate_rps}
        return d | {
            "start": {"x": self.start[0], "y": self.start[1], "heading": self.start[2]},
            "length_m": self.length_m,
            "radius_m": self.radius_m,
            "commanded_radius_m": self.commanded_radius_m,
            "speed_mps": self.speed_mps,
            "terrain": self.terrain,
            "pitch_rad": self.pitch_rad,
            "energy_j": self.energy_j,
            "time_s": self.time_s,
            "peak_power_w": self.peak_power_w,
        }


@dataclass(frozen=True)
class PlanResult:
    """Outcome of one plan.

    Attributes
    ----------
    status : PlanStatus
        ``OK`` (JSON ``"ok"``) or ``NO_FEASIBLE_ROUTE`` (``"no feasible route"``).
    objective, planner, map_name : str
    start, goal : (float, float, float)
        x [m], y [m], heading [rad].
    message : str
        Why there is no route, or which limit the exact model finds exceeded.
    weight_w, speed_mps : float or None
        The weighted objective's price of time [J/s]; the fixed speed [m/s].
    poses : tuple of poses
        The planner's route through its states.
    pieces, speeds : tuple
        The route rebuilt by the local planner, and each chunk's speed [m/s] (a turn in
        place's: its yaw rate [rad/s]).
    planner_cost : float
        The objective by the fast path (what the planner minimised).
    fast : dict
        Energy [J], time [s] and length [m] by the fast path.
    exact : ExactEvaluation or None
        The exact model's re-evaluation.
    segments : tuple of Segment
    stats, limits : dict
        The planner's statistics; the vehicle's limits.
    verified : dict, optional
        How the route was verified (``points``, ``spacing_m``, ``turn_spacing_rad``,
        ``max_excess_pct``, ``repaired_chunks``, ``peak_power_w``; ``RouteVerification``;
        ``min_clearance_m``: the least gap between the robot disc and any bound, obstacle or
        no-go area on the exact map, every ``clearance_spacing_m`` along the route).
    map_file : str or None
        The map's TOML file when it is not an embedded map (``maps.map_file``), so that a
        plan JSON finds its map again.
    """

    status: str
    objective: str
    planner: str
    map_name: str
    start: Pose3
    goal: Pose3
    message: str = ""
    weight_w: float | None = None
    speed_mps: float | None = None
    poses: tuple[Pose3, ...] = ()
    pieces: tuple[Piece, ...] = ()
    speeds: tuple[float, ...] = ()
    planner_cost: float = math.inf  # the objective by the fast path (what OMPL minimised)
    fast: dict[str, float] = field(default_factory=dict)  # energy/time/length by the fast path
    exact: ExactEvaluation | None = None
    segments: tuple[Segment, ...] = ()
    stats: dict[str, Any] = field(default_factory=dict)
    limits: dict[str, float] = field(default_factory=dict)
    verified: dict[str, Any] | None = None
    map_file: str | None = None

    @property
    def ok(self) -> bool:
        """A route was found."""
        return self.status == PlanStatus.OK

    @property
    def route(self) -> Any:
        """The route found (``route.Route``: its segments, as ``to_dict`` writes them and
        ``Route.from_dict`` reads them back)."""
        from .route import Route

        return Route.from_result(self)

    def terrains_crossed(self, tmap: TerrainMap) -> dict[str, float]:
        """Metres of route on each terrain (exact samples).

        Parameters
        ----------
        tmap : TerrainMap

        Returns
        -------
        dict of str to float
            Terrain name -> length [m], terrains not crossed left out.
        """
        if self.exact is None:
            return {}
        ex = self.exact
        ds = np.diff(np.concatenate([[0.0], ex.s])) if len(ex.s) else np.zeros(0)
        ds = np.full(len(ex.s), ex.length_m / max(len(ex.s), 1))
        out: dict[str, float] = {}
        for k, name in enumerate(tmap.terrain_names()):
            m = float(np.sum(ds[ex.terrain == k]))
            if m > 0:
                out[name] = m
        return out

    def to_dict(self, tmap: TerrainMap | None = None) -> dict[str, Any]:
        """The plan as the JSON object ``skidsteer plan --json`` prints.

        Parameters
        ----------
        tmap : TerrainMap, optional
            The map, for the terrain metres and the grade summary.

        Returns
        -------
        dict
        """
        ex = self.exact
        d: dict[str, Any] = {
            "status": self.status,
            "message": self.message,
            "objective": self.objective,
            "weight_w": self.weight_w,
            "planner": self.planner,
            "scenario": self.map_name,
            **({"map_file": self.map_file} if self.map_file else {}),
            "start": {"x": self.start[0], "y": self.start[1], "heading": self.start[2]},
            "goal": {"x": self.goal[0], "y": self.goal[1], "heading": self.goal[2]},
            "speed_policy": "fixed" if self.speed_mps is not None else "fastest feasible per segment",
            "speed_mps": self.speed_mps,
            "limit_w": self.limits.get("P_max", math.nan),
            "limits": self.limits,
            "stats": self.stats,
        }
        if ex is None:
            d.update({"length_m": None, "time_s": None, "energy_j": None, "peak_power_w": None, "segments": []})
            return d
        gain = float(np.ptp(tmap.elevation(ex.x, ex.y))) if tmap is not None and len(ex.x) else 0.0
        d.update(
            {
                "length_m": ex.length_m,
                "time_s": ex.time_s,
                "energy_j": ex.energy_j,
                "peak_power_w": dict(self.verified["peak_power_w"]) if self.verified else ex.peak_power_w,
                "verified": self.verified,
                "feasible": ex.feasible,
                "violations": [v.to_dict() for v in ex.violations],
                "planner_estimate": {"cost": self.planner_cost, **self.fast},
                "terrain_m": self.terrains_crossed(tmap) if tmap is not None else {},
                "grade": {
                    "max_uphill_rad": float(np.max(ex.pitch)) if len(ex.pitch) else 0.0,
                    "max_downhill_rad": float(-np.min(ex.pitch)) if len(ex.pitch) else 0.0,
                    "elevation_range_m": gain,
                    "climb_m": float(np.sum(np.maximum(np.diff(tmap.elevation(ex.x, ex.y)), 0.0))) if tmap is not None and len(ex.x) > 1 else 0.0,
                },
                "radii_used_m": sorted({round(abs(p.radius_m), 6) for p in self.pieces if math.isfinite(p.radius_m)}),
                "poses": [list(p) for p in self.poses],
                "segments": [s.to_dict() for s in self.segments],
            }
        )
        return d


# ---------------------------------------------------------------------------------------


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


def _check_pose(tmap: TerrainMap, pose: Pose3, what: str) -> None:
    why = tmap.blocked_by(pose[0], pose[1])
    if why is not None:
        raise InputError(f"{what} ({pose[0]:g}, {pose[1]:g}) is {why} on map {tmap.name!r}", param=what)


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
        ``length`` uses OMPL's own ``PathLengthOptimizationObjective`` (the shortest route
        at the smallest radius).
    planner : str
        ``rrtstar``, ``bitstar``, ``prmstar``, ``aorrtc`` (``ompl_adapter.PLANNERS``), or
        ``lattice`` (the deterministic state lattice, ``lattice.py``).
    weight_w : float
        Weighted objective: joules charged per second [J/s].
    speed_mps : float, optional
        Fixed planned speed [m/s]; default the fastest feasible speed per segment.
    time_s, iterations : float, int
        Budgets: wall clock [s] and iterations (default ``DEFAULT_ITERATIONS[planner]``).
    seed : int
        OMPL's RNG seed.
    start, goal : Pose or (x, y, heading), optional
        Default: the map's.
    shortcut : bool
        Polish the planner's route: greedy shortcutting for ``length``; for the other
        objectives ``refine_route`` (shortcutting plus a pattern search over the poses).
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
        cheaper route than the sampled one (``_lattice_post_pass``; deterministic, outside
        ``time_s``) and keep the cheaper. ``planner="lattice"`` plans with the lattice
        alone (``lattice.py``; ``time_s``, ``iterations`` and ``seed`` do not apply).
    reverse : bool, optional
        Allow driving backwards (negative speed; default: the map's ``reverse`` key).
    verify : bool
        Verify the route densely (``route_result``); False only to measure what that costs
        (``benchmarks/bench_planner.py``).
    robot : RobotModel, optional
        The calibrated robot (``skidsteer.model.robot``): its effects that draw power are in
        every evaluation (search cost, speeds, limits, the route's energy, its verification).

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
    s0 = _pose3(start if start is not None else tmap.start, "start", tmap)
    g0 = _pose3(goal if goal is not None else tmap.goal, "goal", tmap)
    _check_pose(tmap, s0, "start")
    _check_pose(tmap, g0, "goal")
    if math.hypot(g0[0] - s0[0], g0[1] - s0[1]) < 1e-6 and abs(math.remainder(g0[2] - s0[2], 2 * math.pi)) < 1e-6:
        raise InputError(f"the goal {g0[0]:g}, {g0[1]:g}, {math.degrees(g0[2]):g} deg equals the start: nothing to plan", param="goal")
    return solve_with(tmap, vehicle, opts, s0, g0, progress, robot=robot)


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
    objective, key = opts.objective, opts.key
    local = LocalPlanner(arc_model(vehicle, tmap, robot), objective, weight_w=opts.weight_w, speed_mps=opts.speed_mps, reverse=opts.reverse)
    limits = {"P_max": vehicle.P_max, "P_total_max": vehicle.total_power_limit, "U_max": vehicle.U_max, "i_max": vehicle.i_max}
    t0 = time.monotonic()
    poses, stats = _search(tmap, local, opts, s0, g0, progress)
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
    if opts.shortcut and objective != "length" and key != "lattice" and opts.lattice_check:
        best = _judge_against_lattice(local, opts, s0, g0, poses, stats, common, progress)
        if best is not None:
            return best
    stats["local_evaluations"] = local.evaluations
    stats["local_evaluation_s"] = local.evaluation_s
    if poses is None:
        why = _diagnose(local, s0, g0)
        return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message=f"no feasible route found within the budget ({stats['stopped_by']}); {why}", **common)
    return route_result(local, poses, common, progress, verify=opts.verify)


def _search(tmap: TerrainMap, local: LocalPlanner, opts: PlanOptions, s0: Pose3, g0: Pose3, progress: Callable[[str], None] | None) -> tuple[list[Pose3] | None, dict[str, Any]]:
    """The planner's route (None: none found) and its statistics."""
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
        progress(f"planning {opts.objective} route with {key} on {tmap.name} (budget {iters} iterations / {opts.time_s:g} s)")
    return _run_ompl(tmap, local, key, s0, g0, opts.time_s - refine_s, iters, opts.seed, opts.trace_dt)


def _judge_against_lattice(local: LocalPlanner, opts: PlanOptions, s0: Pose3, g0: Pose3, poses: list[Pose3] | None, stats: dict[str, Any],
                           common: dict[str, Any], progress: Callable[[str], None] | None) -> PlanResult | None:
    """The cheaper by the exact model of the sampled route and the lattice check's route
    (None: the lattice found nothing cheaper, keep the sampled route)."""
    lat_poses = _lattice_post_pass(local, s0, g0, poses, opts.refine_trials, stats, progress)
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


def _route_cost(local: LocalPlanner, poses: Sequence[Pose3]) -> float:
    return sum(local.connect(a, b).cost for a, b in zip(poses[:-1], poses[1:]))


def _lattice_post_pass(local: LocalPlanner, s0: Pose3, g0: Pose3, poses: list[Pose3] | None, refine_trials: int, stats: dict[str, Any],
                       progress: Callable[[str], None] | None) -> list[Pose3] | None:
    """The deterministic check of a sampled route: A* over the state lattice, pruned by the
    sampled route's cost (so it only searches for something cheaper; with a 15 % allowance
    for the fast path's error against the exact model, which then judges both), then the
    same local descent without a deadline. Returns the refined lattice route (None: the
    lattice has nothing cheaper); ``stats["lattice_check"]`` says what it did. Seeds that
    differ only by where their sampled search stopped end at the same lattice route
    unless they found one the exact model rates cheaper."""
    c_ompl = _route_cost(local, poses) if poses is not None else math.inf
    if progress:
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
    from skidsteer.model.steady import steady_state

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


def route_result(local: LocalPlanner, poses: Sequence[Pose3], common: dict[str, Any], progress: Callable[[str], None] | None = None,
                 verify: bool = True) -> PlanResult:
    """Rebuild a route from its poses with the local planner and evaluate it exactly.

    With ``verify`` (the default) the route is verified at every verification point
    (``ArcModel.dense_samples``: every 5 mm of wheel travel, every 0.01 rad of a turn in
    place, with the map's grade along the heading and terrain at each): the speeds are the
    fastest that keep every limit there, a fixed speed over a limit is slowed in that chunk,
    and a route still over a limit by more than ``VERIFY_TOL_PCT`` is refused.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal.
    common : dict
        The result fields every outcome shares (objective, planner, map, start, goal, ...).
    progress : callable, optional
    verify : bool
        Verify densely (False: the speeds from 5 cm samples, no ``verified``; for the
        benchmark of the verification's cost).

    Returns
    -------
    PlanResult
        ``NO_FEASIBLE_ROUTE`` when an edge or (at any speed) a segment is infeasible.
    """
    conns: list[Connection] = [local.connect(a, b) for a, b in zip(poses[:-1], poses[1:])]
    if not all(c.feasible for c in conns):
        return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message="the planner's path has an infeasible edge", **common)
    pieces: list[Piece] = []
    speeds: list[float] = []
    for a, c in zip(poses[:-1], conns):
        ps = c.pieces(a)
        pieces += ps
        speeds += list(c.speeds)
    model = local.model
    if progress:
        progress("re-evaluating the route with the exact model")
    repaired = 0
    if local.speed_mps is None:
        # the final speeds come from the exact model at the route's verification points (the
        # planner's are from the fast path at coarser samples): the fastest feasible speed of
        # each chunk (with the robot's effects, its least-cost one), 2 % in reserve
        how = dict(chunk_m=local.chunk_m, objective=local.objective, weight_w=local.weight_w)
        ex_v = model.dense_speeds(pieces, local.max_speed_mps, **how) if verify else model.exact_speeds(pieces, local.max_speed_mps, **how)
        if np.isnan(ex_v).any():
            return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message="the exact model finds a segment infeasible at any speed", **common)
        speeds = [float(v) for v in ex_v]
    ver = None
    clear = math.nan
    if verify:
        # continuously clear, not only at the search's samples: refused like a limit exceeded
        clear = min_clearance_m(model.map, pieces)
        if not clear > 0.0:
            return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message=f"the dense verification finds the robot disc (radius {model.map.robot_radius_m:g} m) "
                              f"{-clear * 100:.1f} cm into an obstacle, no-go area or the map's bounds (checked every {CLEAR_DS_M * 100:g} cm)", **common)
        ver = model.verify(pieces, speeds, chunk_m=local.chunk_m)
        bad = np.flatnonzero(ver.chunk_excess_pct > VERIFY_TOL_PCT)
        if bad.size:  # a fixed speed (or yaw rate) over a limit somewhere: slow that chunk down
            ok_v = model.dense_speeds(pieces, np.asarray(speeds, float), chunk_m=local.chunk_m)
            if np.isnan(ok_v[bad]).any():
                k = int(bad[np.isnan(ok_v[bad])][0])
                return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message=f"the exact model finds chunk {k} of the route infeasible at any speed (verified densely)", **common)
            speeds = [float(ok_v[k]) if k in set(bad.tolist()) else v for k, v in enumerate(speeds)]
            repaired = int(bad.size)
            ver = model.verify(pieces, speeds, chunk_m=local.chunk_m)
        if ver.worst_excess_pct > VERIFY_TOL_PCT:  # never expected after the repair: refuse rather than report it within limits
            return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message=f"the dense verification finds a limit exceeded by {ver.worst_excess_pct:.2f} %", **common)
    ex = model.exact(pieces, speeds, chunk_m=local.chunk_m)
    segs = _segments(model, pieces, speeds, ex, local.chunk_m, ver)
    fast = {"energy_j": sum(c.energy_j for c in conns), "time_s": sum(c.time_s for c in conns), "length_m": sum(c.length_m for c in conns)}
    cost = sum(c.cost for c in conns)
    status = PlanStatus.OK
    msg = "" if ex.feasible else "the exact model finds a limit exceeded (see violations)"
    verified = None
    if ver is not None:
        verified = ver.to_dict() | {"repaired_chunks": repaired, "peak_power_w": ver.peak_power_w, "min_clearance_m": clear, "clearance_spacing_m": CLEAR_DS_M}
    return PlanResult(status, message=msg, poses=tuple(poses), pieces=tuple(pieces), speeds=tuple(speeds), planner_cost=cost, fast=fast, exact=ex, segments=segs,
                      verified=verified, **common)


def _segments(model: ArcModel, pieces: Sequence[Piece], speeds: Sequence[float], ex: ExactEvaluation, chunk_m: float,
              ver: RouteVerification | None = None) -> tuple[Segment, ...]:
    """One segment per chunk (a piece, or a part of it no longer than ``chunk_m``)."""
    smp = sample_pieces(pieces, ds=0.05, chunk_m=chunk_m)
    bounds = list(smp.chunk_starts) + [len(smp.x)]
    out = []

    def peak(k: int, a: int, b: int) -> dict[str, float]:  # the dense verification's where there is one
        if ver is not None:
            return {"left": float(ver.chunk_peak_power_w[0][k]), "right": float(ver.chunk_peak_power_w[1][k])}
        return {"left": float(np.max(ex.P_l[a:b])), "right": float(np.max(ex.P_r[a:b]))}

    for k in range(len(smp.chunk_starts)):
        a, b = bounds[k], bounds[k + 1]
        p = pieces[int(smp.chunk_piece[k])]
        s_start = float(smp.s[a] - smp.ds[a] / 2)
        s_piece0 = float(sum(q.length_m for q in pieces[: int(smp.chunk_piece[k])]))
        from .dubins import propagate

        start = propagate(p.travel_start, p.curvature, s_start - s_piece0)
        if p.reverse:
            start = (start[0], start[1], start[2] - math.pi)
        length = float(np.sum(smp.ds[a:b]))
        t_idx = int(ex.terrain[a])
        terr = model.map.terrains[t_idx]
        tip = p.turn_in_place
        rc = 0.0 if tip else math.inf if p.curvature == 0 else p.radius_m / terr.alpha
        if p.reverse:  # the command in the vehicle's frame: speed -v, radius -R/alpha
            rc = -rc
        out.append(
            Segment(
                start=start, length_m=length, radius_m=p.radius_m, commanded_radius_m=rc, speed_mps=0.0 if tip else -float(speeds[k]) if p.reverse else float(speeds[k]),
                terrain=terr.name, pitch_rad=float(np.mean(ex.pitch[a:b])), energy_j=float(ex.chunk_energy_j[k]),
                time_s=float(ex.chunk_time_s[k]), peak_power_w=peak(k, a, b),
                kind=p.kind, angle_rad=p.angle_rad if tip else 0.0, yaw_rate_rps=math.copysign(float(speeds[k]), p.angle_rad) if tip else 0.0,
            )
        )
    return tuple(out)


def shortcut_route(local: LocalPlanner, poses: Sequence[Pose3]) -> list[Pose3]:
    """Greedy shortcutting with the local planner (deterministic).

    A run of edges is replaced by one direct connection when that is feasible and cheaper
    for the objective.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal.

    Returns
    -------
    list of (float, float, float)
        A subsequence of ``poses`` with the same ends.
    """
    pts = list(poses)
    i = 0
    while i < len(pts) - 2:
        seg_costs = [local.connect(a, b).cost for a, b in zip(pts[i:-1], pts[i + 1 :])]
        cum = np.cumsum(seg_costs)
        best = None
        for j in range(len(pts) - 1, i + 1, -1):
            c = local.connect(pts[i], pts[j])
            if c.feasible and c.cost < cum[j - i - 1] - 1e-9:
                best = j
                break
        if best is not None:
            pts = pts[: i + 1] + pts[best:]
        i += 1
    return pts


def _poses_near_ends(local: LocalPlanner, poses: Sequence[Pose3], spacing_m: float) -> list[Pose3]:
    """Insert poses on each edge's own connection ``spacing_m`` from both of its ends (one in
    the middle of an edge shorter than twice that, none on one shorter than ``spacing_m``):
    the route is unchanged, the new poses are degrees of freedom next to its vertices."""
    from .dubins import propagate

    out: list[Pose3] = [poses[0]]
    for a, b in zip(poses[:-1], poses[1:]):
        c = local.connect(a, b)
        L = c.length_m if c.feasible and math.isfinite(c.length_m) else 0.0
        at = [spacing_m, L - spacing_m] if L > 2 * spacing_m else [L / 2] if L > spacing_m else []
        pieces = c.pieces(a) if at else []
        new: list[Pose3] = []
        for s in at:
            for p in pieces:
                if p.turn_in_place:
                    continue
                if s <= p.length_m:
                    q = propagate(p.travel_start, p.curvature, s)
                    new.append((q[0], q[1], q[2] - math.pi) if p.reverse else q)
                    break
                s -= p.length_m
        # kept where the pieces reconnect feasibly and within 1 % of the edge's cost (their
        # chunks differ; a pose next to an obstacle may not reconnect)
        chain = [a] + new + [b]
        parts = [local.connect(u, w) for u, w in zip(chain[:-1], chain[1:])]
        if new and all(q.feasible for q in parts) and sum(q.cost for q in parts) <= c.cost + 0.01 * max(1.0, abs(c.cost)):
            out += new
        out.append(b)
    return out


#: cap on the candidate poses the continuous vertex polish costs (``polish_vertices``)
POLISH_TRIALS = 6000
#: the polish's first and last step [m]
POLISH_STEPS_M = (0.5, 0.004)
#: the polish adds a pose along edges longer than this before its second descent [m]
POLISH_INSERT_M = 1.5


@dataclass
class RefineStats:
    """What ``refine_route`` did.

    Attributes
    ----------
    cost_before, cost_after : float
        The route's cost (objective's unit).
    trials, accepted : int
        Moves tried and kept.
    seconds : float
    stopped_by : str
        ``"converged"``, ``"trials"`` or ``"time"``.
    polish_trials, polish_accepted, polish_removed : int
        The continuous polish's candidate poses costed, moves kept and vertices removed.
    """

    cost_before: float = math.inf
    cost_after: float = math.inf
    trials: int = 0
    accepted: int = 0
    seconds: float = 0.0
    stopped_by: str = "converged"
    polish_trials: int = 0
    polish_accepted: int = 0
    polish_removed: int = 0

    def to_dict(self) -> dict[str, Any]:
        """The statistics as a JSON-ready dict."""
        return dict(self.__dict__)


def refine_route(
    local: LocalPlanner, poses: Sequence[Pose3], *, max_trials: int = 1500, deadline: float | None = None, spacing_m: float = POLISH_INSERT_M,
    polish_trials: int = POLISH_TRIALS,
) -> tuple[list[Pose3], RefineStats]:
    """Local descent of the route's objective over its interior poses, then shortcutting.

    The planner's answer is a sample-based approximation; this moves each waypoint sideways,
    along its heading and in heading, keeping a move when the two edges it touches get
    cheaper and stay feasible, with the step halved when a sweep finds nothing. Costs are the
    local planner's, which agree with the exact model to ~1 % (same margin, same speed rule;
    docs/planner.md). Deterministic unless ``deadline`` stops it first. Never returns a
    dearer route.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal.
    max_trials : int
        Cap on the moves tried.
    deadline : float, optional
        A ``time.monotonic()`` value to stop at.
    spacing_m : float
        The polish adds poses near the ends of edges longer than this [m]
        (``polish_vertices``'s ``insert_m``).
    polish_trials : int
        Cap on the candidate poses of the final continuous polish (``polish_vertices``).

    Returns
    -------
    poses : list of (float, float, float)
    stats : RefineStats
    """
    t0 = time.monotonic()
    st = RefineStats()

    def cost(a: Pose3, b: Pose3) -> float:
        return local.connect(a, b).cost

    def total(pts: Sequence[Pose3]) -> float:
        return sum(cost(a, b) for a, b in zip(pts[:-1], pts[1:]))

    orig = list(poses)
    st.cost_before = total(orig)
    pts = shortcut_route(local, orig)
    free = local._tables.free_at
    # the few poses the shortcut kept, coarse steps in their own frame (moves of metres,
    # heading included), then the continuous polish (fine steps, headings re-aimed, poses
    # added near the ends of long edges so the route can bend where it had no waypoint)
    _descend(pts, st, cost, free, max_trials, deadline, 2.0, DESCENT_STEP_MIN_M)
    pts = shortcut_route(local, pts)
    if st.stopped_by != "time":  # its own trial budget
        pts = polish_vertices(local, pts, st, max_trials=polish_trials, deadline=deadline, insert_m=spacing_m)
    st.cost_after = total(pts)
    if not st.cost_after <= st.cost_before:
        pts, st.cost_after = orig, st.cost_before
    st.seconds = time.monotonic() - t0
    return pts, st


def polish_vertices(local: LocalPlanner, poses: Sequence[Pose3], st: RefineStats | None = None, *, max_trials: int = POLISH_TRIALS,
                    deadline: float | None = None, steps_m: tuple[float, float] = POLISH_STEPS_M, insert_m: float = POLISH_INSERT_M) -> list[Pose3]:
    """Continuous polish of a route's interior vertices with the local planner's costs.

    A route from a search has its vertices where the search put them (lattice points,
    samples) and its headings from a finite set. This compass search moves each interior
    vertex in 8 directions by a step halved from ``steps_m[0]`` to ``steps_m[1]``; each
    candidate position keeps the vertex's heading or is re-aimed along the bearing from the
    vertex before or to the vertex after (forward, and backward where reversing is allowed):
    a turn in place then sits at the vertex and the straights on either side take any
    heading, so the route is not bound to the search's directions. A vertex is dropped when
    one connection past it costs no more than its two edges; after the first descent a pose
    is added along every edge longer than ``insert_m`` (on the edge's own curve: the route
    is unchanged) and the descent runs once more from a quarter of the first step, so the
    route can bend round a corner or a hill where it had no vertex.

    Every candidate is costed by the local planner (its words, limits, clearance and speed
    rule; a candidate edge tries the words at the radius the edge uses now and the words
    without arcs, a subset, so its cost bounds the full connection's), so the route stays
    feasible and a move is kept only when the route gets cheaper. Deterministic unless
    ``deadline`` stops it.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal; the ends stay.
    st : RefineStats, optional
        Counts the trials (``polish_trials``, ``polish_accepted``, ``polish_removed``).
    max_trials : int
        Cap on the candidate poses costed.
    deadline : float, optional
        A ``time.monotonic()`` value to stop at.
    steps_m : (float, float)
        First and last step [m].
    insert_m : float
        Edges longer than this get a pose added before the second descent [m].

    Returns
    -------
    list of (float, float, float)
        The polished poses (never a dearer route than ``poses``).
    """
    st = st if st is not None else RefineStats()
    pts = list(poses)
    budget = [0]

    def out_of_budget() -> bool:
        return budget[0] >= max_trials or (deadline is not None and time.monotonic() >= deadline)

    _polish_pass(local, pts, st, budget, out_of_budget, steps_m[0], steps_m[1], drop=True)
    if not out_of_budget() and len(pts) > 2:
        # the added poses are collinear: dropped only after they had their chance to move
        before = list(pts)
        pts[:] = _poses_near_ends(local, pts, insert_m)
        _polish_pass(local, pts, st, budget, out_of_budget, steps_m[0] / 4, steps_m[1], drop=False)
        _polish_pass(local, pts, st, budget, out_of_budget, steps_m[1], steps_m[1], drop=True)
        if not _route_cost(local, pts) < _route_cost(local, before):
            pts[:] = before
    st.polish_trials += budget[0]
    if out_of_budget() and st.stopped_by == "converged":
        st.stopped_by = "trials" if budget[0] >= max_trials else "time"
    return pts


def _edge_words(local: LocalPlanner, a: Pose3, b: Pose3, like: Connection) -> list[Any]:
    """The candidate words a -> b at the radius ``like`` uses, and those without arcs."""
    r = like.word.radius_m if like.word is not None else math.inf
    return local.words(a, b, radii_m=(r,))


def _polish_pass(local: LocalPlanner, pts: list[Pose3], st: RefineStats, budget: list[int], out_of_budget: Callable[[], bool], step: float, step_min: float,
                 drop: bool) -> None:
    """One compass descent of ``polish_vertices`` over ``pts`` (in place); ``drop``: a
    vertex no move improves is dropped where the route is no dearer without it."""
    free = local._tables.free_at
    dirs = tuple((math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)) for k in range(8))
    # heading of a candidate: kept, or along the bearing from the vertex before / to the
    # vertex after (and those reversed where reversing is allowed)
    aims = [(0, 0.0)] + [(side, f) for side in (1, 2) for f in ((0.0, math.pi) if local.reverse else (0.0,))]

    def pose(a: Pose3, p: Pose3, b: Pose3, x: float, y: float, aim: tuple[int, float]) -> Pose3:
        side, f = aim
        if side == 0:
            return (x, y, p[2])
        h = math.atan2(y - a[1], x - a[0]) if side == 1 else math.atan2(b[1] - y, b[0] - x)
        return (x, y, math.remainder(h + f, 2 * math.pi))

    def costs(a: Pose3, b: Pose3, qs: list[Pose3], ca: Connection, cb: Connection) -> list[float]:
        budget[0] += len(qs)
        n = len(qs)
        cs = local.connect_many([(a, q, _edge_words(local, a, q, ca)) for q in qs] + [(q, b, _edge_words(local, q, b, cb)) for q in qs])
        return [cs[k].cost + cs[n + k].cost if cs[k].feasible and cs[n + k].feasible else math.inf for k in range(n)]

    while step >= step_min and not out_of_budget():
        improved = False
        i = 1
        while i < len(pts) - 1 and not out_of_budget():
            a, p, b = pts[i - 1], pts[i], pts[i + 1]
            ca, cb = local.connect(a, p), local.connect(p, b)
            base = ca.cost + cb.cost
            if not math.isfinite(base):
                i += 1
                continue
            moves = [(d, aim) for d in dirs for aim in aims if free(p[0] + step * d[0], p[1] + step * d[1])]
            cands = [pose(a, p, b, p[0] + step * d[0], p[1] + step * d[1], aim) for d, aim in moves]
            cs = costs(a, b, cands, ca, cb) if cands else []
            tol = 1e-9 * max(1.0, abs(base))
            # the cheapest candidate whose edges are clear at dense samples too (the costs
            # sample every ds; a move must not slip a corner between two samples)
            k = next((k for k in sorted(range(len(cs)), key=cs.__getitem__)[:4] if cs[k] < base - tol and _dense_clear(local, a, cands[k], b)), -1)
            if k >= 0:
                q, best = cands[k], cs[k]
                (dx, dy), aim = moves[k]
                far = 2 * step
                # keep going the same way with the step doubled while that pays
                while not out_of_budget() and free(p[0] + far * dx, p[1] + far * dy):
                    q2 = pose(a, p, b, p[0] + far * dx, p[1] + far * dy, aim)
                    c2 = costs(a, b, [q2], ca, cb)[0]
                    if not c2 < best - tol or not _dense_clear(local, a, q2, b):
                        break
                    q, best, far = q2, c2, 2 * far
                pts[i] = q
                st.polish_accepted += 1
                improved = True
            elif drop:
                # no move helps: drop the vertex if the route is no dearer without it
                # (collinear vertices differ by their chunking only)
                direct = local.connect(a, b)
                if direct.feasible and direct.cost <= base * (1 + 1e-9):
                    del pts[i]
                    st.polish_removed += 1
                    improved = True
                    continue
            i += 1
        if not improved:
            # no vertex moves alone: slide neighbouring pairs together (both edges of a
            # crossing move at once) before the step is halved
            for i in range(1, len(pts) - 2):
                if out_of_budget():
                    break
                improved |= _pair_move(local, pts, i, step, dirs, budget, st)
        if not improved:
            step /= 2


def _pair_move(local: LocalPlanner, pts: list[Pose3], i: int, step: float, dirs: Sequence[tuple[float, float]], budget: list[int], st: RefineStats) -> bool:
    """Translate vertices ``i`` and ``i + 1`` together by ``step`` in the cheapest of ``dirs``
    where that makes the route cheaper and stays clear (in place; True if moved)."""
    free = local._tables.free_at
    a, p, q, b = pts[i - 1], pts[i], pts[i + 1], pts[i + 2]
    c0, c1, c2 = local.connect(a, p), local.connect(p, q), local.connect(q, b)
    base = c0.cost + c1.cost + c2.cost
    if not math.isfinite(base):
        return False
    moved = [((p[0] + step * dx, p[1] + step * dy, p[2]), (q[0] + step * dx, q[1] + step * dy, q[2])) for dx, dy in dirs]
    moved = [m for m in moved if free(m[0][0], m[0][1]) and free(m[1][0], m[1][1])]
    if not moved:
        return False
    budget[0] += len(moved)
    n = len(moved)
    cs = local.connect_many([(a, m[0], _edge_words(local, a, m[0], c0)) for m in moved] + [(m[0], m[1], _edge_words(local, m[0], m[1], c1)) for m in moved]
                            + [(m[1], b, _edge_words(local, m[1], b, c2)) for m in moved])
    tot = [cs[k].cost + cs[n + k].cost + cs[2 * n + k].cost if cs[k].feasible and cs[n + k].feasible and cs[2 * n + k].feasible else math.inf for k in range(n)]
    for k in sorted(range(n), key=tot.__getitem__)[:4]:
        if not tot[k] < base - 1e-9 * max(1.0, abs(base)):
            break
        if _dense_clear(local, a, moved[k][0], moved[k][1]) and _dense_clear(local, moved[k][0], moved[k][1], b):
            pts[i], pts[i + 1] = moved[k]
            st.polish_accepted += 1
            return True
    return False


#: spacing of the polish's clearance check along a moved vertex's edges [m]
CLEAR_DS_M = 0.01


def path_points(pieces: Sequence[Piece], ds_m: float = CLEAR_DS_M) -> tuple[np.ndarray, np.ndarray]:
    """Points of the robot's centre along pieces, at most ``ds_m`` apart, both ends of
    every piece included (a turn in place: its point).

    Parameters
    ----------
    pieces : sequence of Piece
    ds_m : float
        Largest spacing along a piece [m].

    Returns
    -------
    x, y : ndarray
        [m].
    """
    from skidsteer.model.kinematics import arc_pose

    xs, ys = [np.zeros(0)], [np.zeros(0)]
    for p in pieces:
        x0, y0, h0 = p.travel_start
        if p.turn_in_place:
            xs.append(np.array([x0])), ys.append(np.array([y0]))
            continue
        s = np.linspace(0.0, p.length_m, max(2, math.ceil(p.length_m / ds_m) + 1))
        x, y, _ = arc_pose(np.full(s.shape, x0), np.full(s.shape, y0), np.full(s.shape, h0), s, p.curvature * s)
        xs.append(x), ys.append(y)
    return np.concatenate(xs), np.concatenate(ys)


def min_clearance_m(tmap: TerrainMap, pieces: Sequence[Piece], ds_m: float = CLEAR_DS_M) -> float:
    """The least gap between the robot's disc and the nearest bound, obstacle or no-go area
    along pieces, checked every ``ds_m`` on the exact map (``TerrainMap.clearance_m`` less
    ``robot_radius_m``; > 0: clear).

    Parameters
    ----------
    tmap : TerrainMap
    pieces : sequence of Piece
    ds_m : float
        Spacing of the check along a piece [m].

    Returns
    -------
    float
        [m] (``inf`` without pieces).
    """
    x, y = path_points(pieces, ds_m)
    return float(np.min(tmap.clearance_m(x, y)) - tmap.robot_radius_m) if x.size else math.inf


def _dense_clear(local: LocalPlanner, a: Pose3, q: Pose3, b: Pose3) -> bool:
    """Whether the route's connections a -> q -> b are clear of obstacles every
    ``CLEAR_DS_M`` along their pieces (on the conservative raster: the polish is fast)."""
    for u, w in ((a, q), (q, b)):
        x, y = path_points(local.connect(u, w).pieces(u))
        if not bool(np.all(local.model.raster.is_free(x, y))):
            return False
    return True


#: the coarse descent's last step [m] (the polish takes over below it)
DESCENT_STEP_MIN_M = 0.2


def _descend(pts: list[Pose3], st: RefineStats, cost: Callable[[Pose3, Pose3], float], free: Callable[[float, float], bool], max_trials: int, deadline: float | None, step0: float,
             step_min: float = 0.1) -> None:
    """Pattern search over the interior poses of ``pts`` (in place); steps ``step0`` [m]
    (and ``step0 / 5`` rad) halved down to ``step_min``."""
    step_xy, step_h = step0, step0 / 5
    while step_xy >= step_min:
        improved = False
        for i in range(1, len(pts) - 1):
            a, p, b = pts[i - 1], pts[i], pts[i + 1]
            best = cost(a, p) + cost(p, b)
            ch, sh = math.cos(p[2]), math.sin(p[2])
            for dl, dt, dh in ((step_xy, 0, 0), (-step_xy, 0, 0), (0, step_xy, 0), (0, -step_xy, 0), (0, 0, step_h), (0, 0, -step_h)):
                if st.trials >= max_trials or (deadline is not None and time.monotonic() >= deadline):
                    st.stopped_by = "trials" if st.trials >= max_trials else "time"
                    break
                q = (p[0] + dt * ch - dl * sh, p[1] + dt * sh + dl * ch, p[2] + dh)
                if not free(q[0], q[1]):
                    continue
                st.trials += 1
                c = cost(a, q) + cost(q, b)
                if c < best - 1e-9:
                    best, p = c, q
                    ch, sh = math.cos(p[2]), math.sin(p[2])
                    st.accepted += 1
                    improved = True
            pts[i] = p
            if st.stopped_by != "converged":
                break
        if st.stopped_by != "converged":
            break
        if not improved:
            step_xy, step_h = step_xy / 2, step_h / 2


# ---------------------------------------------------------------------------------------
# OMPL


@contextlib.contextmanager
def ompl_setup(tmap: TerrainMap, local: LocalPlanner, s0: Pose3, g0: Pose3, guard: Any, *, symmetric: bool = False) -> Iterator[Any]:
    """An OMPL ``SimpleSetup`` for one query, with this package's checks and objective.

    The validity checker, motion validator and objective are this package's (OMPL's
    ``PathLengthOptimizationObjective`` for ``length``). Use it as a context manager and keep
    nothing OMPL beyond the block: on exit the problem is cleared and every reference
    dropped, so that no ``SpaceInformation`` (and no Python callback object it holds) is
    alive at interpreter exit, which nanobind would report as leaked.

    Parameters
    ----------
    tmap : TerrainMap
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    s0, g0 : (float, float, float)
        Start and goal (x [m], y [m], heading [rad]).
    guard : CallbackGuard
        Collects the callbacks' exceptions.
    symmetric : bool
        The symmetrised Dubins space (RRT*, PRM* assume a symmetric distance).

    Yields
    ------
    ompl.geometric.SimpleSetup
    """
    from ompl import base as ob
    from ompl import geometric as og

    from . import ompl_adapter as oa

    space = oa.make_space(tmap, local, symmetric=symmetric)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    ss.setStateValidityChecker(oa.MapValidityChecker(si, tmap, guard))
    si.setMotionValidator(oa.ArcMotionValidator(si, local, guard))
    if local.objective == "length":
        obj = ob.PathLengthOptimizationObjective(si)
    else:
        # no cost-to-go for informed samplers: the wheel cannot take a Python one
        # (EXPLAINED_MESSAGES); BIT*'s queue orders by motionCostHeuristic to the goal
        obj = oa.ArcObjective(si, local, guard)
    ss.setOptimizationObjective(obj)
    a = space.allocState()
    a.setX(s0[0]); a.setY(s0[1]); a.setYaw(s0[2])  # noqa: E702
    b = space.allocState()
    b.setX(g0[0]); b.setY(g0[1]); b.setYaw(g0[2])  # noqa: E702
    ss.setStartAndGoalStates(a, b, 1e-6)
    del obj, a, b, si, space
    try:
        yield ss
    finally:
        ss.clear()
        del ss


def _run_ompl(
    tmap: TerrainMap, local: LocalPlanner, key: str, s0: Pose3, g0: Pose3, time_s: float, iterations: int, seed: int, trace_dt: float | None = None
) -> tuple[list[Pose3] | None, dict[str, Any]]:
    """Build the OMPL setup, solve, and return plain poses and statistics. Everything OMPL
    is created and released inside this function, also when a callback failed.

    ``trace_dt`` [s]: solve in increments of this length and record the best cost after
    each (``stats["cost_trace"]``: [elapsed s, iterations, best cost]); the planners
    continue their search across ``solve`` calls, so the route is the same kind of answer.
    """
    from . import ompl_adapter as oa

    guard = oa.CallbackGuard()
    oa.seed_ompl(seed)
    counter = [0, 0]
    stats: dict[str, Any] = {"seed": seed}
    poses: list[Pose3] | None = None
    with oa.ompl_log() as log, ompl_setup(tmap, local, s0, g0, guard, symmetric=key in oa._SYMMETRIC_SPACE) as ss:
        si = ss.getSpaceInformation()
        planner = oa.make_planner(key, si)
        try:
            ss.setPlanner(planner)
            ss.setup()
            t0, c0 = time.monotonic(), time.thread_time()
            if key == "prmstar":
                planner.growRoadmapPtc(oa.termination(guard, time_s, iterations, counter))
                stats["solve_s"] = time.monotonic() - t0
                if not guard.failed:
                    poses = _roadmap_query(planner, si, local, s0, g0)
            else:
                trace = []
                while True:
                    left = time_s - (time.monotonic() - t0)
                    before = counter[0]
                    ss.solve(oa.termination(guard, min(left, trace_dt or left), iterations, counter))
                    el = time.monotonic() - t0
                    if trace_dt:
                        trace.append([el, counter[0], float(planner.bestCost().value())])
                    # stop: budget spent, or the planner returned on its own (BIT* stops once
                    # its solution costs no more than the heuristic lower bound)
                    if guard.failed or trace_dt is None or el >= time_s or counter[0] > iterations or counter[0] - before <= 1:
                        break
                stats["solve_s"] = time.monotonic() - t0
                if trace_dt:
                    stats["cost_trace"] = trace
                if ss.haveExactSolutionPath() and not guard.failed:
                    poses = [oa.pose_of(s) for s in ss.getSolutionPath().getStates()]
            # OMPL's own answer, before any refinement or lattice check (the benchmarks'
            # "OMPL alone"): whether it found an exact solution and what the objective says it costs
            spent = time.monotonic() - t0
            # this thread's CPU time in the search (the planners run on it): a rate apart from the machine's load
            stats["solve_cpu_s"] = time.thread_time() - c0
            stats["ompl_solved"] = poses is not None
            stats["ompl_cost"] = _route_cost(local, poses) if poses is not None else None
            stats["iterations"] = counter[0]
            stats["stopped_by"] = "iterations" if counter[0] > iterations else "time" if spent >= time_s * 0.999 else "converged"
            stats.update(_graph_size(planner, si, key))
            stats["callbacks"] = dict(guard.calls)
        finally:
            # the planner first (it holds the problem), then the setup (ompl_setup's exit)
            planner.clear()
            del planner, si
    del ss  # the with-target stays bound: drop it before a traceback could hold this frame
    stats["ompl_messages"] = log.to_dict()
    guard.reraise()  # after the setup is released
    if poses is not None and len(poses) >= 2:
        poses[0] = s0
        poses[-1] = g0
    return poses, stats


def _graph_size(planner: Any, si: Any, key: str) -> dict[str, int]:
    """Size of the planner's graph. BIT* is asked for its batch count only: its
    ``getPlannerData`` copies every sample into a function-local *static* set inside OMPL
    (``BITstar::ImplicitGraph::getGraphAsPlannerData``, "so that the states live as long as
    the program"), which keeps the ``SpaceInformation`` alive until exit and makes nanobind
    report it as leaked (see docs/planner.md)."""
    from ompl import base as ob

    if key == "bitstar":
        return {"batches": int(planner.numBatches())}
    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    n = int(pd.numVertices())
    del pd
    return {"vertices": n}


def _roadmap_query(planner: Any, si: Any, local: LocalPlanner, s0: Pose3, g0: Pose3, k_conn: int = 15) -> list[Pose3] | None:
    """Directed A* over PRM*'s roadmap (edges costed by the local planner in the direction
    of travel; start and goal joined to their nearest roadmap vertices)."""
    from ompl import base as ob

    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    n = pd.numVertices()
    verts = [(pd.getVertex(i).getState()) for i in range(n)]
    pts: list[Pose3] = [(s.getX(), s.getY(), s.getYaw()) for s in verts]
    adj: list[set[int]] = [set(pd.getEdges(i)) for i in range(n)]
    for i in range(n):
        for j in adj[i]:
            adj[j].add(i)
    S, Gi = n, n + 1
    pts += [s0, g0]
    adj += [set(), set()]
    xy = np.array([(p[0], p[1]) for p in pts[:n]]) if n else np.zeros((0, 2))
    for idx, p in ((S, s0), (Gi, g0)):
        if n:
            d = np.hypot(xy[:, 0] - p[0], xy[:, 1] - p[1])
            for j in np.argsort(d)[:k_conn]:
                adj[idx].add(int(j))
                adj[int(j)].add(idx)
    adj[S].add(Gi)
    best = {S: 0.0}
    parent: dict[int, int] = {}
    heap = [(local.heuristic(s0, g0), 0.0, S)]
    done: set[int] = set()
    while heap:
        _, g, u = heapq.heappop(heap)
        if u in done:
            continue
        if u == Gi:
            path = [u]
            while path[-1] != S:
                path.append(parent[path[-1]])
            return [pts[i] for i in reversed(path)]
        done.add(u)
        for v in adj[u]:
            if v in done:
                continue
            c = local.connect(pts[u], pts[v])
            if not c.feasible:
                continue
            nv = g + c.cost
            if nv < best.get(v, math.inf):
                best[v] = nv
                parent[v] = u
                heapq.heappush(heap, (nv + local.heuristic(pts[v], g0), nv, v))
    return None


__all__ = ["solve", "solve_with", "PlanOptions", "PlanResult", "Segment", "route_result", "VERIFY_TOL_PCT", "shortcut_route", "refine_route", "polish_vertices", "RefineStats", "POLISH_TRIALS", "arc_model", "DEFAULT_ITERATIONS"]
