"""The planner plugin in your own OMPL setup (the README's example; tests/planner/test_docs_example.py runs it)."""

from ompl import geometric as og

import skidsteer as ss


def plan_energy(seconds=2.0):
    tmap = ss.load_map("outdoor")
    local = ss.LocalPlanner(ss.arc_model(ss.vehicle(tmap.vehicle_name), tmap), "energy")
    guard = ss.CallbackGuard()  # keeps Python exceptions from crossing into C++
    setup = og.SimpleSetup(ss.make_space(tmap, local))
    si = setup.getSpaceInformation()
    setup.setStateValidityChecker(ss.MapValidityChecker(si, tmap, guard))
    si.setMotionValidator(ss.ArcMotionValidator(si, local, guard))
    setup.setOptimizationObjective(ss.ArcObjective(si, local, guard))
    start, goal = setup.getStateSpace().allocState(), setup.getStateSpace().allocState()
    start.setX(tmap.start.x); start.setY(tmap.start.y); start.setYaw(tmap.start.heading)
    goal.setX(tmap.goal.x); goal.setY(tmap.goal.y); goal.setYaw(tmap.goal.heading)
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(ss.make_planner("bitstar", si))  # BIT* as this plug-in recommends it
    with ss.ompl_log():  # OMPL's expected messages counted, any other one on stderr
        setup.solve(seconds)
    guard.reraise()
    solved, cost, refined = setup.haveExactSolutionPath(), None, None
    if solved:
        path = setup.getSolutionPath()
        cost = path.cost(setup.getOptimizationObjective()).value()  # OMPL's own route [J]
        poses = [(s.getX(), s.getY(), s.getYaw()) for s in path.getStates()]
        del path
        refined = ss.refine_route(local, poses)[1].cost_after  # optional: the plug-in's local descent [J]
    setup.clear()  # build and tear down inside a function: nothing OMPL outlives it
    return solved, cost, refined


if __name__ == "__main__":
    print(plan_energy())
