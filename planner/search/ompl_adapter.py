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

The state space is OMPL's ``DubinsStateSpace`` at the smallest candidate radius (its
``ReedsSheppStateSpace`` where reversing is allowed): its distance and interpolation steer
the planner; whether a motion is valid and what it costs is decided by the
``LocalPlanner``, which connects the two states by the cheapest feasible word (Dubins words
over the candidate radii, turns in place, backwards words). A path is therefore its states plus the local
planner, and ``plan.py`` rebuilds it that way.

Traps of the 2.0.1 wheel handled here:

- a Python exception raised in a callback would escape ``solve()`` (or worse, abort):
  every callback runs under a ``CallbackGuard`` that records the first exception, answers
  "invalid"/"infinite cost" and stops the planner through its termination condition; the
  exception is re-raised after ``solve()`` returns;
- OMPL's log defaults to debug on stdout: ``ompl_messages.quiet_ompl()`` sets it to warnings (which go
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
- ``oc.SST`` has no Python constructor: only geometric planners are offered;
- ``setCostToGoHeuristic`` refuses every Python callable (no caster for its
  ``std::function``) and ``costToGo``/``allocInformedStateSampler`` cannot be overridden:
  BIT*'s informed sampler rejects on the cost-to-come bound alone, while its queue and
  pruning use ``motionCostHeuristic`` (``LocalPlanner.bound``, which prices the least
  turning too) both ways (docs/planner.md, "OMPL alone").
"""

from __future__ import annotations

import math
import time
from typing import Any

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .local import LocalPlanner
from ..world.maps_model import TerrainMap

#: planner names accepted by ``--planner`` (case-insensitive) -> OMPL class name
PLANNERS = {
    "rrtstar": "RRTstar",
    "bitstar": "BITstar",
    "prmstar": "PRMstar",
    "aorrtc": "AORRTC",
}
DEFAULT_PLANNER = "bitstar"
_SYMMETRIC_SPACE = {"rrtstar", "prmstar"}


def planner_key(name: str) -> str:
    """Normalise a planner name (``RRT*``, ``rrtstar``, ``BITstar`` ...).

    Parameters
    ----------
    name : str

    Returns
    -------
    str
        A key of ``PLANNERS``.

    Raises
    ------
    KeyError
        An unknown name; the message lists the known ones (``plan.PlanOptions`` turns it
        into an ``InputError``).
    """
    key = name.strip().lower().replace("*", "star").replace("-", "").replace("_", "")
    if key not in PLANNERS:
        raise KeyError(f"unknown planner {name!r}; known: {', '.join(PLANNERS)}")
    return key


def seed_ompl(seed: int) -> None:
    """Seed OMPL's generator of RNG seeds (each planner's samplers draw from it).

    OMPL logs an error when reseeding after the first RNG was made; the reseeding still takes
    effect for every RNG made afterwards, which is what a fresh setup uses, so it is silenced.

    Parameters
    ----------
    seed : int
    """
    old = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) if int(seed) > 0 else 1)
    finally:
        ou.setLogLevel(old)


class CallbackError(RuntimeError):
    """A Python callback (validity checker, motion validator, objective) raised in OMPL.

    Raised after an OMPL ``solve`` in which a callback failed; the original exception is
    the ``__cause__``.
    """


class CallbackGuard:
    """Records the first exception raised in a Python callback so that it does not cross into OMPL.

    In OMPL, the 2.0.1 wheel lets an exception escape ``solve()`` half-way through the
    planner's bookkeeping. ``failed`` stops the planner via the termination condition,
    and ``reraise`` raises it as a :class:`CallbackError` once the setup is released.

    Attributes
    ----------
    error : BaseException or None
        The first exception recorded (its traceback kept as a note), or None.
    where : str
        Which callback raised it.
    calls : dict of str to int
        Calls from OMPL by callback kind (``isValid``, ``checkMotion``, ``motionCost``,
        ``motionCostHeuristic``).
    """

    def __init__(self) -> None:
        self.error: BaseException | None = None
        self.where = ""
        #: calls from OMPL by callback kind (isValid, checkMotion, motionCost, heuristic)
        self.calls: dict[str, int] = {"isValid": 0, "checkMotion": 0, "motionCost": 0, "motionCostHeuristic": 0}

    @property
    def failed(self) -> bool:
        """A callback raised (the planner is being stopped)."""
        return self.error is not None

    def record(self, e: BaseException, where: str = "callback") -> None:
        """Keep the first exception of a callback (its traceback as a note).

        Parameters
        ----------
        e : BaseException
        where : str
            Which callback raised, for the message.
        """
        # an interrupt (Ctrl-C, SIGTERM while writing, sys.exit) wins over an earlier error:
        # the user asked to stop, and it must leave as itself, not as a callback's failure
        if self.error is None or (_is_interrupt(e) and not _is_interrupt(self.error)):
            import traceback

            # keep the traceback as text only: its frames (still executing here, so they
            # cannot be cleared) hold the callback object and OMPL's states, which would
            # keep the SpaceInformation alive for as long as the exception lives
            e.add_note("".join(traceback.format_exception(e)).rstrip())
            self.error = e.with_traceback(None)
            self.where = where

    def reraise(self) -> None:
        """Raise the recorded exception as a :class:`CallbackError`, if any; an interrupt
        (``KeyboardInterrupt``, ``SystemExit``) is raised as itself, so that Ctrl-C during a
        search ends the command as Ctrl-C anywhere else does (exit 130)."""
        if self.error is not None:
            e = self.error
            if _is_interrupt(e):
                raise e
            raise CallbackError(f"the Python {self.where} raised {type(e).__name__}: {e}") from e


def _is_interrupt(e: BaseException) -> bool:
    return isinstance(e, (KeyboardInterrupt, SystemExit))


def pose_of(state: Any) -> tuple[float, float, float]:
    """A Dubins state's pose (x [m], y [m], heading [rad]).

    Parameters
    ----------
    state : ompl.base.State

    Returns
    -------
    (float, float, float)
    """
    return (state.getX(), state.getY(), state.getYaw())


class MapValidityChecker(ob.StateValidityChecker):
    """A state is valid when the robot disc is inside the map and clear of obstacles and no-go areas.

    Parameters
    ----------
    si : ompl.base.SpaceInformation
        The space information the checker is set on.
    tmap : TerrainMap
        The map whose ``is_free`` decides validity (robot disc inside the map, off
        obstacles and no-go areas).
    guard : CallbackGuard
        Records an exception raised in the callback (the state is then invalid).
    """

    def __init__(self, si: ob.SpaceInformation, tmap: TerrainMap, guard: CallbackGuard) -> None:
        super().__init__(si)
        self._map = tmap
        self._guard = guard

    def _free_at(self, x: float, y: float) -> bool:
        import numpy as np

        return bool(self._map.is_free(np.array([x]), np.array([y]))[0])

    def isValid(self, state: Any) -> bool:
        """OMPL's state check: the robot disc at the state is free on the map."""
        try:  # the count too: Ctrl-C may be raised at any line of a callback
            self._guard.calls["isValid"] += 1
            return self._free_at(state.getX(), state.getY())
        except BaseException as e:  # noqa: BLE001 - must not cross into C++
            self._guard.record(e, "state validity checker (isValid)")
            return False


class ArcMotionValidator(ob.MotionValidator):
    """A motion is valid when the local planner finds a feasible connection.

    Feasible: clear of obstacles and, at the speed it is planned at, within every limit
    of each motor (power, voltage, current, wheel speed, left and right separately, and
    the total).

    Parameters
    ----------
    si : ompl.base.SpaceInformation
        The space information the validator is set on.
    local : LocalPlanner
        Connects two poses and judges the connection's feasibility.
    guard : CallbackGuard
        Records an exception raised in the callback (the motion is then invalid).
    """

    def __init__(self, si: ob.SpaceInformation, local: LocalPlanner, guard: CallbackGuard) -> None:
        super().__init__(si)
        self._local = local
        self._guard = guard

    def checkMotion(self, s1: Any, s2: Any, *rest: Any) -> bool:
        """OMPL's motion check: the local planner connects the states feasibly.

        Parameters
        ----------
        s1, s2 : ompl.base.State
            The motion's ends (Dubins states).
        *rest
            OMPL's optional last-valid output (not filled: ``False`` means the whole motion).

        Returns
        -------
        bool
        """
        try:  # the count too: Ctrl-C may be raised at any line of a callback
            self._guard.calls["checkMotion"] += 1
            return self._local.connect(pose_of(s1), pose_of(s2)).feasible
        except BaseException as e:  # noqa: BLE001
            self._guard.record(e, "motion validator (checkMotion)")
            return False


class ArcObjective(ob.OptimizationObjective):
    """Energy [J], time [s] or weighted E + W T [J] of the local planner's connection.

    With an admissible ``motionCostHeuristic`` (and cost-to-go for informed samplers).

    Parameters
    ----------
    si : ompl.base.SpaceInformation
        The space information the objective is defined on.
    local : LocalPlanner
        Gives each motion's cost (``inf`` when infeasible) and its admissible lower bound;
        its ``objective`` decides what the cost is.
    guard : CallbackGuard
        Records an exception raised in the callback (the cost is then ``inf``, the
        heuristic 0).
    """

    #: most heuristic values kept (then the cache starts again)
    HEURISTIC_CACHE_SIZE = 200_000

    def __init__(self, si: ob.SpaceInformation, local: LocalPlanner, guard: CallbackGuard) -> None:
        super().__init__(si)
        self._local = local
        self._guard = guard
        # BIT* asks for the same pairs again and again (every cost-to-go to the goal, each
        # queue edge's estimate): on outdoor ~25 calls per distinct pair
        self._h: dict[tuple[float, ...], float] = {}

    def stateCost(self, s: Any) -> ob.Cost:
        """No cost for being at a state (identity cost)."""
        return ob.Cost(0.0)

    def motionCost(self, s1: Any, s2: Any) -> ob.Cost:
        """The local planner's cost of the motion (``inf`` when infeasible).

        Parameters
        ----------
        s1, s2 : ompl.base.State
            The motion's ends (Dubins states).

        Returns
        -------
        ompl.base.Cost
        """
        try:  # the count too: Ctrl-C may be raised at any line of a callback
            self._guard.calls["motionCost"] += 1
            return ob.Cost(self._local.connect(pose_of(s1), pose_of(s2)).cost)
        except BaseException as e:  # noqa: BLE001
            self._guard.record(e, "objective (motionCost)")
            return ob.Cost(math.inf)

    def motionCostHeuristic(self, s1: Any, s2: Any) -> ob.Cost:
        """The local planner's admissible lower bound of the motion's cost (``LocalPlanner.bound``:
        distance, climb and the least turning the motion needs, each at its least price on
        the map; also a bound of any route between the states, so BIT* uses it as cost-to-go
        to the goal and cost-to-come from the start).

        Parameters
        ----------
        s1, s2 : ompl.base.State
            The motion's ends (Dubins states).

        Returns
        -------
        ompl.base.Cost
        """
        try:  # the count too: Ctrl-C may be raised at any line of a callback
            self._guard.calls["motionCostHeuristic"] += 1
            key = (s1.getX(), s1.getY(), s1.getYaw(), s2.getX(), s2.getY(), s2.getYaw())
            h = self._h.get(key)
            if h is None:
                if len(self._h) >= self.HEURISTIC_CACHE_SIZE:
                    self._h.clear()
                # strictly below the motion's cost: a bound equal to it (a turn in place at
                # its own rate) comes out a few ulps above by rounding, and BIT* crashed
                # (segfault) on a heuristic above a motion's cost
                h = self._h[key] = self._local.bound(key[:3], key[3:]) * (1.0 - 1e-9)
            return ob.Cost(h)
        except BaseException as e:  # noqa: BLE001
            self._guard.record(e, "objective (motionCostHeuristic)")
            return ob.Cost(0.0)

    def isSymmetric(self) -> bool:
        """False: a motion and its reverse cost differ (the grade changes sign, the route differs)."""
        return False


#: the Dubins radius [m] of the steering space when the vehicle only turns in place
#: (``radii_m = [0]``): OMPL's distance then just prefers nearby states with similar headings
TIP_ONLY_SPACE_RADIUS_M = 0.2


def make_space(tmap: TerrainMap, local: LocalPlanner, symmetric: bool = False) -> ob.DubinsStateSpace:
    """OMPL's Dubins space at the smallest candidate radius, bounded by the map.

    It only steers (distance, interpolation): turns in place and every radius are the local
    planner's, which decides validity and cost.

    Parameters
    ----------
    tmap : TerrainMap
    local : LocalPlanner
    symmetric : bool
        The symmetrised Dubins distance (RRT*, PRM*).

    Returns
    -------
    ompl.base.DubinsStateSpace
    """
    radius = min(local.radii_m) if local.radii_m else TIP_ONLY_SPACE_RADIUS_M
    # reversing: OMPL's Reeds-Shepp space (forward and backward curves, symmetric) steers
    space = ob.ReedsSheppStateSpace(radius) if local.reverse else ob.DubinsStateSpace(radius, symmetric)
    b = ob.RealVectorBounds(2)
    x0, y0, x1, y1 = tmap.bounds
    b.setLow(0, x0)
    b.setLow(1, y0)
    b.setHigh(0, x1)
    b.setHigh(1, y1)
    space.setBounds(b)
    return space


#: BIT*'s samples per batch with this plug-in's objectives (OMPL's default is 100). A motion
#: costs ~1 ms of Python here against ~1 us for OMPL's path length, so a batch of 100 takes
#: seconds before BIT* can improve on the direct connection; small batches give a first
#: route around the outdoor hill within the first half second (docs/planner.md, measured)
BITSTAR_SAMPLES_PER_BATCH = 15


def make_planner(name: str, si: ob.SpaceInformation) -> Any:
    """An OMPL geometric planner by (case-insensitive) name; see ``PLANNERS``.

    BIT* gets ``BITSTAR_SAMPLES_PER_BATCH`` samples per batch (the setting this plug-in
    recommends with its objectives); the other planners keep OMPL's defaults.

    Parameters
    ----------
    name : str
    si : ompl.base.SpaceInformation

    Returns
    -------
    ompl.base.Planner
    """
    key = planner_key(name)
    planner = getattr(og, PLANNERS[key])(si)
    if key == "bitstar":
        planner.setSamplesPerBatch(BITSTAR_SAMPLES_PER_BATCH)
    return planner


def termination(guard: CallbackGuard, time_s: float, iterations: int | None, counter: list[int]) -> ob.PlannerTerminationCondition:
    """The planner's termination condition: iterations, time, or a failed callback.

    Stops after ``iterations`` checks of the condition (deterministic: single-threaded
    planners check it once per iteration), after ``time_s`` seconds, or when a callback
    failed.

    Parameters
    ----------
    guard : CallbackGuard
    time_s : float
        [s].
    iterations : int, optional
    counter : list of int
        ``counter[0]`` counts the checks; ``counter[1]`` is set to 1 when time stopped it.

    Returns
    -------
    ompl.base.PlannerTerminationCondition
    """
    t_end = time.monotonic() + time_s

    def fn() -> bool:
        # a callback too: Ctrl-C may arrive here, and nothing may cross into OMPL's C++
        try:
            counter[0] += 1
            if guard.failed:
                return True
            if iterations is not None and counter[0] > iterations:
                return True
            if time.monotonic() >= t_end:
                counter[1] = 1
                return True
            return False
        except BaseException as e:  # noqa: BLE001
            guard.record(e, "termination condition")
            return True

    return ob.PlannerTerminationCondition(fn)


__all__ = [
    "PLANNERS",
    "DEFAULT_PLANNER",
    "planner_key",
    "seed_ompl",
    "CallbackGuard",
    "CallbackError",
    "MapValidityChecker",
    "ArcMotionValidator",
    "ArcObjective",
    "make_space",
    "make_planner",
    "BITSTAR_SAMPLES_PER_BATCH",
    "termination",
]
