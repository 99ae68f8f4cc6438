"""Errors for user mistakes: one clear line naming the file, field or value."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from a user: a file, a field or a value that cannot be used.

    The command line prints ``str(error)`` on one line and exits with status 2; it never
    shows a traceback for an ``InputError``.
    """


def require_finite(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`InputError` naming ``name``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if x != x or x in (float("inf"), float("-inf")):
        raise InputError(f"{name} must be finite, got {value!r}")
    return x
