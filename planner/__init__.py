"""Planning with the chapter's model: OMPL and lattice routes, CasADi velocity profiles,
and checks of a given route or trajectory against the vehicle's limits.

The names below are the public API of ``skidsteer.planner``; each is imported on first use,
so ``import skidsteer.planner`` loads neither OMPL nor CasADi. The modules stay importable
on their own (``skidsteer.planner.search.ompl_adapter``, ...).

Maps and routes
    :func:`load_map`, :class:`TerrainMap`, :class:`Pose`, :func:`solve` (plan a route on a
    map), :class:`PlanResult`, :func:`arc_model`, :func:`refine_route` (the local descent of a
    route's poses), :class:`LocalPlanner`,
    :func:`lattice_route`, :class:`GroundPath`, :func:`load_path`, :class:`Route` (the
    route of a plan, ``Route.from_result``, read back from its JSON by ``Route.from_dict``).
Velocity profiles
    :func:`profile_route`, :func:`solve_profile`, :class:`ProfileProblem`,
    :class:`ProfileResult`, :func:`path_of_plan`.
Checks
    :func:`check_arc`, :func:`check_poses`, :func:`check_wheel_trajectory`,
    :func:`check_speed_radius`, :func:`check_speed_curvature`, :func:`min_feasible_radius`,
    :class:`ArcCheck`, :class:`TrajectoryCheck`.
The plugin in your own OMPL setup
    :func:`make_space`, :class:`MapValidityChecker`, :class:`ArcMotionValidator`,
    :class:`ArcObjective`, :class:`CallbackGuard`, :class:`CallbackError`,
    :func:`quiet_ompl`, :func:`ompl_log`, :func:`make_planner`.
"""

from skidsteer.model._lazy import lazy_exports

_EXPORTS = {
    **dict.fromkeys(["load_map", "TerrainMap", "Pose"], ".world.maps"),
    **dict.fromkeys(["solve", "arc_model"], ".search.plan"),
    **dict.fromkeys(["PlanResult"], ".search.plan_result"),
    **dict.fromkeys(["refine_route"], ".search.plan_refine"),
    **dict.fromkeys(["LocalPlanner"], ".search.local"),
    **dict.fromkeys(["lattice_route"], ".search.lattice"),
    **dict.fromkeys(["GroundPath"], ".routes.ground_path"),
    **dict.fromkeys(["load_path"], ".routes.ground_path_files"),
    **dict.fromkeys(["Route"], ".routes.route"),
    **dict.fromkeys(["profile_route"], ".profiles.profile_drive"),
    **dict.fromkeys(["solve_profile"], ".profiles.profile"),
    **dict.fromkeys(["ProfileProblem", "path_of_plan"], ".profiles.profile_problem"),
    **dict.fromkeys(["ProfileResult"], ".profiles.profile_result"),
    **dict.fromkeys(["check_arc", "min_feasible_radius", "ArcCheck"], "skidsteer.model.feasibility"),
    **dict.fromkeys(["check_poses", "check_wheel_trajectory", "check_speed_radius", "check_speed_curvature", "TrajectoryCheck"],
                    "skidsteer.model.feasibility_trajectory"),
    **dict.fromkeys(["make_space", "MapValidityChecker", "ArcMotionValidator", "ArcObjective", "CallbackGuard", "CallbackError",
                     "make_planner"], ".search.ompl_adapter"),
    **dict.fromkeys(["quiet_ompl", "ompl_log"], ".search.ompl_messages"),
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
