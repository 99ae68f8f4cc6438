"""A ground path from a file: a plan's JSON (``skidsteer plan --json``), the ``path`` of a
profile's JSON (re-read as it was written), a table of ``x,y[,heading]`` waypoints, or a
route file (``route.mcap``, a bag's ``nav_msgs/msg/Path``, ``route.geojson``,
``route.local.json``: ``route_read``).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from skidsteer.model.errors import InputError

from .ground_path import DEFAULT_TRANSITION_M, GroundPath
from .ground_path_plan import from_plan, json_number
from .ground_path_waypoints import from_waypoints
from .input_files import load_json, read_columns
from .route_read import is_route_file, read_route, route_ground_path
from .samples import heading_radians


def number_list(d: Mapping[str, Any], key: str, src: str) -> np.ndarray:
    """A field of a JSON object that must be a flat list of finite numbers.

    Parameters
    ----------
    d : mapping
    key : str
    src : str
        Named in errors (file and object).

    Returns
    -------
    ndarray

    Raises
    ------
    InputError
        The field is missing, not a list, or holds a value that is not a finite number.
    """
    if key not in d:
        raise InputError(f"{src}: field {key!r} is missing")
    v = d[key]
    if isinstance(v, (str, bytes, Mapping)) or not isinstance(v, (list, tuple)):
        raise InputError(f"{src}: field {key!r} must be a list of numbers, got {type(v).__name__}")
    try:
        a = np.asarray(v, float)
    except (TypeError, ValueError):
        raise InputError(f"{src}: field {key!r} must be a list of numbers") from None
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise InputError(f"{src}: field {key!r} must be a flat list of finite numbers")
    return a


def path_from_dict(d: Mapping[str, Any], src: str, terrain: str = "vinyl") -> GroundPath:
    """A path from the ``path`` object of ``skidsteer profile --json`` (``GroundPath.to_dict``).

    Parameters
    ----------
    d : mapping
    src : str
        Its source, for messages.
    terrain : str
        Terrain of zones that name none.

    Returns
    -------
    GroundPath
    """
    src = f"{src}: path"
    sk = number_list(d, "s_knots_m", src)
    kk = number_list(d, "curvature_knots_per_m", src)
    length = json_number(d.get("length_m", sk[-1] if sk.size else 0.0), f"{src}: length_m")
    zones = d.get("zones") or [{"end_m": length, "terrain": terrain, "pitch_rad": 0.0}]
    if not isinstance(zones, list) or not all(isinstance(z, Mapping) for z in zones):
        raise InputError(f"{src}: 'zones' must be a list of objects")
    ends = np.array([json_number(z.get("end_m"), f"{src}: zone end_m") for z in zones])
    pitch = np.array([json_number(z.get("pitch_rad", 0.0), f"{src}: zone pitch_rad") for z in zones])
    st = d.get("start", (0, 0, 0))
    if not isinstance(st, (list, tuple)) or len(st) != 3:
        raise InputError(f"{src}: 'start' must be [x, y, heading]")
    start = tuple(json_number(c, f"{src}: start") for c in st)
    ps = pv = None
    if isinstance(d.get("pitch_profile"), Mapping):
        ps, pv = number_list(d["pitch_profile"], "s_m", src), number_list(d["pitch_profile"], "pitch_rad", src)
    notes = d.get("notes", ())
    return GroundPath(sk, kk, ends, tuple(str(z.get("terrain", terrain)) for z in zones), pitch, start=start,  # type: ignore[arg-type]
                source=src, notes=tuple(str(n) for n in notes) if isinstance(notes, list) else (), pitch_s=ps, pitch_values=pv,
                knot_nodes=bool(d.get("knot_nodes", True)),
                stops=tuple(float(x) for x in number_list(d, "stops_m", src)) if "stops_m" in d else ())


def load_path(
    path: str | Path,
    *,
    terrain: str = "vinyl",
    pitch: float = 0.0,
    smoothing: float = 0.0,
    transition_m: float = DEFAULT_TRANSITION_M,
) -> GroundPath:
    """A path from a file.

    ``skidsteer plan --json`` output (``.json`` with ``segments``, or a ``skidsteer profile
    --json`` output, whose path is re-read), a table of ``x,y[,heading]`` waypoints (CSV
    with a header), or a route file (``route.mcap``, a bag's ``nav_msgs/msg/Path``,
    ``route.geojson``, ``route.local.json``: :mod:`skidsteer.planner.routes.route_read`).

    Parameters
    ----------
    path : str or Path
    terrain, pitch : str, float
        Terrain and grade [rad] of a waypoint path.
    smoothing : float
        Spline smoothing of waypoints [m^2] (0: through every waypoint).
    transition_m : float
        Curvature ramp between a plan's pieces [m].

    Returns
    -------
    GroundPath

    Raises
    ------
    InputError
        A missing or unreadable file, or content that is not a path.
    """
    if is_route_file(path):  # route.mcap, a bag's nav_msgs/Path, route.geojson, route.local.json
        return route_ground_path(read_route(path), terrain=terrain)
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    head = p.read_text(encoding="utf-8", errors="replace").lstrip()[:1]
    if p.suffix.lower() == ".json" or head in ("{", "["):
        data = load_json(p)
        if isinstance(data, Mapping) and isinstance(data.get("plan"), Mapping) and "segments" not in data:
            data = data["plan"]
        if isinstance(data, Mapping) and "segments" in data:
            return from_plan(data, source=str(p), transition_m=transition_m)
        if isinstance(data, Mapping) and isinstance(data.get("path"), Mapping):
            return path_from_dict(data["path"], str(p), terrain)
        raise InputError(f"{p}: JSON without 'segments' (expected `skidsteer plan --json` output)")
    cols = read_columns(p, ["x", "y"], ["heading"])
    if cols["x"].size == 0:
        raise InputError(f"{p}: no waypoints (header only)")
    heading, note = cols.get("heading"), None
    if heading is not None and np.all(np.isfinite(heading)):
        # a heading column in degrees, told by the course
        heading, note = heading_radians(heading, cols["x"], cols["y"], source=str(p))
    path = from_waypoints(cols["x"], cols["y"], heading, terrain=terrain, pitch=pitch, smoothing=smoothing, source=str(p))
    return replace(path, notes=tuple(path.notes) + (note,)) if note else path


__all__ = ["number_list", "path_from_dict", "load_path"]
