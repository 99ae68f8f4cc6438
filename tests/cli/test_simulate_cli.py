"""`skidsteer simulate`: the log it writes, its report, and its errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skidsteer.cli import main
from skidsteer.model.measurement.logs import read_log


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_simulate_writes_a_log_with_hidden_effects(tmp_path, capsys, pioneer):
    out = tmp_path / "run.csv"
    plots = tmp_path / "plots"
    rc = main(["simulate", "pioneer3at/vinyl", "--program", "fig18", "--duration", "6", "--effect", "viscous=0.3,no-load-current",
               "--noise", "realistic", "--seed", "4", "--out", str(out), "--plots", str(plots), "--json"])
    assert rc == 0
    rep = _json(capsys)
    assert rep["status"] == "ok" and rep["effects"] == ["viscous", "no-load-current"]
    assert rep["effect_values"]["visc_c"] == 0.3
    assert rep["summary"]["samples"] == 301 and rep["summary"]["rate_hz"] == pytest.approx(50.0)
    text = out.read_text()
    for word in ("viscous", "visc_c", "no-load", "i_0", "noise", "0.3"):
        assert word not in "\n".join(ln for ln in text.splitlines() if ln.startswith("#")), word
    log = read_log(out, vehicle=pioneer[0])
    for c in ("t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch"):
        assert log.has(c) or c == "pitch"
    assert sorted(p.name for p in plots.iterdir()) == ["run_path.png", "run_signals.png"]


def test_same_seed_same_log_other_seed_other_noise(tmp_path, capsys):
    a, b, c = (tmp_path / f"{k}.csv" for k in "abc")
    for p, seed in ((a, "1"), (b, "1"), (c, "2")):
        assert main(["simulate", "--program", "straight", "--duration", "2", "--noise", "i=0.1", "--seed", seed, "--out", str(p)]) == 0
    capsys.readouterr()
    assert a.read_text() == b.read_text()
    assert a.read_text() != c.read_text()


def test_text_report_names_the_saturation(tmp_path, capsys):
    assert main(["simulate", "--program", "fig18", "--out", str(tmp_path / "f.csv")]) == 0
    out = capsys.readouterr().out
    assert "drive at its limit" in out and "right" in out


def test_scenario_file_with_ground_and_controller(tmp_path, capsys):
    sc = tmp_path / "hill.toml"
    sc.write_text('vehicle = "pioneer3at"\nterrain = "vinyl"\n[ground]\nramp_x = 0.05\n[controller]\nkp = 6.0\nki = 50.0\n')
    out = tmp_path / "h.csv"
    assert main(["simulate", str(sc), "--program", "straight", "--duration", "4", "--effect", "grade", "--out", str(out), "--json"]) == 0
    rep = _json(capsys)
    assert rep["controller"] == {"kp": 6.0, "ki": 50.0, "kd": 0.0}
    log = read_log(out)
    # heading 0 along +x, ramp 0.05 along x: the logged pitch is atan(0.05) once moving
    assert np.median(log["pitch"][log.t > 1]) == pytest.approx(np.arctan(0.05), rel=1e-6)


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--effect", "viscus"], "unknown effect"),
        (["--effect", "viscous=-2"], "outside"),
        (["--noise", "loud"], "--noise"),
        (["--program", "nope"], "unknown program"),
        (["--rate", "33"], "whole number"),
        (["--seed", "x"], "--seed"),
        (["--dt", "0"], "--dt"),
        (["--vehicle", "no-such-robot"], "unknown vehicle"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, extra, match):
    args = ["simulate", "--program", "straight", "--duration", "1", "--out", str(tmp_path / "x.csv")]
    # a later --program overrides the first
    rc = main(args + extra)
    err = capsys.readouterr().err
    assert rc == 2
    assert match in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
