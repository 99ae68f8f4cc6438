"""`skidsteer check`: the JSON contract, exit statuses 0/1/2, and the file kinds."""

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


def test_chapter_arc_is_infeasible_on_the_outer_motor(capsys):
    code, out, _ = run(capsys, "check", "--speed", "0.7", "--radius", "1.2", "--json")
    assert code == 1
    d = json.loads(out)
    assert d["feasible"] is False
    for v in d["violations"]:
        assert {"motor", "quantity", "required", "limit", "at"} <= set(v)
    p = [v for v in d["violations"] if v["quantity"] == "power"]
    assert p and p[0]["motor"] == "right" and p[0]["role"] == "outer" and p[0]["required"] > p[0]["limit"] == 51.0
    assert 0 < d["max_feasible_speed_mps"] < 0.7 and d["min_feasible_radius_m"] > 1.2
    # below the reported maximum speed it is feasible: exit 0
    code, out, _ = run(capsys, "check", "--speed", f"{0.99 * d['max_feasible_speed_mps']}", "--radius", "1.2", "--json")
    assert code == 0 and json.loads(out)["feasible"] is True


def test_text_output_names_the_motor(capsys):
    code, out, _ = run(capsys, "check", "--speed", "0.7", "--radius", "1.2")
    assert code == 1 and "right (outer) power" in out and "INFEASIBLE" in out


@pytest.mark.parametrize(
    "argv,match",
    [
        (["check", "--speed", "0.7"], "both --speed and --radius"),
        (["check", "--speed", "nan", "--radius", "1"], "NaN"),
        (["check", "--speed", "0.5", "--radius", "0"], "point turn"),
        (["check", "/no/such/file.csv"], "no such file"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, match):
    code, out, err = run(capsys, *argv)
    assert code == 2 and match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_timed_files(tmp_path, capsys):
    f = tmp_path / "tvr.csv"
    f.write_text("t,v,radius\n0,0.7,1.2\n2,0.7,1.2\n")
    code, out, _ = run(capsys, "check", str(f), "--json")
    d = json.loads(out)
    assert code == 1 and d["violations"][0]["at"] is not None
    f.write_text("t,v,radius\n0,0.3,inf\n2,0.3,inf\n")
    assert run(capsys, "check", str(f))[0] == 0
    g = tmp_path / "poses.csv"
    g.write_text("t,x,y\n0,0,0\n1,0.3,0\n2,0.6,0\n3,0.9,0\n")
    assert run(capsys, "check", str(g))[0] == 0
    g.write_text("t,x,y\n0,0,0\n1,nan,0\n2,0.6,0\n")
    code, _, err = run(capsys, "check", str(g))
    assert code == 2 and "line 3" in err


def test_log_commands(tmp_path, capsys):
    f = tmp_path / "log.csv"
    rows = ["# vehicle: pioneer3at", "t,omega_l,omega_r,i_l,i_r,cmd_v,cmd_radius"]
    for k in range(11):
        rows.append(f"{0.1 * k:.1f},2.0,3.0,1.0,2.0,0.7,1.2")
    f.write_text("\n".join(rows) + "\n")
    code, out, _ = run(capsys, "check", str(f), "--json")
    d = json.loads(out)
    assert code == 1 and any(v["motor"] == "right" and v["quantity"] == "power" for v in d["violations"])


def test_circle_poses_file_agrees_with_the_equivalent_arc(tmp_path, capsys):
    import math

    R, v, alpha = 1.2, 0.7, 1.5  # vinyl: commanded radius = R / alpha
    rows = ["t,x,y"] + [f"{t:.2f},{R * math.sin(v * t / R):.9f},{R * (1 - math.cos(v * t / R)):.9f}" for t in [0.1 * k for k in range(101)]]
    f = tmp_path / "circle.csv"
    f.write_text("\n".join(rows) + "\n")
    code, out, _ = run(capsys, "check", str(f), "--json")
    d = json.loads(out)
    _, arc, _ = run(capsys, "check", "--speed", "0.7", "--radius", f"{R / alpha}", "--json")
    st = json.loads(arc)["state"]
    assert abs(d["peak"]["P_r_W"] / st["P_r"] - 1) < 0.01  # no false spike at the ends
    assert d["checked"]["points"] > 1000 and d["checked"]["spacing_m"] <= 0.005


SEG = {"start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5}
PATH = {"s_knots_m": [0, 1], "curvature_knots_per_m": [0, 0], "length_m": 1, "start": [0, 0, 0]}


@pytest.mark.parametrize(
    "data,match",
    [
        ({"segments": []}, "no segments"),
        ({"segments": [{k: v for k, v in SEG.items() if k != "speed_mps"}]}, "no speed_mps"),
        ({"segments": [dict(SEG, length_m=2.0, radius_m=0)]}, "point turn"),
        ({"segments": [dict(SEG, length_m=-1.0)]}, "negative"),
        ({"segments": 5}, "'segments' must be a list"),
        ({"segments": ["a", "b"]}, "segment 0: not an object"),
        ({"segments": [dict(SEG, speed_mps="fast")]}, "'fast' is not a number"),
        ({"segments": [dict(SEG, length_m=2e-8)]}, "nothing to check"),
        ({"success": True, "profile": {"s_m": [0, 0.5, 1], "v_mps": [0, 0.3]}, "path": PATH}, "v_mps has 2 values"),
        ({"success": True, "profile": {"s_m": [0, 0.5, 1], "v_mps": [0, 0.3, 0]}, "path": {k: v for k, v in PATH.items() if k != "curvature_knots_per_m"}}, "curvature_knots_per_m"),
        ({"success": True, "profile": {"s_m": [0, 1e-8, 2e-8], "v_mps": [0, 0.3, 0]}, "path": dict(PATH, s_knots_m=[0, 2e-8], length_m=2e-8)}, "zero length"),
        ({"success": True, "profile": {"s_m": "abc", "v_mps": [0, 0.3, 0]}, "path": PATH}, "s_m"),
        ({"success": True, "profile": {"s_m": [0, 0.5, 1], "v_mps": [0, 0.3, 0]}}, "no 'path'"),
        ({"something": 1}, "nothing to check"),
    ],
)
def test_hostile_json_exits_2_with_one_line(tmp_path, capsys, data, match):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(data))
    code, out, err = run(capsys, "check", str(f))
    assert code == 2 and match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "FEASIBLE" not in out


def test_absurd_pitch_exits_2(capsys):
    code, _, err = run(capsys, "check", "--speed", "0.5", "--radius", "1", "--pitch", "10")
    assert code == 2 and "--pitch 10" in err


def _turn_at_rest_rows(with_heading: bool, *, angle=math.pi / 2, yaw=1.0, back=False):
    """East 1 m (a smooth start and stop), a turn in place of ``angle`` at ``yaw`` rad/s, then
    1 m in the new heading (or, ``back``, 1 m backwards with no turn)."""
    T = 6.0
    rows = []
    for t in np.linspace(0.0, T, 121):  # cosine ramp: rest to rest, peak 0.26 m/s
        rows.append((t, 0.5 * (1 - math.cos(math.pi * t / T)), 0.0, 0.0))
    t0 = T
    if not back and angle:
        for t in np.linspace(0.0, abs(angle) / yaw, 40)[1:]:
            rows.append((t0 + t, 1.0, 0.0, math.copysign(yaw * t, angle)))
        t0 += abs(angle) / yaw
    h = 0.0 if back else angle
    d = -1.0 if back else 1.0
    for t in np.linspace(0.0, T, 121)[1:]:
        u = d * 0.5 * (1 - math.cos(math.pi * t / T))
        rows.append((t0 + t, 1.0 + u * math.cos(h), u * math.sin(h), h))
    head = "t,x,y,heading" if with_heading else "t,x,y"
    return "\n".join([head] + [",".join(f"{v:.9f}" for v in (r if with_heading else r[:3])) for r in rows]) + "\n"


def test_a_turn_in_place_in_a_t_x_y_trajectory_asks_for_a_heading_column(tmp_path, capsys):
    # stops heading east, turns 90 degrees in place at 1 rad/s, leaves heading north: the
    # positions do not move during the turn, so without a heading it was FEASIBLE at a few W
    f = tmp_path / "turn.csv"
    f.write_text(_turn_at_rest_rows(False))
    code, _, err = run(capsys, "check", str(f), "--vehicle", "pioneer3at", "--terrain", "vinyl")
    assert code == 2
    assert "t = 6 s" in err and "+90.0 deg" in err and "turn in place" in err and "heading column" in err
    # with a heading column it is evaluated: the turn's power is seen
    g = tmp_path / "turn_h.csv"
    g.write_text(_turn_at_rest_rows(True))
    code, out, _ = run(capsys, "check", str(g), "--json")
    d = json.loads(out)
    from skidsteer.model import params as P
    from skidsteer.model.steady import turn_in_place

    st = turn_in_place(P.vehicle("pioneer3at"), P.terrain("vinyl"), 1.0)
    steady_turn_w = float(max(np.max(st.left.P), np.max(st.right.P)))
    assert code in (0, 1)
    assert max(d["peak"]["P_l_W"], d["peak"]["P_r_W"]) >= 0.99 * steady_turn_w


def test_a_change_to_reverse_in_a_t_x_y_trajectory_asks_for_a_heading_column(tmp_path, capsys):
    f = tmp_path / "back.csv"
    f.write_text(_turn_at_rest_rows(False, back=True))
    code, _, err = run(capsys, "check", str(f))
    assert code == 2 and "t = 6 s" in err and "forward and reverse" in err and "heading column" in err


def test_a_stop_without_a_turn_is_checked_as_before(tmp_path, capsys):
    f = tmp_path / "stop.csv"
    f.write_text(_turn_at_rest_rows(False, angle=0.0))
    code, out, _ = run(capsys, "check", str(f), "--json")
    assert code in (0, 1) and "feasible" in json.loads(out)


def test_turns_at_rest_finds_the_time_and_the_change():
    from skidsteer.planner.checks.check_files import turns_at_rest

    t = np.arange(8.0)
    x = np.array([0, 1, 2, 2, 2, 2, 2, 2.0])
    y = np.array([0, 0, 0, 0, 1, 2, 1, 0.0])  # stops at t = 2 and turns left; reverses at t = 5
    found = turns_at_rest(t, x, y)
    assert [f[0] for f in found] == [2.0, 5.0]
    assert found[0][1] == pytest.approx(math.pi / 2) and abs(found[1][1]) == pytest.approx(math.pi)


def test_a_stop_on_a_straight_with_position_noise_is_not_a_turn():
    from skidsteer.planner.checks.check_files import turns_at_rest

    rng = np.random.default_rng(4)
    t = np.arange(0.0, 12.0, 0.05)
    x = np.where(t < 4, 0.1 * t, np.where(t < 8, 0.4, 0.4 + 0.1 * (t - 8)))  # stops for 4 s, goes on east
    x = x + rng.normal(0.0, 3e-4, t.size)
    y = rng.normal(0.0, 3e-4, t.size)
    assert turns_at_rest(t, x, y) == []
    # the same stop with a quarter turn is found
    y2 = np.where(t < 8, 0.0, 0.1 * (t - 8)) + rng.normal(0.0, 3e-4, t.size)
    x2 = np.where(t < 4, 0.1 * t, 0.4) + rng.normal(0.0, 3e-4, t.size)
    found = turns_at_rest(t, x2, y2)
    assert found and abs(found[0][1] - math.pi / 2) < 0.15
