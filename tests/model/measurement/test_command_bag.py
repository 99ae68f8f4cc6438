"""The designed drive as a Twist command bag to replay on the robot, and the space it needs
(issue 25, item 2): read back with rosbags; the space checked against circles and lines
integrated by hand from eq (3)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from skidsteer.cli import main
from skidsteer.model import params as P
from skidsteer.model.measurement.command_bag import drive_space, write_twist_bag
from skidsteer.model.errors import InputError
from skidsteer.model.programs import Program, Segment

VEH, TER = P.vehicle("pioneer3at"), P.terrain("vinyl", vehicle="pioneer3at")


def read_bag(path):
    out = []
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        for c, t, raw in r.messages():
            out.append((c.topic, c.msgtype, t, r.deserialize(raw, c.msgtype)))
    return out


def test_experiment_writes_a_replayable_twist_bag(capsys, tmp_path):
    d = tmp_path / "exp"
    assert main(["experiment", "--budget-s", "30", "--out", str(d), "--json", "--cmd-topic", "/a200_0000/cmd_vel"]) == 0
    rep = json.loads(capsys.readouterr().out)
    bag = d / "calibration_commands"
    assert str(bag) in rep["files"] and (bag / "metadata.yaml").exists()
    msgs = read_bag(bag)
    assert {(m[0], m[1]) for m in msgs} == {("/a200_0000/cmd_vel", "geometry_msgs/msg/Twist")}
    prog = Program("designed", tuple(Segment(s["duration"], s["speed"], s["radius"]) for s in rep["segments"]))
    t = (np.array([m[2] for m in msgs]) - msgs[0][2]) * 1e-9
    assert np.allclose(np.diff(t)[:-1], 0.05) and t[-1] == pytest.approx(prog.duration, abs=1e-6)
    vx = np.array([m[3].linear.x for m in msgs])
    wz = np.array([m[3].angular.z for m in msgs])
    assert vx[-1] == 0 and wz[-1] == 0  # the bag ends with a stop
    v, r = prog.commands(t[:-1])
    np.testing.assert_allclose(vx[:-1], v, atol=1e-12)
    # angular.z is the commanded (wheel-speed) yaw rate: r (w_r - w_l) / B of the commanded wheels
    from skidsteer.model.kinematics import commanded_wheel_speeds

    wl, wr = commanded_wheel_speeds(v, r, VEH.r, VEH.B)
    np.testing.assert_allclose(wz[:-1], VEH.r * (np.asarray(wr) - np.asarray(wl)) / VEH.B, rtol=1e-9, atol=1e-12)
    assert np.any(np.abs(wz) > 0.1) and np.any(vx > 0.1)
    sp = rep["space"]
    assert sp["length_m"] > 2 * sp["footprint_m"] and sp["width_m"] >= 2 * sp["footprint_m"]
    # run again: the bag folder is replaced whole
    assert main(["experiment", "--budget-s", "30", "--out", str(d)]) == 0
    assert len(read_bag(bag)) == len(msgs)


def test_the_space_of_a_line_and_of_a_circle():
    foot = math.hypot(VEH.L / 2, (VEH.B + VEH.b) / 2)
    line = Program("line", (Segment(4.0, 0.5, math.inf),), accel=1e6)
    sp = drive_space(line, VEH, TER, dt=0.001)
    assert sp.x_max_m - foot == pytest.approx(2.0, abs=2e-3) and sp.x_min_m == pytest.approx(-foot)
    assert sp.y_max_m == pytest.approx(foot, abs=1e-9) and sp.y_min_m == pytest.approx(-foot, abs=1e-9)
    # one lap on a commanded radius R: the actual circle has radius alpha R (eq 3), to the left
    R, v = 1.0, 0.4
    circle = Program("circle", (Segment(2 * math.pi * TER.alpha * R / v, v, R),), accel=1e6)
    sp = drive_space(circle, VEH, TER, dt=0.001)
    rho = TER.alpha * R
    assert sp.y_max_m - foot == pytest.approx(2 * rho, rel=2e-3) and sp.y_min_m == pytest.approx(-foot, abs=1e-3)
    assert sp.x_max_m - foot == pytest.approx(rho, rel=2e-3) and sp.x_min_m + foot == pytest.approx(-rho, rel=2e-3)
    assert sp.max_distance_m == pytest.approx(2 * rho, rel=2e-3)
    # the same lap on a terrain with alpha = 2 needs a wider circle
    wide = drive_space(circle, VEH, P.Terrain("t", TER.mu, TER.K, TER.c_rr, 2.0), dt=0.001)
    assert wide.max_distance_m > sp.max_distance_m


def test_a_bad_topic_is_refused_and_nothing_is_written(tmp_path):
    prog = Program("line", (Segment(1.0, 0.5, math.inf),))
    with pytest.raises(InputError, match="topic 'cmd vel'"):
        write_twist_bag(tmp_path / "b", prog, topic="cmd vel")
    assert list(tmp_path.iterdir()) == []
