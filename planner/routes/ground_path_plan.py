"""The ground path of a plan's JSON (``skidsteer plan --json``: a list of ``segments``, start
pose, length, signed radius, terrain, ...), read defensively, as hand-written plans are:
numeric strings, ``radius``/``radius_m``, a commanded radius only, ``direction`` for
reversing.

The constant-curvature pieces become one :class:`~.ground_path.GroundPath` with curvature
ramps at the junctions (:func:`~.ground_path.from_pieces`). A turn in place or a change of
direction cannot be parameterised by one arc length: such a plan is a route of runs
(``route.Route``).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.validate import number

from .ground_path import DEFAULT_TRANSITION_M, MAX_PITCH_RAD, GroundPath, from_pieces


def radius_to_curvature(value: Any, where: str) -> float:
    """The curvature [1/m] of a segment's signed radius as a plan's JSON writes it.

    Parameters
    ----------
    value : Any
        The radius [m]: a number, a numeric string, ``inf``/``straight``/None (straight) or
        0 (a point turn).
    where : str
        Named in errors (file and segment).

    Returns
    -------
    float
        ``1/r``; 0 for a straight, ``inf`` for a point turn.

    Raises
    ------
    InputError
        Not a number, or NaN.
    """
    if value is None:
        return 0.0
    if isinstance(value, str):
        low = value.strip().lower()
        if low in ("inf", "+inf", "-inf", "infinity", "straight", ""):
            return 0.0
        try:
            value = float(low)
        except ValueError:
            raise InputError(f"{where}: radius {value!r} is not a number") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: radius {value!r} is not a number")
    r = float(value)
    if math.isnan(r):
        raise InputError(f"{where}: radius is NaN")
    if math.isinf(r):
        return 0.0
    if r == 0.0:
        return math.inf  # point turn
    return 1.0 / r


def first_field(seg: Mapping[str, Any], keys: Sequence[str], default: Any = None) -> Any:
    """The value of the first of ``keys`` a segment has (the spellings a plan may use).

    Parameters
    ----------
    seg : mapping
    keys : sequence of str
        In order of preference.
    default : Any

    Returns
    -------
    Any
        ``default`` when it has none.
    """
    for k in keys:
        if k in seg:
            return seg[k]
    return default


def json_number(value: Any, where: str) -> float:
    """A number of a plan's or path's JSON, which may be written by hand: numeric strings are accepted.

    Parameters
    ----------
    value : Any
    where : str
        Named in errors.

    Returns
    -------
    float

    Raises
    ------
    InputError
        Not a number.
    """
    return number(value, where, text=True)


def is_turn_in_place(seg: Mapping[str, Any]) -> bool:
    """Whether a plan segment turns on the spot.

    ``"kind": "turn-in-place"``, or zero length with an angle: it has no arc length, so a
    profile over arc length stops there.

    Parameters
    ----------
    seg : mapping
        One segment of a plan JSON.

    Returns
    -------
    bool
    """
    kind = str(seg.get("kind", "")).lower().replace("_", "-")
    if kind in ("turn-in-place", "point-turn", "turn"):
        return True
    length = seg.get("length_m", 1.0)
    return isinstance(length, (int, float)) and length == 0 and any(k in seg for k in ("angle_rad", "angle", "turn_rad"))


def is_reverse(seg: Mapping[str, Any]) -> bool:
    """Whether a plan segment is driven backwards.

    ``direction`` reverse/-1, ``reverse`` true, or a negative ``speed_mps``.

    Parameters
    ----------
    seg : mapping
        One segment of a plan JSON.

    Returns
    -------
    bool
    """
    d = seg.get("direction")
    if isinstance(d, str) and d.lower() in ("reverse", "backward", "backwards", "-1"):
        return True
    if isinstance(d, (int, float)) and not isinstance(d, bool) and d < 0:
        return True
    if seg.get("reverse") is True:
        return True
    sp = seg.get("speed_mps")
    return isinstance(sp, (int, float)) and not isinstance(sp, bool) and sp < 0


def from_plan(data: Mapping[str, Any], *, source: str = "plan", transition_m: float = DEFAULT_TRANSITION_M) -> GroundPath:
    """A path from ``skidsteer plan --json`` output (a dict with ``segments``).

    Each segment is read defensively: length from ``length_m``/``length``; geometric radius
    from ``radius_m``/``radius`` (signed, ``inf``/null straight, 0 a point turn); if the
    segment gives only a commanded radius (``commanded_radius_m``/``radius_cmd_m``) it is
    divided by the terrain's ``alpha`` (eq 3) when that is known. A turn in place or a change
    of direction cannot be parameterised by one arc length: such a plan is refused (it is a
    route of several runs: ``route.Route``); a reversed plan is the ground track travelled
    forward (heading + pi).

    Parameters
    ----------
    data : mapping
        The plan.
    source : str
        Its name, for messages.
    transition_m : float
        Length of the curvature ramp between pieces [m].

    Returns
    -------
    GroundPath

    Raises
    ------
    InputError
        No segments, or a segment that cannot be read (naming it and the field).
    """
    segs = data.get("segments") if isinstance(data, Mapping) else None
    if not isinstance(segs, list):
        got = "" if not isinstance(data, Mapping) or "segments" not in data else f" ('segments' is {type(segs).__name__})"
        raise InputError(f"{source}: no 'segments' list{got} (expected the output of `skidsteer plan --json`)")
    if not segs:
        raise InputError(f"{source}: the plan has no segments (empty path)")
    lengths, kaps, terrs, pits, notes = [], [], [], [], []
    last_rev = False
    start = None
    default_terrain = str(data.get("terrain", "vinyl")) if isinstance(data.get("terrain", None), str) else "vinyl"
    for k, seg in enumerate(segs):
        where = f"{source}: segment {k}"
        length, kap, terrain = _piece(seg, where, default_terrain)
        if start is None:
            start = _segment_start(seg, where)
        if not math.isfinite(kap) and length > 0 and not is_turn_in_place(seg):
            raise InputError(f"{where}: radius 0 (a point turn) with length {length:g} m: a point turn has no arc length")
        if is_turn_in_place(seg) or (length == 0.0 and not math.isfinite(kap)):
            # one path over arc length cannot hold a heading change at no length: a path
            # through it would run on in the old heading (not the route the plan drew)
            raise InputError(f"{where}: a turn in place: one path over arc length cannot hold it; the plan is a route of runs "
                             "between its turns in place (`skidsteer profile PLAN.json` drives it, `route.Route.from_dict` reads it)")
        if length == 0.0:
            notes.append(f"segment {k}: zero length: left out")
            continue
        rev = is_reverse(seg)
        if lengths and rev != last_rev:
            raise InputError(f"{where}: the direction of travel changes: one path over arc length cannot hold it; the plan is a route of runs "
                             "(`skidsteer profile PLAN.json` drives it, `route.Route.from_dict` reads it)")
        last_rev = rev
        lengths.append(length)
        kaps.append(kap)
        terrs.append(terrain)
        pit = json_number(first_field(seg, ("pitch_rad", "pitch", "grade_rad"), 0.0), f"{where}: pitch")
        if abs(pit) >= MAX_PITCH_RAD:
            raise InputError(f"{where}: pitch {pit:g} rad is not a grade (|pitch| < {MAX_PITCH_RAD:g} rad)")
        pits.append(pit)
    if not lengths:
        raise InputError(f"{source}: the plan has no segment of positive length")
    start = start or (0.0, 0.0, 0.0)
    if last_rev:  # driven backwards: the same ground track in the direction of travel, its grade the other way round
        start = (start[0], start[1], start[2] + math.pi)
        pits = [-p for p in pits]
    return from_pieces(lengths, kaps, terrs, pits, start=start, transition_m=transition_m, source=source, notes=notes)


def _piece(seg: Any, where: str, default_terrain: str) -> tuple[float, float, str]:
    """A plan segment's length [m], geometric curvature [1/m] (``inf``: a point turn) and terrain name."""
    if not isinstance(seg, Mapping):
        raise InputError(f"{where}: not an object")
    length = first_field(seg, ("length_m", "length", "arc_length_m"))
    try:
        length = float(length)
    except (TypeError, ValueError):
        raise InputError(f"{where}: length {length!r} is not a number") from None
    if not math.isfinite(length) or length < 0:
        raise InputError(f"{where}: length {length} must be a finite number >= 0 m")
    terrain = seg.get("terrain", default_terrain)
    if isinstance(terrain, Mapping):
        terrain = terrain.get("name", default_terrain)
    terrain = str(terrain)
    if "radius_m" in seg or "radius" in seg:
        kap = radius_to_curvature(first_field(seg, ("radius_m", "radius")), where)
    elif "curvature_per_m" in seg or "curvature" in seg:
        kap = json_number(first_field(seg, ("curvature_per_m", "curvature")), f"{where}: curvature")
    elif "commanded_radius_m" in seg or "radius_cmd_m" in seg:  # a commanded radius only: divided by the terrain's alpha (eq 3)
        kc = radius_to_curvature(first_field(seg, ("commanded_radius_m", "radius_cmd_m")), where)
        kap = kc / P.terrain(terrain).alpha if math.isfinite(kc) else kc
    else:
        kap = 0.0
    return length, kap, terrain


def _segment_start(seg: Mapping[str, Any], where: str) -> tuple[float, float, float] | None:
    """A segment's start pose (x [m], y [m], heading [rad]) when it has one."""
    st = first_field(seg, ("start", "start_pose", "from"))
    if isinstance(st, Mapping):
        return tuple(json_number(st.get(c, 0.0), f"{where}: start {c}") for c in ("x", "y", "heading"))  # type: ignore[return-value]
    if isinstance(st, (list, tuple)) and len(st) >= 2:
        return (json_number(st[0], f"{where}: start x"), json_number(st[1], f"{where}: start y"),
                json_number(st[2], f"{where}: start heading") if len(st) > 2 else 0.0)
    return None


__all__ = ["radius_to_curvature", "first_field", "json_number", "is_turn_in_place", "is_reverse", "from_plan"]
