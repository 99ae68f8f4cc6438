"""Routes and paths as data: the route a plan returns, its legs and turns in place, ground paths, the files they are read from and written to (JSON, CSV, GeoJSON, MCAP), and timed routes."""
