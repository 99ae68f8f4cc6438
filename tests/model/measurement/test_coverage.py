"""coverage: the operating region a calibration drove, and how much of a log or a route lies
outside it (a maneuver never seen, a label seen for only a few seconds)."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer.model.measurement.coverage import coverage, features, read_region, region_of, route_coverage
from skidsteer.model.measurement.uncertainty import energy_interval


def test_coverage_flags_turns_in_place_a_straight_calibration_never_saw(pioneer):
    v, _ = pioneer
    n = 400
    w = np.full(n, 0.1)
    straight = features(np.full(n, 3.0), np.full(n, 3.0), np.zeros(n), np.zeros(n), v)
    reg = region_of([straight], [w], "vinyl")
    assert coverage(reg, straight, w).outside_pct == 0.0
    # half the route turns in place (wheels opposite): that half is outside
    wl = np.r_[np.full(n // 2, 3.0), np.full(n // 2, -2.0)]
    wr = np.r_[np.full(n // 2, 3.0), np.full(n // 2, 2.0)]
    cov = coverage(reg, features(wl, wr, np.zeros(n), np.zeros(n), v), w)
    assert cov.outside_pct == pytest.approx(50.0)
    assert cov.by["maneuver"] == pytest.approx(50.0)
    assert cov.status == "outside"
    assert any(d["label"] == "turn in place" for d in cov.never_seen)
    assert "turn in place" in cov.text()
    # mirror symmetry: the CW turn in place is the same maneuver
    cov_m = coverage(reg, features(wr, wl, np.zeros(n), np.zeros(n), v), w)
    assert cov_m.outside_pct == cov.outside_pct
    # a route through the library hook
    rc = route_coverage(reg, v, np.arange(n) * 0.1, wl, wr)
    assert rc.outside_pct == pytest.approx(50.0, abs=1.0)


def test_rarely_seen_labels_count_outside_only_when_the_calibration_saw_a_few_seconds(pioneer):
    """A route driven mostly straight against a calibration that is mostly turning: with
    minutes of straight driving calibrated it is flagged (rarely seen) but not outside; with
    a few seconds it is outside, and its energy interval widens."""
    from skidsteer.model.measurement.coverage import RARE_MIN_S
    from skidsteer.model.measurement.uncertainty import NoiseModel, Uncertainty

    v, _ = pioneer
    dt = 0.1

    def region(straight_s, turning_s):
        n_s, n_t = int(straight_s / dt), int(turning_s / dt)
        wl = np.r_[np.full(n_s, 3.0), np.full(n_t, 2.0)]
        wr = np.r_[np.full(n_s, 3.0), np.full(n_t, 4.0)]
        n = wl.size
        return region_of([features(wl, wr, np.zeros(n), np.zeros(n), v)], [np.full(n, dt)], "vinyl")

    n = 3000
    route = features(np.full(n, 3.0), np.full(n, 3.0), np.zeros(n), np.zeros(n), v)
    rich = coverage(region(4 * RARE_MIN_S, 60 * RARE_MIN_S), route, np.full(n, dt))
    thin = coverage(region(0.5 * RARE_MIN_S, 60 * RARE_MIN_S), route, np.full(n, dt))
    # seen for long enough: reported (rarely_seen) but covered; seen for a few seconds: outside
    assert rich.status == "covered" and thin.status == "outside"
    assert rich.outside_pct == 0.0 and not rich.rarely_seen[0]["counted_outside"]
    assert thin.outside_pct == 100.0 and thin.rarely_seen[0]["counted_outside"] and "counted outside" in thin.text()
    unc = Uncertainty((), np.zeros((0, 0)), NoiseModel(1.0, 0.5, 1.0, 0.05, 5))
    lo_r, hi_r = energy_interval(1000.0, n * dt, unc, outside_share=rich.outside_pct / 100)
    lo_t, hi_t = energy_interval(1000.0, n * dt, unc, outside_share=thin.outside_pct / 100)
    assert hi_t - lo_t > 3 * (hi_r - lo_r)


def test_features_label_the_maneuver_speed_and_braking_by_the_physics(pioneer):
    """Equal wheel speeds drive straight, opposite ones turn in place, whichever way; both
    wheels backwards is reverse; a wheel torque against its wheel's speed is braking."""
    v, _ = pioneer
    z = np.zeros(4)
    f = features(np.array([3.0, 3.0, -2.0, -3.0]), np.array([3.0, -3.0, 2.0, -3.0]), z, z, v,
                 tau_l=np.array([1.0, 1.0, 1.0, -1.0]), tau_r=np.array([1.0, -1.0, -1.0, 1.0]))
    assert list(f["maneuver"]) == ["straight", "turn in place", "turn in place", "straight"]
    assert list(f["braking"]) == ["none", "none", "both", "right motor"]
    assert f["speed"][1] == f["speed"][2] != f["speed"][0] and f["speed"][3] == "reverse"
    assert set(f["pitch"]) == {"flat (not logged)"}
    assert set(features(np.ones(2), np.ones(2), np.zeros(2), np.zeros(2), v)["braking"]) == {"not assessed"}


def test_the_region_written_in_a_parameter_file_reads_back(pioneer, tmp_path):
    v, _ = pioneer
    n = 200
    wl, wr = np.r_[np.full(n, 3.0), np.full(n, 2.0)], np.r_[np.full(n, 3.0), np.full(n, 4.0)]
    reg = region_of([features(wl, wr, np.zeros(2 * n), np.zeros(2 * n), v)], [np.full(2 * n, 0.1)], "vinyl")
    f = tmp_path / "p.toml"
    f.write_text(reg.to_toml())
    got = read_region(f)
    assert got.terrain == "vinyl" and got.time_s.keys() == reg.time_s.keys()
    for var in reg.time_s:
        assert got.time_s[var] == pytest.approx(reg.time_s[var])
    assert read_region(None) is None
