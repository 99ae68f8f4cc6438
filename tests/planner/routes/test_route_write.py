"""`plan --out` and `profile --out` write the route for ROS tools: route.mcap (nav_msgs/Path
plus the per-pose speed) read back with rosbags, and route.geojson."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("rosbags")

from skidsteer.cli import main


def read_route_mcap(path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        for c, _, raw in r.messages():
            out[c.topic] = (c.msgtype, r.deserialize(raw, c.msgtype))
    return out


def _yaw(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def test_plan_out_writes_mcap_and_geojson(tmp_path, capsys):
    d = tmp_path / "out"
    assert main(["plan", "lab", "--iterations", "600", "--time", "10", "--json", "--out", str(d)]) == 0
    rep = json.loads(capsys.readouterr().out)
    # lab has no CRS: the GeoJSON-shaped file is in map-frame metres, named so (tests/planner/routes/test_route_write_geojson.py)
    assert sorted(rep["route_files"]) == sorted([str(d / "route.mcap"), str(d / "route.local.json")])
    topics = read_route_mcap(d / "route.mcap")
    assert topics["/route/energy"][0] == "nav_msgs/msg/Path"
    path = topics["/route/energy"][1]
    speed = topics["/route/energy/speed"][1].data
    n = len(path.poses)
    # forward along the route; zero only where the robot turns in place
    assert n > 10 and speed.size == n and np.all(speed >= 0) and np.mean(speed > 0) > 0.5
    x = np.array([p.pose.position.x for p in path.poses])
    y = np.array([p.pose.position.y for p in path.poses])
    t = np.array([p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in path.poses])
    t = (t - t[0]) * 1e-9  # stamps start at --start-time (default: now); integer ns first: a float of 1.7e9 s is 0.2 us coarse
    h = np.array([_yaw(p.pose.orientation) for p in path.poses])
    # the route goes from the scenario's start to its goal
    assert (x[0], y[0]) == pytest.approx((rep["start"]["x"], rep["start"]["y"]), abs=1e-6)
    assert (x[-1], y[-1]) == pytest.approx((rep["goal"]["x"], rep["goal"]["y"]), abs=1e-6)
    assert np.max(np.hypot(np.diff(x), np.diff(y))) < 0.1  # no jumps: the start and goal poses join the samples
    assert math.cos(h[0] - rep["start"]["heading"]) > 0.999
    # times: increasing; the length over the speeds adds up to the route's exact time
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(rep["time_s"], rel=1e-9)  # the last pose at the route's time
    # heading is the direction of travel between poses
    mid = np.arctan2(np.diff(y), np.diff(x))
    assert np.median(np.cos(mid - h[:-1])) > 0.99
    gj = json.loads((d / "route.local.json").read_text())
    f = gj["features"][0]
    assert gj["type"] == "FeatureCollection" and f["geometry"]["type"] == "LineString"
    assert len(f["geometry"]["coordinates"]) == n and f["properties"]["energy_j"] == pytest.approx(rep["energy_j"])
    np.testing.assert_allclose(f["properties"]["speed_mps"], speed)


def test_profile_out_writes_the_timed_profile(tmp_path, capsys):
    th = np.linspace(0, math.pi, 7)
    pts = [(-1.5, 0.0), (-0.7, 0.0)] + [(math.sin(a), 1 - math.cos(a)) for a in th] + [(-0.7, 2.0), (-1.5, 2.0)]
    wp = tmp_path / "wp.csv"
    wp.write_text("x,y\n" + "\n".join(f"{a:.5f},{b:.5f}" for a, b in pts) + "\n")
    d = tmp_path / "p"
    assert main(["profile", str(wp), "--objective", "energy", "--nodes", "60", "--json", "--out", str(d)]) == 0
    rep = json.loads(capsys.readouterr().out)
    topics = read_route_mcap(d / "route.mcap")
    path = topics["/route/profile_energy"][1]
    v = topics["/route/profile_energy/speed"][1].data
    t = np.array([p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in path.poses])
    t = (t - t[0]) * 1e-9  # stamps start at --start-time (default: now); integer ns first: a float of 1.7e9 s is 0.2 us coarse
    assert len(path.poses) == v.size == 60
    assert t[-1] == pytest.approx(rep["total_time_s"], rel=1e-6)
    # a profile from rest to rest: the sidecar speed is that profile (0 at both ends)
    assert v[0] == pytest.approx(0, abs=1e-6) and v[-1] == pytest.approx(0, abs=1e-6) and v.max() > 0.1
    # times agree with the speeds: dt = 2 ds / (v_k + v_k+1) between nodes
    x = np.array([p.pose.position.x for p in path.poses])
    y = np.array([p.pose.position.y for p in path.poses])
    ds = np.hypot(np.diff(x), np.diff(y))
    dt = 2 * ds / (v[1:] + v[:-1])
    np.testing.assert_allclose(np.sum(dt), t[-1], rtol=0.02)
    assert json.loads((d / "route.local.json").read_text())["features"][0]["properties"]["objective"] == "energy"
