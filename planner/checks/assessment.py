"""How far a calibration can be trusted on a route: the share of a planned, profiled or
checked trajectory outside the calibration's operating region, and the 95 % interval of its
predicted energy (issue 14: `plan`, `profile` and `check` with ``--params``).

A route is re-evaluated once with the model's inverse dynamics (``check.
evaluate_wheel_trajectory``) at its samples: the wheel torques label which motor brakes, the
currents give the predicted charge, and the energy drawn per sample weighs the share outside
the coverage. The parameters' covariance reaches the energy through the sensitivity of that
same evaluation (central differences, steps of a tenth of each standard error), so the
interval carries parameter uncertainty, correlated noise, run-to-run discrepancy and the
unseen part, as ``uncertainty.energy_interval`` combines them. Samples on a map terrain other
than the calibrated one are outside the coverage (variable ``terrain``). A parameter file
without ``[coverage]`` or ``[uncertainty]`` (an older fit) gives ``"not covered"`` and no
interval, never an invented one.

The trajectories of plans and profiles are made in ``assessment_routes``; a parameter file
is put on a map in ``calibrated_map``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model import power as PW
from skidsteer.model.measurement.coverage import Coverage, read_region, route_coverage
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility_trajectory import evaluate_wheel_trajectory
from skidsteer.model.params_file import read_params_effects
from skidsteer.model.robot import steady_wheels, wheel_states
from skidsteer.model.status import CoverageStatus, IntervalStatus
from skidsteer.model.measurement.uncertainty import MAX_HALF_WIDTH_PCT, Uncertainty, energy_interval
from skidsteer.model.measurement.uncertainty_file import read_uncertainty

from ..routes.calibrated_map import TERRAIN_KEYS, power_effects

MAX_SAMPLES = 300  # a denser trajectory is assessed at every k-th sample: shares and relative sds do not need more


@dataclass(frozen=True)
class Trajectory:
    """A trajectory to assess: samples at strictly increasing times.

    Attributes
    ----------
    t : ndarray (N,)
        Time [s].
    omega_l, omega_r : ndarray (N,)
        Wheel speeds [rad/s].
    pitch : ndarray (N,)
        Grade along the heading [rad].
    terrains : list of Terrain (N,)
        The terrain under each sample.
    energy_j : float
        The point prediction of the energy drawn [J] the command reports (NaN: the
        re-evaluation's own).
    """

    t: np.ndarray
    omega_l: np.ndarray
    omega_r: np.ndarray
    pitch: np.ndarray
    terrains: list[Any]
    energy_j: float = math.nan


@dataclass(frozen=True)
class RouteAssessment:
    """Calibration coverage and energy interval of one route, profile or trajectory.

    Attributes
    ----------
    status : CoverageStatus
        ``covered``, ``outside`` (more than 5 % outside, or a maneuver driven far more than
        calibrated) or ``not covered`` (the parameter file records no region).
    coverage : Coverage or None
        The coverage report (None without a ``[coverage]`` table).
    interval_status : IntervalStatus
        ``ok``, ``not identified`` (a free parameter of the fit is not identified: no
        interval, the notes say which to hold or which manoeuvres to add), ``too wide``
        (beyond +-100 %: not reported) or ``not covered`` (no ``[uncertainty]`` table).
    energy_j : float
        The point prediction the interval is about [J].
    interval_j : tuple of float or None
        The 95 % prediction interval of the energy drawn [J].
    outside_energy_share : float
        Share (0..1) of the predicted energy outside the coverage.
    rel_param_sd : float
        Relative standard deviation of the energy from the parameters' covariance.
    coverage_note : str
        Why there is no coverage report, when there is none.
    interval_notes : tuple of str
        What the interval leaves out or assumes, in words.
    energy_with_effects_j : float or None
        The route's energy [J] with the fit's effects that draw power (every loads, torques
        and electrical hook; not the reporting-only ones); the interval is about it. For a
        route planned with the calibrated robot it is the route's own ``energy_j``. None
        when the file has no such effect.
    """

    status: CoverageStatus
    coverage: Coverage | None
    interval_status: IntervalStatus
    energy_j: float
    interval_j: tuple[float, float] | None
    outside_energy_share: float = 0.0
    rel_param_sd: float = 0.0
    coverage_note: str = ""
    interval_notes: tuple[str, ...] = ()
    energy_with_effects_j: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """``{"coverage": {...}, "energy_interval_j": [lo, hi] or None, "energy_interval": {...}}``."""
        if self.coverage is not None:
            cov = self.coverage.to_dict()
        else:
            cov = {"status": str(self.status), "outside_pct": None, "by": {}, "never_seen": [], "rarely_seen": [], "note": self.coverage_note}
        return {
            "coverage": cov,
            "energy_interval_j": list(self.interval_j) if self.interval_j is not None else None,
            "energy_interval": {"status": str(self.interval_status), "energy_j": self.energy_j, "outside_energy_share": self.outside_energy_share,
                                "rel_param_sd": self.rel_param_sd, "notes": list(self.interval_notes)},
            "energy_with_effects_j": self.energy_with_effects_j,
        }

    def text(self) -> str:
        """Two lines for a text report: the coverage and the interval."""
        lines = [self.coverage.text() if self.coverage is not None else f"coverage: {self.status} ({self.coverage_note})"]
        if self.interval_j is not None:
            lo, hi = self.interval_j
            fx = "" if self.energy_with_effects_j is None else " (with the fit's drive effects)"
            lines.append(f"95 % interval of the energy: {lo:.1f} to {hi:.1f} J around {self.energy_j:.1f} J{fx}"
                         + (f" (widened for the {100 * self.outside_energy_share:.0f} % of it outside the calibration)" if self.outside_energy_share > 0.005 else ""))
        else:
            lines.append(f"energy interval: {self.interval_status} ({'; '.join(self.interval_notes)})")
        return "\n".join(lines)


def distinct_samples(t: Any, *arrays: Any) -> tuple[np.ndarray, ...]:
    """The samples of evaluation arrays at strictly increasing times.

    Checks and verified profiles evaluate both ends of every interval, so a time appears
    twice; the first evaluation at each time is kept. The further positional arguments
    (``*arrays``, each an array (M,)) are values at those evaluations.

    Parameters
    ----------
    t : array (M,)
        Evaluation times [s], non-decreasing.

    Returns
    -------
    tuple of ndarray (N,)
        ``t`` and each array at the kept evaluations.
    """
    t = np.asarray(t, float)
    keep = np.concatenate([[True], np.diff(t) > 1e-12]) if t.size else np.zeros(0, bool)
    return (t[keep],) + tuple(np.asarray(a)[keep] for a in arrays)


def _thinned(tr: Trajectory) -> Trajectory:
    """At most ``MAX_SAMPLES`` samples, evenly by index, the last one kept."""
    n = tr.t.size
    if n <= MAX_SAMPLES:
        return tr
    idx = np.unique(np.append(np.arange(0, n, int(math.ceil(n / MAX_SAMPLES))), n - 1))
    return replace(tr, t=tr.t[idx], omega_l=tr.omega_l[idx], omega_r=tr.omega_r[idx], pitch=tr.pitch[idx], terrains=[tr.terrains[i] for i in idx])


def _evaluate(tr: Trajectory, vehicle: P.Vehicle, law: str, terrains: Sequence[Any] | None = None,
              effects: Sequence[Any] = (), values: Mapping[str, float] | None = None) -> tuple[np.ndarray, ...]:
    """Per-sample torques, drawn power [W], charge rate [A], and time weights [s] (N,); with
    ``effects`` (those that draw power), every hook of theirs at the same evaluations
    (``robot.wheel_states``: loads, torques, currents and voltages)."""
    terrains = list(terrains or tr.terrains)
    node, _, left, right = evaluate_wheel_trajectory(vehicle, terrains, tr.t, tr.omega_l, tr.omega_r, tr.pitch, law=law)
    n = tr.t.size
    # evaluation 2k is sample k (start of interval k); the last evaluation is the last sample
    pick = np.append(np.arange(0, 2 * (n - 1), 2), 2 * (n - 1) - 1)
    w = np.gradient(tr.t)
    w[0] *= 0.5
    w[-1] *= 0.5
    if effects:
        # the same evaluations (both ends of each interval, with its accelerations)
        k = np.repeat(np.arange(n - 1), 2)
        dt = np.diff(tr.t)[k]
        al = (tr.omega_l[k + 1] - tr.omega_l[k]) / dt
        ar = (tr.omega_r[k + 1] - tr.omega_r[k]) / dt
        wl, wr = np.asarray(left.omega, float), np.asarray(right.omega, float)
        pitch = np.broadcast_to(np.asarray(tr.pitch, float), (n,))[np.asarray(node)]
        names = np.array([terrains[int(j)].name for j in node])
        out = {side: {f: np.empty(wl.size) for f in ("tau", "omega", "i", "U", "P")} for side in ("left", "right")}
        for name in dict.fromkeys(names):
            sel = np.flatnonzero(names == name)
            terr = next(t for t in terrains if t.name == name)
            L, R = wheel_states(vehicle, terr, wl[sel], wr[sel], al[sel], ar[sel], pitch=pitch[sel], effects=effects, values=values, law=law)
            for side, ms in (("left", L), ("right", R)):
                for f in out[side]:
                    out[side][f][sel] = getattr(ms, f)
        left = PW.motor_state(out["left"]["tau"], out["left"]["omega"], vehicle, i=out["left"]["i"], U=out["left"]["U"], P=out["left"]["P"])
        right = PW.motor_state(out["right"]["tau"], out["right"]["omega"], vehicle, i=out["right"]["i"], U=out["right"]["U"], P=out["right"]["P"])
    tau_l, tau_r = np.asarray(left.tau)[pick], np.asarray(right.tau)[pick]
    drawn = np.asarray(PW.total_power(left.P, right.P, vehicle), float)[pick]
    charge = (np.abs(left.i) + np.abs(right.i))[pick]
    return tau_l, tau_r, drawn, charge, w


def _steady_energy(tr: Trajectory, vehicle: P.Vehicle, law: str, effects: Sequence[Any], values: Mapping[str, float] | None, w: np.ndarray) -> float:
    """Energy [J] of the trajectory's samples held steady (no accelerations) with ``effects``:
    ``sum (sigma(P_l) + sigma(P_r)) w`` over the samples (``robot.steady_wheels``)."""
    names = np.array([t.name for t in tr.terrains])
    pitch = np.broadcast_to(np.asarray(tr.pitch, float), tr.t.shape)
    drawn = np.empty(tr.t.size)
    for name in dict.fromkeys(names):
        sel = np.flatnonzero(names == name)
        terr = next(t for t in tr.terrains if t.name == name)
        L, R = steady_wheels(vehicle, terr, tr.omega_l[sel], tr.omega_r[sel], pitch=pitch[sel], effects=effects, values=values, law=law)
        drawn[sel] = PW.total_power(L.P, R.P, vehicle)
    return float(np.sum(drawn * w))


def _with_terrain(cov: Coverage, names: np.ndarray, calibrated: str, w: np.ndarray) -> Coverage:
    """Samples on a terrain other than the calibrated one are outside (variable ``terrain``)."""
    other = names != calibrated
    if not other.any():
        return replace(cov, by=dict(cov.by) | {"terrain": 0.0})
    tot = float(w.sum())
    outside = np.asarray(cov.outside, bool) | other
    never = list(cov.never_seen) + [{"variable": "terrain", "label": str(n), "pct": 100.0 * float(w[names == n].sum()) / tot, "train_pct": 0.0}
                                    for n in dict.fromkeys(names[other])]
    return replace(cov, outside_pct=100.0 * float(w[outside].sum()) / tot, by=dict(cov.by) | {"terrain": 100.0 * float(w[other].sum()) / tot},
                   never_seen=never, outside=outside)


def _perturbed(tr: Trajectory, vehicle: P.Vehicle, k: str, dx: float, calibrated: str | None) -> tuple[P.Vehicle, list[Any]]:
    """The vehicle and terrains with parameter ``k`` moved by ``dx`` (a terrain symbol on the
    calibrated terrain only: the fit says nothing about the others)."""
    if k not in TERRAIN_KEYS:
        return P.with_values(vehicle, tr.terrains[0], {k: float(getattr(vehicle, k)) + dx})[0], list(tr.terrains)
    moved = {t.name: P.with_values(vehicle, t, {k: float(getattr(t, k)) + dx})[1] for t in {t.name: t for t in tr.terrains}.values()
             if calibrated in (None, t.name)}
    return vehicle, [moved.get(t.name, t) for t in tr.terrains]


def _param_sd(tr: Trajectory, vehicle: P.Vehicle, law: str, unc: Uncertainty, calibrated: str | None, e0: float,
              effects: Sequence[Any] = (), values: Mapping[str, float] | None = None) -> tuple[float, list[str]]:
    """Relative sd of the re-evaluated energy ``e0`` [J] (with ``effects`` at ``values``)
    from the parameters' covariance (central differences, steps of a tenth of each
    standard error; one-sided for a parameter fitted at the edge of its physical range,
    such as c_rr at 0), and notes."""
    names = list(unc.names)
    C = np.asarray(unc.cov, float)
    g = np.zeros(len(names))
    values = dict(values or {})
    in_energy = {k for e in effects for k in e.params}
    unused = [k for k in names if k not in P.PARAMETER_SPEC and k not in in_energy]
    for j, k in enumerate(names):
        if k in unused or (k in TERRAIN_KEYS and not any(calibrated in (None, t.name) for t in tr.terrains)):
            continue
        if k in in_energy:
            x = float(values.get(k, 0.0))
        else:
            x = float(getattr(vehicle if k not in TERRAIN_KEYS else next(t for t in tr.terrains if calibrated in (None, t.name)), k))
        h = 0.1 * math.sqrt(C[j, j]) if np.isfinite(C[j, j]) and C[j, j] > 0 else 1e-6 * max(abs(x), 1e-3)
        e: dict[float, float] = {}
        for sign in (-1.0, 1.0):
            try:
                if k in in_energy:
                    veh, terrs, vals = vehicle, tr.terrains, {**values, k: x + sign * h}
                else:
                    (veh, terrs), vals = _perturbed(tr, vehicle, k, sign * h, calibrated), values
                _, _, drawn, _, w = _evaluate(tr, veh, law, terrs, effects=effects, values=vals)
            except InputError:  # a step outside the physical range (c_rr fitted at 0)
                continue
            e[sign] = float(np.sum(drawn * w))
        if len(e) == 2:
            g[j] = (e[1.0] - e[-1.0]) / (2 * h)
        elif e:  # one-sided, from the side that stays in the physical range
            (sign, ei), = e.items()
            g[j] = sign * (ei - e0) / h
    nz = g != 0
    var = float(g[nz] @ C[np.ix_(nz, nz)] @ g[nz]) if nz.any() else 0.0
    notes = [f"effect parameters {', '.join(unused)} are not in the route's energy (no sensitivity from them)"] if unused else []
    if not math.isfinite(var):
        return math.inf, notes
    return (math.sqrt(var) / e0 if e0 > 0 else 0.0), notes


def assess_trajectory(params_path: str, tr: Trajectory, vehicle: P.Vehicle, *, calibrated_terrain: str | None = None,
                      law: str = "exponential", energy_has_effects: bool = False) -> RouteAssessment:
    """Coverage and 95 % energy interval of a trajectory under a fit's parameter file.

    Parameters
    ----------
    params_path : str
        A parameter file written by ``skidsteer fit --out`` (``[coverage]`` and
        ``[uncertainty]`` are read when present).
    tr : Trajectory
        The samples (time [s], wheel speeds [rad/s], pitch [rad], terrain per sample) and
        the point energy [J].
    vehicle : Vehicle
        The vehicle, with the file's values applied.
    calibrated_terrain : str, optional
        The terrain the file's values describe (default: the ``[coverage]`` table's).
    law : str
        Friction law of the re-evaluation (``exponential`` or ``coulomb``).
    energy_has_effects : bool
        ``tr.energy_j`` is already the energy with the file's effects (a route planned with
        the calibrated robot): it is the route's energy and ``energy_with_effects_j``; the
        dense re-evaluation with the effects is reported beside it in a note.

    Returns
    -------
    RouteAssessment
    """
    if tr.t.size < 2:
        raise InputError("coverage: a route needs at least two samples")
    tr = _thinned(tr)
    region, unc = read_region(params_path), read_uncertainty(params_path)
    tau_l, tau_r, drawn, charge, w = _evaluate(tr, vehicle, law)
    e_eval = float(np.sum(drawn * w))
    energy = tr.energy_j if math.isfinite(tr.energy_j) else e_eval
    e_fx, fx_notes = None, []
    # checked against the effect library: an unknown effect or a misspelt parameter is
    # refused, not silently left out of the energy
    names, fx_values = read_params_effects(params_path)
    fx, left_out = power_effects(names)
    if fx:
        # the motors draw what the fit found (a no-load current runs whatever the load):
        # the interval is about the route's energy with it
        _, _, drawn_fx, charge_fx, _ = _evaluate(tr, vehicle, law, effects=fx, values=fx_values)
        e_fx = float(np.sum(drawn_fx * w))
        if energy_has_effects and math.isfinite(tr.energy_j):
            # the planner's model is the calibrated robot: its energy is the route's; the
            # check beside it is the steady model with the effects at every sample
            e_st = _steady_energy(tr, vehicle, law, fx, fx_values, w)
            fx_notes.append(f"the route's energy includes the fit's {', '.join(e.name for e in fx)} (the planner's model); the steady "
                            f"model with them at every sample gives {e_st:.1f} J ({100.0 * (e_st - tr.energy_j) / max(tr.energy_j, 1e-9):+.2f} %)")
            energy = e_fx = float(tr.energy_j)
        else:
            fx_notes.append(f"with the fit's {', '.join(e.name for e in fx)} the route draws {e_fx:.1f} J (energy_with_effects_j) "
                            f"against the chapter's {e_eval:.1f} J; the interval is about it")
            energy = e_fx + (energy - e_eval)  # the planner's own energy, corrected by what the effects add
        drawn, charge = drawn_fx, charge_fx  # (the share outside the coverage is of this energy)
    if left_out:
        fx_notes.append(f"effects {', '.join(left_out)} are not in the route's energy: a report of the drive (what it records, "
                        "not what the motors draw), or not an effect of the library")
    cal = calibrated_terrain or (region.terrain if region is not None and region.terrain else None) or PF.params_file_terrain(params_path)
    cov, share, note = None, 1.0, ""
    if region is not None:
        cov = route_coverage(region, vehicle, tr.t, tr.omega_l, tr.omega_r, pitch=tr.pitch, tau_l=tau_l, tau_r=tau_r)
        if cal:
            cov = _with_terrain(cov, np.array([t.name for t in tr.terrains]), cal, w)
        pos = np.maximum(drawn, 0.0) * w
        share = float(pos[np.asarray(cov.outside, bool)].sum() / pos.sum()) if pos.sum() > 0 else 0.0
        status = CoverageStatus(cov.status)
    else:
        status = CoverageStatus.NOT_COVERED
        note = f"{params_path} records no operating region ([coverage]; written by an older `skidsteer fit`): the whole route counts as outside the calibration"
    istat, interval, rel, notes = _interval(params_path, tr, vehicle, law, unc, cal, e_eval if e_fx is None else e_fx, energy, charge, w, share,
                                            fx, fx_values, region is None)
    return RouteAssessment(status, cov, istat, energy, interval, share, rel, note, tuple(fx_notes + notes),
                           energy_with_effects_j=e_fx)


def _interval(params_path: str, tr: Trajectory, vehicle: P.Vehicle, law: str, unc: Uncertainty | None, cal: str | None, e_ref: float,
              energy: float, charge: np.ndarray, w: np.ndarray, share: float, fx: Sequence[Any], fx_values: Mapping[str, float] | None,
              no_region: bool) -> tuple[IntervalStatus, Any, float, list[str]]:
    """The 95 % interval of the route's ``energy`` [J] (its status, the interval or None, the
    parameters' relative sd at the re-evaluated energy ``e_ref``, and notes)."""
    notes: list[str] = []
    if unc is None:
        istat, interval, rel = IntervalStatus.NOT_COVERED, None, 0.0
        notes.append(f"{params_path} records no [uncertainty] (an older `skidsteer fit`): no interval")
    else:
        rel, notes = _param_sd(tr, vehicle, law, unc, cal, e_ref, effects=fx, values=fx_values)
        q = float(np.sum(charge * w))
        interval = energy_interval(energy, float(tr.t[-1] - tr.t[0]), unc, charge_c=q if q > 0 else None, outside_share=share, rel_param_sd=rel)
        istat = IntervalStatus.OK if interval is not None else IntervalStatus.NOT_IDENTIFIED
        if interval is None:
            notes.append("a free parameter of the fit is not identified: no finite interval")
        elif unc.not_identified:
            # a pseudo-inverse covariance is silent along what the data did not fix: the
            # interval would look fine and mean nothing
            istat, interval = IntervalStatus.NOT_IDENTIFIED, None
            notes.append(unc.advice())
        elif energy > 0 and 100.0 * (interval[1] - energy) / energy > MAX_HALF_WIDTH_PCT:
            half = 100.0 * (interval[1] - energy) / energy
            istat, interval = IntervalStatus.TOO_WIDE, None
            notes.append(f"the 95 % interval of the energy would be +-{half:.0f} % (beyond +-{MAX_HALF_WIDTH_PCT:.0f} %): not reported; "
                         "hold the poorly identified parameters in the fit, or calibrate on driving like this route's (`skidsteer experiment`)")
        if interval is not None and getattr(unc, "held", None):
            notes.append(unc.held_note())
        if no_region:
            notes.append("widened as if the whole route were outside the calibration (no [coverage] recorded)")
    return istat, interval, rel, notes


__all__ = ["Trajectory", "RouteAssessment", "distinct_samples", "assess_trajectory"]
