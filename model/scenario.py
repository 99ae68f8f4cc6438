"""The ``skidsteer simulate`` scenario: which vehicle on which terrain, the ground's shape and
the speed-loop gains, from ``VEHICLE[/TERRAIN]`` or a scenario TOML file.

A scenario file has the fields ``vehicle``, ``terrain`` (names or TOML files), ``name``,
``description``, a ``[ground]`` table (``hill_height``, ``hill_x``, ``hill_y``,
``hill_sigma``, ``ramp_x``, ``ramp_y``; see ``simulate.Ground``) and a ``[controller]``
table (``kp``, ``ki``, ``kd``). Anything else is refused, naming the file and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InputError
from .params import read_toml
from .simulate import Ground, Noise, SimResult, simulate, write_simulated_log
from .simulate_control import Controller
from .status import SimStatus

FIELDS = ("vehicle", "terrain", "ground", "controller", "name", "description")
GROUND_FIELDS = ("hill_height", "hill_x", "hill_y", "hill_sigma", "ramp_x", "ramp_y")
DEFAULT_VEHICLE, DEFAULT_TERRAIN = "pioneer3at", "vinyl"


@dataclass(frozen=True)
class Scenario:
    """What a simulation runs on.

    Attributes
    ----------
    vehicle, terrain : str
        Names or TOML files.
    ground : Ground or None
        The ground's shape (None: the caller's default).
    controller : Controller or None
        The speed-loop gains (None: the caller's default).
    """
    vehicle: str = DEFAULT_VEHICLE
    terrain: str = DEFAULT_TERRAIN
    ground: Ground | None = None
    controller: Controller | None = None


def ground_from(path: str | Path, g: Any) -> Ground:
    """The ``[ground]`` table of a scenario file as a ``Ground``.

    Parameters
    ----------
    path : str or Path
        The file (named in errors).
    g : Any
        The table's content.

    Returns
    -------
    Ground
    """
    if not isinstance(g, dict):
        raise InputError(f"{path}: [ground] must be a table")
    bad = [k for k in g if k not in GROUND_FIELDS]
    if bad:
        raise InputError(f"{path}: [ground] unknown field(s) {', '.join(bad)}; known: {', '.join(GROUND_FIELDS)}")
    vals = {}
    for k, v in g.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"{path}: [ground] {k} must be a finite number, got {v!r}")
        vals[k] = float(v)
    if vals.get("hill_sigma", 1.0) <= 0:
        raise InputError(f"{path}: [ground] hill_sigma must be positive")
    return Ground(**vals)


def read_scenario(spec: str | None) -> Scenario:
    """A scenario from ``VEHICLE[/TERRAIN]`` or a scenario TOML file.

    Parameters
    ----------
    spec : str or None
        ``pioneer3at/vinyl``, ``pioneer3at`` (default terrain), a ``.toml`` file, or None
        (the defaults, pioneer3at on vinyl).

    Returns
    -------
    Scenario
    """
    if not spec:
        return Scenario()
    path = Path(spec)
    if path.suffix != ".toml":
        vname, _, tname = str(spec).partition("/")
        return Scenario(vname, tname or DEFAULT_TERRAIN)

    data = read_toml(path)
    bad = [k for k in data if k not in FIELDS]
    if bad:
        raise InputError(f"{path}: unknown field(s) {', '.join(bad)}; a scenario has {', '.join(sorted(FIELDS))}")
    ctrl = None
    if "controller" in data:
        c = data["controller"]
        if not isinstance(c, dict) or any(k not in ("kp", "ki", "kd") for k in c):
            raise InputError(f"{path}: [controller] takes kp, ki, kd")
        ctrl = Controller(**{k: float(v) for k, v in c.items()})
    ground = ground_from(path, data["ground"]) if "ground" in data else None
    return Scenario(str(data.get("vehicle", DEFAULT_VEHICLE)), str(data.get("terrain", DEFAULT_TERRAIN)), ground, ctrl)


@dataclass(frozen=True)
class SimulatedLog:
    """A closed-loop run written as a measurement log, with what the log does not say.

    Attributes
    ----------
    result : SimResult
        The run.
    log : str
        The log written.
    vehicle, terrain : Vehicle, Terrain
        The plant.
    program : Program
        The commands.
    controller : Controller
        The speed-loop gains.
    effects : list
        The effects acting in the plant (hidden from the log).
    values : dict of str to float
        Their parameter values.
    noise : Noise
        The measurement noise added to the log.
    seed : int
        The noise's (and a random program's) seed.
    """
    result: SimResult
    log: str
    vehicle: Any
    terrain: Any
    program: Any
    controller: Controller
    effects: list[Any]
    values: dict[str, float]
    noise: Noise
    seed: int

    @property
    def status(self) -> SimStatus:
        """``ok``, or ``diverged`` (the run's messages say why)."""
        return SimStatus(self.result.status)

    def to_dict(self) -> dict[str, Any]:
        """The report of `skidsteer simulate` (without its plots)."""
        ctrl = self.controller
        return {
            "status": str(self.status), "log": self.log, "program": self.program.name,
            "vehicle": self.vehicle.name, "terrain": self.terrain.name, "controller": {"kp": ctrl.kp, "ki": ctrl.ki, "kd": ctrl.kd},
            "effects": [e.name for e in self.effects], "effect_values": {k: self.values[k] for e in self.effects for k in e.params},
            "noise": self.noise.to_dict(), "seed": self.seed, "summary": self.result.summary(),
        }


def simulate_log(out: str | Path, vehicle: Any, terrain: Any, prog: Any, *, controller: Controller, noise: Noise, seed: int = 0,
                 effects: Any = (), values: Any = None, **sim_kw: Any) -> SimulatedLog:
    """Simulate a closed-loop run and write it as a measurement log (the effects and the noise unsaid).

    The other keyword arguments ``**sim_kw`` are passed to ``simulate.simulate`` (``dt``,
    ``rate_hz``, ``ground``, ``duration``).

    Parameters
    ----------
    out : str or Path
        The log to write (whole or not at all).
    vehicle, terrain : Vehicle, Terrain
        The plant.
    prog : Program
        The command program.
    controller : Controller
        The speed-loop gains.
    noise : Noise
        Measurement noise added to the written log.
    seed : int
        Seed of the noise.
    effects : sequence of effects
        Acting in the plant.
    values : dict of str to float, optional
        The effects' parameter values.

    Returns
    -------
    SimulatedLog
        The simulation result, the path written and everything that produced it.
    """
    effects, values = list(effects), dict(values or {})
    res = simulate(vehicle, terrain, prog, effects=effects, values=values, controller=controller, **sim_kw)
    write_simulated_log(out, res, noise, seed=seed)
    return SimulatedLog(res, str(out), vehicle, terrain, prog, controller, effects, values, noise, seed)


__all__ = ["Scenario", "read_scenario", "ground_from", "FIELDS", "GROUND_FIELDS", "SimulatedLog", "simulate_log"]
