"""Velocity profiles: TOPP-RA as an independent reference, energy/time ordering, every
profile re-checked by the feasibility checker, physics identities and bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.planner.checks import check as K
from skidsteer.planner.routes.ground_path import GroundPath
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_problem as pq, profile_result as pres

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")


def s_path(r1: float = 0.8) -> GroundPath:
    """Straight, left turn, straight, right turn: both inner/outer roles, ramps between."""
    return from_pieces([1.5, r1 * math.pi / 2, 1.0, 1.2 * math.pi / 3, 1.0], [0, 1 / r1, 0, -1 / 1.2, 0])


def recheck(res: pres.ProfileResult, vehicle=VEH):
    """The profile evaluated every 5 mm on its path by the checker (exact model)."""
    path = res.problem.path
    return K.evaluate_path_motion(vehicle, {n: P.terrain(n, vehicle=vehicle) for n in path.zone_terrain}, path, res.s, res.v, spacing_m=0.005)


def test_min_time_matches_toppra_with_only_speed_and_acceleration_bounds():
    ta = pytest.importorskip("toppra")
    import toppra.algorithm as algo
    import toppra.constraint as tc

    # motors made unlimited so that only the wheel-speed and acceleration bounds act
    big = dataclasses.replace(VEH, P_max=1e7, U_max=math.inf, i_max=math.inf, P_total_max=None)
    path = s_path()
    n = 200
    pb = pq.ProfileProblem(path, big, objective="time", nodes=n, accel_max=0.5, decel_max=0.8)
    res = pr.solve_profile(pb)
    assert res.success, res.message
    nd = pq.node_data(pb)
    s, cap = nd.s, nd.v_wheel_cap
    # toppra: a 1-D geometric path q(s) = s, the wheel-speed bound as a varying velocity limit
    geo = ta.SplineInterpolator(s, s.reshape(-1, 1))
    vel = tc.JointVelocityConstraintVarying(lambda x: np.array([[-np.interp(x, s, cap), np.interp(x, s, cap)]]))
    acc = tc.JointAccelerationConstraint(np.array([[-0.8, 0.5]]), discretization_scheme=tc.DiscretizationType.Collocation)
    inst = algo.TOPPRA([vel, acc], geo, gridpoints=s, parametrizer="ParametrizeConstAccel")
    _sdd, sd, _ = inst.compute_parameterization(0.0, 0.0)
    t_ref = float(np.sum(2 * np.diff(s) / (sd[:-1] + sd[1:])))
    assert abs(res.total_time_s / t_ref - 1) < 5e-3
    # and the speed bounds are really what is active (not an artefact of the formulation)
    kinds = {a.constraint for a in res.active}
    assert kinds <= {"speed", "acceleration", "deceleration"} and "speed" in kinds


@pytest.mark.parametrize("pitch", [0.0, 0.08])
def test_min_energy_uses_no_more_energy_and_is_never_faster(pitch):
    path = from_pieces([1.5, 0.8 * math.pi / 2, 1.5], [0, 1 / 0.8, 0], pitches=pitch)
    fast = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="time", nodes=90))
    slow = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="energy", nodes=90))
    assert fast.success and slow.success
    assert slow.total_energy_J <= fast.total_energy_J * (1 + 1e-6)
    assert slow.total_time_s >= fast.total_time_s * (1 - 1e-6)
    # and the weighted objective lies between the two ends
    mid = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="weighted", weight_w=20.0, nodes=90))
    assert fast.total_time_s * (1 - 1e-6) <= mid.total_time_s <= slow.total_time_s * (1 + 1e-6)
    assert slow.total_energy_J * (1 - 1e-6) <= mid.total_energy_J <= fast.total_energy_J * (1 + 1e-6)


@pytest.mark.parametrize("objective,deadline", [("time", None), ("energy", None), ("weighted", None), ("energy", "mid")])
def test_every_profile_passes_the_independent_check(objective, deadline):
    path = s_path()
    base = pq.ProfileProblem(path, VEH, objective="time", nodes=100, v_end=0.2)
    if deadline == "mid":
        t_min = pr.solve_profile(base).total_time_s
        deadline = 1.1 * t_min
    res = pr.solve_profile(dataclasses.replace(base, objective=objective, deadline_s=deadline))
    assert res.success, res.message
    chk = recheck(res)
    assert all(e is None or e <= pr.VERIFY_TOL_PCT for e in chk.max_excess_pct.values()), chk.max_excess_pct
    assert chk.spacing_m <= 0.005 and chk.points > res.n
    # the optimiser really uses the motors up to their limit somewhere (the check is not vacuous)
    assert max(np.max(chk.left.P), np.max(chk.right.P)) > 0.99 * VEH.P_max
    # at the interval ends the checker's evaluation (friction at the actual wheel speeds)
    # reproduces the optimiser's (unit-speed resistance: rate independence)
    for j, off in ((0, 0), (2, 1)):
        at = chk.s == res.s[chk.interval + off]
        idx = 3 * chk.interval[at] + j
        assert np.allclose(chk.left.P[at], res.left.P[idx], atol=1e-6) and np.allclose(chk.right.P[at], res.right.P[idx], atol=1e-6)
    assert res.to_dict()["verified"]["points"] == chk.points
    if deadline is not None:
        assert res.total_time_s <= deadline * (1 + 1e-6)
    assert res.v[-1] == pytest.approx(0.2)


def test_mirrored_path_swaps_motors_and_keeps_time_and_energy():
    a = from_pieces([1.0, 1.0, 1.0], [0, 1.0, 0])
    b = from_pieces([1.0, 1.0, 1.0], [0, -1.0, 0])
    ra = pr.solve_profile(pq.ProfileProblem(a, VEH, objective="energy", nodes=70))
    rb = pr.solve_profile(pq.ProfileProblem(b, VEH, objective="energy", nodes=70))
    assert ra.total_time_s == pytest.approx(rb.total_time_s, rel=1e-5)
    assert ra.total_energy_J == pytest.approx(rb.total_energy_J, rel=1e-5)
    assert np.allclose(ra.left.P, rb.right.P, atol=1e-3) and np.allclose(ra.right.P, rb.left.P, atol=1e-3)


def test_uphill_costs_more_than_flat_and_downhill():
    e = {}
    for pitch in (-0.05, 0.0, 0.05):
        path = from_pieces([3.0], [0.0], pitches=pitch)
        e[pitch] = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="energy", nodes=60)).total_energy_J
    assert e[0.05] > e[0.0] > e[-0.05]


def test_infeasible_at_any_speed_names_motor_limit_and_place():
    # a 2.5 A current limit: the tight turn's resistance torque needs more even at rest
    weak = dataclasses.replace(VEH, i_max=2.5)
    path = from_pieces([1.0, 0.3, 1.0], [0, 1 / 0.25, 0])
    res = pr.solve_profile(pq.ProfileProblem(path, weak, objective="time", nodes=60))
    assert res.status == "infeasible" and not res.success
    v = res.violations[0]
    assert v.quantity == "current" and v.required > 2.5 and v.limit == 2.5
    assert 1.0 - 0.2 <= v.at <= 1.3 + 0.2  # on the turn (within the ramps)
    assert "any speed" in res.message


def test_start_speed_above_what_the_motors_allow_is_reported():
    path = from_pieces([2.0], [1 / 0.5])
    res = pr.solve_profile(pq.ProfileProblem(path, VEH, nodes=40, v_start=0.9))
    assert res.status == "infeasible" and "start speed" in res.message


def test_deadline_shorter_than_minimum_time_names_the_minimum_time():
    path = from_pieces([2.0], [0.0])
    t_min = pr.solve_profile(pq.ProfileProblem(path, VEH, nodes=40)).total_time_s
    with pytest.raises(InputError, match=r"minimum time %.3f" % t_min):
        pr.solve_profile(pq.ProfileProblem(path, VEH, objective="energy", nodes=40, deadline_s=0.5 * t_min))


def test_warm_start_reproduces_the_solution_in_few_iterations():
    pb = pq.ProfileProblem(s_path(), VEH, objective="time", nodes=80)
    cold = pr.solve_profile(pb)
    warm = pr.solve_profile(pb, warm=cold)
    assert warm.success and warm.total_time_s == pytest.approx(cold.total_time_s, rel=1e-7)
    assert warm.iterations < cold.iterations


def test_unreachable_end_speed_is_reported_by_the_solver_not_a_traceback():
    # 0 -> 0.9 m/s in 1 m needs 0.405 m/s^2 on average; the bound is 0.1
    res = pr.solve_profile(pq.ProfileProblem(from_pieces([1.0], [0.0]), VEH, nodes=40, v_end=0.9, accel_max=0.1))
    assert res.status == "infeasible"
    assert res.violations and res.violations[0].quantity == "acceleration"
    assert res.violations[0].required > 0.1
