"""Errors of the library: one base class, and one clear line for a user's mistake.

Every error the library raises on purpose derives from :class:`SkidsteerError`; a user's
mistake (a file, a field or a value that cannot be used) is an :class:`InputError`, which the
command line prints on one line and turns into exit status 2, never a traceback.
"""

from __future__ import annotations


class SkidsteerError(Exception):
    """Base class of every error the library raises on purpose."""


class InputError(SkidsteerError, ValueError):
    """Bad input from a user: a file, a field or a value that cannot be used.

    Parameters
    ----------
    message : str
        One line naming the file, field or value, and what was expected.
    param : str, optional
        The name of the library parameter at fault (``"time_limit_s"``, ``"radii_m"``, ...).
        The command line maps it to the flag that sets it, so a library message does not
        need to know about flags. Also a ``ValueError``, so ``except ValueError`` in a
        caller's code keeps working.
    """

    def __init__(self, message: str = "", *, param: str | None = None) -> None:
        super().__init__(message)
        self.param = param


class SolverError(SkidsteerError, RuntimeError):
    """A numerical back end (Ipopt, OMPL, a least-squares solver) failed.

    The failure is not the user's input: it is reported as a status where a result object
    exists, raised otherwise.
    """


def require_finite(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`InputError` naming ``name``.

    Parameters
    ----------
    name : str
        What the value is, as the user knows it (a field, a flag, a parameter).
    value : float-like
        The value to check.

    Returns
    -------
    float
        ``value`` as a finite float.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}", param=name) from None
    if x != x or x in (float("inf"), float("-inf")):
        raise InputError(f"{name} must be finite, got {value!r}", param=name)
    return x


__all__ = ["SkidsteerError", "InputError", "SolverError", "require_finite"]
