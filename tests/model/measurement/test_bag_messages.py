"""Decoding a bag's messages into channel samples (``model.bag_messages``): a quaternion's
roll, pitch and yaw against an independent Euler-to-quaternion conversion, joints averaged,
a commanded radius as a ratio, an IMU without orientation, header against receive stamps,
and one-line refusals for a field or index the message does not have."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace as NS

import numpy as np
import pytest

from skidsteer.model.measurement.bag_mapping import Channel, TopicMapping
from skidsteer.model.measurement.bag_messages import channel_stamp, channel_value, typestore_for
from skidsteer.model.errors import InputError


def _quat(roll: float, pitch: float, yaw: float) -> NS:
    """ZYX Euler angles as a unit quaternion (x, y, z, w): q = q_z(yaw) q_y(pitch) q_x(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return NS(x=sr * cp * cy - cr * sp * sy, y=cr * sp * cy + sr * cp * sy, z=cr * cp * sy - sr * sp * cy, w=cr * cp * cy + sr * sp * sy)


@pytest.mark.parametrize("roll, pitch, yaw", [(0.1, -0.2, 2.5), (-0.3, 0.25, -3.0), (0.0, 0.0, 0.0)])
def test_a_quaternion_gives_its_roll_pitch_and_yaw(roll, pitch, yaw):
    q = _quat(roll, pitch, yaw)
    q2 = NS(x=3 * q.x, y=3 * q.y, z=3 * q.z, w=3 * q.w)  # not normalised: the angles are the same
    for which, want in (("roll", roll), ("pitch", pitch), ("yaw", yaw)):
        ch = Channel(which if which != "yaw" else "heading", "/imu", "sensor_msgs/msg/Imu", "orientation", angle=which, scale=-1.0)
        assert channel_value(NS(orientation=q2, orientation_covariance=[0.0] * 9), ch) == pytest.approx(-want, abs=1e-12)


def test_an_imu_without_orientation_gives_nan():
    ch = Channel("pitch", "/imu", "sensor_msgs/msg/Imu", "orientation", angle="pitch")
    assert math.isnan(channel_value(NS(orientation=_quat(0, 0.2, 0), orientation_covariance=[-1.0] + [0.0] * 8), ch))  # REP 145
    assert math.isnan(channel_value(NS(orientation=NS(x=0, y=0, z=0, w=0), orientation_covariance=[]), ch))


def test_joints_are_averaged_and_a_state_without_velocities_is_nan():
    ch = Channel("omega_l", "/joint_states", "sensor_msgs/msg/JointState", "velocity", ("fl", "rl"), scale=2 * math.pi / 60)
    msg = NS(name=["fl", "fr", "rl", "rr"], velocity=np.array([10.0, 99.0, 20.0, 99.0]))
    assert channel_value(msg, ch) == pytest.approx(15.0 * 2 * math.pi / 60)
    assert math.isnan(channel_value(NS(name=["fl", "fr", "rl", "rr"], velocity=np.zeros(0)), ch))


def test_a_ratio_is_a_radius_and_infinite_without_a_yaw_rate():
    ch = Channel("cmd_radius", "/cmd_vel", "geometry_msgs/msg/Twist", "linear.x / angular.z")
    assert channel_value(NS(linear=NS(x=0.5), angular=NS(z=-0.25)), ch) == pytest.approx(-2.0)
    assert channel_value(NS(linear=NS(x=0.5), angular=NS(z=0.0)), ch) == math.inf


@dataclass
class _Power:
    measured_currents: list = field(default_factory=lambda: [1.0, 2.0, 3.0])


def test_a_missing_field_or_index_is_one_line_naming_it():
    ch = Channel("i_l", "/power", "x/msg/Power", "measured_current")
    with pytest.raises(InputError, match=r"topic /power .*no field 'measured_current' for channel i_l .*fields there: measured_currents"):
        channel_value(_Power(), ch)
    assert channel_value(_Power(), Channel("i_r", "/power", "x/msg/Power", "measured_currents[2]", scale=1e-3)) == pytest.approx(3e-3)
    with pytest.raises(InputError, match=r"measured_currents has 3 values, no \[3\] for channel i_r"):
        channel_value(_Power(), Channel("i_r", "/power", "x/msg/Power", "measured_currents[3]"))


def test_the_header_stamp_is_used_unless_the_receive_time_is_asked_or_the_only_one():
    stamped = NS(header=NS(stamp=NS(sec=1_700_000_000, nanosec=20)))
    auto = Channel("i_l", "/s", "x/msg/S", "data")
    assert channel_stamp(stamped, 5, auto) == (1_700_000_000_000_000_020, False)
    assert channel_stamp(stamped, 5, Channel("i_l", "/s", "x/msg/S", "data", stamp="receive")) == (5, True)
    assert channel_stamp(NS(header=NS(stamp=NS(sec=0, nanosec=0))), 7, auto) == (7, True)  # a zero stamp is none
    with pytest.raises(InputError, match="asks for header stamps but the message has none"):
        channel_stamp(NS(data=1.0), 7, Channel("i_l", "/s", "x/msg/S", "data", stamp="header"))


def test_a_vendor_type_that_does_not_parse_is_named():
    pytest.importorskip("rosbags")
    m = TopicMapping("m", "m.toml", {}, {"acme_msgs/msg/Drive": "uint8[ current"})
    with pytest.raises(InputError, match=r"m\.toml: types\.'acme_msgs/msg/Drive': not a valid \.msg definition"):
        typestore_for(m)
    ok = TopicMapping("m", "m.toml", {}, {"acme_msgs/msg/Drive": "float64 current"})
    assert "acme_msgs/msg/Drive" in typestore_for(ok).types
