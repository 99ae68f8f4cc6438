"""Checks of numbers read from users' files and arguments: one place, one wording.

Every reader of a file (a program, a map, a ROS map's YAML, a path or plan JSON) checks its
numbers here, so a bad value is refused the same way everywhere: an :class:`InputError`
naming the file and field and the value found: ``"<name> <value> is not a number"``
(``is not a finite number``, ``is not > 0``, ``is outside [lo, hi]``).
:func:`skidsteer.model.errors.require_finite` is the same check for a library argument
(``number(value, name, text=True, param=name)`` up to its wording).
"""

from __future__ import annotations

import difflib
import math
from typing import Any, Iterable

from .errors import InputError


def number(
    value: Any,
    name: str,
    *,
    lo: float = -math.inf,
    hi: float = math.inf,
    positive: bool = False,
    finite: bool = True,
    text: bool = False,
    param: str | None = None,
) -> float:
    """``value`` as a float, or raise :class:`InputError` naming ``name``.

    Parameters
    ----------
    value : Any
        The value read (a TOML/JSON/YAML number; with ``text``, also a numeric string).
        Booleans are refused: ``true`` is not a number in a file.
    name : str
        Where the value comes from, as the user knows it: ``"maps/lab.toml: radii_m"``,
        ``"program.toml: field 'accel'"``.
    lo, hi : float
        Inclusive bounds.
    positive : bool
        Require ``value > 0``.
    finite : bool
        Refuse ``inf`` (NaN is always refused); ``False`` lets ``+-inf`` through (a
        straight radius).
    text : bool
        Accept strings that ``float`` parses (``"1.5"``, ``"inf"``).
    param : str, optional
        The library parameter at fault, passed on to :class:`InputError`.

    Returns
    -------
    float
        The checked value.

    Raises
    ------
    InputError
        Not a number, NaN, infinite (with ``finite``), not positive (with ``positive``)
        or outside ``[lo, hi]``.
    """
    if isinstance(value, bool) or not (isinstance(value, (int, float)) or (text and isinstance(value, str))):
        raise InputError(f"{name} {value!r} is not a number", param=param)
    try:
        x = float(value)
    except ValueError:
        raise InputError(f"{name} {value!r} is not a number", param=param) from None
    if math.isnan(x) or (finite and math.isinf(x)):
        raise InputError(f"{name} {value!r} is not a finite number", param=param)
    if positive and x <= 0:
        raise InputError(f"{name} {value!r} is not > 0", param=param)
    if not (lo <= x <= hi):
        raise InputError(f"{name} {value!r} is outside [{lo:g}, {hi:g}]", param=param)
    return x


def nearest(name: str, known: Iterable[str]) -> str | None:
    """The known name closest to a misspelt one (``difflib``), or None if none is close.

    Parameters
    ----------
    name : str
        The name found.
    known : iterable of str
        The valid names.

    Returns
    -------
    str or None
    """
    near = difflib.get_close_matches(str(name), list(known), n=1, cutoff=0.6)
    return near[0] if near else None


def known_keys(data: Any, known: Iterable[str], where: str) -> None:
    """Refuse a table's keys that are not in its schema, suggesting the nearest valid name.

    A misspelt key (``radus``, ``accell``) would otherwise be ignored and its default used
    silently.

    Parameters
    ----------
    data : mapping
        The parsed table.
    known : iterable of str
        Its valid keys.
    where : str
        The file and table, for the message (``"prog.toml: segments[2]"``).

    Raises
    ------
    InputError
        Naming the first unknown key, the nearest valid one and the valid ones.
    """
    known = sorted(known)
    for k in data:
        if k not in known:
            near = nearest(k, known)
            hint = f"did you mean {near!r}? " if near else ""
            raise InputError(f"{where}: unknown key {k!r}; {hint}known: {', '.join(known)}")


__all__ = ["number", "nearest", "known_keys"]
