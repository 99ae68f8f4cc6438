"""Pose tables for the tests of trajectory files (``check_files``, ``samples``): a circle
driven at constant speed, sampled at a rate, and a CSV writer of named columns (one place,
imported by the tests that need them; ``tests/`` is on ``sys.path`` through
``tests/conftest.py``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np


def circle(R: float, v: float, hz: float, turns: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A CCW circle of radius ``R`` [m] from the origin heading +x, driven at ``v`` [m/s] and
    sampled at ``hz`` [Hz] for ``turns`` turns: ``(t [s], x [m], y [m], heading [rad])``."""
    t = np.arange(0.0, turns * 2 * math.pi * R / v, 1.0 / hz)
    phi = v * t / R
    return t, R * np.sin(phi), R * (1 - np.cos(phi)), phi


def write_table(path: Path, cols: Mapping[str, np.ndarray], fmt: str = "{:.12g}", bom: bool = False) -> Path:
    """Write ``cols`` as a CSV table at ``path``: a header of the names, each value in
    ``fmt``, with a UTF-8 byte-order mark when ``bom``; returns ``path``."""
    names = list(cols)
    text = ",".join(names) + "\n" + "".join(",".join(fmt.format(cols[n][k]) for n in names) + "\n" for k in range(len(cols[names[0]])))
    path.write_bytes(("\ufeff" if bom else "").encode() + text.encode())
    return path
