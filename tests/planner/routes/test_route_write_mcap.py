"""route.mcap as the ecosystem's tools read it (issue 25, item 2): the ``mcap`` library with
mcap-ros2-support decodes every message (the custom state message from the schema stored in
the file); log times are the header stamps from ``--start-time``; the poses span the route's
whole time, strictly increasing; the orientation carries the map's grade; speed, power per
motor and energy per pose are topics a plot can show.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from skidsteer.cli import main
from skidsteer.model import params as P
from skidsteer.model.steady import steady_state

E0, N0 = 500000.0, 4500000.0
GX, GY = 0.02, 0.01  # the DEM is the plane z = GX (x - E0) + GY (y - N0)


def read_mcap(path: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list] = {}
    with open(path, "rb") as f:
        for _, channel, message, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, msg))
    return out


def ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _sloped_map(d: Path) -> Path:
    import rasterio
    from rasterio.transform import Affine

    z = np.array([[GX * x + GY * y for x in range(13)] for y in range(7)], np.float32)
    with rasterio.open(d / "dem.tif", "w", driver="GTiff", width=13, height=7, count=1, dtype="float32",
                       transform=Affine(1.0, 0.0, E0 - 0.5, 0.0, -1.0, N0 + 6.5), crs="EPSG:32617") as ds:
        ds.write(z[::-1], 1)
    f = d / "slope.toml"
    f.write_text(f'name = "slope"\nvehicle = "pioneer3at"\nrobot_radius_m = 0.3\ndefault_terrain = "vinyl"\nradii_m = [0.6, 1.2]\n'
                 f'elevation = "dem.tif"\nstart = {{ x = {E0 + 1}, y = {N0 + 1}, heading_deg = 0 }}\n'
                 f'goal = {{ x = {E0 + 11}, y = {N0 + 5}, heading_deg = 90 }}\n')
    return f


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    d = tmp_path_factory.mktemp("mcap")
    out = d / "out"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["plan", str(_sloped_map(d)), "--planner", "lattice", "--json", "--out", str(out),
                     "--start-time", "2026-05-01T09:30:00Z"])
    assert code == 0
    return json.loads(buf.getvalue()), read_mcap(out / "route.mcap")


T0 = 1777627800 * 1_000_000_000  # 2026-05-01T09:30:00Z


def test_log_times_are_the_header_stamps_from_the_start_time(planned):
    rep, topics = planned
    assert {"/route/energy", "/route/energy/speed", "/route/energy/pose", "/route/energy/state"} <= set(topics)
    for topic, msgs in topics.items():
        for log_time, msg in msgs:
            assert log_time == ns(msg.header.stamp) if hasattr(msg, "header") else log_time == T0, topic
    path = topics["/route/energy"][0][1]
    stamps = np.array([ns(p.header.stamp) for p in path.poses])
    assert stamps[0] == T0 and np.all(np.diff(stamps) > 0)  # strictly increasing
    # the poses cover the whole route: the last at the route's reported time
    assert (stamps[-1] - T0) * 1e-9 == pytest.approx(rep["time_s"], abs=2e-9)
    assert [ns(m.header.stamp) for _, m in topics["/route/energy/pose"]] == stamps.tolist()


def test_driving_times_are_length_over_speed(planned):
    """Between two poses driven at one speed, dt = ds / |v| (the exact evaluation's time)."""
    _, topics = planned
    poses = [m for _, m in topics["/route/energy/pose"]]
    state = [m for _, m in topics["/route/energy/state"]]
    t = np.array([ns(p.header.stamp) for p in poses]) * 1e-9
    xyz = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in poses])
    v = np.array([s.speed_mps for s in state])
    same = (v[1:] == v[:-1]) & (v[1:] > 0)
    ds = np.hypot(np.diff(xyz[:, 0]), np.diff(xyz[:, 1]))
    # the samples follow arcs: the chord is at most a hair shorter than the arc
    assert same.sum() > 20
    np.testing.assert_allclose(np.diff(t)[same], ds[same] / v[1:][same], rtol=2e-3)


def test_orientation_has_the_maps_yaw_and_pitch(planned):
    _, topics = planned
    poses = [m for _, m in topics["/route/energy/pose"]]
    state = [m for _, m in topics["/route/energy/state"]]
    moving = np.array([s.speed_mps > 0 for s in state])
    found = 0
    for p, mv in zip(poses, moving):
        q = p.pose.orientation
        assert q.x**2 + q.y**2 + q.z**2 + q.w**2 == pytest.approx(1.0, abs=1e-12)
        # the body's x axis, rotated by q
        fx = 1 - 2 * (q.y**2 + q.z**2)
        fy = 2 * (q.x * q.y + q.w * q.z)
        fz = 2 * (q.x * q.z - q.w * q.y)
        h = math.atan2(fy, fx)
        grade = math.atan(GX * math.cos(h) + GY * math.sin(h))  # the plane's slope along the heading
        assert fz == pytest.approx(math.sin(grade), abs=1e-6)
        # z is the DEM's height at the pose
        assert p.pose.position.z == pytest.approx(GX * (p.pose.position.x - E0) + GY * (p.pose.position.y - N0), abs=1e-6)
        found += abs(fz) > 0.005 and mv
    assert found > 20  # the route climbs: pitch is not all zero


def test_power_and_energy_per_pose(planned):
    rep, topics = planned
    state = [m for _, m in topics["/route/energy/state"]]
    veh, ter = P.vehicle("pioneer3at"), P.terrain("vinyl", vehicle="pioneer3at")
    pl = np.array([s.power_left_w for s in state])
    pr = np.array([s.power_right_w for s in state])
    e = np.array([s.energy_j for s in state])
    assert np.all(np.isfinite(pl)) and np.all(np.isfinite(pr))
    # the poses are samples of the route; its peak is the dense verification's (every 5 mm):
    # no pose above it, and the poses come close to it
    peak = max(rep["peak_power_w"].values())
    assert max(pl.max(), pr.max()) <= min(peak, veh.P_max) * (1 + 1e-9)
    assert max(pl.max(), pr.max()) >= 0.995 * peak
    assert e[0] == 0 and np.all(np.diff(e) >= -1e-9) and e[-1] == pytest.approx(rep["energy_j"], rel=1e-9)
    # a pose driving straight: its power is the chapter model's steady state there, on the grade
    poses = [m for _, m in topics["/route/energy/pose"]]
    heads = []
    for p in poses:
        q = p.pose.orientation
        heads.append(math.atan2(2 * (q.x * q.y + q.w * q.z), 1 - 2 * (q.y**2 + q.z**2)))
    heads = np.unwrap(heads)
    checked = 0
    for k in range(2, len(state) - 2):
        v = state[k].speed_mps
        if v > 0 and abs(heads[k + 1] - heads[k - 1]) < 1e-9 and state[k - 1].speed_mps == v == state[k + 1].speed_mps:
            st = steady_state(veh, ter, v, math.inf, pitch=state[k].pitch_rad)
            assert (pl[k], pr[k]) == pytest.approx((float(np.ravel(st.left.P)[0]), float(np.ravel(st.right.P)[0])), rel=1e-6)
            checked += 1
    assert checked > 5


def test_start_time_default_is_now_and_bad_times_are_refused(capsys, tmp_path):
    m = tmp_path / "flat.toml"
    m.write_text('name = "flat"\nvehicle = "pioneer3at"\ndefault_terrain = "vinyl"\nbounds_m = [0, 0, 6, 3]\n'
                 'start = { x = 1, y = 1.5, heading_deg = 0 }\ngoal = { x = 5, y = 1.5, heading_deg = 0 }\n')
    before = time.time_ns()
    assert main(["plan", str(m), "--planner", "lattice", "--out", str(tmp_path / "a")]) == 0
    after = time.time_ns()
    first = read_mcap(tmp_path / "a" / "route.mcap")["/route/energy"][0][0]
    assert before <= first <= after
    assert main(["plan", str(m), "--planner", "lattice", "--out", str(tmp_path / "b"), "--start-time", "1767268800.25"]) == 0
    assert read_mcap(tmp_path / "b" / "route.mcap")["/route/energy"][0][0] == 1767268800_250000000
    capsys.readouterr()
    for bad, needle in (("2026-05-01T09:30:00", "time zone"), ("yesterday", "ISO 8601"), ("-5", "1970")):
        assert main(["plan", str(m), "--planner", "lattice", "--out", str(tmp_path / "c"), "--start-time", bad]) == 2
        assert needle in capsys.readouterr().err
    assert not (tmp_path / "c" / "route.mcap").exists()
