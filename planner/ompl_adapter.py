"""OMPL plug-in: validity checker, motion validator, optimisation objectives and a planner
factory for the ``ompl`` 2.x (nanobind) Python bindings.

Drop-in use in your own OMPL setup::

    local = LocalPlanner(ArcModel(vehicle, tmap), "energy")
    space = make_space(tmap, local)                       # DubinsStateSpace at the smallest radius
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    guard = CallbackGuard()
    ss.setStateValidityChecker(MapValidityChecker(si, tmap, guard))
    si.setMotionValidator(ArcMotionValidator(si, local, guard))
    ss.setOptimizationObjective(ArcObjective(si, local, guard))

The state space is OMPL's ``DubinsStateSpace`` at the smallest candidate radius: its
distance and interpolation steer the planner; whether a motion is valid and what it costs
is decided by the ``LocalPlanner``, which connects the two states by the cheapest feasible
Dubins word over the map's candidate radii. A path is therefore its states plus the local
planner, and ``plan.py`` rebuilds it that way.

Traps of the 2.0.1 wheel handled here:

- a Python exception raised in a callback would escape ``solve()`` (or worse, abort):
  every callback runs under a ``CallbackGuard`` that records the first exception, answers
  "invalid"/"infinite cost" and stops the planner through its termination condition; the
  exception is re-raised after ``solve()`` returns;
- OMPL's log defaults to debug on stdout: ``quiet_ompl()`` sets it to warnings (which go
  to stderr) for the duration of a solve and restores it;
- objects alive at interpreter exit print nanobind "leaked" reports: the subclasses here
  keep no ``SpaceInformation`` (they only pass it to the base class) and ``plan.solve``
  builds the whole setup inside a function, so it is freed on return;
- Dubins distance is asymmetric and RRT*/PRM* warn and assume symmetry: for them the space
  is the symmetrised Dubins space (distance = min of both directions, used only for
  neighbour search) while the objectives declare ``isSymmetric() = False`` so RRT* costs
  each rewiring in its own direction; PRM*'s undirected roadmap is searched by a directed
  A* in Python (``plan.py``) with each edge costed in the direction of travel;
- ``PRMstar.solve`` checks for solutions on a second thread that deadlocks on Python
  callbacks (the binding does not release the GIL), so the roadmap is grown with
  ``growRoadmapPtc`` on this thread and queried in Python;
- ``oc.SST`` has no Python constructor: only geometric planners are offered.
"""

from __future__ import annotations

import contextlib
import math
import time
from typing import Any, Callable, Iterator

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .local import LocalPlanner
from .maps import TerrainMap

#: planner names accepted by ``--planner`` (case-insensitive) -> OMPL class name
PLANNERS = {
    "rrtstar": "RRTstar",
    "informedrrtstar": "InformedRRTstar",
    "bitstar": "BITstar",
    "prmstar": "PRMstar",
    "aorrtc": "AORRTC",
}
DEFAULT_PLANNER = "bitstar"
_SYMMETRIC_SPACE = {"rrtstar", "informedrrtstar", "prmstar"}


def planner_key(name: str) -> str:
    """Normalise a planner name (``RRT*``, ``rrtstar``, ``BITstar`` ...) or raise
    ``KeyError`` listing the known ones."""
    key = name.strip().lower().replace("*", "star").replace("-", "").replace("_", "")
    if key not in PLANNERS:
        raise KeyError(f"unknown planner {name!r}; known: {', '.join(PLANNERS)}")
    return key


@contextlib.contextmanager
def quiet_ompl(level: Any = None) -> Iterator[None]:
    """OMPL log at ``LOG_WARN`` (warnings and errors, on stderr) inside the block."""
    old = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_WARN if level is None else level)
    try:
        yield
    finally:
        ou.setLogLevel(old)


def seed_ompl(seed: int) -> None:
    """Seed OMPL's generator of RNG seeds (each planner's samplers draw from it). OMPL logs
    an error when reseeding after the first RNG was made; the reseeding still takes effect
    for every RNG made afterwards, which is what a fresh setup uses, so it is silenced."""
    old = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) if int(seed) > 0 else 1)
    finally:
        ou.setLogLevel(old)


class CallbackGuard:
    """Records the first exception raised in a Python callback so that it does not cross
    into OMPL; ``failed`` stops the planner via the termination condition."""

    def __init__(self) -> None:
        self.error: BaseException | None = None

    @property
    def failed(self) -> bool:
        return self.error is not None

    def record(self, e: BaseException) -> None:
        if self.error is None:
            self.error = e

    def reraise(self) -> None:
        if self.error is not None:
            raise self.error


def pose_of(state: Any) -> tuple[float, float, float]:
    return (state.getX(), state.getY(), state.getYaw())


class MapValidityChecker(ob.StateValidityChecker):
    """A state is valid when the robot disc is inside the map and clear of obstacles and
    no-go areas."""

    def __init__(self, si: ob.SpaceInformation, tmap: TerrainMap, guard: CallbackGuard) -> None:
        super().__init__(si)
        self._map = tmap
        self._guard = guard

    def isValid(self, state: Any) -> bool:
        try:
            import numpy as np

            return bool(self._map.is_free(np.array([state.getX()]), np.array([state.getY()]))[0])
        except BaseException as e:  # noqa: BLE001 - must not cross into C++
            self._guard.record(e)
            return False


class ArcMotionValidator(ob.MotionValidator):
    """A motion is valid when the local planner finds a connection that is clear of
    obstacles and, at the speed it is planned at, within every limit of each motor
    (power, voltage, current, wheel speed, left and right separately, and the total)."""

    def __init__(self, si: ob.SpaceInformation, local: LocalPlanner, guard: CallbackGuard) -> None:
        super().__init__(si)
        self._local = local
        self._guard = guard

    def checkMotion(self, s1: Any, s2: Any, *rest: Any) -> bool:
        try:
            return self._local.connect(pose_of(s1), pose_of(s2)).feasible
        except BaseException as e:  # noqa: BLE001
            self._guard.record(e)
            return False


class ArcObjective(ob.OptimizationObjective):
    """Energy [J], time [s] or weighted E + W T [J] of the local planner's connection,
    with an admissible ``motionCostHeuristic`` (and cost-to-go for informed samplers)."""

    def __init__(self, si: ob.SpaceInformation, local: LocalPlanner, guard: CallbackGuard) -> None:
        super().__init__(si)
        self._local = local
        self._guard = guard

    def stateCost(self, s: Any) -> ob.Cost:
        return ob.Cost(0.0)

    def motionCost(self, s1: Any, s2: Any) -> ob.Cost:
        try:
            return ob.Cost(self._local.connect(pose_of(s1), pose_of(s2)).cost)
        except BaseException as e:  # noqa: BLE001
            self._guard.record(e)
            return ob.Cost(math.inf)

    def motionCostHeuristic(self, s1: Any, s2: Any) -> ob.Cost:
        try:
            return ob.Cost(self._local.heuristic(pose_of(s1), pose_of(s2)))
        except BaseException as e:  # noqa: BLE001
            self._guard.record(e)
            return ob.Cost(0.0)

    def isSymmetric(self) -> bool:
        return False


def EnergyObjective(si: ob.SpaceInformation, local: LocalPlanner, guard: CallbackGuard) -> ArcObjective:
    """Energy drawn from the battery [J] (sigma per motor unless power is recovered)."""
    assert local.objective == "energy"
    return ArcObjective(si, local, guard)


def make_space(tmap: TerrainMap, local: LocalPlanner, symmetric: bool = False) -> ob.DubinsStateSpace:
    """OMPL's Dubins space at the smallest candidate radius, bounded by the map."""
    space = ob.DubinsStateSpace(min(local.radii_m), symmetric)
    b = ob.RealVectorBounds(2)
    x0, y0, x1, y1 = tmap.bounds
    b.setLow(0, x0)
    b.setLow(1, y0)
    b.setHigh(0, x1)
    b.setHigh(1, y1)
    space.setBounds(b)
    return space


def make_planner(name: str, si: ob.SpaceInformation) -> Any:
    """An OMPL geometric planner by (case-insensitive) name; see ``PLANNERS``."""
    return getattr(og, PLANNERS[planner_key(name)])(si)


def termination(guard: CallbackGuard, time_s: float, iterations: int | None, counter: list[int]) -> ob.PlannerTerminationCondition:
    """Stops after ``iterations`` checks of the condition (deterministic: single-threaded
    planners check it once per iteration), after ``time_s`` seconds, or when a callback
    failed. ``counter[0]`` counts the checks; ``counter[1]`` is set to 1 when time stopped it."""
    t_end = time.monotonic() + time_s

    def fn() -> bool:
        counter[0] += 1
        if guard.failed:
            return True
        if iterations is not None and counter[0] > iterations:
            return True
        if time.monotonic() >= t_end:
            counter[1] = 1
            return True
        return False

    return ob.PlannerTerminationCondition(fn)


def set_goal_heuristic(obj: ArcObjective, local: LocalPlanner, goal: tuple[float, float, float], guard: CallbackGuard) -> bool:
    """Cost-to-go for informed sampling: the admissible heuristic to the goal pose.

    The 2.0.1 wheel does not convert a Python callable to the ``std::function`` this
    needs; then this returns False and informed samplers fall back to rejection sampling
    on ``motionCostHeuristic`` (BIT* orders its search by ``motionCostHeuristic`` anyway)."""

    def ctg(state: Any, _goal: Any) -> ob.Cost:
        try:
            return ob.Cost(local.heuristic(pose_of(state), goal))
        except BaseException as e:  # noqa: BLE001
            guard.record(e)
            return ob.Cost(0.0)

    try:
        obj.setCostToGoHeuristic(ctg)
    except TypeError:
        return False
    return True


__all__ = [
    "PLANNERS",
    "DEFAULT_PLANNER",
    "planner_key",
    "quiet_ompl",
    "seed_ompl",
    "CallbackGuard",
    "MapValidityChecker",
    "ArcMotionValidator",
    "ArcObjective",
    "EnergyObjective",
    "make_space",
    "make_planner",
    "termination",
    "set_goal_heuristic",
]
_: Callable[..., Any] | None = None
