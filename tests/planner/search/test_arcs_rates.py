"""The chunk-rate choice against closed forms: a geometric grid, interpolation exact on
functions linear in log rate, and the least-cost rate of an energy per metre
``a + c/v + b v`` (copper ~ 1/v, viscous ~ v: minimum at sqrt(c/b)) within the feasible
rates, for the energy, weighted and time objectives; every chunk's rate within its feasible
rates and no feasible rate cheaper, and a route driven at them within every limit by the
dense check (planner/search/arcs_rates.py)."""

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
    # below the feasible rates: the lowest feasible rate itself (0.8 lies between grid rates)
    g = rate_grid(2.0)
    assert not np.any(np.isclose(g, 0.8))
    assert _one_chunk(1.0, b, c, 0.8, 1.4)[0] == pytest.approx(0.8, rel=1e-12)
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


@pytest.mark.parametrize("objective, weight_w", [("energy", 0.0), ("weighted", 0.3)])
def test_a_least_cost_below_the_feasible_rates_is_the_lowest_feasible_rate(objective, weight_w):
    """Copper ~ 1/v and viscous ~ v per sample, one chunk whose samples need at least 0.62,
    0.71 and 0.66 m/s (a slower rate breaks a limit there): the cost sum(ds (a + c/v + b v))
    + w L / v is convex with its free minimum at sqrt((sum ds c + w L) / sum ds b) < 0.71, so
    the least-cost feasible rate is the chunk's bound 0.71 itself, not the next grid rate up
    (a grid step is 13 %, which costs energy and time for nothing)."""
    g = rate_grid(2.0)
    a, b, c = np.array([1.0, 2.0, 0.5]), np.array([4.0, 3.0, 5.0]), np.array([1.0, 0.6, 0.8])
    ds = np.array([0.1, 0.2, 0.15])
    e = a[:, None] + c[:, None] / g + b[:, None] * g
    lo, hi = np.array([0.62, 0.71, 0.66]), np.array([1.5, 1.4, 1.6])
    assert math.sqrt((ds @ c + weight_w * ds.sum()) / (ds @ b)) < 0.71 and not np.any(np.isclose(g, 0.71))
    v, ok = choose_rates(e, lo, hi, ds, np.array([0]), g, np.array([math.inf]), objective, weight_w)
    assert ok[0] and v[0] == pytest.approx(0.71, rel=1e-12)


def _tabulated_cost(e, ds, g, v, objective, weight_w):
    """A chunk's cost at rates ``v`` as the planner prices it: the tables interpolated in log
    rate, plus the weighted objective's price of time."""
    n, m = len(ds), len(v)
    E = ds @ interp_rate(np.repeat(e, m, axis=0), g, np.tile(v, n)).reshape(n, m)
    return E + (weight_w * ds.sum() / v if objective == "weighted" else 0.0)


def test_every_chunk_rate_is_feasible_and_no_feasible_rate_is_cheaper():
    """Random convex tables (a + c/v + b v per sample) and feasible rates per sample: each
    chunk's rate lies within the tightest bounds of its samples and its cap, and no rate of
    a dense sweep of those bounds costs less (up to the parabola's refinement between grid
    rates, which estimates the smooth minimum: 0.1 %)."""
    rng = np.random.default_rng(7)
    for _ in range(150):
        g = rate_grid(rng.uniform(0.5, 3.0))
        n_of = rng.integers(1, 5, rng.integers(1, 4))
        starts, N = np.concatenate([[0], np.cumsum(n_of)[:-1]]), int(n_of.sum())
        a, b, c = rng.uniform(0, 5, N), rng.uniform(0, 10, N), rng.uniform(0, 2, N)
        e = a[:, None] + c[:, None] / g + b[:, None] * g
        lo = np.where(rng.random(N) < 0.4, 0.0, rng.uniform(0, 1.5, N))
        hi = np.where(rng.random(N) < 0.3, math.inf, lo + rng.uniform(0.0, 2.0, N))
        ds, cap = rng.uniform(0.05, 0.2, N), np.where(rng.random(len(starts)) < 0.5, math.inf, rng.uniform(0.2, 2.0, len(starts)))
        objective, weight_w = str(rng.choice(["energy", "weighted", "time"])), float(rng.uniform(0, 20))
        v, ok = choose_rates(e, lo, hi, ds, starts, g, cap, objective, weight_w)
        for j in np.flatnonzero(ok):
            s = slice(starts[j], starts[j] + n_of[j])
            bottom, top = max(lo[s].max(), MIN_SPEED), min(hi[s].min(), cap[j], g[-1])
            assert bottom <= v[j] <= top
            if objective == "time":
                assert v[j] == top
                continue
            sweep = np.geomspace(bottom, top, 300)
            best = _tabulated_cost(e[s], ds[s], g, sweep, objective, weight_w).min()
            assert _tabulated_cost(e[s], ds[s], g, np.array([v[j]]), objective, weight_w)[0] <= best * (1 + 1e-3)


def test_a_route_at_the_chosen_rates_passes_the_dense_check():
    """The calibrated Husky's effects (the asphalt fit's regen efficiency and per-side
    no-load currents) with a viscous loss, on a 20 % ramp: tight and wide arcs at their
    least-energy and weighted rates stay within every limit at every verification point
    (the exact model, with the planner's reserve kept)."""
    from skidsteer.model import params as P
    from skidsteer.model.effects import library
    from skidsteer.model.robot import RobotModel
    from skidsteer.planner.search.arcs import ArcModel
    from skidsteer.planner.search.arcs_pieces import Piece
    from skidsteer.planner.world.maps import map_from_dict

    veh, lib = P.vehicle("husky-a200"), library()
    ramp = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "asphalt", "vehicle": "husky-a200",
                          "elevation": {"grid": {"origin_m": [0, 0], "spacing_m": 5.0, "z_m": [[0.2 * 5.0 * i for i in range(5)]] * 5}}})
    names = ("regen-efficiency", "side-no-load-current", "viscous")
    am = ArcModel(veh, ramp, robot=RobotModel(veh, {}, tuple(lib[n] for n in names), {"eta_gen": 0.52, "i_0l": 1.83, "i_0r": 2.48, "visc_c": 0.3}))
    pieces = [Piece((5.0, 10.0, 0.0), 2.0, 1.0), Piece((6.0, 8.0, 1.0), -0.5, 1.5)]
    for objective in ("energy", "weighted"):
        speeds = am.exact_speeds(pieces, 1.0, objective=objective, weight_w=20.0)
        assert np.all(np.isfinite(speeds))
        ver = am.verify(pieces, speeds)
        assert max(ver.max_excess_pct.values()) <= 0.0, ver.max_excess_pct
