"""The world the robot plans in: terrain maps (TOML), their rasters for the planner, and world layers (occupancy grids, images, GeoTIFF elevation and terrain classes)."""
