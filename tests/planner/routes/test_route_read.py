"""profile, pareto and check read the project's own route files and a bag's nav_msgs/Path
(issue 25, item 3): the route read back is the route planned (length, ends, grade), and a
check of it equals the check of the same poses as a t,x,y,heading table."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from skidsteer.cli import main
from skidsteer.model.errors import InputError
from skidsteer.planner.routes.route_read import read_route, route_ground_path

FLAT = ('name = "flat"\nvehicle = "pioneer3at"\ndefault_terrain = "vinyl"\nbounds_m = [0, 0, 12, 8]\nradii_m = [1.2, 2.4]\n'
        'turn_in_place = false\nstart = { x = 1, y = 2, heading_deg = 0 }\ngoal = { x = 10, y = 6, heading_deg = 0 }\n')


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    import contextlib
    import io

    d = tmp_path_factory.mktemp("routes")
    (d / "flat.toml").write_text(FLAT)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["plan", str(d / "flat.toml"), "--planner", "lattice", "--compare", "--json", "--out", str(d / "o")]) == 0
    return d, json.loads(buf.getvalue())


def test_every_route_file_gives_the_planned_route(planned):
    d, rep = planned
    length = rep["routes"]["time"]["length_m"]
    for src in (d / "o" / "route.mcap@/route/time", d / "o" / "route.local.json@time"):
        gp = route_ground_path(read_route(src))
        assert gp.length == pytest.approx(length, rel=2e-3), src  # the spline through the poses: the arcs' length
        tr = read_route(src)
        assert (tr.x[0], tr.y[0]) == pytest.approx((1, 2), abs=1e-6) and (tr.x[-1], tr.y[-1]) == pytest.approx((10, 6), abs=1e-6)
        assert tr.timed and tr.t[-1] == pytest.approx(rep["routes"]["time"]["time_s"], rel=1e-6)


def test_several_routes_need_a_name(planned):
    d, _ = planned
    with pytest.raises(InputError, match=r"several routes \(/route/energy, /route/time\): name one as .*route.mcap@/route/energy"):
        read_route(d / "o" / "route.mcap")
    with pytest.raises(InputError, match="no nav_msgs/msg/Path topic '/plan'"):
        read_route(f"{d / 'o' / 'route.mcap'}@/plan")


def test_profile_and_pareto_run_on_a_route_file(planned, capsys):
    d, rep = planned
    code, out, err = _run(capsys, "profile", f"{d / 'o' / 'route.mcap'}@/route/time", "--objective", "time", "--nodes", "40", "--json")
    assert code == 0, err
    prof = json.loads(out)
    # the profile's minimum time cannot beat the plan's steady-state time at the fastest feasible speeds
    # by more than the acceleration the plan leaves out (it is at least the length over v_max)
    assert prof["total_time_s"] >= rep["routes"]["time"]["length_m"] / 0.93
    code, out, err = _run(capsys, "pareto", f"{d / 'o' / 'route.local.json'}@energy", "--nodes", "30", "--points", "3", "--json")
    assert code == 0, err


def test_check_of_a_route_is_the_check_of_its_poses_as_a_table(planned, capsys, tmp_path):
    d, _ = planned
    src = f"{d / 'o' / 'route.local.json'}@energy"  # a route file without the plan: its poses, timed
    tr = read_route(src)
    table = tmp_path / "poses.csv"
    table.write_text("t,x,y,heading\n" + "\n".join(f"{float(a)!r},{float(b)!r},{float(c)!r},{float(h)!r}" for a, b, c, h in zip(tr.t, tr.x, tr.y, tr.heading)) + "\n")
    code_a, out_a, _ = _run(capsys, "check", src, "--json")
    code_b, out_b, _ = _run(capsys, "check", table, "--json")
    a, b = json.loads(out_a), json.loads(out_b)
    assert code_a == code_b and a["feasible"] == b["feasible"]
    same = [k for k in a if k not in ("source", "notes", "kind")]
    assert len(same) > 3 and {k: a[k] for k in same} == {k: b.get(k) for k in same}


def test_check_of_a_plans_route_mcap_is_the_check_of_the_plan(planned, capsys, tmp_path):
    """route.mcap carries the plan (/route/LABEL/plan): its speed steps are the plan's
    instantaneous changes, checked as `check PLAN.json` checks them, not accelerations."""
    d, rep = planned
    plan = tmp_path / "energy.json"
    plan.write_text(json.dumps(rep["routes"]["energy"]))
    code_a, out_a, _ = _run(capsys, "check", f"{d / 'o' / 'route.mcap'}@/route/energy", "--json")
    code_b, out_b, _ = _run(capsys, "check", plan, "--json")
    a, b = json.loads(out_a), json.loads(out_b)
    assert a["kind"] == b["kind"] == "plan" and code_a == code_b and a["feasible"] == b["feasible"]
    assert a["energy_j"] == pytest.approx(b["energy_j"], rel=1e-9) and a["energy_j"] == pytest.approx(rep["routes"]["energy"]["energy_j"], rel=0.005)
    assert a["peak_power_w"] == b["peak_power_w"]


def test_a_bags_nav_msgs_path(tmp_path, capsys):
    """A planner's Path in a robot's ROS 2 bag: the last message is the route (republished plans)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    H, Tm = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]

    def path_msg(xs, ys):
        poses = []
        for k, (x, y) in enumerate(zip(xs, ys)):
            h = math.atan2(np.gradient(ys)[k], np.gradient(xs)[k])
            poses.append(T["geometry_msgs/msg/PoseStamped"](header=H(stamp=Tm(sec=0, nanosec=0), frame_id="map"), pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(h / 2), w=math.cos(h / 2)))))
        return T["nav_msgs/msg/Path"](header=H(stamp=Tm(sec=0, nanosec=0), frame_id="map"), poses=poses)

    th = np.linspace(0, math.pi / 2, 40)
    bag = tmp_path / "robot_bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/plan", "nav_msgs/msg/Path", typestore=ts)
        w.write(c, 1, ts.serialize_cdr(path_msg(np.linspace(0, 1, 5), np.zeros(5)), c.msgtype))  # an old plan
        w.write(c, 2, ts.serialize_cdr(path_msg(3 * np.sin(th), 3 - 3 * np.cos(th)), c.msgtype))  # a quarter circle, r = 3 m
    tr = read_route(bag)
    assert not tr.timed  # unstamped poses: a path, not a trajectory
    gp = route_ground_path(tr)
    assert gp.length == pytest.approx(3 * math.pi / 2, rel=1e-3)
    code, out, err = _run(capsys, "profile", bag, "--objective", "time", "--nodes", "30", "--json")
    assert code == 0, err
    code, _, err = _run(capsys, "check", bag)
    assert code == 2 and "no increasing times" in err


def test_a_turn_in_place_inside_a_route_is_refused(tmp_path):
    from skidsteer.planner.routes.route_read import RouteTrack

    x = np.array([0.0, 1.0, 1.0, 1.0, 1.0])
    y = np.array([0.0, 0.0, 0.0, 0.0, 1.0])
    h = np.array([0.0, 0.0, 0.8, math.pi / 2, math.pi / 2])
    tr = RouteTrack("r", np.arange(5.0), x, y, h, np.zeros(5))
    with pytest.raises(InputError, match=r"turns in place at x = 1.000, y = 0.000 m"):
        route_ground_path(tr)


def test_profile_of_a_plans_route_mcap_is_the_profile_of_the_plan(tmp_path, capsys):
    """A plan with turns in place: its route.mcap is profiled as the route planned (read from
    the plan topic, turns kept), the same answer as profiling the plan's JSON; before, the
    file's poses were read as one path and refused at the first turn in place."""
    (tmp_path / "turns.toml").write_text(FLAT.replace("turn_in_place = false", "turn_in_place = true")
                                         .replace("goal = { x = 10, y = 6, heading_deg = 0 }", "goal = { x = 3, y = 6, heading_deg = 180 }"))
    code, out, err = _run(capsys, "plan", tmp_path / "turns.toml", "--planner", "lattice", "--json", "--out", tmp_path / "o")
    assert code == 0, err
    rep = json.loads(out)
    assert any(s["kind"] == "turn-in-place" for s in rep["segments"])
    (tmp_path / "plan.json").write_text(out)
    runs = {}
    for src in (tmp_path / "plan.json", tmp_path / "o" / "route.mcap"):
        code, out, err = _run(capsys, "profile", src, "--objective", "energy", "--nodes", "40", "--json")
        assert code == 0, err
        runs[src.suffix] = json.loads(out)
    a, b = runs[".json"], runs[".mcap"]
    assert a["kind"] == b["kind"] == "route-profile" and len(a["legs"]) == len(b["legs"]) > 1
    assert b["energy_j"] == pytest.approx(a["energy_j"], rel=1e-9) and b["time_s"] == pytest.approx(a["time_s"], rel=1e-9)
