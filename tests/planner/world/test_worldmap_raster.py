"""A raster read by window: only the cells under the planning area."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rasterio")

from skidsteer.planner.world.worldmap_raster import read_raster_window


def test_window_reads_only_the_planning_area(tmp_path):
    import rasterio
    from rasterio.transform import Affine



    z = np.arange(200 * 300, dtype=np.float32).reshape(200, 300)
    with rasterio.open(tmp_path / "big.tif", "w", driver="GTiff", width=300, height=200, count=1, dtype="float32",
                       transform=Affine(2.0, 0.0, 100.0, 0.0, -2.0, 600.0), tiled=True, blockxsize=64, blockysize=64) as ds:
        ds.write(z, 1)
    rw = read_raster_window(tmp_path / "big.tif", (200.0, 300.0, 240.0, 320.0))
    assert rw.values.shape[0] <= 12 + 2 and rw.values.shape[1] <= 20 + 2 and rw.shape_full == (200, 300)
    # the cell whose centre is (221, 311): column (221 - 100) / 2 = 60, row (600 - 311) / 2 = 144
    i = int((221 - rw.x0) / rw.res_m)
    j = int((311 - rw.y0) / rw.res_m)
    assert rw.values[j, i] == z[144, 60]
