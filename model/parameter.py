"""A first-class parameter: value, unit, bounds, free or fixed, source and standard error,
the form every file, fit and report handles the chapter's symbols and the effects'
parameters in."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Parameter:
    """One physical parameter as a user sees it.

    Attributes
    ----------
    name : str
        The chapter's symbol (``mu``, ``K``, ...).
    value : float
        Value in SI ``unit``.
    unit : str
    min, max : float
        Bounds used by fitting (``-inf``/``inf`` when open).
    vary : bool
        Free in a fit (True) or fixed (False).
    source : str
        Where the value comes from (publication, measurement, fit).
    stderr : float or None
        Standard error after a fit.
    """

    name: str
    value: float
    unit: str = ""
    min: float = -math.inf
    max: float = math.inf
    vary: bool = False
    source: str = ""
    stderr: float | None = None
    description: str = ""

    def at_bound(self, rtol: float = 1e-6) -> bool:
        """Whether the value lies within ``rtol`` (relative, at least absolute ``rtol``) of a finite bound.

        Parameters
        ----------
        rtol : float
            Tolerance relative to ``max(|value|, 1)``.

        Returns
        -------
        bool
        """
        span = max(abs(self.value), 1.0) * rtol
        return (math.isfinite(self.min) and self.value - self.min <= span) or (
            math.isfinite(self.max) and self.max - self.value <= span
        )

    def to_dict(self) -> dict[str, Any]:
        """Value, unit, source, and the finite bounds and stderr, as a JSON-ready dict."""
        d = {"value": self.value, "unit": self.unit, "source": self.source}
        if math.isfinite(self.min):
            d["min"] = self.min
        if math.isfinite(self.max):
            d["max"] = self.max
        if self.stderr is not None:
            d["stderr"] = self.stderr
        return d


__all__ = ["Parameter"]
