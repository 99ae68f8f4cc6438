"""Bounded work whatever a map holds (issue 21): the local planner's grade table holds the
drivable grades only (traction and motor limits), steeper cells are no-go, so a 20 x 12
GeoTIFF DEM with a 50 m step (or heights of 1e6 m) plans under a memory cap, fast; an
image declaring 100000 x 100000 pixels and bounds of a square kilometre are refused
before anything is allocated."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
RES = 0.5  # m per cell: 20 x 12 cells = 10 m x 6 m
CLIFF_X = 7.0  # the step runs across the whole map here


def write_step_map(d: Path, step_m: float, goal=(5.0, 4.5, 90)) -> Path:
    import rasterio
    from rasterio.transform import Affine

    nx, ny = 20, 12
    z = np.zeros((ny, nx), np.float32)
    z[:, int(CLIFF_X / RES):] = step_m
    with rasterio.open(d / "dem.tif", "w", driver="GTiff", width=nx, height=ny, count=1, dtype="float32",
                       transform=Affine(RES, 0, 0, 0, -RES, ny * RES), crs="EPSG:32618") as ds:
        ds.write(z[::-1], 1)
    p = d / "step.toml"
    p.write_text('name = "step"\nvehicle = "pioneer3at"\nrobot_radius_m = 0.3\ndefault_terrain = "vinyl"\nradii_m = [0.6, 1.2]\n'
                 'elevation = "dem.tif"\nstart = { x = 1.0, y = 1.5, heading_deg = 0 }\n'
                 f"goal = {{ x = {goal[0]}, y = {goal[1]}, heading_deg = {goal[2]} }}\n")
    return p


@pytest.mark.parametrize("step_m", [50.0, 1e6])
def test_steep_dem_plans_under_a_memory_cap(tmp_path, step_m):
    """1.5 GB of address space (numpy, OMPL and CasADi loaded take ~1 GB of it): the old
    table (2 tan(89.9 deg) / 0.0005 grade rows) needed tens of GB and was killed."""
    m = write_step_map(tmp_path, step_m)
    cap = 1536 * 2**20
    code = ("import resource, runpy, sys; resource.setrlimit(resource.RLIMIT_AS, (%d, %d)); "
            "sys.argv = ['skidsteer', 'plan', %r, '--time', '0.5', '--json']; runpy.run_module('skidsteer', run_name='__main__')") % (cap, cap, str(m))
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(ROOT)), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    rep = json.loads(p.stdout)
    route = rep["routes"][0] if "routes" in rep else rep
    assert route["status"] == "ok" and route["feasible"]
    # the route keeps to the flat side: it never climbs the step
    assert route["grade"]["climb_m"] < 0.01 and abs(route["grade"]["max_uphill_rad"]) < 0.01


def _tables(m: Path):
    from skidsteer.model import params as P
    from skidsteer.planner.search.arcs import ArcModel
    from skidsteer.planner.search.local import LocalPlanner
    from skidsteer.planner.world.maps import load_map

    tmap = load_map(m)
    return tmap, LocalPlanner(ArcModel(P.vehicle("pioneer3at"), tmap), "energy")


def test_the_grade_table_stops_at_the_traction_limit_and_steeper_rows_are_no_go(tmp_path):
    from skidsteer.planner.search.local_tables import EdgeTables

    tmap, lp = _tables(write_step_map(tmp_path, 50.0))
    tb = lp._tables
    assert tmap.max_slope > math.radians(89)  # the map itself is as steep as a map gets
    vinyl = tmap.terrains[0]
    # beyond tan p = mu + c_rr the ground cannot hold the vehicle on the slope (Coulomb
    # friction on every wheel against gravity and rolling resistance): the table ends there
    g_traction = vinyl.mu + vinyl.c_rr
    assert g_traction <= tb.g_max <= math.tan(math.atan(g_traction) + 2 * math.atan(g_traction) / (EdgeTables.N_PITCH_SCAN - 1))
    assert tb.n_grade <= EdgeTables.N_GRADE_MAX and tb.table.nbytes < 20e6
    # a sample on the cliff (grade ~ 100 along x) takes an edge row: infeasible at any speed
    blocks = tb.table.reshape(-1, tb.n_grade, 6)
    assert np.all(blocks[:, [0, -1], 1] < blocks[:, [0, -1], 0])
    # rows inside the table are the model's: straight ahead on the flat is drivable
    assert blocks[0, tb.n_grade // 2, 1] > 0.5


def test_a_mild_map_keeps_its_whole_grade_range():
    from skidsteer.model import params as P
    from skidsteer.planner.search.arcs import ArcModel
    from skidsteer.planner.search.local import LocalPlanner
    from skidsteer.planner.world.maps import load_map

    tmap = load_map("outdoor")
    tb = LocalPlanner(ArcModel(P.vehicle("pioneer3at"), tmap), "energy")._tables
    assert tb.g_max == pytest.approx(math.tan(tmap.max_slope))
    blocks = tb.table.reshape(-1, tb.n_grade, 6)
    assert np.any(blocks[:, -1, 1] >= np.maximum(blocks[:, -1, 0], 0.0))  # its steepest cells stay drivable


def test_the_steepest_drivable_grade_matches_the_exact_model():
    """Within the traction limit, the motor limits decide: a drive whose current is limited
    to 2 A can neither climb nor brake down the map's steepest grade, and its table stops
    where the exact steady model (model.feasibility) says no speed is feasible on the straight
    up or down, and reaches the grades it can drive."""
    from skidsteer.model import params as P
    from skidsteer.model import feasibility as K
    from skidsteer.planner.search.arcs import ArcModel
    from skidsteer.planner.search.local_tables import EdgeTables
    from skidsteer.planner.world.maps import load_map

    from dataclasses import replace

    weak = replace(P.vehicle("pioneer3at"), i_max=2.0)
    tmap = load_map("outdoor")
    am = ArcModel(weak, tmap)
    kap = np.array([0.0, 1 / 0.6, -1 / 0.6])
    g = EdgeTables.drivable_grade(am, kap)
    assert g < 0.9 * math.tan(tmap.max_slope)  # the weak drive cannot take the map's steepest grade
    # independent check with the exact model on each terrain: straight uphill/downhill
    def any_speed(p):
        return any(K.check_arc(weak, t, 0.05, math.inf, pitch=s * p).max_feasible_speed_mps is not None for t in tmap.terrains for s in (1, -1))

    p = math.atan(g)
    assert any_speed(p - 0.005)
    assert not any_speed(p + 0.005)


BOMB_MAP = ('name = "bomb"\nvehicle = "pioneer3at"\nrobot_radius_m = 0.3\ndefault_terrain = "vinyl"\noccupancy = "site.yaml"\n{bounds}'
            'start = {{ x = 1.0, y = 1.0, heading_deg = 0 }}\ngoal = {{ x = 3.0, y = 3.0, heading_deg = 0 }}\n')


@pytest.mark.parametrize("header,match", [(b"P5\n100000 100000\n255\n", "100000 x 100000"),  # binary: GDAL reads its header
                                          (b"P2\n100000 100000\n255\n0 0 0 0\n", "decompression bomb"),  # ASCII: Pillow's
                                          (b"P2\n12000 12000\n255\n0 0 0 0\n", "12000 x 12000")])
def test_an_image_declaring_a_huge_size_is_one_line_exit_2(capsys, tmp_path, header, match):
    from skidsteer.cli import main

    (tmp_path / "big.pgm").write_bytes(header + bytes(1000))
    (tmp_path / "site.yaml").write_text("image: big.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n")
    (tmp_path / "map.toml").write_text(BOMB_MAP.format(bounds=""))
    code = main(["plan", str(tmp_path / "map.toml"), "--time", "0.2"])
    err = capsys.readouterr().err
    assert code == 2 and match in err and "big.pgm" in err and len(err.strip().splitlines()) == 1, err


def test_bounds_too_large_for_the_planner_raster_are_refused(capsys, tmp_path):
    from skidsteer.cli import main

    (tmp_path / "map.toml").write_text(BOMB_MAP.format(bounds="bounds_m = [0, 0, 1000, 1000]\n").replace('occupancy = "site.yaml"\n', ""))
    code = main(["plan", str(tmp_path / "map.toml"), "--time", "0.2"])
    err = capsys.readouterr().err
    assert code == 2 and "bounds_m" in err and "400,000,000 cells" in err and len(err.strip().splitlines()) == 1, err


def _cut_images(d):
    """One 60 x 40 occupancy image (a wall in it) in three encodings, each cut short: a
    binary PGM missing its last 600 pixels, an ASCII PGM with 30 of its 40 rows, a PNG cut
    in half. Returns {file name: (pixels declared, pixels found)}."""
    from PIL import Image

    h, w = 40, 60
    g = np.full((h, w), 254, np.uint8)
    g[10:20, 10:20] = 0
    full = f"P5\n{w} {h}\n255\n".encode() + g.tobytes()
    (d / "cut.pgm").write_bytes(full[:-600])
    (d / "short.pgm").write_text(f"P2\n{w} {h}\n255\n" + "\n".join(" ".join(str(v) for v in row) for row in g[:30]))
    Image.fromarray(g).save(d / "whole.png")
    b = (d / "whole.png").read_bytes()
    (d / "cut.png").write_bytes(b[: len(b) // 2])
    return {"cut.pgm": "1,800 bytes", "short.pgm": "1,800 samples", "cut.png": "no IEND"}


@pytest.mark.parametrize("bounds", ["", "bounds_m = [0, 0, 3, 2]\n"])
def test_a_truncated_occupancy_image_is_refused_naming_what_is_missing(capsys, tmp_path, bounds):
    """GDAL read a cut binary PGM's missing pixels as 0 (occupied) without a word, with
    bounds_m or without: every cut image is one line naming the file, the pixels its header
    declares and what the file holds; the whole PNG still reads."""
    from skidsteer.cli import main
    from skidsteer.planner.world.worldmap_occupancy import read_occupancy

    found = _cut_images(tmp_path)
    for name, holds in found.items():
        (tmp_path / "site.yaml").write_text(f"image: {name}\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n")
        (tmp_path / "map.toml").write_text(BOMB_MAP.format(bounds=bounds))
        code = main(["plan", str(tmp_path / "map.toml"), "--time", "0.2"])
        err = capsys.readouterr().err
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert f"image {name} is truncated" in err and "60 x 40 = 2,400 pixels" in err and holds in err, err
    (tmp_path / "site.yaml").write_text("image: whole.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n")
    shape, _ = read_occupancy(tmp_path / "site.yaml", (0.0, 0.0, 3.0, 2.0) if bounds else None)
    assert shape.inside.sum() == (10 if bounds else 100)  # the wall's cells under the window
