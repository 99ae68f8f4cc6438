"""ROS bags as measurement logs: bags written with rosbags' own writers (ROS 1, ROS 2 sqlite3,
ROS 2 MCAP, a plain .mcap file) from a simulated log read back to the same numbers."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from skidsteer.model.measurement.bag_mapping import load_mapping
from skidsteer.model.measurement.bags import bag_columns, convert_bag, is_bag, read_bag
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log

T0_NS = 1_700_000_000_020_000_000  # a ROS epoch stamp
HUSKY_STATUS = load_mapping("husky-a200").types["husky_msgs/msg/HuskyStatus"]


def _typestore():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg(HUSKY_STATUS, "husky_msgs/msg/HuskyStatus"))
    return ts


def _quat(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """ZYX Euler angles to a quaternion (x, y, z, w), independent of the reader's inverse."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def write_husky_bag(log, path: Path, kind: str, *, order=None, skip=(), joint_names=None, dup_status=False, status_times=None, no_orientation=False):
    """The columns of ``log`` as the topics a Husky records, with rosbags' writers.

    kind: ``ros1`` (.bag), ``sqlite3`` / ``mcap`` (ROS 2 folders). ``order`` permutes the
    /status messages in the file; ``skip`` leaves topics out."""
    from rosbags.rosbag1 import Writer as W1
    from rosbags.rosbag2 import StoragePlugin, Writer as W2

    ts = _typestore()
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    V3, Q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]

    def hdr(ns):
        return Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="base_link")

    t = log["t"]
    stamps = [T0_NS + int(round(x * 1e9)) for x in t]
    names = joint_names or ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"]
    if path.exists():
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    w = W1(path) if kind == "ros1" else W2(path, version=9, storage_plugin=StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3)
    types = {"/joint_states": "sensor_msgs/msg/JointState", "/status": "husky_msgs/msg/HuskyStatus",
             "/husky_velocity_controller/cmd_vel": "geometry_msgs/msg/Twist", "/imu/data": "sensor_msgs/msg/Imu",
             "/odometry/filtered": "nav_msgs/msg/Odometry"}
    msgs = []
    for k, ns in enumerate(stamps):
        wl, wr = float(log["omega_l"][k]), float(log["omega_r"][k])
        msgs.append((ns, "/joint_states", T["sensor_msgs/msg/JointState"](header=hdr(ns), name=names, position=np.zeros(4),
                                                                         velocity=np.array([wl, wr, wl, wr]), effort=np.zeros(4))))
        g = (lambda c: float(log[c][k]) if c in log.data else math.nan)  # not logged: NaN
        st_ns = stamps[k] if status_times is None else status_times[k]
        msgs.append((st_ns, "/status", T["husky_msgs/msg/HuskyStatus"](
            header=hdr(st_ns), uptime=k, ros_control_loop_freq=10.0, mcu_and_user_port_current=0.5,
            left_driver_current=g("i_l"), right_driver_current=g("i_r"), battery_voltage=26.0,
            left_driver_voltage=g("u_l"), right_driver_voltage=g("u_r"), left_driver_temp=30.0, right_driver_temp=30.0,
            left_motor_temp=30.0, right_motor_temp=30.0, capacity_estimate=400, charge_estimate=90.0,
            timeout=False, lockout=False, e_stop=False, ros_pause=False, no_battery=False, current_limit=False)))
        if dup_status and k == 10:
            msgs.append(msgs[-1])
        if "cmd_v" in log.data:
            v, rc = float(log["cmd_v"][k]), float(log["cmd_radius"][k])
            msgs.append((ns, "/husky_velocity_controller/cmd_vel", T["geometry_msgs/msg/Twist"](
                linear=V3(x=v, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0 if math.isinf(rc) else (v / rc if rc != 0 else 1.0)))))
        # REP 103: a nose-up grade is a negative rotation about y (left)
        pitch = float(log["pitch"][k]) if "pitch" in log.data else 0.0
        qx, qy, qz, qw = _quat(0.0, -pitch, 0.0)
        cov = np.array([-1.0] + [0.0] * 8) if no_orientation else np.zeros(9)  # REP 145: -1 = no orientation
        imu = T["sensor_msgs/msg/Imu"](header=hdr(ns), orientation=Q(x=qx, y=qy, z=qz, w=qw), orientation_covariance=cov,
                                        angular_velocity=V3(x=0.0, y=0.0, z=0.0), angular_velocity_covariance=np.zeros(9),
                                        linear_acceleration=V3(x=0.0, y=0.0, z=9.81), linear_acceleration_covariance=np.zeros(9))
        msgs.append((ns, "/imu/data", imu))
    if order is not None:
        st = [m for m in msgs if m[1] == "/status"]
        rest = [m for m in msgs if m[1] != "/status"]
        order = list(order) + list(range(len(order), len(st)))
        # receive times stay in order; the header stamps (and contents) are permuted
        msgs = rest + [(st[k][0], "/status", st[i][2]) for k, i in enumerate(order)]
    with w:
        conns = {topic: w.add_connection(topic, typ, typestore=ts) for topic, typ in types.items() if topic not in skip}
        # the bag's own time (receive time) is the header stamp here; write order as given
        for ns, topic, m in msgs:
            if topic in skip:
                continue
            c = conns[topic]
            w.write(c, ns, ts.serialize_ros1(m, c.msgtype) if kind == "ros1" else ts.serialize_cdr(m, c.msgtype))
    return path


@pytest.fixture(scope="module")
def sim_mapping(tmp_path_factory):
    """The Husky's topics for the simulated Pioneer log: a user's own mapping file."""
    text = load_mapping("husky-a200").source
    src = Path(text).read_text()
    src = src.replace('vehicle = "husky-a200"', 'vehicle = "pioneer3at"\nterrain = "vinyl"').replace('current = "magnitude"', 'current = "signed"')
    p = tmp_path_factory.mktemp("mapping") / "sim-husky-topics.toml"
    p.write_text(src)
    return p


def _compare_numbers(log, pioneer):
    from skidsteer.model.measurement.compare import compare_log

    v, t = pioneer
    c = compare_log(log, v, t, [], {}, rollout=True)
    d = {f"{k}.{a}": getattr(m, a) for k, m in c.channels.items() for a in ("fit_pct", "rmse", "bias")}
    d["charge"] = c.charge_error_pct
    d.update({f"roll.{k}.fit": m.fit_pct for k, m in c.rollout_channels.items()})
    return d


@pytest.mark.parametrize("kind", ["ros1", "sqlite3", "mcap"])
def test_bag_gives_the_csv_numbers(kind, simulated_log, sim_mapping, pioneer, tmp_path):
    path, _, _ = simulated_log("viscous")
    csv = read_log(path, vehicle=pioneer[0])
    bag = write_husky_bag(csv, tmp_path / ("run.bag" if kind == "ros1" else f"run_{kind}"), kind)
    assert is_bag(bag)
    log = read_bag(bag, sim_mapping, vehicle=pioneer[0])
    assert log.meta["time_offset_s"] == f"{T0_NS / 1e9:.9f}"
    assert log.t[0] == 0.0 and len(log) == len(csv)
    for c in ("t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r", "cmd_v"):
        np.testing.assert_allclose(log[c], csv[c], rtol=0, atol=1e-12, err_msg=c)
    np.testing.assert_allclose(log["pitch"], csv["pitch"], atol=1e-12)
    a, b = _compare_numbers(csv, pioneer), _compare_numbers(log, pioneer)
    assert a.keys() == b.keys()
    for k in a:
        assert b[k] == pytest.approx(a[k], abs=1e-9, nan_ok=True), k


def test_plain_mcap_file_and_convert(simulated_log, sim_mapping, pioneer, tmp_path):
    path, _, _ = simulated_log("viscous")
    csv = read_log(path, vehicle=pioneer[0])
    folder = write_husky_bag(csv, tmp_path / "run_mcap", "mcap")
    plain = tmp_path / "plain.mcap"
    shutil.copy(next(folder.glob("*.mcap")), plain)
    out = tmp_path / "conv.csv"
    rep = convert_bag(plain, sim_mapping, out)
    back = read_log(out, vehicle=pioneer[0])
    assert rep["rows"] == len(csv) == len(back)
    assert back.meta["vehicle"] == "pioneer3at" and back.meta["current"] == "signed"
    np.testing.assert_allclose(back["i_r"], csv["i_r"], atol=1e-12)


def test_status_at_its_own_times_is_interpolated(simulated_log, sim_mapping, pioneer, tmp_path):
    """/status stamped half a sample late: the currents are interpolated onto the wheel clock
    (linear between neighbours, the last sample outside the span is dropped and reported)."""
    path, _, _ = simulated_log("")
    csv = read_log(path, vehicle=pioneer[0])
    dt_ns = int(round(csv.dt_median * 1e9))
    st = [T0_NS + int(round(x * 1e9)) + dt_ns // 2 for x in csv.t]
    bag = write_husky_bag(csv, tmp_path / "late.bag", "ros1", status_times=st)
    log = read_bag(bag, sim_mapping, vehicle=pioneer[0])
    # first wheel sample precedes every status message: no current there -> row dropped
    assert len(log) == len(csv) - 1
    assert any(r.rule == "nan-rows" for r in log.repairs)
    # wheel sample k lies halfway between the status messages k-1 and k
    np.testing.assert_allclose(log["i_l"], 0.5 * (csv["i_l"][:-1] + csv["i_l"][1:]), atol=1e-9)
    np.testing.assert_allclose(log.t, csv.t[1:], atol=1e-12)


def test_out_of_order_and_duplicate_and_missing(simulated_log, sim_mapping, pioneer, tmp_path):
    path, _, _ = simulated_log("")
    csv = read_log(path, vehicle=pioneer[0])
    n = len(csv)
    order = list(range(n))
    order[5], order[6] = order[6], order[5]
    bag = write_husky_bag(csv, tmp_path / "ooo_sqlite", "sqlite3", order=order, dup_status=True)
    log = read_bag(bag, sim_mapping, vehicle=pioneer[0])
    rules = {r.rule: r for r in log.repairs}
    assert {"out-of-order", "repeated-time"} <= set(rules), rules
    assert rules["out-of-order"].count == 1
    np.testing.assert_allclose(log["i_l"], csv["i_l"], atol=1e-12)  # sorted back: same data
    # no /status at all: a required column is missing -> one line
    bag2 = write_husky_bag(csv, tmp_path / "nostatus.bag", "ros1", skip=("/status",))
    with pytest.raises(InputError, match=r"topic /status .*not in the bag"):
        read_bag(bag2, sim_mapping)
    # no IMU: optional, reported
    bag3 = write_husky_bag(csv, tmp_path / "noimu.bag", "ros1", skip=("/imu/data",))
    log3 = read_bag(bag3, sim_mapping)
    assert "pitch" not in log3.data and any(r.rule == "missing-topic" for r in log3.repairs)
    # an IMU without orientation (REP 145): pitch and roll not logged, reported
    bag4 = write_husky_bag(csv, tmp_path / "nocov.bag", "ros1", no_orientation=True)
    log4 = read_bag(bag4, sim_mapping)
    assert not log4.has("pitch") and any(r.rule == "nan-cells" and r.column == "pitch" for r in log4.repairs)


def test_wrong_joint_name_is_one_line(simulated_log, sim_mapping, pioneer, tmp_path):
    path, _, _ = simulated_log("")
    csv = read_log(path, vehicle=pioneer[0])
    bag = write_husky_bag(csv, tmp_path / "joints.bag", "ros1", joint_names=["fl", "fr", "rl", "rr"])
    with pytest.raises(InputError) as e:
        read_bag(bag, sim_mapping)
    msg = str(e.value)
    assert "\n" not in msg and "front_left_wheel" in msg and "joint names there: fl, fr, rl, rr" in msg


def test_dropped_wheel_messages_split_the_log(simulated_log, sim_mapping, pioneer, tmp_path):
    """Dropped /joint_states messages are a gap of the log's own clock: split there (the log
    format's rule), reported, never interpolated."""
    path, _, _ = simulated_log("")
    csv = read_log(path, vehicle=pioneer[0])
    from dataclasses import replace

    keep = np.ones(len(csv), bool)
    keep[100:130] = False
    cut = replace(csv, data={k: v[keep] for k, v in csv.data.items()})
    bag = write_husky_bag(cut, tmp_path / "drop.bag", "ros1")
    log = read_bag(bag, sim_mapping, vehicle=pioneer[0])
    assert len(log.segments) == 2 and any(r.rule == "gap" for r in log.repairs)


# --------------------------------------------------------------------------- commands


def test_cli_compare_diagnose_convert_check_on_a_bag(simulated_log, sim_mapping, pioneer, tmp_path, capsys):
    """Every measurement command takes the bag where it takes the CSV, with the same answer;
    diagnose on the bag finds the effect hidden in the simulated plant."""
    import json

    from skidsteer.cli import main

    path, _, _ = simulated_log("viscous")
    csv = read_log(path, vehicle=pioneer[0])
    bag = write_husky_bag(csv, tmp_path / "run_mcap", "mcap")

    def run(*argv):
        rc = main(list(argv))
        out = capsys.readouterr()
        return rc, out.out, out.err

    rc, out_csv, _ = run("compare", str(path), "--json")
    rc2, out_bag, _ = run("compare", str(bag), "--mapping", str(sim_mapping), "--json")
    assert rc == rc2 == 0
    a, b = json.loads(out_csv)["logs"][0], json.loads(out_bag)["logs"][0]
    assert set(a["channels"]) == set(b["channels"]) >= {"i_l", "i_r", "u_l", "u_r"}
    for part in ("channels",):
        for k, m in a[part].items():
            for q in ("fit_pct", "rmse", "bias"):
                assert b[part][k][q] == pytest.approx(m[q], abs=1e-9), (k, q)
    for k, m in a["rollout"]["channels"].items():
        assert b["rollout"]["channels"][k]["rmse"] == pytest.approx(m["rmse"], abs=1e-9), k
    assert b["charge_error_pct"] == pytest.approx(a["charge_error_pct"], abs=1e-9)

    rc, out, _ = run("diagnose", str(bag), "--mapping", str(sim_mapping), "--json")
    rep = json.loads(out)
    assert rc == 0 and rep["ranking"][0]["effect"] == "viscous" and rep["added"] == ["viscous"]

    conv = tmp_path / "conv.csv"
    rc, out, _ = run("convert", str(bag), "--mapping", str(sim_mapping), "--out", str(conv))
    assert rc == 0 and conv.exists() and "time_offset_s" in out
    head = conv.read_text().splitlines()[:6]
    assert "# vehicle: pioneer3at" in head and "# current: signed" in head

    rc, out, _ = run("check", str(bag), "--mapping", str(sim_mapping), "--json")
    assert rc in (0, 1) and "feasible" in json.loads(out)

    # a bag without --mapping, and a wrong joint name: one line, exit 2
    rc, out, err = run("compare", str(bag))
    assert rc == 2 and "--mapping" in err and err.count("\n") == 1
    bad = write_husky_bag(csv, tmp_path / "bad.bag", "ros1", joint_names=["a", "b", "c", "d"])
    rc, out, err = run("compare", str(bad), "--mapping", "husky-a200")
    assert rc == 2 and "names no terrain" in err and "--terrain" in err  # never the Pioneer's vinyl for a Husky
    rc, out, err = run("compare", str(bad), "--mapping", "husky-a200", "--terrain", "asphalt")
    assert rc == 2 and "front_left_wheel" in err and err.count("\n") == 1 and "Traceback" not in err


def test_borealtc_run_as_a_husky_bag(tmp_path, shared_data):
    """A real Husky run (BorealTC) turned into /joint_states and /status at its logged times
    and read with the embedded husky-a200 mapping compares within 1 % of the CSV."""
    from skidsteer.model import params as P
    from skidsteer.model.measurement.compare import compare_log

    v, t = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    csv = read_log(shared_data / "borealtc" / "asphalt" / "run_00.csv", vehicle=v)
    bag = write_husky_bag(csv, tmp_path / "husky_sqlite", "sqlite3", skip=("/imu/data", "/husky_velocity_controller/cmd_vel", "/odometry/filtered"))
    log = read_bag(bag, "husky-a200", vehicle=v)
    assert log.current_magnitude and log.meta["vehicle"] == "husky-a200"
    missing = {r.column for r in log.repairs if r.rule == "missing-topic"}
    assert {"pitch,roll", "x,y,heading", "cmd_v,cmd_radius"} <= missing, log.repairs
    assert not log.has("u_l") and len(log) == len(csv)
    a = compare_log(csv, v, t, [], {})
    b = compare_log(log, v, t, [], {})
    for k, m in a.channels.items():
        assert abs(b.channels[k].rmse - m.rmse) <= 0.01 * abs(m.rmse), k
        assert abs(b.channels[k].fit_pct - m.fit_pct) <= 1.0, k
    assert abs(b.charge_error_pct - a.charge_error_pct) <= 1.0


def test_fit_on_a_bag_and_bad_vendor_type(simulated_log, sim_mapping, pioneer, tmp_path, capsys):
    import json

    from skidsteer.cli import main

    path, _, _ = simulated_log("")
    csv = read_log(path, vehicle=pioneer[0])
    bag = write_husky_bag(csv, tmp_path / "fit.bag", "ros1")
    assert main(["fit", str(bag), "--mapping", str(sim_mapping), "--free", "mu", "--max-nfev", "5", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["train_files"] == [str(bag)] and rep["vehicle"] == "pioneer3at"
    bad = tmp_path / "bad-types.toml"
    bad.write_text(sim_mapping.read_text().replace("float64 left_driver_current", "flaot64[ left_driver_current"))
    assert main(["compare", str(bag), "--mapping", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "types." in err and err.count("\n") == 1


class _Cols:
    """Columns as ``write_husky_bag`` reads them from a log."""

    def __init__(self, data):
        self.data = data

    def __getitem__(self, k):
        return self.data[k]


def test_a_bag_with_all_nan_wheel_speeds_is_refused_not_converted(simulated_log, sim_mapping, pioneer, tmp_path):
    path, _, _ = simulated_log("")
    csv = read_log(path, vehicle=pioneer[0])
    cols = {c: np.asarray(csv[c], float) for c in csv.data}
    cols["omega_l"] = np.full(len(csv), np.nan)
    cols["omega_r"] = np.full(len(csv), np.nan)
    bag = write_husky_bag(_Cols(cols), tmp_path / "nanwheels.bag", "ros1")
    out = tmp_path / "out.csv"
    with pytest.raises(InputError, match=r"nanwheels\.bag: .*NaN in every message"):
        convert_bag(bag, sim_mapping, out)
    assert not out.exists()
    cols["omega_l"], cols["omega_r"] = np.asarray(csv["omega_l"], float), np.asarray(csv["omega_r"], float)
    cols["i_r"] = np.zeros(len(csv))
    bag = write_husky_bag(_Cols(cols), tmp_path / "zerocurrent.bag", "ros1")
    with pytest.raises(InputError, match=r"zerocurrent\.bag: channel i_r .* is 0 in every message"):
        convert_bag(bag, sim_mapping, out)
    assert not out.exists()
