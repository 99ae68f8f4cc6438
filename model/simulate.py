"""Closed-loop simulation of the skid-steered vehicle: commanded (v, radius) over time ->
per-side PI(D) wheel-speed loops on the drive voltage, saturated by the drive's voltage and
power limits -> the motors (quasi-static electrics, eqs 27, 36) -> the dynamics (eq 26) ->
wheel speeds, currents, voltages and pose (eq 3).

Model of one step (fixed step ``dt``, 1 kHz by default like the chapter's controller):

* controller: ``U = kp e + ki integral(e) + kd de/dt`` per side, ``e = omega_cmd - omega``,
  computed from the state at the start of the step and held over it (a sampled controller);
  anti-windup by conditional integration (the integral stops while the output is clipped
  and the error would push it further);
* drive: ``|U| <= U_max`` and ``U i <= P_max``; with ``i = (U - E)/R_e`` the admissible
  voltages are ``(E - sqrt(E^2 + 4 R_e P_max))/2 <= U <= (E + sqrt(E^2 + 4 R_e P_max))/2``;
  effects that change what the drive sees (``electrical`` hooks) are handled by solving for
  the motor torque whose reported voltage equals the drive's output (the hooks are affine
  in the torque between kinks; evaluated at two torques per step);
* motor torque ``tau = K_T gear eta i`` (eq 36) at the wheel;
* mechanics: ``M domega = tau - tau_Res - dtau_effects`` with the sliding friction from a
  per-patch table over the direction of the wheel-speed vector (exact in structure, see
  ``skidsteer.model.fastpath``), integrated by a linearly implicit Euler step in the
  friction (the friction torque is rate-independent, so its stiffness grows as 1/|omega|
  near rest);
* static friction: a wheel at rest stays at rest while the torque needed to hold it is below
  its breakaway (rolling-resistance) torque, and a wheel whose speed would change sign in a
  step stops at zero first (Karnopp's stick-slip treatment; no regularisation of sign);
* pose: exact integration of eq (3) over each step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import InputError
from .fileio import atomic_write
from .kinematics import commanded_wheel_speeds
from .params import Terrain, Vehicle
from .power import MotorState, back_emf, mechanical_power
from .programs import Program
from .robot import DriveModel
from .simulate_control import Controller
from .simulate_loop import RECORD, Run, integrate
from .simulate_plant import plant
from .status import SimStatus


# ---------------------------------------------------------------------------------------
# Configuration


@dataclass(frozen=True)
class Ground:
    """Ground height ``h(x, y)`` [m]: a Gaussian hill plus a planar ramp.

    Attributes
    ----------
    hill_height : float
        Height of the hill's top [m] (0: no hill).
    hill_x, hill_y : float
        Position of the hill's top [m].
    hill_sigma : float
        Width (standard deviation) of the hill [m].
    ramp_x, ramp_y : float
        Slope of the ramp, ``dh/dx`` and ``dh/dy`` [1].
    """

    hill_height: float = 0.0
    hill_x: float = 0.0
    hill_y: float = 3.0
    hill_sigma: float = 2.0
    ramp_x: float = 0.0
    ramp_y: float = 0.0

    @property
    def flat(self) -> bool:
        """True when the ground is level everywhere (no hill, no ramp)."""
        return self.hill_height == 0.0 and self.ramp_x == 0.0 and self.ramp_y == 0.0

    def pitch(self, x: float, y: float, heading: float) -> float:
        """The grade along the heading, ``atan(grad h . (cos heading, sin heading))``.

        Parameters
        ----------
        x, y : float
            Position [m].
        heading : float
            Heading [rad].

        Returns
        -------
        float
            Pitch [rad], nose-up positive.
        """
        if self.flat:
            return 0.0
        dx, dy = x - self.hill_x, y - self.hill_y
        s2 = self.hill_sigma**2
        g = self.hill_height * math.exp(-(dx * dx + dy * dy) / (2 * s2))
        gx = -g * dx / s2 + self.ramp_x
        gy = -g * dy / s2 + self.ramp_y
        return math.atan(gx * math.cos(heading) + gy * math.sin(heading))


#: the hilly ground used when the ``grade`` effect is switched on without a ground of its own
HILLY = Ground(hill_height=0.4, hill_x=1.5, hill_y=2.0, hill_sigma=2.0, ramp_x=0.04, ramp_y=0.02)


# ---------------------------------------------------------------------------------------
# Result


@dataclass(frozen=True)
class SimResult:
    """A closed-loop run sampled at the log rate.

    Every array has shape (N,), one entry per log row, in SI units; per side ``_l`` is the
    left and ``_r`` the right one (``left`` / ``right`` give them as ``power.MotorState``).

    Attributes
    ----------
    status : SimStatus
        ``"ok"``, or ``"diverged"`` when the state stopped being finite (the arrays then end
        at the last finite row; ``messages`` says when).
    t : ndarray (N,)
        Time [s] from 0.
    cmd_v, cmd_radius : ndarray (N,)
        The program's commanded speed [m/s] and turning radius [m] (``inf``: straight).
    cmd_omega_l, cmd_omega_r : ndarray (N,)
        Commanded wheel speeds [rad/s].
    omega_l, omega_r : ndarray (N,)
        Wheel speeds [rad/s].
    domega_l, domega_r : ndarray (N,)
        Wheel accelerations [rad/s^2].
    tau_l, tau_r : ndarray (N,)
        Motor torque at the wheel [N m].
    i_l, i_r, u_l, u_r : ndarray (N,)
        Current [A] and voltage [V] as the drive reports them (after any effect's
        ``electrical`` hook).
    P_l, P_r : ndarray (N,)
        Power the drive supplies, ``u i`` [W].
    x, y : ndarray (N,)
        Position [m].
    heading : ndarray (N,)
        Heading [rad], unwrapped.
    pitch : ndarray (N,)
        Grade along the heading [rad], nose-up positive.
    sat_l, sat_r : ndarray (N,) of bool
        True where that side's drive was at its voltage or power limit.
    sat_power_l, sat_power_r, sat_voltage_l, sat_voltage_r : ndarray (N,) of bool
        Which of the two limits held.
    energy : dict of float
        Step-rate integrals over the run [J]: ``electrical``, ``mechanical``, ``copper``,
        ``motor_work``, ``resistance_work``, ``kinetic_final``.
    vehicle, terrain, program : the plant and the program run.
    effects : tuple
        Effects acting in the plant.
    values : dict of float
        Their parameters' values.
    dt : float
        Integration and control step [s].
    messages : tuple of str
        Warnings (divergence).
    """

    status: SimStatus
    t: np.ndarray
    cmd_v: np.ndarray
    cmd_radius: np.ndarray
    cmd_omega_l: np.ndarray
    cmd_omega_r: np.ndarray
    omega_l: np.ndarray
    omega_r: np.ndarray
    domega_l: np.ndarray
    domega_r: np.ndarray
    tau_l: np.ndarray
    tau_r: np.ndarray
    i_l: np.ndarray
    i_r: np.ndarray
    u_l: np.ndarray
    u_r: np.ndarray
    P_l: np.ndarray
    P_r: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    pitch: np.ndarray
    sat_l: np.ndarray
    sat_r: np.ndarray
    sat_power_l: np.ndarray
    sat_power_r: np.ndarray
    sat_voltage_l: np.ndarray
    sat_voltage_r: np.ndarray
    energy: dict = field(default_factory=dict)
    vehicle: Vehicle | None = field(default=None, repr=False)
    terrain: Terrain | None = field(default=None, repr=False)
    program: Program | None = field(default=None, repr=False)
    effects: tuple = field(default=(), repr=False)
    values: dict = field(default_factory=dict, repr=False)
    dt: float = 1e-3
    messages: tuple = ()

    def side(self, which: str) -> MotorState:
        """One side's electrical state as a ``power.MotorState``.

        Parameters
        ----------
        which : {"l", "r"}
            Left or right.

        Returns
        -------
        MotorState
            Arrays (N,): ``tau``, ``omega``, ``i``, ``U`` and ``P = U i`` as simulated (what
            the drive reports), the back-EMF ``E`` and the mechanical part ``P_m = tau omega /
            eta`` from ``power``; ``P_e = P - P_m`` is the rest (copper losses, and what
            effects add). ``E`` and ``P_m`` are NaN without a vehicle.
        """
        if which not in ("l", "r"):
            raise InputError(f"side {which!r} must be 'l' or 'r'", param="which")
        tau, omega = getattr(self, f"tau_{which}"), getattr(self, f"omega_{which}")
        P = getattr(self, f"P_{which}")
        if self.vehicle is None:
            E = P_m = np.full_like(omega, np.nan)
        else:
            E, P_m = back_emf(omega, self.vehicle), mechanical_power(tau, omega, self.vehicle)
        return MotorState(tau=tau, omega=omega, i=getattr(self, f"i_{which}"), U=getattr(self, f"u_{which}"), E=E, P=P, P_m=P_m, P_e=P - P_m)

    @property
    def left(self) -> MotorState:
        """The left side as a ``MotorState`` (see ``side``)."""
        return self.side("l")

    @property
    def right(self) -> MotorState:
        """The right side as a ``MotorState`` (see ``side``)."""
        return self.side("r")

    def summary(self) -> dict[str, Any]:
        """The run in numbers, for reports (the ``summary`` of ``simulate --json``).

        Returns
        -------
        dict
            ``status``, ``duration_s``, ``samples``, ``rate_hz``, ``step_s``, the fractions
            of time at a limit, per-side power statistics [W], ``distance_m``, ``energy_J``
            and ``messages``.
        """

        def stats(a):
            return {"mean": float(np.mean(a)), "max": float(np.max(a)), "min": float(np.min(a))}

        return {
            "status": self.status,
            "duration_s": float(self.t[-1] - self.t[0]) if self.t.size else 0.0,
            "samples": int(self.t.size),
            "rate_hz": float(1.0 / np.median(np.diff(self.t))) if self.t.size > 1 else math.nan,
            "step_s": self.dt,
            "saturated_fraction": {"left": float(np.mean(self.sat_l)), "right": float(np.mean(self.sat_r))},
            "power_saturated_fraction": {"left": float(np.mean(self.sat_power_l)), "right": float(np.mean(self.sat_power_r))},
            "P_l": stats(self.P_l),
            "P_r": stats(self.P_r),
            "distance_m": float(np.sum(np.hypot(np.diff(self.x), np.diff(self.y)))),
            "energy_J": dict(self.energy),
            "messages": list(self.messages),
        }


# ---------------------------------------------------------------------------------------
# Setup


MAX_STEPS = 1e7  # largest run (~1 GB of step arrays; 2.8 h of simulated time at 1 kHz)


def _setup(model: DriveModel, program: Program, controller: Controller, dt: float, rate_hz: float, ground: Ground | None,
           duration: float | None, pitch_series: tuple[Any, Any] | None) -> Run:
    """Validate ``simulate``'s arguments and resolve them (see ``simulate``); ``model.values``
    are the given effect values, completed here with each parameter's default."""
    if not (dt > 0 and math.isfinite(dt)):
        raise InputError(f"step dt = {dt} must be positive", param="dt")
    n_sub = int(round(1.0 / (rate_hz * dt)))
    if n_sub < 1 or abs(n_sub * dt * rate_hz - 1.0) > 1e-9:
        raise InputError(f"log rate {rate_hz} Hz is not a whole number of {dt} s steps", param="rate_hz")
    vals: dict[str, float] = {}
    for e in model.effects:
        for k, p in e.params.items():
            vals[k] = float(p.value)
    vals.update(model.values or {})
    if ground is None:
        ground = HILLY if any(e.name == "grade" for e in model.effects) else Ground()
    T = program.duration if duration is None else float(duration)
    if not (T > 0 and math.isfinite(T)):
        raise InputError(f"duration {T} s must be positive and finite", param="duration")
    if T / dt > MAX_STEPS:  # the step arrays and log rows would not fit in memory
        raise InputError(
            f"duration {T:g} s at step {dt:g} s is {T / dt:.3g} steps (about {T / dt * 100 / 1e9:.3g} GB and "
            f"{T / dt / 6e4 / 60:.2g} h of computing); at most {MAX_STEPS:.0e}: shorten `duration` or lengthen `dt`", param="duration"
        )
    n_steps = int(round(T / dt))
    t_steps = np.arange(n_steps + 1) * dt
    v_cmd, r_cmd = program.commands(t_steps)
    vehicle = model.vehicle
    wl_cmd, wr_cmd = commanded_wheel_speeds(v_cmd, r_cmd, vehicle.r, vehicle.B)
    pitch_steps = None
    if pitch_series is not None:
        tp, pp = (np.asarray(a, float) for a in pitch_series)
        ok = np.isfinite(tp) & np.isfinite(pp)
        if not ok.any():
            raise InputError("pitch_series has no finite samples", param="pitch_series")
        pitch_steps = np.interp(t_steps, tp[ok], pp[ok]).tolist()
    return Run(model.replace(values=vals), program, controller, dt, n_sub, n_steps,
               wl_cmd.tolist(), wr_cmd.tolist(), pitch_steps, ground, plant(vehicle, model.terrain))


def _result(run: Run, rec: np.ndarray, energy: dict[str, float], messages: list[str]) -> SimResult:
    """The ``SimResult`` of a run from its log rows."""
    col = {n: np.ascontiguousarray(rec[n]) for n in RECORD.names}
    cmd_v, cmd_radius = run.program.commands(col["t"])
    return SimResult(
        status=SimStatus.DIVERGED if messages else SimStatus.OK,
        cmd_v=cmd_v, cmd_radius=cmd_radius, P_l=col["u_l"] * col["i_l"], P_r=col["u_r"] * col["i_r"], **col,
        energy=energy, vehicle=run.model.vehicle, terrain=run.model.terrain, program=run.program, effects=run.model.effects,
        values=run.model.values, dt=run.dt, messages=tuple(messages),
    )


def simulate(
    vehicle: Vehicle,
    terrain: Terrain,
    program: Program,
    *,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
    controller: Controller = Controller(),
    dt: float = 1e-3,
    rate_hz: float = 50.0,
    ground: Ground | None = None,
    duration: float | None = None,
    pitch_series: tuple[Any, Any] | None = None,
) -> SimResult:
    """Run ``program`` in closed loop (the model of the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    terrain : Terrain
        The chapter's parameters of the plant.
    program : Program
        Commanded speed and radius over time.
    effects : sequence of effects
        Effects acting in the plant (``skidsteer.model.effects``).
    values : mapping of str to float, optional
        Values of the effects' parameters (default: each parameter's ``value``, which is
        the fit's starting value; ``effects.parse_effect_specs`` gives the ``typical`` ones).
    controller : Controller
        PI(D) gains of each side's speed loop.
    dt : float
        Integration and control step [s] (1 ms: the chapter's 1 kHz controller).
    rate_hz : float
        Output (log) rate [Hz]; ``1/rate_hz`` must be a multiple of ``dt``.
    ground : Ground, optional
        Ground shape (pitch along the path); the hilly ``HILLY`` when the ``grade`` effect
        is on and no ground is given, else flat.
    duration : float, optional
        Simulated time [s] (default: the program's duration).
    pitch_series : (t, pitch) arrays, optional
        The pitch [rad] as a function of time [s] (e.g. a log's IMU pitch, linearly
        interpolated), used instead of the ground's pitch along the path. Gravity acts
        through the ``grade`` effect only, as in the one-step prediction.

    Returns
    -------
    SimResult
        The run at the log rate, arrays (N,) with ``N = duration * rate_hz + 1``.

    Raises
    ------
    InputError
        For a step, rate, duration or pitch series that cannot be run.
    """
    run = _setup(DriveModel(vehicle, terrain, tuple(effects), dict(values or {})), program, controller, dt, rate_hz, ground, duration, pitch_series)
    rec, energy, messages = integrate(run)
    return _result(run, rec, energy, messages)


# ---------------------------------------------------------------------------------------
# Writing a measurement log


@dataclass(frozen=True)
class Noise:
    """Standard deviations of white Gaussian measurement noise added to the log columns.

    Attributes
    ----------
    omega : float
        Wheel speeds [rad/s].
    i : float
        Currents [A].
    u : float
        Voltages [V].
    pitch : float
        Pitch [rad].
    """

    omega: float = 0.0
    i: float = 0.0
    u: float = 0.0
    pitch: float = 0.0

    @classmethod
    def realistic(cls) -> "Noise":
        """The noise levels of the synthetic practice logs (a robot's logger)."""
        return cls(omega=0.01, i=0.05, u=0.05, pitch=0.002)

    @classmethod
    def parse(cls, text: str | None) -> "Noise":
        """Noise levels from text.

        Parameters
        ----------
        text : str or None
            ``none`` (or empty, ``0``, None), ``realistic``, or
            ``omega=0.01,i=0.05,u=0.05,pitch=0.002`` (SI units; keys left out are 0).

        Returns
        -------
        Noise

        Raises
        ------
        InputError
            For an unknown key, a value that is not a number, negative or larger than any
            signal of a log (``NOISE_MAX``).
        """
        if text is None or str(text).strip().lower() in ("", "none", "0"):
            return cls()
        t = str(text).strip().lower()
        if t in ("realistic", "default", "practice"):
            return cls.realistic()
        kw: dict[str, float] = {}
        for tok in t.split(","):
            key, sep, val = tok.partition("=")
            key = key.strip()
            if not sep or key not in ("omega", "i", "u", "pitch"):
                raise InputError(f"noise {text!r}: expected none, realistic or omega=..,i=..,u=..,pitch=.. (got {tok!r})", param="noise")
            try:
                x = float(val)
            except ValueError:
                raise InputError(f"noise {text!r}: {val!r} is not a number", param="noise") from None
            if not (math.isfinite(x) and x >= 0):
                raise InputError(f"noise {text!r}: {key} = {val} must be >= 0", param="noise")
            if x > NOISE_MAX[key]:  # more than any sensor's noise: the log would be noise
                raise InputError(f"noise {text!r}: {key} = {val} exceeds {NOISE_MAX[key]:g} {NOISE_UNIT[key]}, larger than any signal of a log", param="noise")
            kw[key] = x
        return cls(**kw)

    def to_dict(self) -> dict[str, float]:
        """The JSON form (``simulate --json``'s ``noise``)."""
        return {"omega": self.omega, "i": self.i, "u": self.u, "pitch": self.pitch}


NOISE_MAX = {"omega": 10.0, "i": 50.0, "u": 50.0, "pitch": 0.5}  # standard deviations beyond any drive's signal
NOISE_UNIT = {"omega": "rad/s", "i": "A", "u": "V", "pitch": "rad"}

LOG_COLUMNS = ("t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch")


def log_columns(result: SimResult, noise: Noise = Noise(), seed: int = 0) -> dict[str, np.ndarray]:
    """The log's columns of a run with measurement noise added.

    Parameters
    ----------
    result : SimResult
        The run.
    noise : Noise
        Standard deviations of the white Gaussian noise added to the measured channels;
        the pose and the commands are written exactly.
    seed : int
        Seed of the noise.

    Returns
    -------
    dict of ndarray (N,)
        ``LOG_COLUMNS``, SI units (new arrays: ``result`` is not changed).
    """
    rng = np.random.default_rng(seed)
    n = result.t.size

    def noisy(a: np.ndarray, s: float) -> np.ndarray:
        return a + rng.normal(0.0, s, n) if s > 0 else a.copy()

    return {
        "t": result.t.copy(),
        "omega_l": noisy(result.omega_l, noise.omega),
        "omega_r": noisy(result.omega_r, noise.omega),
        "i_l": noisy(result.i_l, noise.i),
        "i_r": noisy(result.i_r, noise.i),
        "u_l": noisy(result.u_l, noise.u),
        "u_r": noisy(result.u_r, noise.u),
        "cmd_v": result.cmd_v.copy(),
        "cmd_radius": result.cmd_radius.copy(),
        "x": result.x.copy(),
        "y": result.y.copy(),
        "heading": result.heading.copy(),
        "pitch": noisy(result.pitch, noise.pitch),
    }


def write_simulated_log(path: Any, result: SimResult, noise: Noise = Noise(), seed: int = 0, description: str | None = None) -> dict[str, np.ndarray]:
    """Write a simulated run as a measurement log (``docs/measurement-log.md``), with noise.

    The metadata names the vehicle, terrain and rate only: which effects acted in the plant
    (and the noise) is *not* written, so the log can test ``diagnose`` blind. The file is
    written atomically (``fileio.atomic_write``). For columns of your own, use
    ``logs.write_log``.

    Parameters
    ----------
    path : str or Path
        The log file to write.
    result : SimResult
        The run.
    noise : Noise
        Standard deviations of the measurement noise added (``log_columns``).
    seed : int
        Seed of the noise.
    description : str, optional
        The ``# description:`` line (default: the program's description or name).

    Returns
    -------
    dict of ndarray (N,)
        The columns written (``LOG_COLUMNS``), SI units.
    """
    cols = log_columns(result, noise, seed)
    rate = 1.0 / float(np.median(np.diff(result.t))) if result.t.size > 1 else 0.0
    lines = [
        f"# vehicle: {result.vehicle.name if result.vehicle else ''}",
        f"# terrain: {result.terrain.name if result.terrain else ''}",
        f"# rate_hz: {rate:g}",
        "# source: skidsteer simulate (closed loop)",
        f"# description: {description if description is not None else (result.program.description or result.program.name if result.program else '')}",
        ",".join(LOG_COLUMNS),
    ]
    data = np.column_stack([cols[c] for c in LOG_COLUMNS])
    # Whole or not at all: an interrupted or concurrent run never leaves a partial log.
    with atomic_write(path) as fh:
        fh.write("\n".join(lines) + "\n")
        for row in data:
            fh.write(",".join(_fmt(v) for v in row) + "\n")
    return cols


def _fmt(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.7g}"


__all__ = ["Ground", "HILLY", "SimResult", "simulate", "Noise", "log_columns", "write_simulated_log", "LOG_COLUMNS"]
