"""Command programs for the closed-loop simulation: commanded linear speed and commanded
turning radius over time, as a planner or a joystick would send them.

A program is a list of segments (duration [s], target speed [m/s], commanded radius [m],
signed, ``inf`` straight). The speed command ramps towards each target at ``accel``
[m/s^2]; the radius switches at the start of its segment. Programs come from TOML files
(``scenarios/programs/*.toml`` by name, or a path)::

    name = "fig18"
    accel = 1.0                   # m/s^2
    segments = [
      { duration = 12.0, speed = 0.7, radius = 1.2 },
      { duration = 2.0,  speed = 0.0, radius = inf },
    ]

or are drawn at random (``[random]`` table: ``duration``, ``seed``, ``speed_min``,
``speed_max``, ``radius_min``, ``radius_max``), like the practice logs' commands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .errors import InputError
from .params import read_toml
from .validate import known_keys, number

_PROGRAM_KEYS = ("name", "description", "accel", "segments", "random")
_RANDOM_KEYS = ("duration", "seed", "speed_min", "speed_max", "radius_min", "radius_max")
_SEGMENT_KEYS = ("duration", "speed", "radius")


@dataclass(frozen=True)
class Segment:
    """One stretch of a program at constant commands.

    Attributes
    ----------
    duration : float
        [s].
    speed : float
        Target commanded linear speed [m/s] (the ramp at ``Program.accel`` leads to it).
    radius : float
        Commanded radius r_c [m], signed (CCW positive), ``inf`` straight.
    """
    duration: float  # [s]
    speed: float  # target commanded linear speed [m/s]
    radius: float  # commanded radius r_c [m], signed, inf straight


@dataclass(frozen=True)
class Program:
    """A command program (see the module docstring).

    Attributes
    ----------
    name : str
    segments : tuple of Segment
        Run in order.
    accel : float
        Ramp rate of the speed command [m/s^2].
    description : str
    """
    name: str
    segments: tuple[Segment, ...]
    accel: float = 1.0  # ramp rate of the speed command [m/s^2]
    description: str = field(default="", compare=False)

    @property
    def duration(self) -> float:
        """Total duration [s] of the segments."""
        return float(sum(s.duration for s in self.segments))

    def commands(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Commanded speed and radius at times ``t``.

        Parameters
        ----------
        t : array, shape (N,)
            Increasing times [s].

        Returns
        -------
        v : array, shape (N,)
            Commanded speed [m/s] (ramped at ``accel``).
        radius : array, shape (N,)
            Commanded radius [m].
        """
        t = np.asarray(t, float)
        starts = np.cumsum([0.0] + [s.duration for s in self.segments])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)
        radius = np.array([s.radius for s in self.segments])[idx]
        target = np.array([s.speed for s in self.segments])[idx]
        # speed ramp: integrate the rate-limited command exactly on the segment boundaries
        v = np.empty_like(t)
        v_start = np.empty(len(self.segments))
        cur = 0.0
        for k, s in enumerate(self.segments):
            v_start[k] = cur
            cur = _ramp(cur, s.speed, self.accel, s.duration)
        dt = t - starts[idx]
        v0 = v_start[idx]
        step = np.minimum(np.abs(target - v0), self.accel * dt)
        v = v0 + np.sign(target - v0) * step
        return v, radius


def _ramp(v0: float, target: float, accel: float, dt: float) -> float:
    return v0 + math.copysign(min(abs(target - v0), accel * dt), target - v0)


def random_program(
    duration: float = 90.0,
    seed: int = 0,
    speed_min: float = 0.2,
    speed_max: float = 0.6,
    radius_min: float = 0.6,
    radius_max: float = 20.0,
    accel: float = 1.0,
    name: str = "random",
) -> Program:
    """Random circles and straight runs at random speeds, starting and ending at rest.

    Circles have a log-uniform |radius| in [radius_min, radius_max], either direction; each
    stretch lasts 3-8 s.

    Parameters
    ----------
    duration : float
        [s].
    seed : int
    speed_min, speed_max : float
        [m/s].
    radius_min, radius_max : float
        Commanded radius magnitudes [m].
    accel : float
        Ramp rate of the speed command [m/s^2].
    name : str

    Returns
    -------
    Program
    """
    rng = np.random.default_rng(seed)
    segs: list[Segment] = []
    total = 0.0
    end = duration - 2.0
    while total < end:
        d = float(min(rng.uniform(3.0, 8.0), end - total))
        if d < 1.0:
            break
        v = float(np.round(rng.uniform(speed_min, speed_max), 2))
        if rng.uniform() < 0.25:
            rad = math.inf
        else:
            rad = float(np.round(math.exp(rng.uniform(math.log(radius_min), math.log(radius_max))), 2))
            rad *= 1 if rng.uniform() < 0.5 else -1
        segs.append(Segment(d, v, rad))
        total += d
    segs.append(Segment(duration - total, 0.0, math.inf))
    return Program(name, tuple(segs), accel, f"random circles and straights, seed {seed}")


def _programs_dir() -> Path:
    return Path(str(resources.files("skidsteer.scenarios").joinpath("programs")))


def available_programs() -> list[str]:
    """Names of the embedded programs.

    Returns
    -------
    list of str
        Sorted stems of ``scenarios/programs/*.toml``.
    """
    d = _programs_dir()
    return sorted(p.stem for p in d.glob("*.toml")) if d.is_dir() else []


def _num(path: Any, key: str, v: Any, lo: float = -math.inf, hi: float = math.inf, finite: bool = True) -> float:
    return number(v, f"{path}: field {key!r}", lo=lo, hi=hi, finite=finite)


def program_from_dict(data: Mapping[str, Any], where: str = "program", seed: int | None = None) -> Program:
    """A program from its TOML table (a ``segments`` list or a ``random`` table).

    Parameters
    ----------
    data : mapping
        The parsed TOML.
    where : str
        Its source, for messages and as the default name.
    seed : int, optional
        Overrides a random program's seed.

    Returns
    -------
    Program

    Raises
    ------
    InputError
        A missing or bad field, naming it.
    """
    known_keys(data, _PROGRAM_KEYS, where)
    if "random" in data and "segments" in data:
        # one would silently replace the other: the segments were dropped
        raise InputError(f"{where}: has both 'segments' and a [random] table; keep one (a program is either)")
    name = str(data.get("name", where))
    accel = _num(where, "accel", data.get("accel", 1.0), 1e-6, 100.0)
    if "random" in data:
        r = data["random"]
        if not isinstance(r, Mapping):
            raise InputError(f"{where}: field 'random' must be a table")
        known_keys(r, _RANDOM_KEYS, f"{where}: [random]")
        kw = {k: _num(where, f"random.{k}", r[k], 0.0) for k in ("duration", "speed_min", "speed_max", "radius_min", "radius_max") if k in r}
        s = seed if seed is not None else r.get("seed", 0)
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2**32:
            raise InputError(f"{where}: field 'random.seed' = {s!r} must be a whole number in [0, 2^32)")
        return random_program(seed=s, accel=accel, name=name, **kw)
    segs_raw = data.get("segments")
    if not isinstance(segs_raw, list) or not segs_raw:
        raise InputError(f"{where}: needs a non-empty 'segments' list or a [random] table")
    segs = []
    for k, s in enumerate(segs_raw):
        if not isinstance(s, Mapping):
            raise InputError(f"{where}: segments[{k}] must be a table")
        known_keys(s, _SEGMENT_KEYS, f"{where}: segments[{k}]")
        for key in ("duration", "speed"):
            if key not in s:
                raise InputError(f"{where}: segments[{k}] has no {key!r}")
        rad = s.get("radius", math.inf)
        if isinstance(rad, str) and rad.lower() in ("inf", "straight"):
            rad = math.inf
        radv = _num(where, f"segments[{k}].radius", rad, finite=False)
        if radv == 0:
            raise InputError(f"{where}: segments[{k}].radius = 0 (a point turn) is not a (v, radius) command")
        segs.append(Segment(_num(where, f"segments[{k}].duration", s["duration"], 1e-3), _num(where, f"segments[{k}].speed", s["speed"], -5.0, 5.0), radv))
    return Program(name, tuple(segs), accel, str(data.get("description", "")))


def program(name_or_path: str | Path, seed: int | None = None) -> Program:
    """An embedded program by name (``fig18``, ``straight``, ``mixed``, ...) or a TOML file.

    Parameters
    ----------
    name_or_path : str or Path
    seed : int, optional
        Overrides a random program's seed.

    Returns
    -------
    Program

    Raises
    ------
    InputError
        An unknown name, or a bad file (naming it and the field).
    """
    p = Path(name_or_path)
    if not (p.suffix == ".toml" or p.exists()):
        cand = _programs_dir() / f"{name_or_path}.toml"
        if not cand.exists():
            raise InputError(f"unknown program {str(name_or_path)!r}; known: {', '.join(available_programs())} (or a TOML file)")
        p = cand
    if not p.exists():
        raise InputError(f"{p}: no such file")

    data = read_toml(p)
    return program_from_dict(data, str(p), seed)


__all__ = ["Segment", "Program", "random_program", "program", "program_from_dict", "available_programs"]
