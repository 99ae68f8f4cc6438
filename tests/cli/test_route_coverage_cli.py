"""`check`, `profile` and `plan` with `--params` report the calibration's coverage of the
route and the 95 % interval of its energy (issue 14): JSON `coverage` and
`energy_interval_j`, a line of each in the text."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from cli_inprocess import run_in_process

ROOT = Path(__file__).resolve().parents[2]


def _run(*args):
    return run_in_process(*args, cwd=ROOT, env={"SKIDSTEER_PROGRESS": "0"})


@pytest.fixture(scope="module")
def fits(simulated_log, tmp_path_factory):
    d = tmp_path_factory.mktemp("routecov")
    out = {}
    for name, prog in (("mixed", "mixed-short"), ("straight", "straight")):
        log, _, _ = simulated_log("", prog=prog)
        r = _run("fit", str(log), "--free", "mu,c_rr", "--holdout", "0", "--out", str(d / f"{name}.toml"))
        assert r.returncode == 0, r.stderr
        out[name] = d / f"{name}.toml"
    text = out["mixed"].read_text()
    (d / "old.toml").write_text(re.split(r"^\[uncertainty\]", text, flags=re.M)[0])  # an older fit: no [uncertainty], no [coverage]
    out["old"] = d / "old.toml"
    return out


@pytest.fixture
def spin(tmp_path):
    """Timed poses turning in place at 0.8 rad/s for 10 s."""
    f = tmp_path / "spin.csv"
    f.write_text("t,x,y,heading\n" + "".join(f"{0.05 * k:.3f},0,0,{0.8 * min(0.05 * k, 10.0):.5f}\n" for k in range(201)))
    return f


@pytest.fixture
def cruise(tmp_path):
    """Straight at a constant 0.6 m/s for 20 s."""
    f = tmp_path / "cruise.csv"
    f.write_text("t,v,radius\n" + "".join(f"{0.1 * k:.3f},0.6,inf\n" for k in range(201)))
    return f


def test_check_turns_in_place_against_a_straight_calibration(fits, spin):
    r = _run("check", str(spin), "--params", str(fits["straight"]), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["coverage"]["outside_pct"] > 95.0
    assert any(x["variable"] == "maneuver" and x["label"] == "turn in place" for x in d["coverage"]["never_seen"])
    lo, hi = d["energy_interval_j"]
    assert lo < d["energy_interval"]["energy_j"] < hi
    t = _run("check", str(spin), "--params", str(fits["straight"]))
    assert "outside the calibration" in t.stdout and "turn in place" in t.stdout and "95 % interval of the energy" in t.stdout


def test_check_straight_cruise_inside_a_mixed_calibration(fits, cruise):
    r = _run("check", str(cruise), "--params", str(fits["mixed"]), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["coverage"]["outside_pct"] < 1.0 and not d["coverage"]["never_seen"]
    lo, hi = d["energy_interval_j"]
    e = d["energy_interval"]["energy_j"]
    assert lo < e < hi and (hi - lo) / e < 0.2
    plain = json.loads(_run("check", str(cruise), "--json").stdout)
    assert "coverage" not in plain and "energy_interval_j" not in plain  # without --params: as before


def test_check_with_an_older_parameter_file_says_not_covered(fits, cruise):
    r = _run("check", str(cruise), "--params", str(fits["old"]), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["coverage"]["status"] == "not covered" and d["coverage"]["outside_pct"] is None
    assert d["energy_interval_j"] is None
    t = _run("check", str(cruise), "--params", str(fits["old"]))
    assert "not covered" in t.stdout and "older" in t.stdout


def test_profile_with_params_reports_coverage_and_interval(fits, tmp_path):
    f = tmp_path / "line.csv"
    f.write_text("x,y\n0,0\n2,0\n4,0\n")
    r = _run("profile", str(f), "--params", str(fits["mixed"]), "--nodes", "60", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert 0.0 <= d["coverage"]["outside_pct"] <= 100.0 and "by" in d["coverage"]
    lo, hi = d["energy_interval_j"]
    assert lo < d["energy_j"] < hi
    t = _run("profile", str(f), "--params", str(fits["mixed"]), "--nodes", "60")
    assert "coverage:" in t.stdout and "95 % interval of the energy" in t.stdout


def test_plan_compare_with_params_reports_each_route(fits):
    r = _run("plan", "lab", "--compare", "--params", str(fits["mixed"]), "--params-terrain", "vinyl", "--time", "1", "--json")
    assert r.returncode in (0, 1), r.stderr
    d = json.loads(r.stdout)
    for name, rep in d["routes"].items():
        if rep["status"] != "ok":
            continue
        assert 0.0 <= rep["coverage"]["outside_pct"] <= 100.0 + 1e-9
        lo, hi = rep["energy_interval_j"]
        assert lo < rep["energy_j"] < hi, name


def test_check_a_tight_arc_against_a_straight_calibration_gives_coverage_and_no_interval(fits):
    r = _run("check", "--speed", "0.3", "--radius", "0.3", "--params", str(fits["straight"]), "--json")
    assert r.returncode in (0, 1), r.stderr
    d = json.loads(r.stdout)
    assert d["coverage"]["outside_pct"] > 95.0
    assert any(x["variable"] == "maneuver" and x["label"] == "tight arc" for x in d["coverage"]["never_seen"])
    assert d["energy_interval_j"] is None  # an arc has no duration: no invented interval
    straight = json.loads(_run("check", "--speed", "0.5", "--radius", "inf", "--params", str(fits["straight"]), "--json").stdout)
    assert not any(x["variable"] == "maneuver" for x in straight["coverage"]["never_seen"])
