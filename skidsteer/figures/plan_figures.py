"""The figure of `skidsteer plan`: the routes on their map, coloured by each motor's power."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from skidsteer.figures.plots import savefig, use_agg


def plot_routes(tmap: Any, results: Sequence[Any], path: str | Path) -> str:
    """The routes found, one panel each, on the map: terrains, elevation contours,
    obstacles and no-go zones, and each motor's power along its track.

    Parameters
    ----------
    tmap : TerrainMap
        The map.
    results : sequence of PlanResult
        The plans (those without a route are left out).
    path : str or Path
        The PNG file to write.

    Returns
    -------
    str
        The file written.
    """
    use_agg()
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    ok = [r for r in results if r.ok]
    fig, axes = plt.subplots(1, len(ok), figsize=(6.5 * len(ok) + 1.5, 5.6), squeeze=False)
    cmap = plt.get_cmap("Pastel2")
    lc = None
    walls = False
    for ax, r in zip(axes[0], ok):
        walls = _draw_map(ax, tmap, cmap) or walls
        lc = _draw_route(ax, r, tmap)
    if lc is not None:
        fig.colorbar(lc, ax=list(axes[0]), label="motor power [W] (left/right tracks)", shrink=0.8)
    # one key for the terrains (colours of the map) and the markers, outside the data
    handles = [Patch(color=cmap(k / 7.0), alpha=0.8, label=t.name) for k, t in enumerate(tmap.terrains)]
    if walls:
        handles.append(Patch(color="0.45", label="occupied or unknown (occupancy map)"))
    handles += axes[0][0].get_legend_handles_labels()[0] if ok else []
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 8), fontsize=8, frameon=False)
    fig.suptitle(f"{tmap.name}: {tmap.description}" if getattr(tmap, "description", "") else tmap.name, fontsize=9)
    return savefig(fig, path)


def _draw_map(ax: Any, tmap: Any, cmap: Any) -> bool:
    """The map in one panel: its terrains, elevation contours, obstacles and no-go zones;
    True when it drew a raster's occupied cells (an occupancy map's walls)."""
    import numpy as np

    x0, y0, x1, y1 = tmap.bounds
    X, Y = np.meshgrid(np.linspace(x0, x1, 200), np.linspace(y0, y1, 150))
    ax.imshow(tmap.terrain_index(X, Y), origin="lower", extent=(x0, x1, y0, y1), cmap=cmap, vmin=0, vmax=7, alpha=0.8)
    if tmap.has_elevation:
        Z = tmap.elevation(X, Y)
        lo, hi = float(np.min(Z)), float(np.max(Z))
        if hi - lo > 1e-6:  # levels strictly between the lowest and highest ground: no loops at a flat base
            cs = ax.contour(X, Y, Z, levels=np.linspace(lo, hi, 10)[1:-1], colors="0.5", linewidths=0.6)
            ax.clabel(cs, fontsize=6, fmt="%.1f m")
    walls = False
    for shapes, colour, alpha, default in ((tmap.obstacles, "0.3", 1.0, "obstacle"), (tmap.nogo, "tab:blue", 0.5, "no-go")):
        for s in shapes:
            o = s.outline()
            if len(o) == 0 and hasattr(s, "contains"):  # a raster (map_server walls and unknown cells): its cells
                GX, GY = np.meshgrid(np.linspace(x0, x1, 600), np.linspace(y0, y1, 450))
                cells = np.ma.masked_where(~np.asarray(s.contains(GX, GY), bool), np.ones(GX.shape))
                ax.imshow(cells, origin="lower", extent=(x0, x1, y0, y1), cmap="Greys", vmin=0, vmax=1.4, alpha=0.9,
                          interpolation="nearest")
                walls = True
                continue
            if len(o) == 0:
                continue
            ax.fill(o[:, 0], o[:, 1], color=colour, alpha=alpha)
            ax.annotate(s.label or default, (float(np.mean(o[:, 0])), float(np.max(o[:, 1]))), xytext=(0, 2),
                        textcoords="offset points", ha="center", va="bottom", fontsize=7)
    return walls


def _draw_route(ax: Any, r: Any, tmap: Any) -> Any:
    """One plan in its panel: each motor's power along its track (offset to its side), the
    turns in place with their angles, start and goal; returns the power's line collection."""
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.collections import LineCollection

    ex = r.exact
    lc = None
    # each motor's track on its own side: (nx, ny) is the unit normal to the left of travel
    for off, power in ((0.12, ex.left.P), (-0.12, ex.right.P)):
        nx, ny = -np.sin(ex.heading), np.cos(ex.heading)
        q = np.column_stack([ex.x + off * nx, ex.y + off * ny])
        lc = LineCollection(np.stack([q[:-1], q[1:]], axis=1), cmap="inferno", norm=plt.Normalize(-10, r.limits.get("P_max", 51.0)))
        lc.set_array(power[:-1])
        lc.set_linewidth(2.5)
        ax.add_collection(lc)
    tips = [sg for sg in getattr(r, "segments", ()) if sg.kind == "turn-in-place"]
    if tips:
        ax.plot([sg.start[0] for sg in tips], [sg.start[1] for sg in tips], "o", mfc="none", mec="tab:cyan", mew=1.8, ms=11,
                label="turn in place")
        spots: dict[tuple[float, float], list[float]] = {}  # back-to-back turns at one spot: one label
        for sg in tips:
            spots.setdefault((round(sg.start[0], 3), round(sg.start[1], 3)), []).append(np.degrees(sg.angle_rad))
        for (px, py), angles in spots.items():
            ax.annotate(" ".join(f"{a:+.0f}" for a in angles) + " deg", (px, py), xytext=(6, -10), textcoords="offset points",
                        fontsize=6, color="tab:cyan")
    ax.plot(*r.start[:2], "go", label="start")
    ax.plot(*r.goal[:2], "r*", ms=12, label="goal")
    ax.set_title(f"{r.objective}: {ex.energy_j:.0f} J, {ex.time_s:.1f} s, {ex.length_m:.1f} m", fontsize=10)
    x0, y0, x1, y1 = tmap.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.ticklabel_format(useOffset=False, style="plain")  # eastings as 500010, not +5e5 offsets
    crs = getattr(tmap, "crs", None)
    ax.set_xlabel(f"x [m] ({crs} easting)" if crs else "x [m]")
    ax.set_ylabel(f"y [m] ({crs} northing)" if crs else "y [m]")
    return lc

__all__ = ["plot_routes"]
