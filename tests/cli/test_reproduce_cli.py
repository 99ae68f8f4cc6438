"""`skidsteer reproduce` (skidsteer/commands/reproduce.py): the chapter's characteristic
numbers from the model, in JSON and text, checked against the chapter's physics rather
than against themselves (the published numbers, the power limit of the Fig. 18 run, the
exponential against the Coulomb friction law)."""

from __future__ import annotations

import json

import pytest


@pytest.fixture(scope="module")
def report(cli_run):
    r = cli_run("reproduce", "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_the_published_numbers_are_compared_within_their_tolerances(report):
    assert report["vehicle"] == "pioneer3at" and report["terrain"] == "vinyl"
    rows = {c["quantity"]: c for c in report["comparison"]}
    for c in rows.values():
        err = c["model"] - c["published"] if c["unit"] == "decade" else c["model"] / c["published"] - 1.0
        assert c["error"] == pytest.approx(err, abs=1e-12) and c["within"] == (abs(err) <= c["tolerance"])
    assert report["unmet"] == [k for k, c in rows.items() if not c["within"]] and report["targets_met"] == (not report["unmet"])
    # the chapter: about 3 W (exponential friction) against 35 W (Coulomb) at a large radius
    P = report["outer_power_large_radius_w"]
    assert P["coulomb"] > 5 * P["exponential"] > 0


def test_the_arc_and_the_closed_loop_run_obey_the_motor_limit(report):
    arc = report["arc_0p7_1p2"]
    assert arc["feasible"] == (arc["outer_w"] <= arc["limit_w"]) and arc["total_limit_w"] == 2 * arc["limit_w"]
    # the outer motor alone is over its limit while the total stays within the total's
    assert arc["outer_w"] > arc["limit_w"] and arc["total_w"] <= arc["total_limit_w"] and not arc["feasible"]
    lo, hi = report["inner_transition_radii_m"]
    assert 0 < lo < hi  # the inner motor generates between the two radii
    f18 = report["fig18_closed_loop"]
    # the outer motor, held at its power limit, falls short of its command; the inner settles on it
    assert f18["outer_power_w"] == pytest.approx(arc["limit_w"], rel=1e-9) and f18["outer_power_limited_fraction"] > 0.5
    assert f18["outer_settled_rad_s"] < f18["outer_commanded_rad_s"]
    assert f18["outer_shortfall_pct"] == pytest.approx(100 * (1 - f18["outer_settled_rad_s"] / f18["outer_commanded_rad_s"]), rel=1e-9)
    assert f18["inner_settled_rad_s"] == pytest.approx(f18["inner_commanded_rad_s"], rel=1e-6)
    assert report["figures"] == []  # no --out: no figures


def test_the_text_names_every_quantity_and_a_bad_vehicle_is_one_line(cli_run, report):
    r = cli_run("reproduce")
    assert r.returncode == 0 and r.stdout.startswith("Chapter characteristics: pioneer3at on vinyl")
    assert all(c["quantity"] in r.stdout for c in report["comparison"])
    bad = cli_run("reproduce", "--vehicle", "no-such-robot")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "no-such-robot" in bad.stderr
