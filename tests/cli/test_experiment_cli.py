"""`skidsteer experiment`: writes a program that `simulate` runs and a command CSV; bad
input is one line and exit status 2."""

from __future__ import annotations

import json
from pathlib import Path

from cli_inprocess import run_in_process

ROOT = Path(__file__).resolve().parents[2]


def _run(*args):
    return run_in_process(*args, cwd=ROOT)


def test_experiment_writes_a_program_simulate_runs(tmp_path):
    r = _run("experiment", "--vehicle", "pioneer3at", "--terrain", "vinyl", "--budget-s", "30", "--free", "mu,c_rr", "--json", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["status"] == "ok" and rep["duration_s"] <= 30.0
    assert set(rep["predicted_stderr"]) == {"mu", "c_rr"}
    prog = tmp_path / "calibration_program.toml"
    assert (tmp_path / "calibration_commands.csv").read_text().startswith("t,cmd_v,cmd_radius\n")
    s = _run("simulate", "--program", str(prog), "--vehicle", "pioneer3at", "--terrain", "vinyl", "--out", str(tmp_path / "sim.csv"))
    assert s.returncode == 0, s.stderr


def test_experiment_bad_input():
    for args, word in ((("--budget-s", "5"), "--budget-s"), (("--free", "mu,zz"), "zz"), (("--budget-s", "nan"), "--budget-s")):
        r = _run("experiment", *args)
        assert r.returncode == 2 and word in r.stderr and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
