"""The README's main job and the commands no other test ran: ``plan --compare --out plots``
exactly as the README gives it, ``plan --out``, ``calibrate``, and every shipped vehicle and
terrain (found by listing scenarios/, so a new file is covered without editing this test).

Physics, not only exit codes: the compared routes are ordered by their objectives, the
planned route passes the independent ``check`` of its own output, the calibration is held to
the chapter's published numbers (typed from the chapter, section 4.2 / 5.2), and every
vehicle x terrain pair satisfies P = U i, the straight-line power of the chapter's equations
and the CW/CCW mirror symmetry.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from skidsteer.cli import main

ROOT = Path(__file__).resolve().parents[2]
VEHICLES = sorted(p.stem for p in (ROOT / "scenarios" / "vehicles").glob("*.toml"))
TERRAINS = sorted(p.stem for p in (ROOT / "scenarios" / "terrains").glob("*.toml"))

from chapter_reference import straight_power


def _skidsteer(*args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "skidsteer", *args], capture_output=True, text=True, timeout=timeout, cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_shipped_scenarios_are_all_listed():
    assert {"pioneer3at", "husky-a200"} <= set(VEHICLES)
    assert {"vinyl", "asphalt", "flooring", "ice"} <= set(TERRAINS)


def test_readme_main_job_plan_compare_out_plots(tmp_path):
    """``python3 -m skidsteer plan --compare --out plots``, run as the README runs it (from a
    fresh directory, default scenario and budget)."""
    readme = (ROOT / "README.md").read_text()
    assert "python3 -m skidsteer plan --compare --out plots" in readme
    r = _skidsteer("plan", "--compare", "--out", "plots", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    out = r.stdout
    assert "energy-optimal route" in out and "time-optimal route" in out
    pngs = list((tmp_path / "plots").glob("*.png"))
    assert pngs and all(p.stat().st_size > 10_000 for p in pngs)
    # the two routes, re-evaluated with the exact model, are ordered by their objectives
    energy = [float(x) for x in re.findall(r"^\s*energy\s+([0-9.]+) J", out, re.M)]
    time_s = [float(x) for x in re.findall(r"^\s*time\s+([0-9.]+) s", out, re.M)]
    assert len(energy) == 2 and len(time_s) == 2, out
    e_energy, t_energy = energy  # energy of the energy-optimal and of the time-optimal route
    assert e_energy < t_energy, "the energy-optimal route must not use more energy than the time-optimal one"
    m = re.search(r"energy-optimal saves ([0-9.]+) J", out)
    assert m and float(m.group(1)) == pytest.approx(t_energy - e_energy, abs=0.15)
    # every motor within its limit on both routes
    for left, right in re.findall(r"peak power\s+left\s+([0-9.]+) W, right\s+([0-9.]+) W", out):
        assert float(left) <= 51.0 + 1e-6 and float(right) <= 51.0 + 1e-6


def test_plan_compare_json_orders_both_objectives(tmp_path):
    r = _skidsteer("plan", "--compare", "--json", "--out", str(tmp_path), "--iterations", "1500", "--time", "10")
    assert r.returncode == 0, r.stderr[-2000:]
    d = json.loads(r.stdout)
    e, t = d["routes"]["energy"], d["routes"]["time"]
    assert e["energy_j"] <= t["energy_j"] * (1 + 1e-9)
    assert t["time_s"] <= e["time_s"] * (1 + 1e-9)
    for route in (e, t):
        assert route["feasible"] and route["violations"] == []
        assert max(route["peak_power_w"].values()) <= route["limit_w"] * (1 + 1e-9)


def test_plan_out_writes_the_plot_and_passes_the_independent_check(tmp_path):
    r = _skidsteer("plan", "lab", "--out", str(tmp_path / "plots"), "--json", "--iterations", "800", "--time", "10")
    assert r.returncode == 0, r.stderr[-2000:]
    d = json.loads(r.stdout)
    plot = Path(d["plot"])
    assert plot.is_file() and plot.parent == tmp_path / "plots" and plot.stat().st_size > 10_000
    assert d["feasible"] and d["energy_j"] > 0 and d["time_s"] > 0
    # the route, re-checked from the file the command wrote, by `check FILE`
    f = tmp_path / "plan.json"
    f.write_text(r.stdout)
    c = _skidsteer("check", str(f), "--json")
    assert c.returncode == 0, c.stdout[-2000:] + c.stderr[-2000:]
    assert json.loads(c.stdout)["feasible"] is True


def test_calibrate_meets_the_chapters_numbers_except_the_recorded_miss(capsys):
    assert main(["calibrate", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["fit"]["status"] == "converged"
    after = {row["quantity"]: row for row in d["after"]}
    # the chapter's numbers (section 4.2: r_lower ~ 10^0 m, r_upper ~ 10^1.1 m; section 5.2:
    # outer motor ~3 W (exponential) and ~35 W (Coulomb) at large radius, 58 W on the 0.7 m/s,
    # 1.2 m arc)
    published = {"log10_r_lower": 0.0, "log10_r_upper": 1.1, "outer_power_large_radius_exponential_w": 3.0,
                 "outer_power_large_radius_coulomb_w": 35.0, "arc_0p7_1p2_outer_w": 58.0}
    for q, val in published.items():
        assert after[q]["published"] == pytest.approx(val)
    for q in ("log10_r_upper", "outer_power_large_radius_exponential_w", "outer_power_large_radius_coulomb_w", "arc_0p7_1p2_outer_w"):
        assert after[q]["within"], after[q]
    # r_lower: missed by 0.133 decade (see tests/model/test_power.py, a strict xfail); the
    # command must say so rather than hide it
    assert after["log10_r_lower"]["within"] is False
    assert main(["calibrate"]) == 0
    assert re.search(r"log10_r_lower.*MISSED", capsys.readouterr().out)


def _pairs() -> list[tuple[str, str]]:
    """Every (vehicle, terrain) a shipped terrain file holds values for (terrain values belong
    to a tyre on a ground: tests/model/test_terrain_per_vehicle.py checks the others are refused)."""
    from skidsteer.model import params as P

    return [(v, t) for t in TERRAINS for v in P.terrain_vehicles(t)]


@pytest.mark.parametrize("vehicle, terrain", _pairs())
def test_every_vehicle_on_every_terrain(capsys, vehicle, terrain):
    from skidsteer.model import params as P

    veh, ter = P.vehicle(vehicle), P.terrain(terrain, vehicle=vehicle)
    v = 0.4
    assert main(["steady", "--vehicle", vehicle, "--terrain", terrain, "--speed", str(v), "--radius", "2,inf,-2", "--json"]) == 0
    pts = json.loads(capsys.readouterr().out)["points"]
    ccw, straight, cw = pts
    for p in pts:
        for s in ("l", "r"):
            assert p[f"P_{s}"] == pytest.approx(p[f"u_{s}"] * p[f"i_{s}"], rel=1e-9, abs=1e-9)  # P = U i
            assert p[f"P_{s}"] == pytest.approx(p[f"P_{s}_mech"] + p[f"P_{s}_elec"], rel=1e-9, abs=1e-9)
    # straight line: no sliding friction, the chapter's rolling-resistance power on each side
    ref = straight_power(veh, ter, v, 0.0)
    assert straight["P_l"] == pytest.approx(ref, rel=1e-9) and straight["P_r"] == pytest.approx(ref, rel=1e-9)
    # mirror: a CW turn is the CCW one with the motors swapped
    for q in ("omega", "tau", "i", "u", "P"):
        assert cw[f"{q}_l"] == pytest.approx(ccw[f"{q}_r"], rel=1e-9, abs=1e-12)
        assert cw[f"{q}_r"] == pytest.approx(ccw[f"{q}_l"], rel=1e-9, abs=1e-12)
    # turning costs more than going straight (sliding friction on both sides)
    assert ccw["P_total"] > straight["P_total"]
    # and the checker gives the same verdict as steady's own limits at that point
    code = main(["check", "--vehicle", vehicle, "--terrain", terrain, "--speed", str(v), "--radius", "2", "--json"])
    chk = json.loads(capsys.readouterr().out)
    assert code == (0 if ccw["feasible"] else 1) and chk["feasible"] is ccw["feasible"]
    vmax = chk["max_feasible_speed_mps"]
    if ccw["feasible"]:
        assert vmax is not None and vmax >= v * (1 - 1e-9)
    else:
        assert vmax is None or vmax < v
