"""The path flags of `profile` and `pareto` (skidsteer/commands/_path_args.py): a CSV of
waypoints is a path (no route to plan), the problem carries the flags' bounds, the model
and the path's terrain; too many nodes are refused before anything is built."""

from __future__ import annotations

import argparse
import math

import pytest

from skidsteer.commands import _common as C
from skidsteer.commands._limits import MAX_NODES
from skidsteer.commands._path_args import add_path_arguments, problem_from_args, route_from_args
from skidsteer.model.errors import InputError


def _args(*argv):
    p = argparse.ArgumentParser()
    add_path_arguments(p)
    C.add_model_arguments(p)
    return p.parse_args([str(a) for a in argv])


@pytest.fixture()
def line(tmp_path):
    f = tmp_path / "line.csv"
    f.write_text("x,y\n0,0\n1,0\n2,0\n")
    return f


def test_a_waypoint_file_is_a_path_with_the_flags_bounds(line):
    args = _args(line, "--nodes", 40, "--v-cap", 0.5, "--accel-max", 1.0, "--terrain", "asphalt", "--friction", "coulomb")
    assert route_from_args(args) is None  # waypoints: no route to plan
    pb = problem_from_args(args, objective="energy", deadline=30.0)
    assert pb.nodes == 40 and pb.v_cap == 0.5 and pb.accel_max == 1.0 and math.isinf(pb.decel_max) and pb.law == "coulomb"
    assert pb.objective == "energy" and pb.deadline_s == 30.0 and pb.vehicle.name == "pioneer3at"
    assert pb.terrains["asphalt"].name == "asphalt"
    assert pb.path.length == pytest.approx(2.0, rel=1e-6)


def test_too_many_nodes_are_refused_before_the_path_is_read(tmp_path):
    with pytest.raises(InputError, match=f"--nodes {MAX_NODES + 1}: at most {MAX_NODES}"):
        problem_from_args(_args(tmp_path / "never-read.csv", "--nodes", MAX_NODES + 1))
