"""`skidsteer profile` and `skidsteer pareto`: contract, round trip through `check`, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from skidsteer.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture()
def waypoints(tmp_path):
    th = np.linspace(0, math.pi, 7)
    pts = [(-1.5, 0.0), (-0.7, 0.0)] + [(math.sin(a), 1 - math.cos(a)) for a in th] + [(-0.7, 2.0), (-1.5, 2.0)]
    f = tmp_path / "wp.csv"
    f.write_text("x,y\n" + "\n".join(f"{x:.5f},{y:.5f}" for x, y in pts) + "\n")
    return f


def test_profile_json_then_check_round_trip(tmp_path, capsys, waypoints):
    code, out, _ = run(capsys, "profile", str(waypoints), "--objective", "energy", "--nodes", "80", "--json", "--out", str(tmp_path / "plots"))
    assert code == 0
    d = json.loads(out)
    for k in ("status", "total_time_s", "total_energy_J", "active", "solve_time_s", "profile", "samples"):
        assert k in d
    assert d["success"] and d["objective"] == "energy" and d["total_time_s"] >= d["min_time_s"]
    assert (tmp_path / "plots" / "profile_energy.png").stat().st_size > 0
    f = tmp_path / "prof.json"
    f.write_text(out)
    code, out, _ = run(capsys, "check", str(f), "--json")
    assert code == 0 and json.loads(out)["feasible"] is True


def test_deadline_shorter_than_minimum_time(capsys, waypoints):
    code, _, err = run(capsys, "profile", str(waypoints), "--objective", "energy", "--deadline", "1", "--nodes", "60")
    assert code == 2 and "minimum time" in err and "Traceback" not in err


@pytest.mark.parametrize(
    "content,match",
    [("", "empty"), ("x,y\n0,0\n", "only one waypoint"), ("x,y\n0,0\nnan,1\n2,2\n", "NaN"), ("x,y\n", "no waypoints")],
)
def test_bad_path_files_exit_2(tmp_path, capsys, content, match):
    f = tmp_path / "p.csv"
    f.write_text(content)
    for cmd in ("profile", "pareto"):
        code, _, err = run(capsys, cmd, str(f))
        assert code == 2 and match in err and len(err.strip().splitlines()) == 1


def test_unknown_scenario_exits_2(capsys):
    code, _, err = run(capsys, "profile", "no-such-scenario-or-file")
    assert code == 2 and "no such path file" in err


def test_infeasible_profile_exits_1(tmp_path, capsys):
    f = tmp_path / "p.csv"
    f.write_text("x,y\n0,0\n1,0\n")
    code, out, _ = run(capsys, "profile", str(f), "--nodes", "30", "--v-end", "0.9", "--accel-max", "0.1", "--json")
    d = json.loads(out)
    assert code == 1 and d["status"] == "infeasible" and d["violations"][0]["quantity"] == "acceleration"


def test_pareto_table_and_png(tmp_path, capsys, waypoints):
    code, out, _ = run(capsys, "pareto", str(waypoints), "--points", "3", "--nodes", "60", "--json", "--out", str(tmp_path))
    assert code == 0
    d = json.loads(out)
    pts = d["points"]
    assert len(pts) == 3
    T = [p["total_time_s"] for p in pts]
    E = [p["total_energy_J"] for p in pts]
    # a front: more time allowed never costs more energy
    assert all(e2 <= e1 * (1 + 1e-6) for e1, e2 in zip(E, E[1:])) and T == sorted(T)
    assert d["min_energy_J"] <= d["energy_at_min_time_J"]
    assert (tmp_path / "pareto.png").stat().st_size > 0


def test_profile_of_a_planned_scenario_uses_the_maps_terrains(capsys):
    # SCENARIO: the route comes from `skidsteer plan`, its terrains from the map file
    code, out, err = run(capsys, "profile", "lab", "--objective", "time", "--nodes", "80", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["success"] and d["total_time_s"] > 0 and d["kind"] == "route-profile"
    assert {t for leg in d["legs"] if leg["kind"] == "run" for t in leg["profile"]["profile"]["terrain"]} == {"vinyl"}


SEG = {"start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5}


@pytest.mark.parametrize(
    "data,match",
    [
        ({"segments": []}, "no segments"),
        ({"segments": [dict(SEG, length_m=2.0, radius_m=0)]}, "point turn"),
        ({"segments": [dict(SEG, length_m=-1.0)]}, "length -1.0"),
        ({"segments": 5}, "no 'segments' list"),
        ({"segments": ["a"]}, "segment 0: not an object"),
        ({"segments": [dict(SEG, pitch_rad=10)]}, "pitch 10"),
        ({"segments": [dict(SEG, length_m=2e-8)]}, "zero length"),
        ({"path": {"s_knots_m": [0, 1], "length_m": 1, "start": [0, 0, 0]}, "profile": {}}, "curvature_knots_per_m"),
    ],
)
def test_hostile_plan_json_exits_2(tmp_path, capsys, data, match):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(data))
    code, _, err = run(capsys, "profile", str(f))
    assert code == 2 and match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_profile_json_has_verified_and_the_common_keys(capsys, waypoints):
    code, out, _ = run(capsys, "profile", str(waypoints), "--objective", "time", "--nodes", "60", "--json")
    assert code == 0
    d = json.loads(out)
    ver = d["verified"]
    assert ver["spacing_m"] <= 0.005 and ver["points"] > d["nodes"]
    assert set(ver["max_excess_pct"]) >= {"power", "voltage", "current"}
    assert all(v is None or v <= 0.5 for k, v in ver["max_excess_pct"].items() if k in ("power", "voltage", "current"))
    assert d["energy_j"] == d["total_energy_J"] and d["time_s"] == d["total_time_s"]
    for k in ("s_m", "v_mps", "curvature_per_m", "pitch_rad", "terrain"):
        assert len(d["profile"][k]) == d["nodes"]
    for k in ("s_knots_m", "curvature_knots_per_m", "length_m", "start"):
        assert k in d["path"]


def test_profile_of_a_scenario_plans_with_the_fitted_vehicle_and_map(tmp_path, capsys, monkeypatch):
    # --params reaches the pre-plan: the route is planned with the fitted vehicle values and
    # the fitted terrain values on the map (before, the pre-plan reloaded the vehicle by name)
    from skidsteer.model import params as P
    from skidsteer.planner.search import plan as PL

    f = tmp_path / "fit.toml"
    f.write_text('[fit]\nvehicle = "pioneer3at"\nterrain = "asphalt"\n\n[parameters]\n'
                 'R_e = { value = 0.9, unit = "ohm", source = "test" }\nmu = { value = 0.61, unit = "1", source = "test" }\n')
    seen = {}

    class Stop(Exception):
        pass

    def fake_solve(tmap, vehicle, objective="energy", **kw):
        seen["vehicle"], seen["map"] = vehicle, tmap
        raise Stop

    monkeypatch.setattr(PL, "solve", fake_solve)
    main(["profile", "outdoor", "--params", str(f), "--json"])  # the CLI reports the Stop as an internal error
    assert seen["vehicle"].R_e == 0.9 and seen["vehicle"].R_e != P.vehicle("pioneer3at").R_e
    asphalt = next(t for t in seen["map"].terrains if t.name == "asphalt")
    assert asphalt.mu == 0.61


def test_plan_time_bounds_a_scenarios_planning(capsys):
    # --plan-time reaches the planner of a SCENARIO's route: its progress line names the budget
    code, out, err = run(capsys, "profile", "lab", "--objective", "time", "--nodes", "80", "--plan-time", "0.4", "--json")
    assert code == 0, err
    assert "/ 0.4 s" in err and "(budget 4000 iterations / 2 s" not in err
    assert json.loads(out)["kind"] == "route-profile"


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_plan_time_must_be_positive_and_finite(capsys, value):
    code, out, err = run(capsys, "profile", "lab", "--plan-time", value)
    assert code == 2 and "--plan-time" in err and "Traceback" not in err


def test_plan_time_is_refused_for_a_path_file_not_ignored(capsys, waypoints):
    code, out, err = run(capsys, "profile", str(waypoints), "--plan-time", "1")
    assert code == 2 and "--plan-time" in err and "map scenario only" in err


def test_profile_of_a_scenario_plans_with_the_calibrated_robot(tmp_path, capsys, monkeypatch):
    # --params with effects: the pre-plan gets the calibrated robot, as `plan --params` does,
    # so `profile SCENARIO --params` drives the route `plan SCENARIO --params` plans
    from skidsteer.planner.search import plan as PL

    f = tmp_path / "fit.toml"
    f.write_text('[fit]\nvehicle = "husky-a200"\nterrain = "asphalt"\n\n[parameters]\n'
                 'mu = { value = 0.9, unit = "1", source = "test" }\n\n'
                 '[effects]\nnames = ["side-no-load-current"]\n\n[effects.values]\n'
                 'i_0l = { value = 1.8, unit = "A", source = "test" }\ni_0r = { value = 2.4, unit = "A", source = "test" }\n')
    seen = {}

    class Stop(Exception):
        pass

    def fake_solve(tmap, vehicle, objective="energy", **kw):
        seen.update(kw)
        raise Stop

    monkeypatch.setattr(PL, "solve", fake_solve)
    main(["profile", "outdoor", "--params", str(f), "--json"])  # the CLI reports the Stop as an internal error
    robot = seen["robot"]
    assert robot is not None and [e.name for e in robot.effects] == ["side-no-load-current"]
    assert robot.values["i_0l"] == 1.8 and robot.values["i_0r"] == 2.4
