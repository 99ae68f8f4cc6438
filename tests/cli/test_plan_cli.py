import json
import subprocess
import sys

import pytest


def _run(*args):
    """A new interpreter: for what only the process shows (the bindings' leak report at its exit)."""
    return subprocess.run([sys.executable, "-m", "skidsteer.cli", "plan", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["lab", "--planner", "nope"], "unknown --planner 'nope'"),
        (["lab", "--objective", "fast"], "--objective"),
    ],
)
def test_bad_arguments_exit_2(args, needle, cli_run):
    r = cli_run("plan", *args)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr


def test_start_in_obstacle_and_outside_map(tmp_path, cli_run):
    base = open(__import__("skidsteer.planner.world.maps", fromlist=["x"]).maps_dir() / "lab.toml").read()
    f = tmp_path / "m.toml"
    f.write_text(base.replace("start = { x = 1.0, y = 1.0", "start = { x = 2.8, y = 1.0"))
    r = cli_run("plan", str(f))
    assert r.returncode == 2 and "obstacle" in r.stderr
    f.write_text(base.replace("goal  = { x = 7.0", "goal  = { x = 70.0"))
    r = cli_run("plan", str(f))
    assert r.returncode == 2 and "outside the map" in r.stderr


def test_malformed_scenario(tmp_path, cli_run):
    f = tmp_path / "bad.toml"
    f.write_text("bounds_m = [0, 0, 5]\n")
    r = cli_run("plan", str(f))
    assert r.returncode == 2 and "bad.toml" in r.stderr and "Traceback" not in r.stderr
    f.write_text("this is = = not toml")
    assert cli_run("plan", str(f)).returncode == 2


def test_json_contract_and_clean_stdout(cli_run):
    r = cli_run("plan", "lab", "--json", "--time", "5", "--iterations", "1500")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for k in ("status", "length_m", "time_s", "energy_j", "peak_power_w", "limit_w", "segments"):
        assert k in d
    assert set(d["peak_power_w"]) == {"left", "right"}
    for seg in d["segments"]:
        for k in ("kind", "start", "length_m", "radius_m", "commanded_radius_m", "speed_mps", "terrain", "pitch_rad", "energy_j", "time_s", "peak_power_w"):
            assert k in seg
        assert seg["kind"] in ("straight", "arc", "turn-in-place")
        if seg["kind"] == "turn-in-place":
            assert seg["radius_m"] == 0.0 and seg["length_m"] == 0.0 and seg["speed_mps"] == 0.0
            assert seg["angle_rad"] * seg["yaw_rate_rps"] > 0
            assert seg["time_s"] == pytest.approx(seg["angle_rad"] / seg["yaw_rate_rps"], rel=1e-9)


def test_no_route_exits_1_and_names_the_blocking_limit(tmp_path, cli_run):
    """narrow without turns in place at a fixed 0.7 m/s: every radius it lists breaks the
    outer motor's 51 W (81 W at 0.45 m on vinyl), and the message says so."""
    from skidsteer.planner.world.maps import maps_dir

    f = tmp_path / "narrow_no_tip.toml"
    f.write_text((maps_dir() / "narrow.toml").read_text().replace("radii_m = [", "turn_in_place = false\nradii_m = ["))
    r = cli_run("plan", str(f), "--speed", "0.7", "--iterations", "300", "--json")
    assert r.returncode == 1
    d = json.loads(r.stdout)
    assert d["status"] == "no feasible route"
    assert "turn_in_place = false" in d["message"] and "r = 0.45 m at 0.7 m/s: right/outer motor power" in d["message"]


@pytest.mark.parametrize(
    "args, needle",
    [
        (["outdoor", "--start", "2,9"], "X,Y,HEADING_DEG"),
        (["outdoor", "--start", "2,9,1.57"], "looks like radians"),
        (["outdoor", "--goal", "28,9,north"], "heading"),
        (["outdoor", "--start", "8,4,0"], "obstacle 'tree'"),
        (["outdoor", "--start", "28,9,0"], "equals the start"),
    ],
)
def test_bad_start_and_goal_exit_2(args, needle, cli_run):
    r = cli_run("plan", *args, "--time", "0.5")
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_aorrtc_with_energy_is_refused_with_a_reason(cli_run):
    r = cli_run("plan", "lab", "--planner", "aorrtc")
    assert r.returncode == 2 and "ignores the optimisation objective" in r.stderr and "Traceback" not in r.stderr


def test_compare_leaves_no_leak_report_and_no_unexplained_ompl_output():
    r = _run("lab", "--compare", "--json", "--iterations", "800", "--time", "10")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["routes"]) == {"energy", "time"}
    assert "leaked" not in r.stderr and "RejectionInfSampler" not in r.stderr and "OMPL " not in r.stderr
    assert d["routes"]["energy"]["stats"]["ompl_messages"]["explained"]["informed_sampler_without_cost_to_go"] == 1


def test_plan_takes_a_fitted_parameter_file(tmp_path, capsys):
    # a calibrated model flows into planning: vehicle values to the vehicle, terrain values
    # to the terrain the file was fitted on
    from skidsteer.cli import main

    f = tmp_path / "fit.toml"
    f.write_text('[fit]\nvehicle = "pioneer3at"\nterrain = "vinyl"\n\n[parameters]\nmu = { value = 0.6, unit = "1" }\n')
    assert main(["plan", "lab", "--params", str(f), "--json", "--iterations", "800", "--time", "10"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert any("mu applied to 'vinyl'" in n for n in d["notes"])
    # a file that does not name its terrain, on a map with several, is refused clearly
    g = tmp_path / "bare.toml"
    g.write_text("[parameters]\nmu = 0.6\n")
    assert main(["plan", "outdoor", "--params", str(g)]) == 2
    err = capsys.readouterr().err
    assert "--params-terrain" in err and "Traceback" not in err


def test_lattice_planner_gives_the_same_route_every_time(cli_run):
    a = cli_run("plan", "lab", "--planner", "lattice", "--json", "--seed", "1")
    b = cli_run("plan", "lab", "--planner", "lattice", "--json", "--seed", "5")
    assert a.returncode == 0 and b.returncode == 0, a.stderr
    da, db = json.loads(a.stdout), json.loads(b.stdout)
    assert da["planner"] == "lattice" and da["stats"]["route_from"] == "lattice"
    assert da["energy_j"] == db["energy_j"] and da["poses"] == db["poses"] and da["feasible"]
