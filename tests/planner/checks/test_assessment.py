"""Route assessment against a calibration (issue 14): coverage of a route's maneuvers and the
95 % interval of its energy, from a parameter file written by `skidsteer fit --out`."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from cli_inprocess import run_in_process

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.measurement.uncertainty import energy_interval
from skidsteer.model.measurement.uncertainty_file import read_uncertainty
from skidsteer.planner.checks.assessment import Trajectory, assess_trajectory, distinct_samples

ROOT = Path(__file__).resolve().parents[3]


def _fit(log: Path, out: Path) -> Path:
    r = run_in_process("fit", str(log), "--free", "mu,c_rr", "--holdout", "0", "--out", str(out), cwd=ROOT, env={"SKIDSTEER_PROGRESS": "0"})
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def fits(simulated_log, tmp_path_factory):
    d = tmp_path_factory.mktemp("assess")
    mixed, _, _ = simulated_log("", prog="mixed-short")
    straight, _, _ = simulated_log("", prog="straight")
    return {"mixed": _fit(mixed, d / "mixed.toml"), "straight": _fit(straight, d / "straight.toml")}


def _model(params: Path):
    return PF.apply_params_file(P.vehicle("pioneer3at"), P.terrain("vinyl"), str(params))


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
    other = P.terrain("asphalt", vehicle=v)
    half = [t] * 200 + [other] * (tr.t.size - 200)
    a = assess_trajectory(str(fits["mixed"]), Trajectory(tr.t, tr.omega_l, tr.omega_r, tr.pitch, half), v)
    assert a.coverage.by["terrain"] == pytest.approx(50.0, abs=2.0)
    assert any(x["variable"] == "terrain" and x["label"] == other.name for x in a.coverage.never_seen)


def test_distinct_samples_keeps_the_first_evaluation_of_each_time():
    t = np.array([0.0, 1.0, 1.0, 2.0, 2.0, 3.0])
    x = np.array([10, 11, 12, 13, 14, 15])
    tt, xx = distinct_samples(t, x)
    assert tt.tolist() == [0.0, 1.0, 2.0, 3.0] and xx.tolist() == [10, 11, 13, 15]


def _with_effects(src: Path, dst: Path, names: list[str], values: dict[str, float]) -> Path:
    """The fit's file with an [effects] table added, as `fit --effects ...` writes it."""
    text = src.read_text()
    assert "[effects]" not in text
    rows = "\n".join(f'{k} = {{ value = {x!r}, unit = "A" }}' for k, x in values.items())
    dst.write_text(text + "\n[effects]\nnames = [" + ", ".join(f'"{n}"' for n in names) + "]\n\n[effects.values]\n" + rows + "\n")
    return dst


def test_a_no_load_current_adds_its_power_to_the_route_energy(fits, tmp_path):
    """Each running motor draws its no-load current i_0 on top of the chapter's i: the
    route's energy grows by sum over motors of i_0 (U + R_e i) + R_e i_0^2 (with U, i of
    the chapter's exact evaluation), and the interval is about that energy; a report of
    the drive (motoring-only-current) adds nothing."""
    from skidsteer.model.feasibility_trajectory import evaluate_wheel_trajectory

    v, t = _model(fits["mixed"])
    tr = _cruise(v, t, T=20.0)
    i0 = {"i_0l": 1.2, "i_0r": 0.7}
    f = _with_effects(fits["mixed"], tmp_path / "fx.toml", ["side-no-load-current", "motoring-only-current"], {**i0, "i_gen": 0.5})
    plain = assess_trajectory(str(fits["mixed"]), tr, v)
    a = assess_trajectory(str(f), tr, v)
    assert plain.energy_with_effects_j is None
    _, _, left, right = evaluate_wheel_trajectory(v, [t] * tr.t.size, tr.t, tr.omega_l, tr.omega_r, tr.pitch)
    extra = sum(i * (float(np.mean(m.U)) + v.R_e * float(np.mean(m.i))) + v.R_e * i * i for i, m in ((i0["i_0l"], left), (i0["i_0r"], right)))
    assert a.energy_with_effects_j - plain.energy_j == pytest.approx(extra * 20.0, rel=2e-3)
    assert a.energy_j == pytest.approx(a.energy_with_effects_j, rel=1e-9)
    lo, hi = a.interval_j
    assert lo < a.energy_with_effects_j < hi and lo > plain.energy_j
    assert any("motoring-only-current" in n and "not in the route's energy" in n for n in a.interval_notes)
    only_report = _with_effects(fits["mixed"], tmp_path / "rep.toml", ["motoring-only-current"], {"i_gen": 0.5})
    assert assess_trajectory(str(only_report), tr, v).energy_with_effects_j is None


def test_a_parameter_fitted_at_zero_gets_a_one_sided_sensitivity(fits, tmp_path):
    """c_rr fitted at its bound 0 (a no-load current took its place): the central step
    would leave the physical range; the interval is still given."""
    text = fits["mixed"].read_text()
    f = tmp_path / "zero.toml"
    f.write_text(re.sub(r"(?m)^c_rr = \{ value = [^,]+,", "c_rr = { value = 0.0,", text))
    v, t = _model(f)
    assert t.c_rr == 0.0
    a = assess_trajectory(str(f), _spin(v, t), v)  # (a straight without rolling resistance draws nothing)
    assert a.energy_j > 0 and a.interval_j is not None and a.rel_param_sd > 0
