"""The chunk-rate choice against closed forms: a geometric grid, interpolation exact on
functions linear in log rate, and the least-cost rate of an energy per metre
``a + c/v + b v`` (copper ~ 1/v, viscous ~ v: minimum at sqrt(c/b)) within the feasible
rates, for the energy, weighted and time objectives (planner/search/arcs_rates.py)."""

import math

import numpy as np
import pytest

from skidsteer.planner.search.arcs_rates import MIN_SPEED, choose_rates, interp_rate, rate_grid


def test_rate_grid_is_geometric_from_the_slowest_speed():
    g = rate_grid(2.0, 30)
    assert len(g) == 30 and g[0] == pytest.approx(MIN_SPEED) and g[-1] == pytest.approx(2.0)
    assert np.allclose(g[1:] / g[:-1], (2.0 / MIN_SPEED) ** (1 / 29))
    assert rate_grid(0.01)[-1] == pytest.approx(2 * MIN_SPEED)  # never an empty span


def test_interpolation_is_exact_for_functions_linear_in_log_rate():
    g = rate_grid(1.5, 12)
    e = np.vstack([3.0 + 2.0 * np.log(g), -1.0 * np.log(g)])
    v = np.array([0.137, 0.9])
    assert interp_rate(e, g, v) == pytest.approx([3.0 + 2.0 * math.log(0.137), -math.log(0.9)])
    assert interp_rate(e, g, g[[4, 11]]) == pytest.approx([e[0, 4], e[1, 11]])
    assert interp_rate(e, g, np.array([0.001, 50.0])) == pytest.approx([e[0, 0], e[1, -1]])  # clipped to the grid


def _one_chunk(a, b, c, lo, hi, n=10, top=2.0, objective="energy", weight_w=0.0):
    g = rate_grid(top)
    e = np.tile(a + c / g + b * g, (n, 1))
    ds = np.full(n, 0.1)
    v, ok = choose_rates(e, np.full(n, lo), np.full(n, hi), ds, np.array([0]), g, np.array([math.inf]), objective, weight_w)
    return float(v[0]), bool(ok[0])


@pytest.mark.parametrize("a, b, c", [(5.0, 4.0, 1.0), (2.0, 10.0, 0.4), (0.0, 1.0, 1.2)])
def test_energy_rate_is_the_minimum_of_copper_plus_viscous(a, b, c):
    v, ok = _one_chunk(a, b, c, 0.0, math.inf)
    assert ok and v == pytest.approx(math.sqrt(c / b), rel=0.01)


def test_weighted_rate_prices_time_as_extra_energy_per_second():
    a, b, c, w = 5.0, 4.0, 1.0, 3.0
    v, ok = _one_chunk(a, b, c, 0.0, math.inf, objective="weighted", weight_w=w)
    assert ok and v == pytest.approx(math.sqrt((c + w) / b), rel=0.01)


def test_the_minimum_is_clipped_to_the_feasible_rates_and_time_takes_the_top():
    b, c = 4.0, 1.0  # free minimum at 0.5 m/s
    assert _one_chunk(1.0, b, c, 0.0, 0.3)[0] == pytest.approx(0.3)
    # below the feasible rates: the lowest allowed grid rate, at most one grid step above lo
    # (the exact minimum would be lo itself; choose_rates only tries grid rates and the top)
    g = rate_grid(2.0)
    v = _one_chunk(1.0, b, c, 0.8, 1.4)[0]
    assert 0.8 <= v <= 0.8 * g[1] / g[0] + 1e-12
    assert _one_chunk(1.0, b, c, 0.0, 1.4, objective="time")[0] == pytest.approx(1.4)
    assert _one_chunk(1.0, b, c, 0.0, math.inf, top=1.1, objective="time")[0] == pytest.approx(1.1)


def test_a_chunk_infeasible_at_every_rate_is_flagged():
    v, ok = _one_chunk(1.0, 4.0, 1.0, 0.9, 0.4)
    assert not ok and v == 1.0  # a finite placeholder, never used as a speed
    v, ok = _one_chunk(1.0, 4.0, 1.0, 0.0, MIN_SPEED / 2)  # only slower than the slowest speed allowed
    assert not ok


def test_each_chunk_takes_the_tightest_limit_of_its_samples():
    g = rate_grid(2.0)
    e = np.tile(1.0 + 1.0 / g + 4.0 * g, (6, 1))
    lo = np.zeros(6)
    hi = np.array([2.0, 0.35, 2.0, 2.0, 2.0, 0.9])
    v, ok = choose_rates(e, lo, hi, np.full(6, 0.2), np.array([0, 3]), g, np.array([math.inf, 0.4]), "time")
    assert ok.all() and v == pytest.approx([0.35, 0.4])  # a sample's limit, then the chunk's cap
