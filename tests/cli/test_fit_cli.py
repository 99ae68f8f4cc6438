"""`skidsteer fit`: contract, held-out score, the written file flowing into `compare`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from skidsteer.cli import main
from skidsteer.model import params as P
from skidsteer.model.measurement.logs import write_log
from skidsteer.model.programs import random_program
from skidsteer.model.simulate import simulate


def _logs(tmp_path):
    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    paths = []
    for seed in (11, 12):
        s = simulate(v, t, random_program(duration=12.0, seed=seed), rate_hz=50.0)
        cols = {"t": s.t, "omega_l": s.omega_l, "omega_r": s.omega_r, "i_l": s.i_l, "i_r": s.i_r}
        paths.append(write_log(tmp_path / f"r{seed}.csv", cols, {"vehicle": "pioneer3at", "terrain": "vinyl"}))
    return paths


def test_fit_json_holdout_and_params_file_flow(capsys, tmp_path):
    a, b = _logs(tmp_path)
    start = tmp_path / "start.toml"
    start.write_text('[parameters]\nmu = { value = 0.3, unit = "1" }\nc_rr = { value = 0.03, unit = "1" }\n')
    out_file = tmp_path / "cal.toml"
    code = main(["fit", a, b, "--params", str(start), "--free", "mu,c_rr", "--out", str(out_file), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    rep = json.loads(out)
    assert rep["free"] == ["mu", "c_rr"]
    assert rep["train_files"] == [a] and rep["held_out_files"] == [b]
    for k in ("mu", "c_rr"):
        assert rep["params"][k]["stderr"] > 0
    assert abs(rep["params"]["mu"]["value"] - 0.44) < 0.03
    assert rep["summary"]["held_out_current_fit_pct"] > 80
    assert isinstance(rep["correlations"], list) and isinstance(rep["warnings"], list)
    # the file is accepted by compare --params, and the model it carries is the fitted one
    code = main(["compare", b, "--params", str(out_file), "--json", "--no-rollout"])
    out2, err2 = capsys.readouterr()
    assert code == 0, err2
    held = json.loads(out2)["logs"][0]
    assert held["channels"]["i_l"]["fit_pct"] == rep["held_out"][0]["channels"]["i_l"]["fit_pct"]
    assert json.loads(out2)["parameters"]["mu"] == rep["params"]["mu"]["value"]
    # ... and by the planner, which applies the terrain values to the terrain it was fitted on
    code = main(["plan", "lab", "--params", str(out_file), "--json", "--iterations", "800", "--time", "10"])
    out3, err3 = capsys.readouterr()
    assert code == 0, err3
    assert any("applied to 'vinyl'" in n for n in json.loads(out3)["notes"])
    # ... and by check and profile
    code = main(["check", "--speed", "0.4", "--radius", "2", "--params", str(out_file), "--json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["feasible"] is True


def test_fit_text_and_errors(capsys, tmp_path):
    a, b = _logs(tmp_path)
    code = main(["fit", a, "--free", "mu", "--max-nfev", "20"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "mu" in out and "+-" in out and "no held-out logs" in out
    code = main(["fit", a, "--free", "nope"])
    _, err = capsys.readouterr()
    assert code == 2 and "'nope' is not a parameter" in err and len(err.strip().splitlines()) == 1
    # logs on two terrains cannot be fitted together without --terrain
    other = Path(tmp_path / "ice.csv")
    other.write_text(Path(b).read_text().replace("# terrain: vinyl", "# terrain: ice"))
    code = main(["fit", a, str(other)])
    _, err = capsys.readouterr()
    assert code == 2 and "different terrains" in err


def test_effects_named_without_a_value_are_fitted_by_default(capsys, tmp_path):
    # a no-load current hidden in the plant: `fit --effects no-load-current` fits its i_0
    # (near the truth: c_rr shares its signature, so not to the digit); `--effects
    # no-load-current=0.2` keeps the value given
    from skidsteer.model.effects import library

    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    eff = library()["no-load-current"]
    s = simulate(v, t, random_program(duration=20.0, seed=5), effects=[eff], values={"i_0": 0.5}, rate_hz=50.0)
    cols = {"t": s.t, "omega_l": s.omega_l, "omega_r": s.omega_r, "i_l": s.i_l, "i_r": s.i_r}
    log = write_log(tmp_path / "nl.csv", cols, {"vehicle": "pioneer3at", "terrain": "vinyl"})
    assert main(["fit", log, "--effects", "no-load-current", "--holdout", "0", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["free"] == ["mu", "K", "c_rr", "i_0"]
    assert abs(rep["params"]["i_0"]["value"] - 0.5) < 0.1 and rep["params"]["i_0"]["stderr"] > 0
    assert main(["fit", log, "--effects", "no-load-current=0.2", "--holdout", "0", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["free"] == ["mu", "K", "c_rr"]
