"""`skidsteer calibrate` (skidsteer/commands/calibrate.py): fitting an unpublished value to
the chapter's characteristic numbers brings the model no further from them, keeps the
value in its bounds and leaves the published values alone; a parameter that cannot be
calibrated is refused naming --free."""

from __future__ import annotations

import json

import pytest


@pytest.fixture(scope="module")
def report(cli_run):
    r = cli_run("calibrate", "--free", "mu", "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _misfit(rows):
    return sum((c["error"] / c["tolerance"]) ** 2 for c in rows)


def test_the_fit_brings_the_model_no_further_from_the_chapters_numbers(report):
    assert report["free"] == ["mu"] and report["fit"]["status"] == "converged"
    assert [c["quantity"] for c in report["before"]] == [c["quantity"] for c in report["after"]]
    assert _misfit(report["after"]) <= _misfit(report["before"]) * (1 + 1e-9)
    mu = report["fit"]["params"]["mu"]
    assert mu["vary"] and mu["min"] <= mu["value"] <= mu["max"]
    assert not any(p["vary"] for k, p in report["fit"]["params"].items() if k != "mu")  # the published values stay


def test_a_parameter_that_cannot_be_calibrated_is_one_line(cli_run):
    r = cli_run("calibrate", "--free", "mu,P_max")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--free: P_max cannot be calibrated" in r.stderr, r.stderr
