"""The profile NLP's derivatives, assembled from one interval's (``pn._build``), equal
CasADi's own differentiation of the whole NLP, for every formulation (slacks, recovery,
deadline, total-power rows) and at any node count: Ipopt sees the same problem as a
symbolic build of the whole NLP would give it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_nlp as pn, profile_problem as pq


def _reference(nlp):
    """Jacobian and Hessian of the NLP by CasADi's AD through the assembled f and g."""
    import casadi as ca

    fF, fG = nlp.solver.get_function("nlp_f"), nlp.solver.get_function("nlp_g")
    x, p = ca.MX.sym("x", nlp.n_x), ca.MX.sym("p", fF.size1_in(1))
    lf, lg = ca.MX.sym("lf"), ca.MX.sym("lg", nlp.n_g)
    f, g = fF(x, p), fG(x, p)
    jac = ca.Function("j", [x, p], [ca.jacobian(g, x)])
    grad = ca.Function("gr", [x, p], [ca.gradient(f, x)])
    hess = ca.Function("h", [x, p, lf, lg], [ca.triu(ca.hessian(lf * f + ca.dot(lg, g), x)[0])])
    return grad, jac, hess


@pytest.mark.parametrize("slacks, regen, deadline, total", [(True, False, True, True), (True, False, False, False), (False, False, False, False),
                                                            (False, True, True, True)])
def test_assembled_derivatives_equal_casadis_own(slacks, regen, deadline, total):
    veh = P.vehicle("pioneer3at")
    veh = dataclasses.replace(veh, recover_regen=regen, P_total_max=1.3 * veh.P_max if total else veh.P_total_max, i_max=6.0)
    path = from_pieces([0.6, 0.8 * math.pi / 4, 0.5], [0, 1 / 0.8, 0])
    pb = pq.ProfileProblem(path, veh, objective="energy", nodes=9)
    nd = pq.node_data(pb)
    n = nd.s.size
    nlp = pn._build(n, slacks, regen, veh, warm=False, deadline=deadline)
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(0.05, 0.6, n), rng.uniform(0.0, 40.0, nlp.n_x - n)])
    p = pn._params(nd, (0.3, 0.7, 5.0, 100.0))
    lam = rng.normal(size=nlp.n_g)
    grad, jac, hess = _reference(nlp)
    got_grad = np.asarray(nlp.solver.get_function("nlp_grad_f")(x, p)[1]).ravel()
    got_jac = nlp.solver.get_function("nlp_jac_g")(x, p)[1]
    got_hess = nlp.solver.get_function("nlp_hess_l")(x, p, 0.8, lam)
    np.testing.assert_allclose(got_grad, np.asarray(grad(x, p)).ravel(), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.asarray(got_jac.full()), np.asarray(jac(x, p).full()), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(np.asarray(got_hess.full()), np.asarray(hess(x, p, 0.8, lam).full()), rtol=1e-9, atol=1e-9)
    # the rows are where the blocks say (the deadline's row is the total time)
    g = np.asarray(nlp.solver.get_function("nlp_g")(x, p)).ravel()
    out = nlp.outputs(x=x, p=p)
    for q, _motor, start, length in nlp.blocks:
        if q == "time":
            assert length == 1 and g[start] == pytest.approx(float(out["T"]), rel=1e-12)
        elif q == "acceleration":
            np.testing.assert_allclose(g[start:start + length], np.asarray(out["acc"]).ravel(), rtol=1e-12)
    assert (not deadline) or any(q == "time" for q, *_ in nlp.blocks)
    assert (not total) or any(q == "total-power" for q, *_ in nlp.blocks)


def test_profiles_solved_in_threads_at_once_agree_with_one_solved_alone():
    """Each thread builds its own solver (a CasADi solver used by two threads at once
    crashes): a Dask worker with several threads profiles safely."""
    import threading

    path = from_pieces([1.0, 0.8 * math.pi / 2, 1.0], [0, 1 / 0.8, 0])
    pb = pq.ProfileProblem(path, P.vehicle("pioneer3at"), objective="energy", nodes=60)
    alone = pr.solve_profile(pb).total_energy_J
    got: dict[int, float] = {}

    def solve(k: int) -> None:
        got[k] = pr.solve_profile(pb).total_energy_J

    threads = [threading.Thread(target=solve, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(got) == [0, 1, 2] and all(e == alone for e in got.values())


@pytest.mark.parametrize("regen", [False, True])
@pytest.mark.parametrize("total", [2 * 51.0, 80.0, math.inf])
def test_the_nlp_has_a_total_power_row_exactly_where_the_total_binds(regen, total):
    # each motor's P <= P_max already keeps the sum within 2 P_max: a total at or above it
    # (or none) adds no row; below it, one row per evaluation point, on the power drawn
    veh = dataclasses.replace(P.vehicle("pioneer3at"), recover_regen=regen, P_total_max=total)
    slacks = not regen  # the epigraph slacks, the NLP's form of sigma(P) without recovery
    it = pn._interval(slacks, regen, veh, ())
    rows = {(q, motor): width for q, motor, width, _ in it.blocks}
    assert (("total-power", "both") in rows) == (total < 2 * veh.P_max)
    assert rows[("power-epigraph" if slacks else "power", "left")] == 3 == rows[("voltage", "right")]
    assert ("current", "left") not in rows  # i_max = inf: no row
