"""`fit --out` records the operating region and the uncertainty; `compare --params` reports
per log `coverage` and `charge_interval_pct` (JSON) and a line of each (text)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from cli_inprocess import run_in_process

ROOT = Path(__file__).resolve().parents[2]


def _run(*args):
    return run_in_process(*args, cwd=ROOT)


def test_fit_then_compare_reports_coverage_and_interval(simulated_log, tmp_path):
    a, _, _ = simulated_log("")
    b, _, _ = simulated_log("", seed=4, prog="mixed")
    params = tmp_path / "p.toml"
    r = _run("fit", str(a), "--free", "mu,c_rr", "--holdout", "0", "--out", str(params))
    assert r.returncode == 0, r.stderr
    assert "operating region recorded" in r.stdout and "uncertainty recorded" in r.stdout
    text = params.read_text()
    assert "[uncertainty]" in text and "[coverage]" in text
    r = _run("compare", str(b), "--params", str(params), "--no-rollout", "--json")
    assert r.returncode == 0, r.stderr
    log = json.loads(r.stdout)["logs"][0]
    lo, hi = log["charge_interval_pct"]
    assert lo < 0 < hi
    e = log["charge_error_pct"]
    assert lo <= -e / (1 + e / 100) <= hi  # the same simulator: the measured charge is inside
    assert set(log["coverage"]) >= {"outside_pct", "by"} and 0 <= log["coverage"]["outside_pct"] <= 100
    # one sign convention: the interval stated in the charge error's own sign holds it
    # exactly when the measured charge is in the measured-relative interval
    elo, ehi = log["charge_error_interval_pct"]
    assert elo == pytest.approx(-hi / (1 + hi / 100)) and ehi == pytest.approx(-lo / (1 + lo / 100))
    assert log["charge_inside"] is True and elo <= e <= ehi
    t = _run("compare", str(b), "--params", str(params), "--no-rollout")
    assert "95 % interval of the charge error" in t.stdout and "coverage:" in t.stdout
    line = next(x for x in t.stdout.splitlines() if "95 % interval of the charge error" in x)
    assert f"charge error {e:+.1f} %" in line and "(inside)" in line
