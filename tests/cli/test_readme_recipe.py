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
    from skidsteer.model.robot_files import params_effects
    from skidsteer.model.robot import steady_wheels
    from skidsteer.planner.routes.calibrated_map import map_with_params_file
    from skidsteer.planner.search.dubins import propagate
    from skidsteer.planner.world.maps import load_map

    tmap, veh, _, _ = map_with_params_file(load_map("outdoor", vehicle="husky-a200"), P.vehicle("husky-a200"), "robot.toml")  # the Husky's terrain values
    effects, values, _ = params_effects("robot.toml")
    terr = {t.name: t for t in tmap.terrains}
    total = chapter = 0.0
    for seg in plan["segments"]:
        if seg["kind"] == "turn-in-place":
            t = terr[seg["terrain"]]
            wl, wr = point_turn_wheel_speeds(t.alpha * seg["yaw_rate_rps"], veh.r, veh.B)
            dur = abs(seg["angle_rad"] / seg["yaw_rate_rps"])
            ground, pitch = [t] * 1, np.atleast_1d(seg["pitch_rad"])
            wl, wr = np.atleast_1d(wl), np.atleast_1d(wr)
        else:  # the map's terrain and grade under 201 points of the segment's ground track
            rc = seg["commanded_radius_m"]
            rc = math.inf if rc in ("inf", "-inf") else float(rc)
            dur = seg["length_m"] / abs(seg["speed_mps"])
            st, kap = seg["start"], 0.0 if rc == math.inf else math.copysign(1.0 / seg["radius_m"], rc)
            pts = np.array([propagate((st["x"], st["y"], st["heading"]), kap, d) for d in np.linspace(0.0, seg["length_m"], 201)])
            ground = [tmap.terrains[int(i)] for i in np.asarray(tmap.terrain_index(pts[:, 0], pts[:, 1])).ravel()]
            pitch = np.asarray(tmap.pitch(pts[:, 0], pts[:, 1], pts[:, 2]), float)
            # the ground track is the segment's arc on every terrain it crosses: on each, the
            # wheels command the arc's radius over that terrain's ICR expansion (the reported
            # commanded radius is the segment's own terrain's)
            wl, wr = np.empty(pitch.size), np.empty(pitch.size)
            for t in {g.name: g for g in ground}.values():
                sel = np.array([g.name == t.name for g in ground])
                rc_t = rc if rc == math.inf else math.copysign(seg["radius_m"], rc) / t.alpha
                wl[sel], wr[sel] = commanded_wheel_speeds(seg["speed_mps"], rc_t, veh.r, veh.B)
        drawn, drawn0 = np.empty(pitch.size), np.empty(pitch.size)
        for t in {g.name: g for g in ground}.values():
            sel = np.array([g.name == t.name for g in ground])
            L, R = steady_wheels(veh, t, wl[sel], wr[sel], pitch=pitch[sel], effects=effects, values=values)
            drawn[sel] = total_power(L.P, R.P, veh)
            L0, R0 = steady_wheels(veh, t, wl[sel], wr[sel], pitch=pitch[sel])
            drawn0[sel] = total_power(L0.P, R0.P, veh)
        mean = (lambda p: float(np.mean(p)) if p.size == 1 else float(np.sum(p[1:] + p[:-1]) / (2 * (p.size - 1))))
        e = mean(drawn) * dur
        # the plan's exact evaluation samples every 5 cm: a terrain boundary inside a segment
        # falls between its samples, so such a segment is held to 3 %, the others to 1 %
        crosses = len({g.name for g in ground}) > 1
        assert e == pytest.approx(seg["energy_j"], rel=0.03 if crosses else 0.01, abs=0.05), json.dumps(seg)
        total += e
        chapter += mean(drawn0) * dur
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
