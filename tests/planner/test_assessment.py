"""Route assessment against a calibration (issue 14): coverage of a route's maneuvers and the
95 % interval of its energy, from a parameter file written by `skidsteer fit --out`."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.uncertainty import energy_interval, read_uncertainty
from skidsteer.planner.assessment import Trajectory, assess_trajectory, distinct_samples

ROOT = Path(__file__).resolve().parents[2]


def _fit(log: Path, out: Path) -> Path:
    env = dict(os.environ, PYTHONPATH=str(ROOT), SKIDSTEER_PROGRESS="0")
    r = subprocess.run([sys.executable, "-m", "skidsteer", "fit", str(log), "--free", "mu,c_rr", "--holdout", "0", "--out", str(out)],
                       capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def fits(simulated_log, tmp_path_factory):
    d = tmp_path_factory.mktemp("assess")
    mixed, _, _ = simulated_log("", prog="mixed-short")
    straight, _, _ = simulated_log("", prog="straight")
    return {"mixed": _fit(mixed, d / "mixed.toml"), "straight": _fit(straight, d / "straight.toml")}


def _model(params: Path):
    return P.apply_params_file(P.vehicle("pioneer3at"), P.terrain("vinyl"), str(params))


def _cruise(vehicle, terrain, v: float = 0.6, T: float = 20.0) -> Trajectory:
    """Straight, flat, at constant speed: the plainest maneuver a mixed program drives."""
    t = np.linspace(0.0, T, 401)
    w = np.full(t.size, v / vehicle.r)
    return Trajectory(t, w, w.copy(), np.zeros(t.size), [terrain] * t.size)


def _spin(vehicle, terrain, yaw: float = 1.0, T: float = 20.0) -> Trajectory:
    """Turning in place at a constant yaw rate: the wheels turn in opposite directions."""
    t = np.linspace(0.0, T, 401)
    w = np.full(t.size, yaw * vehicle.B / (2 * vehicle.r))
    return Trajectory(t, -w, w, np.zeros(t.size), [terrain] * t.size)


def test_a_route_inside_the_calibration_is_covered_and_its_interval_holds_the_point(fits):
    v, t = _model(fits["mixed"])
    a = assess_trajectory(str(fits["mixed"]), _cruise(v, t), v)
    assert a.coverage is not None and a.coverage.outside_pct < 1.0
    assert not a.coverage.never_seen and a.outside_energy_share < 0.01
    lo, hi = a.interval_j
    assert lo < a.energy_j < hi
    # constant speed, flat: the energy drawn is the steady power times the time
    from skidsteer.model.steady import steady_state

    st = steady_state(v, t, 0.6, np.array([math.inf]))
    steady_j = 20.0 * float(P_total(st, v).ravel()[0])
    assert a.energy_j == pytest.approx(steady_j, rel=0.02)


def P_total(st, v):
    from skidsteer.model import power as PW

    return np.asarray(PW.total_power(st.left.P, st.right.P, v))


def test_turns_in_place_against_straight_driving_are_outside_and_named(fits):
    v, t = _model(fits["straight"])
    a = assess_trajectory(str(fits["straight"]), _spin(v, t), v)
    d = a.to_dict()
    assert d["coverage"]["outside_pct"] > 95.0
    never = {(x["variable"], x["label"]) for x in d["coverage"]["never_seen"]}
    assert ("maneuver", "turn in place") in never
    assert "turn in place" in a.text()
    assert a.outside_energy_share > 0.95


def test_the_interval_widens_with_the_share_outside(fits):
    unc = read_uncertainty(str(fits["mixed"]))
    widths = []
    for share in (0.0, 0.25, 0.5, 1.0):
        lo, hi = energy_interval(500.0, 30.0, unc, charge_c=200.0, outside_share=share)
        assert lo < 500.0 < hi
        widths.append(hi - lo)
    assert all(b > a for a, b in zip(widths, widths[1:]))
    v, t = _model(fits["mixed"])
    inside = assess_trajectory(str(fits["mixed"]), _cruise(v, t), v)
    outside = assess_trajectory(str(fits["mixed"]), _spin(v, t), v)
    rel = lambda a: (a.interval_j[1] - a.interval_j[0]) / a.energy_j  # noqa: E731
    assert rel(outside) > 3 * rel(inside)


def test_an_older_parameter_file_gives_no_invented_interval(fits, tmp_path):
    text = Path(fits["mixed"]).read_text()
    old = re.split(r"^\[uncertainty\]", text, flags=re.M)[0]  # [uncertainty] and [coverage] follow it
    assert "[coverage" not in old and "[parameters]" in old
    f = tmp_path / "old.toml"
    f.write_text(old)
    v, t = _model(f)
    a = assess_trajectory(str(f), _cruise(v, t), v)
    d = a.to_dict()
    assert d["coverage"]["status"] == "not covered" and d["coverage"]["outside_pct"] is None
    assert d["energy_interval_j"] is None and d["energy_interval"]["status"] == "not covered"
    assert "older" in a.text()


def test_samples_on_another_terrain_are_outside(fits):
    v, t = _model(fits["mixed"])
    tr = _cruise(v, t)
    other = P.terrain("asphalt")
    half = [t] * 200 + [other] * (tr.t.size - 200)
    a = assess_trajectory(str(fits["mixed"]), Trajectory(tr.t, tr.omega_l, tr.omega_r, tr.pitch, half), v)
    assert a.coverage.by["terrain"] == pytest.approx(50.0, abs=2.0)
    assert any(x["variable"] == "terrain" and x["label"] == other.name for x in a.coverage.never_seen)


def test_distinct_samples_keeps_the_first_evaluation_of_each_time():
    t = np.array([0.0, 1.0, 1.0, 2.0, 2.0, 3.0])
    x = np.array([10, 11, 12, 13, 14, 15])
    tt, xx = distinct_samples(t, x)
    assert tt.tolist() == [0.0, 1.0, 2.0, 3.0] and xx.tolist() == [10, 11, 13, 15]
