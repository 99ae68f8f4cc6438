"""Plain values of results for reports: JSON (what ``--json`` prints and a sweep stores) and
numbers in text."""

from __future__ import annotations

import math
from json.encoder import encode_basestring_ascii
from typing import Any

import numpy as np


def jsonable(x: Any) -> Any:
    """Plain JSON values: numpy scalars and arrays to Python, NaN to None, infinities to strings.

    Parameters
    ----------
    x : Any
        A result, a mapping, a sequence, a numpy array or scalar, or an object with
        ``to_dict()`` (a result object), nested in any way.

    Returns
    -------
    Any
        The same structure made of dict, list, str, int, float, bool and None only
        (``float('nan')`` -> None, ``inf`` -> ``"inf"``, ``-inf`` -> ``"-inf"``).
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        f = float(x)
        if math.isnan(f):
            return None
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return f
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if hasattr(x, "to_dict"):
        return jsonable(x.to_dict())
    return x


def json_text(x: Any, indent: int = 2) -> str:
    """The JSON text of plain values, character for character ``json.dumps(x, indent=indent, allow_nan=False)``.

    In about half the time: a list of floats (or ints, or strings), the bulk of a report's
    samples, is written in one join instead of value by value.

    Parameters
    ----------
    x : Any
        dict, list, tuple, str, int, float, bool and None, nested (``jsonable``'s output).
    indent : int
        Spaces per level.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        A NaN or an infinity (as ``allow_nan=False``).
    TypeError
        A value of another type, or a dict key that is not str, int, float, bool or None.
    """
    out: list[str] = []
    _encode(x, "\n", " " * indent, out)
    return "".join(out)


def _float_text(f: float) -> str:
    if f != f or f in (math.inf, -math.inf):
        raise ValueError("Out of range float values are not JSON compliant: " + repr(f))
    return float.__repr__(f)


def _scalar_text(x: Any) -> str | None:
    """A scalar's JSON text (json's order of checks: str, None, bools, int, float); None: not a scalar."""
    if isinstance(x, str):
        return encode_basestring_ascii(x)
    if x is None:
        return "null"
    if x is True:
        return "true"
    if x is False:
        return "false"
    if isinstance(x, int):
        return int.__repr__(x)
    if isinstance(x, float):
        return _float_text(x)
    return None


def _key_text(k: Any) -> str:
    if isinstance(k, str):
        return encode_basestring_ascii(k)
    if isinstance(k, (float, int)) or k is None:  # json writes such keys as strings of their JSON text
        return encode_basestring_ascii(_scalar_text(k))  # type: ignore[arg-type]
    raise TypeError(f"keys must be str, int, float, bool or None, not {type(k).__name__}")


#: the text of each value of a list whose values all have one of these types
_ARRAY_TEXT = {float: float.__repr__, int: int.__repr__, str: encode_basestring_ascii}


def _encode(x: Any, nl: str, step: str, out: list[str]) -> None:
    """Append ``x``'s JSON text, at the indentation ``nl`` (a newline and this level's spaces)."""
    text = _scalar_text(x)
    if text is not None:
        out.append(text)
        return
    inner = nl + step
    if isinstance(x, (list, tuple)):
        if not x:
            out.append("[]")
            return
        kinds = set(map(type, x))
        if len(kinds) == 1 and (kind := kinds.pop()) in _ARRAY_TEXT:  # the arrays of a report: one join
            if kind is float and not all(map(math.isfinite, x)):
                _float_text(next(v for v in x if not math.isfinite(v)))  # raises, as json does
            out.append("[" + inner + ("," + inner).join(map(_ARRAY_TEXT[kind], x)) + nl + "]")
            return
        out.append("[")
        for i, v in enumerate(x):
            out.append("," + inner if i else inner)
            _encode(v, inner, step, out)
        out.append(nl + "]")
    elif isinstance(x, dict):
        if not x:
            out.append("{}")
            return
        out.append("{")
        for i, (k, v) in enumerate(x.items()):
            out.append(("," + inner if i else inner) + _key_text(k) + ": ")
            _encode(v, inner, step, out)
        out.append(nl + "}")
    else:
        raise TypeError(f"Object of type {type(x).__name__} is not JSON serializable")


def fmt(x: Any, spec: str = ".1f") -> str:
    """A number for a text report: ``-`` for None, NaN and infinities.

    Parameters
    ----------
    x : float or None
        The value.
    spec : str
        A ``format`` specification (default ``.1f``).

    Returns
    -------
    str
    """
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


__all__ = ["jsonable", "json_text", "fmt"]
