"""compare_rollout: the logged commands become a program segment by segment, and a log made by
the closed-loop simulator is reproduced by its rollout."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.measurement.compare_rollout import log_program
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log, write_log

V = P.vehicle("pioneer3at")
T = P.terrain("vinyl")


def test_rollout_runs_and_is_labelled_when_commands_are_logged():

    log = read_log(Path(__file__).resolve().parents[2] / "data" / "badlogs" / "clean.csv")
    c = compare_log(log, V, T)
    d = c.to_dict()
    assert d["kind"] == "one-step"
    assert d["rollout"]["kind"] == "rollout" and "channels" in d["rollout"]
    # the fixture was made by the same closed-loop simulator: the rollout reproduces it
    assert c.rollout_channels["omega_l"].fit_pct > 95.0


def test_the_logged_commands_become_the_program(tmp_path):
    t = np.arange(0.0, 2.0, 0.5)
    cols = {"t": t, "omega_l": np.full(4, 2.0), "omega_r": np.full(4, 3.0), "i_l": np.ones(4), "i_r": np.ones(4),
            "cmd_v": np.array([0.0, 0.2, 0.4, 0.4]), "cmd_radius": np.array([math.inf, 2.0, 2.0, -1.0])}
    prog = log_program(read_log(write_log(tmp_path / "cmd.csv", cols, {"vehicle": "pioneer3at"})))
    # segment k: from sample k to k+1, toward cmd_v[k+1] on radius cmd_radius[k]; the ramp is the fastest logged
    assert [(s.duration, s.speed, s.radius) for s in prog.segments[:3]] == [(0.5, 0.2, math.inf), (0.5, 0.4, 2.0), (0.5, 0.4, 2.0)]
    assert prog.segments[-1].speed == 0.4 and prog.segments[-1].radius == -1.0
    assert prog.accel == pytest.approx(0.4)
    cols["cmd_v"] = np.array([0.0, np.nan, 0.4, 0.4])
    with pytest.raises(InputError, match="cmd_v is empty; a rollout needs a command at every sample"):
        log_program(read_log(write_log(tmp_path / "gap.csv", cols, {"vehicle": "pioneer3at"})))
