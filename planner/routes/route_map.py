"""The map a plan, a profile or a path names, and the terrains a route may cross: one reading
of each, for ``profile``, ``check``, ``Route.from_dict`` and the route inputs alike.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

from skidsteer.model import params as P
from skidsteer.model.errors import InputError

from ..world.maps import load_map


def map_reference(data: Any) -> str | None:
    """What a plan or profile JSON names as its map.

    Its ``map_file`` (a user's TOML file, ``maps.map_file``), else its ``scenario`` (a map
    name, a TOML path or ``{"name": ...}``).

    Parameters
    ----------
    data : Any
        The JSON object.

    Returns
    -------
    str or None
        What ``load_map`` takes; None when it names no map.
    """
    if not isinstance(data, Mapping):
        return None
    ref = data.get("map_file") if isinstance(data.get("map_file"), str) else data.get("scenario")
    ref = ref.get("name") if isinstance(ref, Mapping) else ref
    return ref if isinstance(ref, str) else None


def scenario_map(name: Any, vehicle: str | None = None) -> Any:
    """The map a plan or profile names in its ``scenario``.

    Parameters
    ----------
    name : Any
        A map name, a TOML path, or ``{"name": ...}``.
    vehicle : str, optional
        The vehicle whose terrain values the map's embedded terrains take (``load_map``);
        default the map's own.

    Returns
    -------
    TerrainMap or None
        ``None`` when it names none or the map cannot be read.
    """
    name = name.get("name") if isinstance(name, Mapping) else name
    if not isinstance(name, str):
        return None
    try:
        return load_map(name, vehicle=vehicle)
    except InputError:
        return None


def map_terrains(tmap: Any) -> dict[str, P.Terrain]:
    """The terrains of a map by name.

    A plan's segments name the map's terrains, which need not be embedded terrain files.

    Parameters
    ----------
    tmap : TerrainMap or None
        The map a plan or profile comes from.

    Returns
    -------
    dict of str to Terrain
        Empty for None.
    """
    return {} if tmap is None else {t.name: t for t in tmap.terrains}


def path_scenario(arg: str) -> str | None:
    """The map a path comes from: a map name or TOML file, or the ``scenario`` a plan's JSON names.

    Parameters
    ----------
    arg : str
        A path file (plan JSON, waypoint CSV) or a map scenario name or TOML file.

    Returns
    -------
    str or None
        The map's name or file; None when ``arg`` names no map.
    """
    fs = Path(arg)
    if fs.suffix == ".json" and fs.is_file():
        try:
            data = json.loads(fs.read_text())
        except (OSError, ValueError):
            return None
        return map_reference(data)
    if arg in P.available("maps") or (fs.suffix == ".toml" and fs.is_file()):
        return arg
    return None


def route_terrains(tmap: Any, extra: Mapping[str, P.Terrain] | None = None, names: Sequence[str] = ()) -> dict[str, P.Terrain]:
    """The terrains a route may name: the map's, then ``extra``, then any other by its name.

    Parameters
    ----------
    tmap : TerrainMap, optional
    extra : mapping, optional
    names : sequence of str
        Further names, loaded as embedded terrains.

    Returns
    -------
    dict of str to Terrain
    """
    out: dict[str, P.Terrain] = dict(extra or {})
    if tmap is not None:
        out.update({t.name: t for t in tmap.terrains})
    for nm in names:
        if nm not in out:
            out[nm] = P.terrain(nm)
    return out


__all__ = ["map_reference", "scenario_map", "map_terrains", "path_scenario", "route_terrains"]
