"""`skidsteer pareto` (skidsteer/commands/pareto.py): the time-versus-energy front along a
path is a front (more time never costs more energy), from the minimum time to the minimum
energy, every point within its deadline and each motor's power limit, its energy the sum of
its parts on flat ground; its PNG written; a front of one point refused naming the flag."""

from __future__ import annotations

import json

import pytest


@pytest.fixture(scope="module")
def front(cli_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("pareto")
    path = out / "l.csv"
    path.write_text("x,y\n0,0\n2,0\n3,1\n3,3\n")  # a straight run into a left turn, on flat vinyl
    r = cli_run("pareto", path, "--nodes", "30", "--points", "3", "--json", "--out", out / "png")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), out


def test_more_time_never_costs_more_energy(front):
    rep, _ = front
    pts = [p for p in rep["points"] if p["status"] == "optimal"]
    assert len(pts) == 3
    times = [p["total_time_s"] for p in pts]
    energies = [p["total_energy_J"] for p in pts]
    assert times == sorted(times) and all(b <= a * (1 + 1e-6) for a, b in zip(energies, energies[1:]))
    assert all(p["total_time_s"] <= p["time_limit_s"] * (1 + 1e-6) for p in pts)  # each within its deadline
    assert rep["min_time_s"] <= times[0] * (1 + 1e-6) and rep["min_energy_J"] <= min(energies) * (1 + 1e-6)
    assert rep["energy_saving_fraction"] == pytest.approx(1 - rep["min_energy_J"] / rep["energy_at_min_time_J"], rel=1e-9)
    assert all(max(p["peak_P_l_W"], p["peak_P_r_W"]) <= 51.0 * (1 + 1e-6) for p in pts)  # the Pioneer's P_max


def test_on_flat_ground_the_energy_is_copper_plus_resistance_plus_discarded_generation(front):
    rep, out = front
    for p in rep["points"]:
        # from rest to rest on level ground nothing is stored: what the motors draw is lost
        # in their windings, to the ground's resistance, or generated and thrown away
        parts = p["copper_J"] + p["resistance_J"] + p["discarded_generation_J"]
        assert parts == pytest.approx(p["total_energy_J"], rel=1e-4)
    assert (out / "png" / "pareto.png").is_file()


def test_a_front_of_one_point_is_refused_naming_the_flag(cli_run, tmp_path):
    line = tmp_path / "line.csv"
    line.write_text("x,y\n0,0\n1,0\n2,0\n")
    bad = cli_run("pareto", line, "--points", "1")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "--points 1" in bad.stderr, bad.stderr
