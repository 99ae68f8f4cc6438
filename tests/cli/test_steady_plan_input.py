"""steady and plan refuse absurd input at once, with one line (issue 11 leftovers)."""

from __future__ import annotations

import pytest

from skidsteer import cli


@pytest.mark.parametrize("argv", [
    ["steady", "--speed", "1e308", "--radius", "2"],
    ["steady", "--speed", "0", "--radius", "0", "--yaw-rate", "1e300"],
])
def test_steady_refuses_speeds_the_model_cannot_evaluate(argv, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "beyond 100x" in err[0]


def test_steady_still_reports_limits_just_beyond_top_speed(capsys):
    # twice the top speed is a limits verdict, not an input error
    assert cli.main(["steady", "--speed", "1.86", "--radius", "5", "--json"]) == 0
    import json

    rep = json.loads(capsys.readouterr().out)
    assert rep["points"][0]["violations"], "a wheel at twice its top speed must be reported"


def test_plan_out_is_checked_before_planning(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert cli.main(["plan", "--planner", "lattice", "--out", str(blocker / "plots")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "planning" not in err, err
