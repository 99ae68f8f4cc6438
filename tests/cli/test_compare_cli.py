"""`skidsteer compare`: the JSON contract, exit statuses, plots, and the bad-log fixtures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from skidsteer.cli import main

BAD = Path(__file__).resolve().parents[1] / "data" / "badlogs"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_contract_and_labels(capsys, tmp_path):
    code, out, err = run(capsys, "compare", str(BAD / "clean.csv"), str(BAD / "nan_runs.csv"), "--json", "--out", str(tmp_path))
    assert code == 0, err
    rep = json.loads(out)
    assert [e["file"] for e in rep["logs"]] == [str(BAD / "clean.csv"), str(BAD / "nan_runs.csv")]
    for e in rep["logs"]:
        assert e["kind"] == "one-step"
        for ch in ("i_l", "i_r", "u_l", "u_r", "P_l", "P_r"):
            assert set(e["channels"][ch]) >= {"fit_pct", "rmse", "bias"}
        assert isinstance(e["charge_error_pct"], float)
        assert e["rollout"]["kind"] == "rollout"
        for p in e["plots"]:
            assert Path(p).is_file() and Path(p).stat().st_size > 1000
    # the clean log is rolled out (a skipped rollout must not pass); the log with gaps says why not
    clean, nan = rep["logs"]
    assert "skipped" not in clean["rollout"]
    assert {"omega_l", "omega_r", "i_l", "i_r"} <= set(clean["rollout"]["channels"])
    for ch in ("omega_l", "omega_r", "i_l", "i_r"):
        assert set(clean["rollout"]["channels"][ch]) >= {"fit_pct", "rmse", "bias"}
    assert "gaps" in nan["rollout"]["skipped"]
    # the repaired log says what was dropped, and where
    rules = {r["rule"]: r for r in nan["repairs"]}
    assert rules["nan-rows"]["count"] == 8 and rules["nan-rows"]["action"] == "dropped"
    assert nan["samples"]["rows"] == 192


def test_text_report_counts_exclusions(capsys):
    code, out, err = run(capsys, "compare", str(BAD / "clean.csv"), "--no-rollout")
    assert code == 0, err
    assert "one-step" in out and "smoothed 200 samples" in out and "standstill" in out
    assert "charge error" in out


@pytest.mark.parametrize(
    "name, words",
    [
        ("empty.csv", ["empty file"]),
        ("header_only.csv", ["no data rows"]),
        ("missing_column.csv", ["missing required column", "i_r"]),
        ("text_in_number.csv", ["line 55", "omega_l", "fast"]),
        ("unsorted_time.csv", ["line 87", "decreases"]),
        ("magnitude_negative.csv", ["line 77", "magnitude"]),
    ],
)
def test_refused_logs_exit_2_with_one_line(capsys, name, words):
    code, out, err = run(capsys, "compare", str(BAD / name))
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert name in lines[0]
    for w in words:
        assert w in lines[0]


@pytest.mark.parametrize(
    "name, rule",
    [("repeated_time.csv", "repeated-time"), ("nan_runs.csv", "nan-rows"), ("heading_degrees.csv", "degrees"),
     ("rpm_wheels.csv", "rpm"), ("wrong_current_sign.csv", "current-sign")],
)
def test_repaired_logs_report_the_repair(capsys, name, rule):
    code, out, err = run(capsys, "compare", str(BAD / name), "--json", "--no-rollout")
    assert code == 0, err
    (e,) = json.loads(out)["logs"]
    rep = [r for r in e["repairs"] if r["rule"] == rule]
    assert rep and all(r["count"] > 0 and r["detail"] for r in rep)
    code, out, err = run(capsys, "compare", str(BAD / name), "--no-rollout")
    assert f"reader: {rule}" in out


def test_repaired_logs_predict_like_the_clean_one(capsys):
    """A repair restores the data: rpm, sign and degree fixtures score as the clean log."""
    _, out, _ = run(capsys, "compare", str(BAD / "clean.csv"), str(BAD / "rpm_wheels.csv"), str(BAD / "wrong_current_sign.csv"), "--json", "--no-rollout")
    logs = json.loads(out)["logs"]
    ref = logs[0]["channels"]["i_l"]["fit_pct"]
    for e in logs[1:]:
        assert e["channels"]["i_l"]["fit_pct"] == pytest.approx(ref, abs=0.05)


def test_unknown_vehicle_in_metadata_needs_a_flag(capsys, tmp_path):
    src = (BAD / "clean.csv").read_text().replace("# vehicle: pioneer3at", "# vehicle: robot-x")
    p = tmp_path / "x.csv"
    p.write_text(src)
    code, out, err = run(capsys, "compare", str(p))
    assert code == 2 and "robot-x" in err and "--vehicle" in err
    code, out, err = run(capsys, "compare", str(p), "--vehicle", "pioneer3at", "--no-rollout")
    assert code == 0, err
