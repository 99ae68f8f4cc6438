"""The Clearpath ROS 2 A200 mapping (issue 25, item 3): namespaced platform topics, the
MCU's clearpath_platform_msgs/msg/Power arrays by their A200 indices, the namespace as a
parameter. A bag written with rosbags in that layout reads back to the columns it was made of."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from skidsteer.model import params as P
from skidsteer.model.measurement.bag_mapping import load_mapping
from skidsteer.model.measurement.bags import read_bag
from skidsteer.model.errors import InputError

NS = "/a200_0421"
T0 = 1_700_000_000 * 10**9


def _columns(n=300, rate=50.0):
    t = np.arange(n) / rate
    wl = 2.0 + 0.5 * np.sin(0.7 * t)
    wr = 2.0 + 0.5 * np.cos(0.5 * t)
    return {"t": t, "omega_l": wl, "omega_r": wr, "i_l": 3.0 + np.sin(t) ** 2, "i_r": 2.5 + np.cos(t) ** 2, "cmd_v": 0.3 + 0.0 * t}


def write_a200_ros2_bag(path: Path, cols, ns=NS):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg(load_mapping("husky-a200-ros2").types["clearpath_platform_msgs/msg/Power"], "clearpath_platform_msgs/msg/Power"))
    T = ts.types
    Time, Header, V3 = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"], T["geometry_msgs/msg/Vector3"]
    Power = T["clearpath_platform_msgs/msg/Power"]

    def hdr(ns_):
        return Header(stamp=Time(sec=ns_ // 10**9, nanosec=ns_ % 10**9), frame_id="base_link")

    names = ["front_left_wheel_joint", "front_right_wheel_joint", "rear_left_wheel_joint", "rear_right_wheel_joint"]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        cj = w.add_connection(f"{ns}/platform/joint_states", "sensor_msgs/msg/JointState", typestore=ts)
        cp = w.add_connection(f"{ns}/platform/mcu/status/power", "clearpath_platform_msgs/msg/Power", typestore=ts)
        cc = w.add_connection(f"{ns}/platform/cmd_vel_unstamped", "geometry_msgs/msg/Twist", typestore=ts)
        for k, tk in enumerate(cols["t"]):
            stamp = T0 + int(round(tk * 1e9))
            wl, wr = float(cols["omega_l"][k]), float(cols["omega_r"][k])
            js = T["sensor_msgs/msg/JointState"](header=hdr(stamp), name=names, position=np.zeros(4),
                                                 velocity=np.array([wl, wr, wl, wr]), effort=np.zeros(4))
            w.write(cj, stamp, ts.serialize_cdr(js, cj.msgtype))
            pw = Power(header=hdr(stamp), shore_power_connected=0, battery_connected=1, power_12v_user_nominal=1, charger_connected=0,
                       charging_complete=0, measured_voltages=np.array([26.1, 25.9, 25.8], np.float32),
                       measured_currents=np.array([0.7, cols["i_l"][k], cols["i_r"][k]], np.float32))
            w.write(cp, stamp, ts.serialize_cdr(pw, cp.msgtype))
            tw = T["geometry_msgs/msg/Twist"](linear=V3(x=float(cols["cmd_v"][k]), y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.1))
            w.write(cc, stamp, ts.serialize_cdr(tw, cc.msgtype))
    return path


def test_a_namespaced_a200_bag_reads_back_to_its_columns(tmp_path):
    cols = _columns()
    bag = write_a200_ros2_bag(tmp_path / "a200", cols)
    log = read_bag(bag, f"husky-a200-ros2@{NS}", vehicle=P.vehicle("husky-a200"))
    assert log.meta["vehicle"] == "husky-a200" and log.current_magnitude
    np.testing.assert_allclose(log["omega_l"], cols["omega_l"], rtol=1e-12)
    np.testing.assert_allclose(log["omega_r"], cols["omega_r"], rtol=1e-12)
    # float32 on the wire: the driver currents at index 1 and 2, never the MCU's 0.7 A at index 0
    np.testing.assert_allclose(log["i_l"], cols["i_l"], rtol=1e-6)
    np.testing.assert_allclose(log["i_r"], cols["i_r"], rtol=1e-6)
    assert "u_l" not in log.data  # the driver voltage is the supply, not the motor's (see the mapping)


def test_the_namespace_is_a_parameter(tmp_path):
    bag = write_a200_ros2_bag(tmp_path / "a200", _columns(n=60))
    with pytest.raises(InputError, match="/a200_0000/platform/joint_states"):
        read_bag(bag, "husky-a200-ros2", vehicle=P.vehicle("husky-a200"))  # the default namespace is not this robot's
    m = load_mapping("husky-a200-ros2@a200_0421/")
    assert m.channels["i_l"].topic == "/a200_0421/platform/mcu/status/power"
    assert load_mapping("husky-a200-ros2@/").channels["omega_l"].topic == "/platform/joint_states"  # no namespace
    with pytest.raises(InputError, match="take no namespace"):
        load_mapping("husky-a200@/a200_0421")


def test_the_power_message_is_clearpaths():
    """Field names, order and types of clearpath_platform_msgs/msg/Power (clearpath_msgs >= 0.2.0)
    and its A200 indices: a different layout would decode other bytes as currents."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    text = load_mapping("husky-a200-ros2").types["clearpath_platform_msgs/msg/Power"]
    ts.register(get_types_from_msg(text, "clearpath_platform_msgs/msg/Power"))
    cls = ts.types["clearpath_platform_msgs/msg/Power"]
    import dataclasses

    assert [f.name for f in dataclasses.fields(cls) if not f.name.isupper() and not f.name.startswith("_")] == [
        "header", "shore_power_connected", "battery_connected", "power_12v_user_nominal", "charger_connected",
        "charging_complete", "measured_voltages", "measured_currents"]
    assert (cls.A200_BATTERY_VOLTAGE, cls.A200_LEFT_DRIVER_VOLTAGE, cls.A200_RIGHT_DRIVER_VOLTAGE) == (0, 1, 2)
    assert (cls.A200_MCU_AND_USER_PORT_CURRENT, cls.A200_LEFT_DRIVER_CURRENT, cls.A200_RIGHT_DRIVER_CURRENT) == (0, 1, 2)


def test_an_index_beyond_the_array_is_one_clear_line(tmp_path):
    bad = tmp_path / "short.toml"
    src = Path(load_mapping("husky-a200-ros2").source).read_text().replace("measured_currents[2]", "measured_currents[7]")
    bad.write_text(src)
    bag = write_a200_ros2_bag(tmp_path / "a200", _columns(n=40))
    with pytest.raises(InputError, match=r"measured_currents has 3 values, no \[7\]"):
        read_bag(bag, f"{bad}@{NS}", vehicle=P.vehicle("husky-a200"))
