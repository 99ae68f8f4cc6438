"""The figure of `skidsteer plan` (skidsteer/figures/plan_figures.py): one panel per route found, on
the map's terrains and obstacles; each motor's power coloured along a track on its own
side of the route (the left motor's to the left of travel); turns in place marked."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from skidsteer.figures.plan_figures import plot_routes
from skidsteer.planner.world.maps import load_map
from skidsteer.figures.plots import figure_problems


def _route(objective, ok=True):
    """A plan result's shape: a straight run along +x at y = 2 m, the left motor drawing
    more than the right, and one turn in place at its end."""
    x = np.linspace(1.0, 4.0, 7)
    ex = SimpleNamespace(x=x, y=np.full_like(x, 2.0), heading=np.zeros_like(x), left=SimpleNamespace(P=np.full_like(x, 30.0)),
                         right=SimpleNamespace(P=np.full_like(x, 5.0)), energy_j=120.0, time_s=8.0, length_m=3.0)
    turn = SimpleNamespace(kind="turn-in-place", start=(4.0, 2.0), angle_rad=np.pi / 2)
    return SimpleNamespace(ok=ok, exact=ex if ok else None, limits={"P_max": 51.0}, segments=[turn], start=(1.0, 2.0, 0.0),
                           goal=(4.0, 2.0, 0.0), objective=objective)


def test_one_readable_panel_per_route_with_each_motor_on_its_own_side(tmp_path, saved):
    tmap = load_map("lab")
    out = plot_routes(tmap, [_route("energy"), _route("time", ok=False), _route("time")], tmp_path / "plan.png")
    assert out == str(tmp_path / "plan.png") and (tmp_path / "plan.png").is_file()
    fig = saved["plan.png"]
    assert figure_problems(fig) == []
    panels = [ax for ax in fig.get_axes() if ax.get_label() != "<colorbar>"]
    assert len(panels) == 2  # the route not found has no panel
    assert panels[0].get_title() == "energy: 120 J, 8.0 s, 3.0 m"
    from matplotlib.collections import LineCollection

    tracks = [c for c in panels[0].collections if isinstance(c, LineCollection) and c.get_array() is not None and len(c.get_array()) == 6]
    assert len(tracks) == 2
    by_power = {float(np.mean(c.get_array())): np.mean([seg[:, 1].mean() for seg in c.get_segments()]) for c in tracks}
    assert by_power[30.0] > 2.0 > by_power[5.0]  # heading +x: the left motor's track is at +y
    labels = [t.get_text() for t in panels[0].texts]
    assert "+90 deg" in labels  # the turn in place and its angle


def test_a_route_on_a_projected_map_names_the_easting_and_northing(tmp_path, saved):
    tmap = load_map("lab")
    proj = SimpleNamespace(**{k: getattr(tmap, k) for k in ("bounds", "terrain_index", "has_elevation", "elevation", "obstacles", "nogo",
                                                           "terrains", "name", "description")}, crs="EPSG:32632")
    plot_routes(proj, [_route("energy")], tmp_path / "p.png")
    ax = saved["p.png"].get_axes()[0]
    assert ax.get_xlabel() == "x [m] (EPSG:32632 easting)" and ax.get_ylabel() == "y [m] (EPSG:32632 northing)"
