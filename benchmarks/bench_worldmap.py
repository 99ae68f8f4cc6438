"""Memory of a large elevation raster: a 4000 x 4000 cell GeoTIFF (0.5 m cells, 2 km x 2 km,
float32, tiled) under a 60 m x 40 m planning area is read by window, not whole.

Each case runs in a fresh process and reports the peak of Python/numpy allocations
(``tracemalloc``) and the process's peak resident set (``resource.getrusage``, which also
counts GDAL's block cache), for

- ``window``: ``load_map`` of a map TOML with ``bounds_m`` of the planning area, then a plan
  on it (few iterations);
- ``whole``: the same raster with ``bounds_m`` of the whole raster (what reading it whole
  costs), load only.

and prints the ratios whole / window. Usage: python benchmarks/bench_worldmap.py [--json]
[--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

N = 4000
RES = 0.5
ROOT = Path(__file__).resolve().parents[1]

CHILD = r'''
import json, resource, sys, time, tracemalloc
sys.path.insert(0, {root!r})
tracemalloc.start()
t0 = time.perf_counter()
from skidsteer.planner.world.maps import load_map
m = load_map({toml!r})
load_s = time.perf_counter() - t0
cur, peak = tracemalloc.get_traced_memory()
out = {{"load_s": load_s, "tracemalloc_peak_mb": peak / 2**20, "grid_cells": list(m.grid.z_m.shape)}}
if {plan!r}:
    from skidsteer.model.params import vehicle
    from skidsteer.planner.search.plan import solve
    t1 = time.perf_counter()
    r = solve(m, vehicle("pioneer3at"), "energy", time_s=20, iterations=600, seed=1)
    out.update(plan_status=r.status, plan_s=time.perf_counter() - t1, energy_j=r.exact.energy_j if r.ok else None)
    out["tracemalloc_peak_with_plan_mb"] = tracemalloc.get_traced_memory()[1] / 2**20
out["maxrss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
'''

MAP = '''name = "{name}"
vehicle = "pioneer3at"
bounds_m = {bounds}
robot_radius_m = 0.3
default_terrain = "asphalt"
radii_m = [1.0, 2.0]
start = {{ x = {sx}, y = {sy}, heading_deg = 0 }}
goal  = {{ x = {gx}, y = {gy}, heading_deg = 0 }}
elevation = "dem.tif"
'''


def write_dem(path: Path) -> None:
    """Gentle rolling terrain, written tile by tile (the writer never holds it whole)."""
    import numpy as np
    import rasterio
    from rasterio.transform import Affine
    from rasterio.windows import Window

    with rasterio.open(path, "w", driver="GTiff", width=N, height=N, count=1, dtype="float32", tiled=True,
                       blockxsize=256, blockysize=256, transform=Affine(RES, 0, 0.0, 0, -RES, N * RES), crs="EPSG:32618") as ds:
        for r0 in range(0, N, 500):
            rows = np.arange(r0, r0 + 500)
            y = (N - rows - 0.5) * RES
            x = (np.arange(N) + 0.5) * RES
            X, Y = np.meshgrid(x, y)
            z = (0.8 * np.sin(X / 17.0) * np.cos(Y / 23.0) + 0.002 * X).astype(np.float32)
            ds.write(z, 1, window=Window(0, r0, N, 500))


def run_case(d: Path, name: str, bounds: list[float], plan: bool) -> dict:
    x0, y0, x1, y1 = bounds
    toml = d / f"{name}.toml"
    toml.write_text(MAP.format(name=name, bounds=bounds, sx=x0 + 3, sy=(y0 + y1) / 2, gx=x0 + 3 + min(50.0, x1 - x0 - 6), gy=(y0 + y1) / 2))
    code = CHILD.format(root=str(ROOT), toml=str(toml), plan=plan)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900)
    if res.returncode != 0:
        raise SystemExit(f"{name}: {res.stderr.strip().splitlines()[-1] if res.stderr.strip() else res.returncode}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--keep", default=None, help="keep the raster and maps in this folder")
    a = ap.parse_args()
    tmp = tempfile.TemporaryDirectory(prefix="bench-worldmap-") if not a.keep else None
    d = Path(a.keep or tmp.name)
    d.mkdir(parents=True, exist_ok=True)
    print(f"writing a {N} x {N} float32 GeoTIFF ({N * N * 4 / 2**20:.0f} MiB of heights) ...", file=sys.stderr)
    write_dem(d / "dem.tif")
    print("window case (60 m x 40 m) with a plan ...", file=sys.stderr)
    win = run_case(d, "window", [1000.0, 1000.0, 1060.0, 1040.0], plan=True)
    print("whole-raster case (load only) ...", file=sys.stderr)
    whole = run_case(d, "whole", [0.0, 0.0, N * RES, N * RES], plan=False)
    rep = {"raster_cells": [N, N], "cell_m": RES, "window": win, "whole": whole,
           "ratio_tracemalloc_whole_over_window": whole["tracemalloc_peak_mb"] / win["tracemalloc_peak_mb"],
           "ratio_maxrss_whole_over_window": whole["maxrss_mb"] / win["maxrss_mb"]}
    if a.json:
        print(json.dumps(rep, indent=2))
    else:
        print(f"{N} x {N} cells of {RES} m; planning area 60 m x 40 m")
        for k in ("window", "whole"):
            r = rep[k]
            print(f"  {k:6s}: grid read {r['grid_cells']}, load {r['load_s']:.2f} s, tracemalloc peak {r['tracemalloc_peak_mb']:.1f} MiB, max RSS {r['maxrss_mb']:.0f} MiB"
                  + (f"; plan {r['plan_status']} in {r['plan_s']:.1f} s ({r['energy_j']:.0f} J), peak with plan {r['tracemalloc_peak_with_plan_mb']:.1f} MiB" if "plan_status" in r else ""))
        print(f"  whole / window: tracemalloc {rep['ratio_tracemalloc_whole_over_window']:.0f} x, max RSS {rep['ratio_maxrss_whole_over_window']:.1f} x")
    if tmp:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
