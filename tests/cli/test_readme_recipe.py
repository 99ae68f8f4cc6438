"""The README's calibration recipe, run as printed on the shared Husky asphalt runs (a tested
doc): diagnose, fit, compare, plan, profile, check; the fit names the effects diagnose added,
the commands take the vehicle from the parameter file, and the plan's energy is the energy of
the calibrated robot."""

from __future__ import annotations

import json
import math
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from skidsteer.cli import main

README = Path(__file__).resolve().parents[2] / "README.md"


def recipe() -> list[str]:
    """The command lines of the README's calibration recipe, as printed."""
    text = README.read_text()
    start = text.index("Calibrating your own robot on your logs")
    block = text[start:].split("```", 2)[1]
    return [line[2:] for line in block.splitlines() if line.startswith("$ skidsteer ")]


def _run(capsys, line: str) -> tuple[int, str, str]:
    cmd = line.split("#", 1)[0]
    out_file = None
    if ">" in cmd:
        cmd, out_file = (x.strip() for x in cmd.split(">", 1))
    argv = shlex.split(cmd)[1:]
    code = main(argv)
    cap = capsys.readouterr()
    if out_file:
        Path(out_file).write_text(cap.out)
    return code, cap.out, cap.err


def test_readme_recipe_runs_as_printed(shared_data, tmp_path, monkeypatch, capsys):
    runs = sorted((shared_data / "borealtc" / "asphalt").glob("run_*.csv"))
    assert len(runs) >= 4
    for r in runs:
        (tmp_path / r.name).symlink_to(r)
    monkeypatch.chdir(tmp_path)
    lines = recipe()
    assert [ln.split()[1] for ln in lines] == ["diagnose", "fit", "compare", "plan", "profile", "check"]
    outputs = {}
    for line in lines:
        code, out, err = _run(capsys, line)
        assert code == 0, (line, err[-2000:])
        outputs[line.split()[1]] = out
    # the fit names exactly the effects diagnose added (the README's two lines agree)
    added = json.loads(Path("diag.json").read_text())["added"]
    fit_effects = re.search(r"--effects (\S+)", lines[1]).group(1).split(",")
    assert sorted(added) == sorted(fit_effects)
    # the parameter file names its vehicle, terrain and the logs' rate
    from skidsteer.model.params_file import params_file_rate_hz, params_file_terrain, params_file_vehicle

    assert params_file_vehicle("robot.toml") == "husky-a200" and params_file_terrain("robot.toml") == "asphalt"
    assert 6.0 < params_file_rate_hz("robot.toml") < 7.0  # the BorealTC logs' ~6.5 Hz
    plan = json.loads(outputs["plan"])
    assert plan["status"] == "ok"
    assert any("from robot.toml" in n for n in plan["notes"])  # the vehicle came from the file
    assert plan["energy_with_effects_j"] == plan["energy_j"]
    # every segment's energy, re-evaluated independently: the calibrated robot's steady
    # state at the segment's speed and commanded radius (robot.steady_wheels with the
    # file's power-drawing effects), power times time
    from skidsteer.model import params as P
    from skidsteer.model.kinematics import commanded_wheel_speeds, point_turn_wheel_speeds
    from skidsteer.model.power import total_power
    from skidsteer.model.robot import params_effects, steady_wheels
    from skidsteer.planner.assessment import map_with_params_file
    from skidsteer.planner.maps import load_map

    tmap, veh, _, _ = map_with_params_file(load_map("outdoor", vehicle="husky-a200"), P.vehicle("husky-a200"), "robot.toml")  # the Husky's terrain values
    effects, values, _ = params_effects("robot.toml")
    terr = {t.name: t for t in tmap.terrains}
    total = chapter = 0.0
    for seg in plan["segments"]:
        t = terr[seg["terrain"]]
        if seg["kind"] == "turn-in-place":
            wl, wr = point_turn_wheel_speeds(t.alpha * seg["yaw_rate_rps"], veh.r, veh.B)
            dur = abs(seg["angle_rad"] / seg["yaw_rate_rps"])
        else:
            rc = seg["commanded_radius_m"]
            rc = math.inf if rc in ("inf", "-inf") else float(rc)
            wl, wr = commanded_wheel_speeds(seg["speed_mps"], rc, veh.r, veh.B)
            dur = seg["length_m"] / abs(seg["speed_mps"])
        L, R = steady_wheels(veh, t, np.atleast_1d(wl), np.atleast_1d(wr), pitch=seg["pitch_rad"], effects=effects, values=values)
        e = float(total_power(L.P, R.P, veh)[0]) * dur
        assert e == pytest.approx(seg["energy_j"], rel=0.01, abs=0.05), seg
        total += e
        L0, R0 = steady_wheels(veh, t, np.atleast_1d(wl), np.atleast_1d(wr), pitch=seg["pitch_rad"])
        chapter += float(total_power(L0.P, R0.P, veh)[0]) * dur
    assert total == pytest.approx(plan["energy_j"], rel=0.005)
    # the fitted no-load currents are a large part of the Husky's draw: the chapter's model
    # with the fitted values alone sees much less
    assert plan["energy_j"] > 1.2 * chapter
    prof = json.loads(outputs["profile"])
    assert prof["success"] and prof.get("energy_with_effects_j") is not None
    # the profile optimises with the smooth effects (side-no-load-current) and names the one
    # it leaves out of the optimiser (regen-efficiency's hard switch)
    assert any("regen-efficiency switch at i omega = 0" in n for n in prof.get("notes", []))
    chk = json.loads(outputs["check"])
    assert chk["feasible"] in (True, False) and "coverage" in chk
    # check of the plan evaluates the same calibrated robot: the plan's energy and verdict
    Path("plan.json").write_text(outputs["plan"])
    code, out, err = _run(capsys, "skidsteer check plan.json --params robot.toml --json")
    chk_plan = json.loads(out)
    assert chk_plan["kind"] == "plan" and chk_plan["feasible"] == plan["feasible"], err
    assert chk_plan["energy_j"] == pytest.approx(plan["energy_j"], rel=0.005)
