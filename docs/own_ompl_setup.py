"""The planner plugin in your own OMPL setup (the README's example; tests/planner/test_docs_example.py runs it)."""

from ompl import base as ob, geometric as og

from skidsteer.model import vehicle
from skidsteer.planner import ompl_adapter as oa
from skidsteer.planner.local import LocalPlanner
from skidsteer.planner.maps import load_map
from skidsteer.planner.plan import arc_model


def plan_energy(seconds=2.0):
    tmap = load_map("outdoor")
    local = LocalPlanner(arc_model(vehicle(tmap.vehicle_name), tmap), "energy")
    guard = oa.CallbackGuard()  # keeps Python exceptions from crossing into C++
    ss = og.SimpleSetup(oa.make_space(tmap, local))
    si = ss.getSpaceInformation()
    ss.setStateValidityChecker(oa.MapValidityChecker(si, tmap, guard))
    si.setMotionValidator(oa.ArcMotionValidator(si, local, guard))
    ss.setOptimizationObjective(oa.ArcObjective(si, local, guard))
    start, goal = ss.getStateSpace().allocState(), ss.getStateSpace().allocState()
    start.setX(tmap.start.x); start.setY(tmap.start.y); start.setYaw(tmap.start.heading)
    goal.setX(tmap.goal.x); goal.setY(tmap.goal.y); goal.setYaw(tmap.goal.heading)
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.BITstar(si))
    with oa.quiet_ompl():
        solved = ss.solve(seconds)
    guard.reraise()
    cost = ss.getSolutionPath().cost(ss.getOptimizationObjective()).value() if solved else None
    ss.clear()  # build and tear down inside a function: nothing OMPL outlives it
    return bool(solved), cost


if __name__ == "__main__":
    print(plan_energy())
