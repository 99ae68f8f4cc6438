"""Design of a calibration drive: the short program that most reduces the standard errors of
the free parameters, from the Fisher information of the one-step model.

Problem
-------
The fit (``skidsteer.model.measurement.logfit``) minimises the one-step current residuals; near the
solution its covariance is ``sigma^2 (J^T J)^-1`` with ``J`` (n, k) the derivatives of the
predicted currents with respect to the ``k`` free parameters at the ``n`` predicted
samples and ``sigma`` the residual std per channel. ``J^T J / sigma^2`` is the Fisher
information; it adds over the samples, hence over the maneuvers of a drive.

Algorithm
---------
1. Candidate maneuvers (``candidates``): turns in place, tight and wide arcs at two speeds
   (each as a mirror pair, counter-clockwise then clockwise), straights at three speeds, and
   a few seconds of driving; a drive chains them without stopping.
2. All candidates are driven once in the closed-loop simulator (noise free) with the model
   to calibrate; the one-step Jacobian is computed by central differences over that log,
   and each candidate's information ``F_c`` is the sum over its time window.
   A maneuver that drives a motor to its voltage or power limit (more than 10 % of its
   samples) is not a candidate: the drive then reports a capped current.
3. Greedy D-optimal selection with repetition within the time budget: add the candidate
   with the largest gain of ``log det F`` per second of driving until no candidate fits in
   the remaining budget; ``F = sum(J_c^T J_c) / s^2`` with ``s^2`` the time-weighted mean
   residual variance of the chosen maneuvers (the fit pools one sigma).
   Each candidate's information is divided by its own one-step residual variance, from
   the same drive logged with the robot's logger noise (``simulate.Noise``) and predicted
   at the true values: the noise through the derivative filter, and the filter's lag at
   starts and stops, which make transient-heavy maneuvers worth less than they seem.
4. The designed program (the chosen candidates in order) is simulated again and its own
   Jacobian and residual level give the predicted standard errors
   ``sqrt(diag((J^T J)^-1)) sigma``: what ``fit`` will report on such a log. A maneuver
   whose residual in the designed drive (with its transitions) is larger than estimated
   gets that residual, and the selection is repeated (at most three drives; the best by
   the simulated information is kept). They are also given with correlated residuals
   (divided by the square root of the effective-sample fraction of the noise model).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..effect_api import effect_params
from ..errors import InputError
from .logs import MeasurementLog
from ..params import PARAMETER_SPEC
from .predict import one_step, prepare, split_values
from ..programs import Program, Segment, random_program
from ..robot import DriveModel
from .signals import DerivativeFilter
from ..simulate import Noise, log_columns, simulate
from ..status import DesignStatus

STOP_S = 1.5  # [s] at rest at the end of the drive
TURN_BACK_S = 2.0  # [s] straight between the counter-clockwise and the clockwise halves


@dataclass(frozen=True)
class Maneuver:
    """One candidate maneuver of a calibration drive.

    Attributes
    ----------
    label : str
        What it drives (reported in the design).
    segments : tuple of Segment
        Its driving (the counter-clockwise half of a turning maneuver).
    mirror : tuple of Segment
        The clockwise half of a turning maneuver (empty for straight driving).
    """

    label: str
    segments: tuple[Segment, ...]
    mirror: tuple[Segment, ...] = ()  # the clockwise half of a turning maneuver

    @property
    def duration(self) -> float:
        """Driving time [s] of both halves."""
        return float(sum(s.duration for s in self.segments + self.mirror))

    @property
    def tightness(self) -> float:
        """1/|radius| of its turn [1/m] (0 for straight driving): the order of a drive."""
        r = [abs(s.radius) for s in self.segments if math.isfinite(s.radius)]
        return 1.0 / min(r) if r else 0.0


def candidates(vehicle: Any, *, drive_s: float = 6.0, v_max: float | None = None, n_random: int = 12, random_seed: int = 0) -> list[Maneuver]:
    """The candidate maneuvers for a vehicle.

    Turns in place (a radius of B/20: the wheels turn opposite at 0.15 or 0.3 v_max), tight
    arcs (radius 0.5, 1 and 2 m at 0.15 and 0.3 v_max: slow, so that the inner motor stays
    within its limits), wide arcs (4 and 10 m at 0.3 and 0.6 v_max) and ``n_random`` arcs of
    a random drive (radius 0.6 to 20 m, 0.2 to 0.6 v_max), each as a mirror pair (CCW, then
    CW); straights (0.3, 0.6, 0.9 v_max) and a stop-go at v_max; ``drive_s`` seconds each. A drive chains them without
    stopping (a stop wastes the budget: standstill samples are excluded).

    Parameters
    ----------
    vehicle : Vehicle
        Its B sets the turn-in-place radius, its v_max the speeds (at most 1.5 m/s).
    drive_s : float
        Duration of each maneuver [s].
    v_max : float, optional
        Top speed to scale the maneuvers [m/s] (default: the vehicle's, at most 1.5).
    n_random : int
        Number of random arcs.
    random_seed : int
        Seed of the random arcs.

    Returns
    -------
    list of Maneuver
        The candidates: turns in place, tight and wide arcs, straights, random arcs and the
        stop-go, in that order.
    """
    vm = float(v_max if v_max is not None else min(getattr(vehicle, "v_max", 1.0) or 1.0, 1.5))
    out: list[Maneuver] = []
    r_pit = vehicle.B / 20.0
    half = drive_s / 2
    # turns come in mirror pairs (CCW then CW): both motors see both roles, and the log's
    # sides stay balanced (the reader judges the current sign on near-straight travel)
    # body speed that puts the wheels at about +-0.3 v_max: v (B / 2r - 1) = 0.3 v_max
    for wf in (0.15, 0.3):
        v = wf * vm / (vehicle.B / (2 * r_pit) - 1)
        out.append(Maneuver(f"turn in place CCW + CW, wheels at {wf * vm:.2g} m/s", (Segment(half, v, r_pit),), (Segment(half, v, -r_pit),)))
    for rad in (0.5, 1.0, 2.0, 4.0, 10.0):
        kind = "tight" if rad < 2.5 else "wide"
        for frac in ((0.15, 0.3) if rad < 2.5 else (0.3, 0.6)):
            out.append(Maneuver(f"{kind} arc r={rad:g} m CCW + CW at {frac * vm:.2g} m/s",
                                (Segment(half, frac * vm, rad),), (Segment(half, frac * vm, -rad),)))
    for frac in (0.3, 0.6, 0.9):
        out.append(Maneuver(f"straight at {frac * vm:.2g} m/s", (Segment(drive_s, frac * vm, math.inf),)))
    # arcs of a random drive (the naive calibration's kind), as mirror pairs: radii
    # log-uniform in [0.6, 20] m, speeds in [0.2, 0.6] v_max
    rng = np.random.default_rng(random_seed)
    for _ in range(n_random):
        rad = float(np.round(math.exp(rng.uniform(math.log(0.6), math.log(20.0))), 2))
        sp = float(np.round(rng.uniform(0.2, 0.6) * vm, 2))
        out.append(Maneuver(f"arc r={rad:g} m CCW + CW at {sp:g} m/s", (Segment(half, sp, rad),), (Segment(half, sp, -rad),)))
    half = drive_s / 4
    out.append(Maneuver(f"stop-go to {vm:.2g} m/s", (Segment(half, vm, math.inf), Segment(half, 0.0, math.inf), Segment(half, vm, math.inf), Segment(half, 0.0, math.inf))))
    return out


@dataclass(frozen=True)
class Design:
    """A designed calibration drive.

    Attributes
    ----------
    status : ``"ok"`` or ``"not identified"`` (the budget cannot identify every parameter).
    program : Program to ``simulate`` (and send to the robot as commands).
    chosen : labels of the maneuvers in the order driven.
    free : parameter names.
    stderr : predicted standard error of each parameter after the drive (fit's convention:
        white residuals), and ``stderr_correlated`` with the noise model's correlation.
    naive_stderr : the same for a naive drive of equal length (for comparison).
    """

    status: DesignStatus
    program: Program
    chosen: tuple[str, ...]
    free: tuple[str, ...]
    values: dict[str, float]
    stderr: dict[str, float]
    stderr_correlated: dict[str, float]
    sigma_a: float
    naive_program: Program | None = None
    naive_stderr: dict[str, float] = field(default_factory=dict)
    information_logdet: float = math.nan
    #: predicted standard errors of a fit on the calibration's logs and this drive together
    #: (the calibration's covariance as prior information); empty without one
    stderr_with_calibration: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The design for ``--json``.

        Returns
        -------
        dict
            Status, duration [s], maneuvers, free parameters, values and the predicted
            standard errors (white and correlated residuals), and the naive drive's.
        """
        return {
            "status": self.status, "duration_s": self.program.duration, "maneuvers": list(self.chosen), "free": list(self.free),
            "values": dict(self.values), "predicted_stderr": dict(self.stderr), "predicted_stderr_correlated": dict(self.stderr_correlated),
            "sigma_a": self.sigma_a, "naive": {"program": self.naive_program.name if self.naive_program else None, "predicted_stderr": dict(self.naive_stderr)},
            "information_logdet": self.information_logdet,
            "predicted_stderr_with_calibration": dict(self.stderr_with_calibration),
        }


def layout(maneuvers: Sequence[Maneuver]) -> tuple[tuple[Segment, ...], list[list[tuple[float, float]]]]:
    """The segments of a drive through ``maneuvers`` without stopping, and each maneuver's windows.

    The time windows are in [s]. The order: the counter-clockwise halves from the widest turn to the tightest, the
    straight driving, then the clockwise halves from the tightest to the widest, and a stop
    out of the widest turn (a stop out of a tight turn is a violent transient; a
    mirror-symmetric drive).

    Parameters
    ----------
    maneuvers : sequence of Maneuver
        The maneuvers to chain (a mirror pair's two halves are driven apart, as above).

    Returns
    -------
    (tuple of Segment, list of list of (float, float))
        The drive's segments, ending at rest, and each maneuver's windows [s].
    """
    idx = sorted(range(len(maneuvers)), key=lambda j: maneuvers[j].tightness)
    turning = [j for j in idx if maneuvers[j].mirror]
    rest = [j for j in idx if not maneuvers[j].mirror]
    parts = [(j, maneuvers[j].segments) for j in turning] + [(j, maneuvers[j].segments) for j in rest]
    if turning and not rest:
        # from the tightest CCW turn straight into its mirror is a violent transient: a
        # straight stretch between the two halves (no maneuver's window)
        last = maneuvers[turning[-1]].segments[-1]
        parts.append((-1, (Segment(TURN_BACK_S, last.speed, math.inf),)))
    parts += [(j, maneuvers[j].mirror) for j in reversed(turning)]
    segs: list[Segment] = []
    wins: list[list[tuple[float, float]]] = [[] for _ in maneuvers]
    t = 0.0
    for j, ss in parts:
        d = float(sum(x.duration for x in ss))
        if j >= 0:
            wins[j].append((t, t + d))
        segs += ss
        t += d
    return tuple(segs) + (Segment(STOP_S, 0.0, math.inf),), wins


def program_of(maneuvers: Sequence[Maneuver], name: str = "calibration", accel: float = 1.0) -> Program:
    """The maneuvers as one drive (``layout``), ending at rest.

    Parameters
    ----------
    maneuvers : sequence of Maneuver
        The maneuvers to chain.
    name : str
        The program's name.
    accel : float
        Ramp rate of the commanded speed [m/s^2].

    Returns
    -------
    Program
    """
    segs, _ = layout(maneuvers)
    return Program(name, segs, accel, "designed calibration drive: " + ", ".join(m.label for m in maneuvers))


def jacobian(model: DriveModel, program: Program, free: Sequence[str], rate_hz: float = 50.0, noise: Any = None,
             seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """One-step Jacobian of the currents over a noise-free simulated drive, and the fit's residual.

    The residual is the one-step residual the fit will see on the same drive logged with
    ``noise`` (``simulate.Noise``).

    Parameters
    ----------
    model : DriveModel
        The true model of the simulated drive: vehicle, terrain, the effects acting in the
        simulation and included in the one-step model, and the parameter values (chapter
        symbols and effect parameters; defaults: each effect parameter's ``value``).
    program : Program
        The command program of the drive.
    free : sequence of str (k,)
        The parameters to differentiate by (chapter symbols or effect parameters).
    rate_hz : float
        Logging rate of the simulated drive [Hz].
    noise : simulate.Noise, optional
        Measurement noise of the noisy log (default ``Noise.realistic()``).
    seed : int
        Seed of the noise.

    Returns
    -------
    J : ndarray (2 n, k)
        d(i_l, i_r)/d(theta) [A per unit] at the predicted samples (both sides stacked).
    t : ndarray (n,)
        Times [s] of the predicted samples.
    x0 : ndarray (k,)
        The parameter values.
    residual : (t_r (m,), r2 (m,))
        Times [s] and mean squared one-step current residual [A^2] (both sides) of the
        noisy log at the true values: the logger's noise through the derivative filter and
        the filter's lag at transients, which the fit's sigma contains. Samples where a
        drive is at its voltage or power limit are marked by a negative ``r2``.

    Raises
    ------
    InputError
        When the simulation of the drive fails.
    """
    vehicle, terrain, effects, vals = model.vehicle, model.terrain, model.effects, dict(model.values)
    sim = simulate(vehicle, terrain, program, effects=effects, values=vals, rate_hz=rate_hz)
    if sim.status != "ok":
        raise InputError(f"experiment: the simulation of the drive failed ({sim.status})")
    residual = _noisy_residual(model, sim, noise, seed)
    prep = prepare(_as_log(sim), vehicle, filt=DerivativeFilter())
    defaults = {k: p.value for e in effects for k, p in dict(getattr(e, "params", {}) or {}).items()}
    _, _, full = split_values({**defaults, **vals}, vehicle, terrain)
    m = prep.mask
    cols = []
    x0 = np.array([float(full[k]) for k in free])
    bounds = _bounds(free, effects)
    for j, k in enumerate(free):
        h = 1e-4 * max(abs(x0[j]), 1e-4)
        # central differences inside the physical range; one-sided at a bound (a value
        # fitted at its edge, c_rr at 0): a step outside would be refused by the model
        lo_b, hi_b = bounds[k]
        a = x0[j] - h if x0[j] - h >= lo_b else x0[j]
        b = x0[j] + h if x0[j] + h <= hi_b else x0[j]
        if b <= a:
            raise InputError(f"experiment: parameter {k} = {x0[j]:g} has no room within its range [{lo_b:g}, {hi_b:g}] for a derivative", param="free")
        out = []
        for xx in (a, b):
            p = one_step(prep, DriveModel(vehicle, terrain, effects, {**vals, k: xx}))
            out.append(np.r_[p.left.i[m], p.right.i[m]])
        cols.append((out[1] - out[0]) / (b - a))
    return np.column_stack(cols) if cols else np.zeros((2 * int(m.sum()), 0)), prep.t[m], x0, residual


def _noisy_residual(model: DriveModel, sim: Any, noise: Any, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and mean squared one-step current residual [A^2] of the simulated drive
    ``sim`` logged with ``noise`` (default ``Noise.realistic()``) and predicted at the true
    values; negative where the drive is at its voltage or power limit."""
    noisy = _as_log(sim, log_columns(sim, noise if noise is not None else Noise.realistic(), seed))
    pn = prepare(noisy, model.vehicle)
    rn = one_step(pn, model)
    mn = rn.mask
    r2 = ((rn.left.i[mn] - noisy["i_l"][mn]) ** 2 + (rn.right.i[mn] - noisy["i_r"][mn]) ** 2) / 2
    # a drive at its voltage or power limit reports a capped current the one-step model
    # does not predict: its residual there is what the fit will see (flagged: a maneuver
    # mostly at the limit is no candidate)
    sat = (np.asarray(sim.sat_l, bool) | np.asarray(sim.sat_r, bool))[mn]
    return pn.t[mn], np.where(sat, -r2 - 1e-300, r2)  # negative marks a saturated sample


def _bounds(free: Sequence[str], effects: Sequence[Any]) -> dict[str, tuple[float, float]]:
    """The physical range of each free parameter (chapter symbols and effects' parameters)."""
    eff = effect_params(effects)
    out = {}
    for k in free:
        if k in PARAMETER_SPEC:
            out[k] = (float(PARAMETER_SPEC[k][1]), float(PARAMETER_SPEC[k][2]))
        elif k in eff:
            out[k] = (float(eff[k].min), float(eff[k].max))
        else:
            out[k] = (-math.inf, math.inf)
    return out


def _with_prior(prior_cov: Any, Fd: np.ndarray, sigma_a: float, free: Sequence[str]) -> dict[str, float]:
    """Predicted stderrs of one fit on a calibration's logs (covariance ``prior_cov``) and a
    drive of information ``Fd / sigma_a^2`` together."""
    C0 = np.asarray(prior_cov, float)
    if C0.shape != (len(free), len(free)):
        raise InputError(f"experiment: the calibration's covariance is {C0.shape}, not {len(free)} x {len(free)} for {', '.join(free)}", param="free")
    # a parameter the calibration did not identify (infinite variance) brings no prior
    # information; the pseudo-inverse takes the rest
    ok = np.isfinite(np.diag(C0))
    info0 = np.zeros_like(C0)
    if ok.any():
        info0[np.ix_(ok, ok)] = np.linalg.pinv(C0[np.ix_(ok, ok)], rcond=1e-12, hermitian=True)
    return dict(zip(free, _stderr(info0 * sigma_a**2 + Fd, sigma_a).tolist()))


def _as_log(sim: Any, cols: Mapping[str, np.ndarray] | None = None) -> MeasurementLog:
    """The simulated drive (or its logged columns ``cols``) as a measurement log."""
    src = cols if cols is not None else {"t": sim.t, "omega_l": sim.omega_l, "omega_r": sim.omega_r, "i_l": sim.i_l, "i_r": sim.i_r}
    data = {k: np.asarray(src[k], float) for k in ("t", "omega_l", "omega_r", "i_l", "i_r")}
    n = sim.t.size
    return MeasurementLog("designed drive (simulated)", {}, data, {}, False, (), ((0, n),), np.arange(n) + 1, n, tuple(data))


def _stderr(F: np.ndarray, sigma: float) -> np.ndarray:
    try:
        C = np.linalg.inv(F)
    except np.linalg.LinAlgError:
        return np.full(F.shape[0], math.inf)
    d = np.diag(C)
    return np.where(d > 0, np.sqrt(np.abs(d)) * sigma, math.inf)


def _window_stats(tt: np.ndarray, Jx: np.ndarray, trx: np.ndarray, r2x: np.ndarray, w: list[tuple[float, float]]) -> tuple[np.ndarray, float]:
    """Information J^T J (k, k) of the samples in the windows ``w`` [s] and their mean
    squared residual [A^2] (inf for a maneuver mostly at the drive's limits)."""
    m = tt.size
    sel = np.zeros(m, bool)
    selr = np.zeros(trx.size, bool)
    for a, b in w:
        sel |= (tt >= a) & (tt < b)
        selr |= (trx >= a) & (trx < b)
    Js = np.r_[Jx[:m][sel], Jx[m:][sel]]
    # a maneuver's information is worth its own residual level (transients are noisy);
    # one mostly at the drive's limits is no candidate
    s2 = float(np.mean(np.abs(r2x[selr]))) if selr.any() and np.mean(r2x[selr] < 0) <= 0.1 else math.inf
    return Js.T @ Js, s2


#: longest calibration drive designed [s]: the design simulates the drive at 1 kHz a few times
MAX_BUDGET_S = 1800.0


def _check_request(free: tuple[str, ...], budget_s: float) -> None:
    if not free:
        raise InputError("experiment: no free parameter")
    if not (budget_s >= 10.0 and math.isfinite(budget_s)):
        raise InputError(f"budget_s {budget_s}: must be at least 10 s", param="budget_s")
    if budget_s > MAX_BUDGET_S:  # bounded work: the drive is simulated several times at 1 kHz
        raise InputError(f"budget_s {budget_s:g}: at most {MAX_BUDGET_S:g} s (half an hour of driving); design several drives", param="budget_s")


def _greedy(cands: Sequence[Maneuver], G: Sequence[np.ndarray], s2c: Sequence[float], prior: np.ndarray, budget_s: float) -> list[int]:
    """Greedy D-optimal selection with repetition: the candidate of the largest gain of
    ``log det F`` per second of driving, until none fits the budget left [s] or none
    gains. The fit pools one sigma over the drive: the information of a set of maneuvers
    is sum(G) / (time-weighted mean residual variance), not sum(G / s2)."""
    k = prior.shape[0]
    Gs, s2t, Tt = np.zeros((k, k)), 0.0, 0.0
    chosen: list[int] = []
    left = budget_s - STOP_S - TURN_BACK_S  # the drive ends at rest; the turn back
    while True:
        ld0 = np.linalg.slogdet(prior + Gs / (s2t / Tt))[1] if Tt > 0 else np.linalg.slogdet(prior)[1]
        pick, best_gain = None, -math.inf
        for j, c in enumerate(cands):
            if c.duration > left + 1e-9 or not math.isfinite(s2c[j]):
                continue
            d = c.duration
            _, ld = np.linalg.slogdet(prior + (Gs + G[j]) / ((s2t + s2c[j] * d) / (Tt + d)))
            gain = (ld - ld0) / d
            if gain > best_gain:
                pick, best_gain = j, gain
        if pick is None or (chosen and best_gain <= 0):
            return chosen
        chosen.append(pick)
        d = cands[pick].duration
        Gs, s2t, Tt = Gs + G[pick], s2t + s2c[pick] * d, Tt + d
        left -= d


def _designed_drive(model: DriveModel, free: tuple[str, ...], cands: Sequence[Maneuver], G: Sequence[np.ndarray], s2c: list[float],
                    prior: np.ndarray, budget_s: float, rate_hz: float, noise: Any, seed: int,
                    progress: Any) -> tuple[float, list[Maneuver], Program, np.ndarray, float]:
    """Select (``_greedy``), simulate the drive, and select again where a maneuver's residual
    in the drive (its transitions included) is larger than estimated (``s2c``, updated):
    at most three drives, the best by its simulated information ``log det(F / sigma_a^2)``.
    Returns that log det, the maneuvers, the program, ``F = J^T J`` and ``sigma_a`` [A]."""
    best_design = None
    for it in range(3):
        chosen = _greedy(cands, G, s2c, prior, budget_s)
        if not chosen:
            raise InputError(f"budget_s {budget_s}: no maneuver fits in the budget", param="budget_s")
        order = [cands[j] for j in chosen]  # ``layout`` orders the drive
        prog = program_of(order, f"calibration-{'-'.join(free)}")
        if progress:
            progress(f"simulating the designed drive ({it + 1})")
        # the fit's convention: one pooled sigma over the drive, s^2 (J^T J)^-1
        Jd, td, _, (trd, r2d) = jacobian(model, prog, free, rate_hz, noise, seed + 1)
        sigma_a = math.sqrt(float(np.mean(np.abs(r2d))))
        Fd = Jd.T @ Jd
        _, ld = np.linalg.slogdet(Fd / sigma_a**2)
        if best_design is None or ld > best_design[0]:
            best_design = (ld, order, prog, Fd, sigma_a)
        # the residual of a maneuver in this drive (its transitions included) replaces the
        # estimate from the candidates' drive when larger; design again
        changed = False
        for j, w in zip(chosen, layout(order)[1]):
            _, s2_in = _window_stats(td, Jd, trd, r2d, w)
            if s2_in > 1.2 * s2c[j]:
                s2c[j], changed = s2_in, True
        if not changed:
            break
    return best_design


def design(
    model: DriveModel, free: Sequence[str], *, budget_s: float = 120.0, noise: Any = None, ess_fraction: float = 1.0, rate_hz: float = 50.0,
    naive: Program | None = None, progress: Any = None, seed: int = 0, prior_cov: Any = None,
) -> Design:
    """Design a calibration drive of at most ``budget_s`` seconds (see the module docstring).

    Parameters
    ----------
    model : DriveModel
        The model to calibrate (its current best values): vehicle, terrain, the effects in
        it and their parameter values.
    free : sequence of str
        Names of the parameters the fit will free.
    budget_s : float
        Length of the drive [s] (at least 10).
    noise : simulate.Noise, optional
        The robot's logger noise (the residual each maneuver will leave through the
        derivative filter); default ``simulate.Noise.realistic()``.
    ess_fraction : float
        Effective samples per sample of correlated residuals (0..1], for
        ``stderr_correlated``.
    rate_hz : float
        The robot's log rate [Hz].
    naive : Program, optional
        A drive to compare with (default: ``programs.random_program`` of equal length).
    progress : callable, optional
        Called with a message at each stage.
    seed : int
        Seed of the simulated logger noise.
    prior_cov : ndarray (k, k), optional
        An existing calibration's covariance of ``free``: ``stderr_with_calibration``.

    Returns
    -------
    Design
    """
    free = tuple(free)
    _check_request(free, budget_s)
    cands = candidates(model.vehicle)
    # every candidate once, in one drive; each one's information from its own time window
    if progress:
        progress("simulating the candidate maneuvers")
    J, t, x0, (tr, r2) = jacobian(model, program_of(cands, "all candidates"), free, rate_hz, noise, seed)
    stats = [_window_stats(t, J, tr, r2, w) for w in layout(cands)[1]]
    G = [g for g, _ in stats]
    s2c = [s2 for _, s2 in stats]
    # a weak prior (1e-6 of the mean information's scale per parameter) keeps log det finite
    finite = [g / s2 for g, s2 in zip(G, s2c) if math.isfinite(s2)]
    if not finite:
        raise InputError("experiment: every candidate maneuver drives the motors to their limits")
    prior = np.diag(np.maximum(np.diag(sum(finite) / len(finite)), 1e-300)) * 1e-6
    ld, order, prog, Fd, sigma_a = _designed_drive(model, free, cands, G, s2c, prior, budget_s, rate_hz, noise, seed, progress)
    se = _stderr(Fd, sigma_a)
    # the undesigned drive of the practice logs: random circles and straights
    naive = naive or random_program(duration=prog.duration, seed=1, name="naive (random circles and straights)")
    if progress:
        progress("simulating the naive drive")
    Jn, _, _, (_, r2n) = jacobian(model, naive, free, rate_hz, noise, seed + 2)
    se_n = _stderr(Jn.T @ Jn, math.sqrt(float(np.mean(np.abs(r2n)))))
    status = DesignStatus.OK if np.all(np.isfinite(se)) else DesignStatus.NOT_IDENTIFIED
    return Design(
        status, prog, tuple(c.label for c in order), free, dict(zip(free, x0.tolist())),
        dict(zip(free, se.tolist())), dict(zip(free, (se / math.sqrt(max(ess_fraction, 1e-6))).tolist())), sigma_a,
        naive, dict(zip(free, se_n.tolist())), float(ld), {} if prior_cov is None else _with_prior(prior_cov, Fd, sigma_a, free),
    )


def program_toml(prog: Program) -> str:
    """The program as a TOML file that ``skidsteer simulate --program FILE`` runs.

    Parameters
    ----------
    prog : Program
        The command program.

    Returns
    -------
    str
        TOML text (``name``, ``description``, ``accel`` [m/s^2] and ``segments`` with
        duration [s], speed [m/s] and radius [m], ``inf`` for straight).
    """
    # a JSON string literal is a valid TOML basic string (quotes and backslashes escaped)
    lines = [f"name = {json.dumps(prog.name)}", f"description = {json.dumps(prog.description)}", f"accel = {prog.accel!r}", "segments = ["]
    for s in prog.segments:
        r = "inf" if math.isinf(s.radius) else repr(float(s.radius))
        lines.append(f"  {{ duration = {float(s.duration)!r}, speed = {float(s.speed)!r}, radius = {r} }},")
    lines.append("]")
    return "\n".join(lines) + "\n"


def commands_csv(prog: Program, rate_hz: float = 10.0) -> str:
    """The program's commands as CSV rows to send to a robot.

    Parameters
    ----------
    prog : Program
        The command program.
    rate_hz : float
        Command rate [Hz].

    Returns
    -------
    str
        ``t,cmd_v,cmd_radius`` rows: time [s], speed [m/s], radius [m] (``inf``: straight).
    """
    t = np.arange(0.0, prog.duration + 1e-9, 1.0 / rate_hz)
    v, r = prog.commands(t)
    rows = ["t,cmd_v,cmd_radius"] + [f"{a:.3f},{b:.4f},{'inf' if math.isinf(c) else f'{c:.4f}'}" for a, b, c in zip(t, v, r)]
    return "\n".join(rows) + "\n"


__all__ = ["MAX_BUDGET_S", "Maneuver", "Design", "candidates", "design", "jacobian", "layout", "program_of", "program_toml", "commands_csv"]
