"""The measurement log's columns and units (``docs/measurement-log.md``), and the record of
what the reader did to a log (``Repair``): shared by the CSV reader (``logs``), its rules
(``log_rows``, ``log_units``, ``log_currents``) and the bag converter (``bags``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

REQUIRED = ("t", "omega_l", "omega_r", "i_l", "i_r")
NUMERIC = REQUIRED + ("u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch", "roll")
LABELS = ("terrain",)
UNITS = {
    "t": "s", "omega_l": "rad/s", "omega_r": "rad/s", "i_l": "A", "i_r": "A", "u_l": "V", "u_r": "V",
    "cmd_v": "m/s", "cmd_radius": "m", "x": "m", "y": "m", "heading": "rad", "pitch": "rad", "roll": "rad",
}
GAP_FACTOR = 2.5  # a step longer than this many median steps splits the log


@dataclass(frozen=True)
class Repair:
    """One thing the reader did to the data (or noticed), for the report.

    Attributes
    ----------
    rule : str
        ``"repeated-time"``, ``"nan-rows"``, ``"nan-cells"``, ``"gap"``, ``"degrees"``,
        ``"rpm"``, ``"current-sign"``, ``"note"``.
    column : str or None
    count : int
        Rows (samples) affected.
    action : str
        ``"dropped"``, ``"converted"``, ``"flipped"``, ``"excluded"``, ``"split"``, ``"noted"``.
    detail : str
        One line for people.
    ranges : tuple of (float, float)
        Time ranges [s] affected (first and last affected sample of each run).
    """

    rule: str
    column: str | None
    count: int
    action: str
    detail: str
    ranges: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (every command's ``repairs``)."""
        return {
            "rule": self.rule, "column": self.column, "count": self.count, "action": self.action,
            "detail": self.detail, "ranges": [list(r) for r in self.ranges],
        }


__all__ = ["REQUIRED", "NUMERIC", "LABELS", "UNITS", "GAP_FACTOR", "Repair"]
