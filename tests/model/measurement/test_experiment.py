"""The designed calibration drive: on simulated data it shrinks the fit's standard errors
against a naive drive of the same length as predicted (within 30 %)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.measurement.experiment import candidates, commands_csv, design, program_toml
from skidsteer.model.measurement.logfit import fit_logs
from skidsteer.model.measurement.logs import read_log
from skidsteer.model.programs import program
from skidsteer.model.robot import DriveModel
from skidsteer.model.simulate import Noise, simulate, write_simulated_log

FREE = ["mu", "K", "c_rr"]
BUDGET_S = 80.0  # below about a minute random circles are as informative as any design


def _fit_stderr(prog, v, t, path, seed):
    res = simulate(v, t, prog)
    write_simulated_log(path, res, Noise.realistic(), seed=seed)
    f = fit_logs([read_log(path, vehicle=v)], v, t, FREE, values={"mu": t.mu * 1.02, "K": t.K * 0.98, "c_rr": t.c_rr * 1.02})
    assert f.status == "converged"
    return {k: f.fit.params[k].stderr for k in FREE}, f


@pytest.fixture(scope="module")
def designed(simulated_log, pioneer):
    v, t = pioneer
    path, _, _ = simulated_log("")
    prior = fit_logs([read_log(path, vehicle=v)], v, t, FREE)  # the noise model of the robot's logger
    return design(DriveModel(v, t), FREE, budget_s=BUDGET_S, noise=Noise.realistic(), ess_fraction=prior.uncertainty.noise.ess_fraction)


def test_design_fits_the_budget_and_uses_informative_maneuvers(designed):
    assert designed.status == "ok"
    assert designed.program.duration <= BUDGET_S + 1e-9
    # the friction parameters need turning: the design turns
    assert any("arc" in c or "turn in place" in c for c in designed.chosen)
    # predicted: every stderr below the naive drive's
    for k in FREE:
        assert designed.stderr[k] < designed.naive_stderr[k], k


def test_designed_drive_shrinks_stderrs_as_predicted(designed, pioneer, tmp_path):
    v, t = pioneer
    se_d, fd = _fit_stderr(designed.program, v, t, tmp_path / "designed.csv", 11)
    se_n, _ = _fit_stderr(designed.naive_program, v, t, tmp_path / "naive.csv", 12)
    for k in FREE:
        assert se_d[k] < se_n[k], k  # the design shrinks every stderr
        # each stderr as predicted, and the shrink designed / naive as predicted, within 30 %
        assert se_d[k] == pytest.approx(designed.stderr[k], rel=0.3), (k, se_d[k], designed.stderr[k])
        assert se_n[k] == pytest.approx(designed.naive_stderr[k], rel=0.3), (k, se_n[k], designed.naive_stderr[k])
        pred = designed.stderr[k] / designed.naive_stderr[k]
        assert se_d[k] / se_n[k] == pytest.approx(pred, rel=0.3), k
    # and the fit on the designed drive finds the truth within its stderrs
    for k in FREE:
        assert abs(fd.fit.params[k].value - getattr(t, k)) < 4 * se_d[k] + 1e-3 * abs(getattr(t, k)), k


def test_program_and_commands_files_round_trip(designed, tmp_path):
    p = tmp_path / "cal.toml"
    p.write_text(program_toml(designed.program))
    prog = program(p)
    assert prog.duration == pytest.approx(designed.program.duration)
    assert [s.radius for s in prog.segments] == [s.radius for s in designed.program.segments]
    rows = commands_csv(prog).splitlines()
    assert rows[0] == "t,cmd_v,cmd_radius" and len(rows) > 10 * prog.duration


def test_candidates_are_mirror_pairs(pioneer):
    """Every turning candidate drives its mirror image (CW after CCW), and a drive through
    all of them is mirror symmetric."""
    from skidsteer.model.measurement.experiment import layout

    v, _ = pioneer
    cs = candidates(v)
    for c in cs:
        for a, b in zip(c.segments, c.mirror):
            assert b.radius == -a.radius and b.speed == a.speed and b.duration == a.duration
    segs, wins = layout(cs)
    turns = [s_.radius for s_ in segs if math.isfinite(s_.radius)]
    assert turns == [-r for r in reversed(turns)]
    assert sum(b - a for w in wins for a, b in w) == pytest.approx(sum(c.duration for c in cs))
