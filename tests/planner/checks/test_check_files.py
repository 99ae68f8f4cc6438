"""Every file ``check`` takes, one reader per format: a commanded table is the steady arc it
commands, a plan's JSON is checked as a plan, positions that turn at rest are refused without
a heading, ambiguous or reversed tables are named."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility import check_arc
from skidsteer.model.steady import steady_state
from skidsteer.planner.checks.check_files import check_file, turns_at_rest

from pose_tables import circle, write_table

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")


def test_a_table_of_two_formats_is_ambiguous_and_a_bom_header_reads(tmp_path):
    t, x, y, _ = circle(1.0, 0.3, 10.0, 0.2)
    both = {"t": t, "x": x, "y": y, "v": np.full(t.size, 0.3), "radius": np.full(t.size, 1.0)}
    with pytest.raises(InputError, match=r"both\.csv: .*ambiguous"):
        check_file(write_table(tmp_path / "both.csv", both), VEH, TER)
    plain = check_file(write_table(tmp_path / "plain.csv", {"t": t, "x": x, "y": y}), VEH, TER)
    bom = check_file(write_table(tmp_path / "bom.csv", {"t": t, "x": x, "y": y}, bom=True), VEH, TER)
    np.testing.assert_array_equal(bom.result.right.P, plain.result.right.P)


def test_rows_in_reverse_time_order_are_named_as_such(tmp_path):
    t, x, y, _ = circle(1.0, 0.3, 10.0, 0.2)
    f = write_table(tmp_path / "rev.csv", {"t": t[::-1], "x": x[::-1], "y": y[::-1]})
    with pytest.raises(InputError, match="reverse time order"):
        check_file(f, VEH, TER)


def test_a_constant_command_table_is_the_steady_arc_it_commands(tmp_path):
    t = np.linspace(0.0, 5.0, 51)
    f = write_table(tmp_path / "cmd.csv", {"t": t, "v": np.full(t.size, 0.4), "radius": np.full(t.size, 1.2)})
    got = check_file(f, VEH, TER)
    st = steady_state(VEH, TER, 0.4, np.array([1.2]))
    assert got.kind == "trajectory" and got.feasible == check_arc(VEH, TER, 0.4, 1.2).feasible
    assert np.allclose(got.result.left.P, st.left.P[0], rtol=1e-6) and np.allclose(got.result.right.P, st.right.P[0], rtol=1e-6)


def test_a_plans_json_is_checked_as_a_plan(tmp_path):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps({"segments": [{"kind": "straight", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf",
                                           "speed_mps": 0.3, "terrain": "vinyl"}]}))
    got = check_file(f, VEH, TER)
    assert got.kind == "plan" and got.to_dict()["kind"] == "plan" and got.to_dict()["duration_s"] == pytest.approx(1.0 / 0.3)
    f.write_text(json.dumps({"neither": 1}))
    with pytest.raises(InputError, match="neither 'segments'"):
        check_file(f, VEH, TER)


def test_a_turn_at_rest_is_found_and_refused_without_a_heading(tmp_path):
    # 0.8 m east, a stop, then 0.8 m north: the direction of travel turns 90 deg at rest
    x = np.concatenate([np.linspace(0.0, 0.8, 41), np.full(10, 0.8), np.full(40, 0.8)])
    y = np.concatenate([np.zeros(41), np.zeros(10), np.linspace(0.02, 0.8, 40)])
    t = 0.1 * np.arange(x.size)
    (when, turn), = turns_at_rest(t, x, y)
    assert turn == pytest.approx(math.pi / 2, abs=1e-9) and when == pytest.approx(t[40])
    with pytest.raises(InputError, match=r"turn in place.*add a heading column"):
        check_file(write_table(tmp_path / "turn.csv", {"t": t, "x": x, "y": y}), VEH, TER)
