"""Topic mappings (``model.bag_mapping``): each log column's topic, field, unit and sign,
validated in one line naming the file and the field; units of the column's quantity only,
converted to SI (a surface speed through the wheel radius); namespaced topics."""

from __future__ import annotations

import math

import pytest

from skidsteer.model.measurement.bag_mapping import load_mapping, mapping_from_dict, mapping_meta, with_namespace
from skidsteer.model.errors import InputError


def test_a_namespace_replaces_the_placeholder_and_a_bad_one_is_refused():
    table = {"channels": {"omega_l": {"topic": "{namespace}/platform/joint_states"}, "i_l": {"topic": "/status"}}}
    out = with_namespace(table, "a200_0421/", "m.toml")
    assert out["channels"]["omega_l"]["topic"] == "/a200_0421/platform/joint_states"
    assert out["channels"]["i_l"]["topic"] == "/status" and table["channels"]["omega_l"]["topic"].startswith("{")  # the input is left as it was
    with pytest.raises(InputError, match="give the robot's namespace"):
        with_namespace(table, None, "m.toml")
    with pytest.raises(InputError, match="not a ROS namespace"):
        with_namespace(table, "/a 200", "m.toml")
    with pytest.raises(InputError, match="take no namespace"):
        with_namespace({"channels": {"i_l": {"topic": "/status"}}}, "/robot", "m.toml")


def test_the_mapping_gives_the_logs_metadata_and_commands_are_held():
    assert mapping_meta("husky-a200") == {"vehicle": "husky-a200", "current": "magnitude"}
    m = load_mapping("husky-a200")
    assert m.channels["cmd_v"].hold and not m.channels["i_l"].hold  # a controller holds its last command
    assert {c.column for cs in m.topics().values() for c in cs} == set(m.channels)


def test_bad_mapping_lines(tmp_path):
    with pytest.raises(InputError, match="required log column"):
        mapping_from_dict({"channels": {"omega_l": {"topic": "/a", "type": "std_msgs/msg/Float64", "field": "data", "unit": "rad/s"}}})
    with pytest.raises(InputError, match="unit 'furlong'"):
        mapping_from_dict({"channels": {"omega_l": {"topic": "/a", "type": "x/y", "field": "data", "unit": "furlong"}}})


def _mapping(**over):
    """The four required channels, each overridable (``i_l={"unit": "rpm"}``)."""
    base = {c: {"topic": "/s", "type": "std_msgs/msg/Float64", "field": "data", "unit": u}
            for c, u in (("omega_l", "rad/s"), ("omega_r", "rad/s"), ("i_l", "A"), ("i_r", "A"))}
    extra = {k: v for k, v in over.items() if k not in base and k.startswith(("cmd_", "x", "y", "heading", "pitch", "roll", "u_"))}
    for k, v in over.items():
        if k in base:
            base[k] = {**base[k], **v}
    for k, v in extra.items():
        base[k] = {"topic": "/s", "type": "std_msgs/msg/Float64", "field": "data", **v}
    top = {k: v for k, v in over.items() if k not in base}
    return {"channels": base, **top}


@pytest.mark.parametrize("col, unit", [
    ("i_l", "rpm"), ("i_r", "V"), ("omega_l", "A"), ("omega_r", "m"), ("cmd_radius", "deg"),
    ("cmd_v", "rad/s"), ("x", "km/h"), ("heading", "m"), ("u_l", "mA"), ("pitch", "rad/s"),
])
def test_a_unit_of_another_quantity_is_refused(col, unit):
    with pytest.raises(InputError) as e:
        mapping_from_dict(_mapping(**{col: {"unit": unit}}), "my-map.toml")
    msg = str(e.value)
    assert msg.startswith("my-map.toml") and f"channels.{col}" in msg and repr(unit) in msg and "\n" not in msg


@pytest.mark.parametrize("col, unit, factor", [
    ("i_l", "mA", 1e-3), ("omega_l", "rpm", 2 * math.pi / 60), ("omega_r", "deg/s", math.pi / 180),
    ("cmd_radius", "cm", 0.01), ("cmd_v", "km/h", 1 / 3.6), ("heading", "deg", math.pi / 180), ("u_r", "mV", 1e-3),
])
def test_a_legitimate_unit_is_converted_to_si(col, unit, factor):
    m = mapping_from_dict(_mapping(**{col: {"unit": unit, "sign": -1}}))
    assert m.channels[col].scale == pytest.approx(-factor, rel=1e-12)


def test_a_wheel_surface_speed_needs_and_uses_the_wheel_radius():
    from skidsteer.model import params as P
    with pytest.raises(InputError, match=r"channels\.omega_l: unit 'km/h' is a surface speed.*wheel radius"):
        mapping_from_dict(_mapping(omega_l={"unit": "km/h"}), "m.toml")
    # 3.6 km/h = 1 m/s on a 0.2 m wheel = 5 rad/s
    m = mapping_from_dict(_mapping(omega_l={"unit": "km/h"}, wheel_radius_m=0.2))
    assert 3.6 * m.channels["omega_l"].scale == pytest.approx(5.0)
    # else the mapping's vehicle's wheel radius
    m = mapping_from_dict(_mapping(omega_r={"unit": "m/s"}, vehicle="husky-a200"))
    assert m.channels["omega_r"].scale == pytest.approx(1.0 / P.vehicle("husky-a200").r)
    with pytest.raises(InputError, match="wheel_radius_m"):
        mapping_from_dict(_mapping(omega_l={"unit": "m/s"}, wheel_radius_m=-1.0), "m.toml")


def test_a_quaternion_angle_takes_no_unit_and_a_misspelt_key_is_named():
    with pytest.raises(InputError, match=r"channels\.pitch: unit 'deg' on a quaternion"):
        mapping_from_dict(_mapping(pitch={"type": "sensor_msgs/msg/Imu", "field": "orientation", "angle": "pitch", "unit": "deg"}), "m.toml")
    with pytest.raises(InputError, match=r"channels\.i_l: unknown key 'unti'; did you mean 'unit'"):
        mapping_from_dict(_mapping(i_l={"unti": "A"}), "m.toml")
    with pytest.raises(InputError, match=r"unknown key 'vehicel'; did you mean 'vehicle'"):
        mapping_from_dict(_mapping(vehicel="x"), "m.toml")


def test_embedded_mappings_pass_the_unit_table():
    for name in ("husky-a200", "generic-diff-drive"):
        assert load_mapping(name).channels["omega_l"].scale == 1.0
