"""`skidsteer convert` (skidsteer/commands/convert.py): a ROS 2 bag of a robot the project has
a topic mapping for becomes a measurement log whose wheel speeds, currents and voltages are
the ones recorded, its missing topics reported as repairs, never invented; a bag that does
not exist is one line, and an existing output is not overwritten by a failed run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skidsteer.model.measurement.logs import read_log

pytest.importorskip("rosbags")

T0_NS = 1_700_000_000 * 10**9


def _write_bag(log, path):
    """The log's wheel speeds on /joint_states and its motors on /motor_status, as the
    embedded generic-diff-drive mapping names them (rosbags' MCAP writer)."""
    import tomllib
    from importlib import resources

    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    mapping = tomllib.loads(resources.files("skidsteer.scenarios").joinpath("mappings/generic-diff-drive.toml").read_text())
    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg(mapping["types"]["diff_drive_msgs/msg/MotorStatus"], "diff_drive_msgs/msg/MotorStatus"))
    T = ts.types
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        js = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts)
        ms = w.add_connection("/motor_status", "diff_drive_msgs/msg/MotorStatus", typestore=ts)
        for k, t in enumerate(log["t"]):
            ns = T0_NS + int(round(t * 1e9))
            hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9), frame_id="base_link")
            joint = T["sensor_msgs/msg/JointState"](header=hdr, name=["left_wheel_joint", "right_wheel_joint"], position=np.zeros(2),
                                                    velocity=np.array([log["omega_l"][k], log["omega_r"][k]]), effort=np.zeros(2))
            motor = T["diff_drive_msgs/msg/MotorStatus"](header=hdr, left_current=float(log["i_l"][k]), right_current=float(log["i_r"][k]),
                                                         left_voltage=float(log["u_l"][k]), right_voltage=float(log["u_r"][k]))
            w.write(js, ns, ts.serialize_cdr(joint, js.msgtype))
            w.write(ms, ns, ts.serialize_cdr(motor, ms.msgtype))
    return path


def test_a_bag_becomes_the_log_it_recorded(cli_run, simulated_log, pioneer, tmp_path):
    src, _, _ = simulated_log()
    log = read_log(src, vehicle=pioneer[0])
    bag = _write_bag(log, tmp_path / "run")
    out = tmp_path / "run.csv"
    r = cli_run("convert", bag, "--mapping", "generic-diff-drive", "--out", out, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["rows"] == len(log) and rep["out"] == str(out) and {"omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r"} <= set(rep["columns"])
    missing = {x["column"] for x in rep["repairs"] if x["rule"] == "missing-topic"}
    assert {"cmd_v,cmd_radius", "x,y,heading"} <= missing, rep["repairs"]  # not recorded: reported, not made up
    got = read_log(out, vehicle=pioneer[0])
    assert np.allclose(got["t"] - got["t"][0], log["t"] - log["t"][0], atol=1e-9)
    for k in ("omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r"):
        assert np.allclose(got[k], log[k], rtol=1e-9, atol=1e-9), k
    assert not got.has("cmd_v")


def test_a_missing_bag_is_one_line_and_leaves_the_output_alone(cli_run, tmp_path):
    out = tmp_path / "keep.csv"
    out.write_text("earlier\n")
    r = cli_run("convert", tmp_path / "absent.mcap", "--mapping", "generic-diff-drive", "--out", out)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "absent.mcap" in r.stderr, r.stderr
    assert out.read_text() == "earlier\n"
