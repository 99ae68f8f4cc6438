"""Plain values of results for reports: JSON (what ``--json`` prints and a sweep stores) and
numbers in text."""

from __future__ import annotations

import math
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


__all__ = ["jsonable", "fmt"]
