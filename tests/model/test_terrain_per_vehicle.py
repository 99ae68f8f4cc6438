"""Terrain values per vehicle (issue 25, item 6).

The chapter's terrain parameters (mu, K, c_rr, alpha) belong to a tyre on a ground: the
Husky's fitted asphalt (its c_rr absorbs the Husky motors' no-load current) left a Pioneer
map on asphalt "infeasible at any speed". A terrain file holds one table per vehicle; a
vehicle without values is refused by name, never handed another vehicle's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from skidsteer.cli import main
from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility import check_arc

ROOT = Path(__file__).resolve().parents[2]
TERRAINS = sorted(p.stem for p in (ROOT / "scenarios" / "terrains").glob("*.toml"))
VEHICLES = sorted(p.stem for p in (ROOT / "scenarios" / "vehicles").glob("*.toml"))
PAIRS = [(v, t) for t in TERRAINS for v in P.terrain_vehicles(t)]
SOURCES = ("published", "calibrated", "assumed")


def test_every_shipped_terrain_names_its_vehicles_and_each_vehicle_has_some():
    assert all(P.terrain_vehicles(t) for t in TERRAINS)  # no terrain for "any vehicle"
    assert {v for v, _ in PAIRS} == set(VEHICLES)
    assert ("pioneer3at", "asphalt") in PAIRS and ("husky-a200", "asphalt") in PAIRS


@pytest.mark.parametrize("vehicle, terrain", PAIRS)
def test_each_value_says_where_it_comes_from_and_drives(vehicle, terrain):
    """Every value keeps its source; the vehicle drives a straight line and a 2 m arc at 40 %
    of its top speed within its motors' limits (not "infeasible at any speed")."""
    veh, ter = P.vehicle(vehicle), P.terrain(terrain, vehicle=vehicle)
    assert set(ter.sources) == {"mu", "K", "c_rr", "alpha"}
    for k, src in ter.sources.items():
        assert src.startswith(SOURCES), f"{terrain} for {vehicle}: {k} source {src!r}"
    for radius in (math.inf, 2.0):
        res = check_arc(veh, ter, 0.4 * veh.v_max, radius)
        assert res.feasible, (vehicle, terrain, radius, res.status)


def test_the_pioneer_and_the_husky_get_their_own_asphalt():
    pio, hus = P.terrain("asphalt", vehicle="pioneer3at"), P.terrain("asphalt", vehicle=P.vehicle("husky-a200"))
    assert pio.name == hus.name == "asphalt"
    assert pio.c_rr < hus.c_rr  # the Husky's effective c_rr carries its motors' no-load current
    assert pio.sources["c_rr"].startswith("assumed") and hus.sources["c_rr"].startswith("calibrated")


def test_no_values_for_a_vehicle_is_a_refusal_naming_both():
    with pytest.raises(InputError, match=r"ice.toml: terrain 'ice' has no values for vehicle 'pioneer3at' \(values for: husky-a200\)"):
        P.terrain("ice", vehicle="pioneer3at")
    with pytest.raises(InputError, match="several vehicles .*husky-a200, pioneer3at.*: say which vehicle"):
        P.terrain("asphalt")
    assert P.terrain("vinyl").name == "vinyl"  # one vehicle's values: unambiguous


def test_a_flat_terrain_file_with_a_vehicle_key_refuses_another_vehicle(tmp_path):
    f = tmp_path / "mud.toml"
    f.write_text('name = "mud"\nvehicle = "husky-a200"\nmu = 0.4\nK = 0.02\nc_rr = 0.2\nalpha = 2.5\n')
    assert P.terrain(f, vehicle="husky-a200").mu == 0.4
    with pytest.raises(InputError, match="holds values for vehicle 'husky-a200', not 'pioneer3at'"):
        P.terrain(f, vehicle="pioneer3at")
    g = tmp_path / "any.toml"  # no vehicle key: the user's file, for whichever vehicle they name
    g.write_text('mu = 0.4\nK = 0.02\nc_rr = 0.05\nalpha = 2.0\n')
    assert P.terrain(g, vehicle="pioneer3at").c_rr == 0.05
    h = tmp_path / "mixed.toml"
    h.write_text('mu = 0.4\n[vehicles.pioneer3at]\nmu = 0.4\nK = 0.02\nc_rr = 0.05\nalpha = 2.0\n')
    with pytest.raises(InputError, match="at the top level beside"):
        P.terrain(h, vehicle="pioneer3at")


def _map(tmp_path, vehicle, terrain):
    f = tmp_path / f"{vehicle}_{terrain}.toml"
    f.write_text(f'name = "yard"\nvehicle = "{vehicle}"\nbounds_m = [0, 0, 8, 4]\nrobot_radius_m = 0.3\n'
                 f'default_terrain = "{terrain}"\nstart = {{ x = 1, y = 2, heading_deg = 0 }}\ngoal = {{ x = 7, y = 2, heading_deg = 0 }}\n')
    return f


@pytest.mark.parametrize("vehicle", ["pioneer3at", "husky-a200"])
def test_a_map_on_embedded_asphalt_plans_for_its_vehicle(capsys, tmp_path, vehicle):
    """The issue's case: a Pioneer map with default_terrain = "asphalt" found "no feasible
    route ... infeasible at any speed" on the Husky's values; now each plans on its own."""
    code = main(["plan", str(_map(tmp_path, vehicle, "asphalt")), "--planner", "lattice", "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0 and rep["status"] == "ok", rep.get("message")
    assert rep["limit_w"] == P.vehicle(vehicle).P_max
    # the straight 6 m at the fastest feasible speed: its time is at least 6 m / v_max
    assert rep["time_s"] >= 6.0 / P.vehicle(vehicle).v_max * (1 - 1e-9)


def test_a_map_and_vehicle_without_values_is_refused_with_exit_2(capsys, tmp_path):
    code = main(["plan", str(_map(tmp_path, "pioneer3at", "ice")), "--planner", "lattice", "--json"])
    out, err = capsys.readouterr()
    assert code == 2 and "no values for vehicle 'pioneer3at'" in err and json.loads(out)["status"] == "bad_input"
    # --vehicle replaces the map's vehicle for its terrains too
    code = main(["plan", str(_map(tmp_path, "pioneer3at", "ice")), "--vehicle", "husky-a200", "--planner", "lattice", "--json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["status"] == "ok"
    code = main(["steady", "--vehicle", "husky-a200", "--terrain", "vinyl", "--speed", "0.4", "--radius", "2"])
    assert code == 2 and "vinyl.toml: terrain 'vinyl' has no values for vehicle 'husky-a200'" in capsys.readouterr().err
