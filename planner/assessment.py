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

Also here: ``map_with_params_file``, a fit's parameter file applied to a map for planning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model import power as PW
from skidsteer.model.coverage import Coverage, read_region, route_coverage
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility import evaluate_wheel_trajectory
from skidsteer.model.status import CoverageStatus, IntervalStatus
from skidsteer.model.uncertainty import MAX_HALF_WIDTH_PCT, Uncertainty, energy_interval
from skidsteer.model.uncertainty_file import read_uncertainty

TERRAIN_KEYS = ("mu", "K", "c_rr", "alpha")  # the chapter's terrain symbols; the others are the vehicle's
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
        from skidsteer.model.robot import wheel_states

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
    from skidsteer.model.robot import steady_wheels

    names = np.array([t.name for t in tr.terrains])
    pitch = np.broadcast_to(np.asarray(tr.pitch, float), tr.t.shape)
    drawn = np.empty(tr.t.size)
    for name in dict.fromkeys(names):
        sel = np.flatnonzero(names == name)
        terr = next(t for t in tr.terrains if t.name == name)
        L, R = steady_wheels(vehicle, terr, tr.omega_l[sel], tr.omega_r[sel], pitch=pitch[sel], effects=effects, values=values, law=law)
        drawn[sel] = PW.total_power(L.P, R.P, vehicle)
    return float(np.sum(drawn * w))


def power_effects(names: Sequence[str]) -> tuple[list[Any], list[str]]:
    """The effects of a parameter file that the route's energy includes, and those it leaves out.

    Included are the effects that change the power the motors draw (every ``loads``,
    ``torques`` and ``electrical`` hook: ``robot.wheel_states``); left out are the
    ``reporting_only`` ones (what the drive reports, not what it draws) and names that are
    not effects of the library.

    Parameters
    ----------
    names : sequence of str
        The file's effect names.

    Returns
    -------
    (list of effects, list of str)
    """
    from skidsteer.model.effect_api import has_hook
    from skidsteer.model.effects import candidates

    lib = candidates(None)
    used, left = [], []
    for k in names:
        e = lib.get(k)
        if e is None or getattr(e, "reporting_only", False) or not any(has_hook(e, h) for h in ("torques", "loads", "electrical")):
            left.append(k)
        else:
            used.append(e)
    return used, left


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
    from skidsteer.model.params_file import read_params_effects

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
    notes: list[str] = []
    if unc is None:
        istat, interval, rel = IntervalStatus.NOT_COVERED, None, 0.0
        notes.append(f"{params_path} records no [uncertainty] (an older `skidsteer fit`): no interval")
    else:
        rel, notes = _param_sd(tr, vehicle, law, unc, cal, e_eval if e_fx is None else e_fx, effects=fx, values=fx_values)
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
        if region is None:
            notes.append("widened as if the whole route were outside the calibration (no [coverage] recorded)")
    return RouteAssessment(status, cov, istat, energy, interval, share, rel, note, tuple(fx_notes + notes),
                           energy_with_effects_j=e_fx)


def route_trajectory(result: Any, tmap: Any) -> Trajectory:
    """A planned route (``plan.PlanResult`` with its exact evaluation) as timed samples.

    Each exact sample is reached at its chunk's planned speed: a moving sample after
    ``ds / |v|``, a turn-in-place sample after ``|d heading| / |yaw rate|``.

    Parameters
    ----------
    result : PlanResult
        A route that was found (``result.exact`` set).
    tmap : TerrainMap
        Its map (the terrain under each sample).

    Returns
    -------
    Trajectory
    """
    ex = result.exact
    ds = np.abs(np.diff(ex.s))
    dpsi = np.abs(np.angle(np.exp(1j * np.diff(ex.heading))))
    tip = np.asarray(ex.yaw_rate, float)[1:] != 0 if len(ex.yaw_rate) else np.zeros(ds.size, bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(tip, dpsi / np.abs(np.asarray(ex.yaw_rate, float)[1:] if tip.any() else 1.0), ds / np.abs(ex.speed[1:]))
    dt = np.where(np.isfinite(dt), dt, 0.0)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    t, wl, wr, th, tid = distinct_samples(t, ex.omega_l, ex.omega_r, ex.pitch, ex.terrain)
    return Trajectory(t, wl, wr, np.asarray(th, float), [tmap.terrains[int(k)] for k in tid], float(ex.energy_j))


def profile_trajectory(res: Any) -> Trajectory:
    """A solved speed profile (``profile.ProfileResult``) as timed samples.

    The samples are the points of its dense verification (else its nodes), with the path's
    grade and terrain there.

    Parameters
    ----------
    res : ProfileResult
        A profile that solved.

    Returns
    -------
    Trajectory
        Wheel speeds [rad/s], grade [rad] and terrain at strictly increasing times [s],
        with the profile's total energy [J].
    """
    nd, pb = res.nodes, res.problem
    chk = res.verification
    if chk is not None:
        t, s, wl, wr = distinct_samples(chk.t, chk.s, chk.left.omega, chk.right.omega)
    else:
        wl, wr = res.wheel_speeds()
        t, s, wl, wr = distinct_samples(res.t, res.s, wl, wr)
    k = np.clip(np.searchsorted(nd.s, s, side="right") - 1, 0, len(nd.s) - 1)  # the node interval of each point
    pitch = np.interp(s, nd.s, nd.pitch)
    return Trajectory(t, np.asarray(wl, float), np.asarray(wr, float), pitch, [pb.terrain(nd.terrain[int(j)]) for j in k], float(res.total_energy_J))


def route_profile_trajectory(rp: Any) -> Trajectory:
    """A profiled route (``profile.RouteProfile``) as timed samples.

    Each run's dense points (a reversed run's wheels turning backwards, sides swapped), each
    turn in place's points.

    Parameters
    ----------
    rp : RouteProfile
        A route profile that solved.

    Returns
    -------
    Trajectory
        With the route's total energy [J].
    """
    from .route import driven_legs

    t0, parts = 0.0, []
    for dl in driven_legs(rp.route, rp.legs):
        leg, rev = dl.result, dl.reverse
        if not dl.is_turn:
            tr = profile_trajectory(leg)
            wl, wr = (-tr.omega_r, -tr.omega_l) if rev else (tr.omega_l, tr.omega_r)
            parts.append((tr.t + t0, wl, wr, -tr.pitch if rev else tr.pitch, tr.terrains))
            t0 += float(leg.total_time_s)
        else:
            seg = dl.leg
            # the turn's terrain as the runs have it (the vehicle's values; a route starting with a turn too)
            terr = rp.runs[0].problem.terrain(seg.terrain) if rp.runs else P.terrain(seg.terrain)
            parts.append((t0 + np.linspace(0.0, leg.time_s, leg.points), np.asarray(leg.left.omega, float), np.asarray(leg.right.omega, float), leg.pitch, [terr] * leg.points))
            t0 += float(leg.time_s)
    t = np.concatenate([p[0] for p in parts])
    cols = [np.concatenate([p[i] for p in parts]) for i in (1, 2, 3)]
    terrs = [x for p in parts for x in p[4]]
    idx = np.arange(t.size)
    t, wl, wr, th, k = distinct_samples(t, cols[0], cols[1], cols[2], idx)
    return Trajectory(t, np.asarray(wl, float), np.asarray(wr, float), np.asarray(th, float), [terrs[int(j)] for j in k], float(rp.energy_j))


def route_profile_energy(rp: Any, robot: Any, tmap: Any = None) -> float:
    """A profiled route's energy [J] with every effect of a calibrated robot that draws power.

    Each run's profile re-evaluated densely on its path (``check.evaluate_path_motion`` with
    the robot: the hard switches the profile's optimiser leaves out included), each turn in
    place at its evaluated yaw rate (``route.evaluate_turn`` with the robot): what
    ``check`` reports for the route profile's JSON.

    Parameters
    ----------
    rp : RouteProfile
        A route profile that solved.
    robot : RobotModel
    tmap : TerrainMap, optional
        Its map (the grade along each turn's heading).

    Returns
    -------
    float
    """
    from dataclasses import replace as dc_replace

    from .check import evaluate_path_motion
    from .route import driven_legs, evaluate_turn

    total = 0.0
    for dl in driven_legs(rp.route, rp.legs):
        if dl.is_turn:
            pb = rp.runs[0].problem if rp.runs else None
            terr = {dl.leg.terrain: pb.terrain(dl.leg.terrain)} if pb is not None else dict(robot.terrains)
            if tmap is not None:
                terr.update({t.name: t for t in tmap.terrains})
            ev = evaluate_turn(dc_replace(dl.leg, yaw_rate_rps=dl.result.yaw_rate_rps), robot.vehicle, terr, tmap, law=robot.law, robot=robot)
            total += ev.energy_j
        else:
            res, pb = dl.result, dl.result.problem
            terrains = {n: pb.terrain(n) for n in dict.fromkeys(pb.path.zone_terrain)}
            total += evaluate_path_motion(pb.vehicle, terrains, pb.path, res.s, res.v, law=pb.law, robot=robot).energy_j
    return float(total)


def assess_route_profile(params_path: str, rp: Any, *, robot: Any = None, tmap: Any = None) -> RouteAssessment:
    """Coverage and energy interval of a profiled route under a fit's parameter file.

    Parameters
    ----------
    params_path : str
        The parameter file (``skidsteer fit --out``).
    rp : RouteProfile
        A route profile that solved.
    robot : RobotModel, optional
        The calibrated robot: the route's ``energy_with_effects_j`` is then its exact dense
        re-evaluation with every effect that draws power (:func:`route_profile_energy`,
        as ``check`` of the profile reports it), and the interval is about it.
    tmap : TerrainMap, optional
        The route's map.

    Returns
    -------
    RouteAssessment
    """
    if not rp.success or not rp.runs:
        why = f"the route was not profiled ({rp.status})"
        return RouteAssessment(CoverageStatus.NOT_COVERED, None, IntervalStatus.NOT_COVERED, math.nan, None, coverage_note=why, interval_notes=(why,))
    veh = rp.runs[0].problem.vehicle
    tr = route_profile_trajectory(rp)
    exact = robot is not None and bool(robot.drawing_effects)
    if exact:
        tr = replace(tr, energy_j=route_profile_energy(rp, robot, tmap))
    return assess_trajectory(params_path, tr, veh, law=rp.runs[0].problem.law if rp.runs else "exponential", energy_has_effects=exact)


def assess_profile(params_path: str, res: Any) -> RouteAssessment:
    """Coverage and energy interval of a speed profile under a fit's parameter file.

    Parameters
    ----------
    params_path : str
        The parameter file (``skidsteer fit --out``).
    res : ProfileResult
        The profile; one that did not solve is reported ``not covered`` with no interval.

    Returns
    -------
    RouteAssessment
    """
    if not res.success:
        why = f"the profile did not solve ({res.status})"
        return RouteAssessment(CoverageStatus.NOT_COVERED, None, IntervalStatus.NOT_COVERED, math.nan, None, coverage_note=why, interval_notes=(why,))
    return assess_trajectory(params_path, profile_trajectory(res), res.problem.vehicle, law=res.problem.law)


ARC_ASSESS_S = 10.0  # [s] a constant arc is assessed as this long a steady run


def assess_arc(params_path: str, vehicle: P.Vehicle, terrain: Any, speed: float, radius: float, *, pitch: float = 0.0,
               law: str = "exponential") -> RouteAssessment:
    """Coverage of a constant arc (``check --speed --radius``) under a fit's parameter file.

    The arc is assessed as a steady run of ``ARC_ASSESS_S``; it has no duration of its own,
    so no energy interval is given (the report says so).

    Parameters
    ----------
    params_path : str
        The parameter file (``skidsteer fit --out``).
    vehicle, terrain : Vehicle, Terrain
        The model.
    speed : float
        Commanded speed [m/s].
    radius : float
        Commanded radius [m] (signed, ``inf`` straight).
    pitch : float
        Grade [rad].
    law : str
        Friction law.

    Returns
    -------
    RouteAssessment
        With ``interval_j`` None.
    """
    from skidsteer.model.kinematics import commanded_wheel_speeds

    t = np.linspace(0.0, ARC_ASSESS_S, 21)
    wl, wr = commanded_wheel_speeds(np.full(t.size, float(speed)), np.full(t.size, float(radius)), vehicle.r, vehicle.B)
    a = assess_trajectory(params_path, Trajectory(t, np.asarray(wl, float), np.asarray(wr, float), np.full(t.size, float(pitch)), [terrain] * t.size),
                          vehicle, law=law)
    return replace(a, interval_status=IntervalStatus.NOT_COVERED, interval_j=None, energy_j=math.nan,
                   interval_notes=("a constant arc has no duration: check a timed trajectory (t,v,radius) for an energy interval",))


def map_with_params_file(tmap: Any, vehicle: P.Vehicle, path: str, terrain_name: str | None = None) -> tuple[Any, P.Vehicle, str | None, list[str]]:
    """A fit's parameter file applied to a map for planning.

    The file's vehicle symbols replace the vehicle's values, its terrain symbols those of one
    map terrain: ``terrain_name``, else the terrain the file was fitted on.

    Parameters
    ----------
    tmap : TerrainMap
        The map.
    vehicle : Vehicle
        The map's (or the user's) vehicle; the file must have been fitted on it.
    path : str
        The parameter file (``skidsteer fit --out``).
    terrain_name : str, optional
        The map terrain the file's terrain values describe.

    Returns
    -------
    tuple
        ``(map, vehicle, terrain, notes)``: the map and vehicle with the values, the map
        terrain that received the terrain values (None when the file has none), and one
        note per thing applied or ignored.
    """
    from skidsteer.model.params_file import read_params_effects

    from .maps import map_with_values

    params = PF.load_params_file(path)
    PF.require_params_vehicle(path, vehicle)
    vals = {k: p.value for k, p in params.items()}
    tkeys = sorted(k for k in vals if k in TERRAIN_KEYS)
    notes = [f"{path}: vehicle values {', '.join(sorted(k for k in vals if k not in TERRAIN_KEYS)) or 'none'} applied"]
    name = None
    if tkeys:
        name = terrain_name or PF.params_file_terrain(path)
        names = [t.name for t in tmap.terrains]
        if name is None:
            raise InputError(f"{path}: the file does not say which terrain it was fitted on; pass `terrain_name` (one of {', '.join(names)})", param="terrain_name")
        if name not in names:
            raise InputError(f"{path}: terrain {name!r} is not on map {tmap.name!r} (its terrains: {', '.join(names)}); pass `terrain_name`", param="terrain_name")
        notes.append(f"{path}: terrain values {', '.join(tkeys)} applied to {name!r}")
    tmap, vehicle = map_with_values(tmap, vehicle, vals, name)
    eff_names, _ = read_params_effects(path)  # checked: an unknown effect is refused, not ignored
    if eff_names:
        used, left = power_effects(eff_names)
        if used:
            notes.append(f"{path}: effects {', '.join(e.name for e in used)} are in the planner's model (search cost, speeds, limits "
                         "and energy_j)")
        if left:
            notes.append(f"{path}: effects {', '.join(left)} are left out of the energy (a report of the drive, not what the motors draw)")
    return tmap, vehicle, name, notes


def robot_for_map(path: str, tmap: Any, vehicle: P.Vehicle, terrain_name: str | None = None) -> Any:
    """The calibrated robot of a parameter file on a map (after :func:`map_with_params_file`).

    Parameters
    ----------
    path : str
        The parameter file.
    tmap : TerrainMap
        The map with the file's values applied (its terrains are the robot's).
    vehicle : Vehicle
        The vehicle with the file's values applied.
    terrain_name : str, optional
        The map terrain the file's terrain values describe (default: the file's).

    Returns
    -------
    RobotModel
        Its effects are those of the file that draw power (:func:`power_effects`) and the
        reporting-only ones (left out of every energy).
    """
    from skidsteer.model.params_file import read_params_effects
    from skidsteer.model.robot import RobotModel

    names, values = read_params_effects(path)
    used, _ = power_effects(names)
    from skidsteer.model.effects import candidates

    lib = candidates(None)
    reporting = [lib[n] for n in names if n in lib and getattr(lib[n], "reporting_only", False)]
    cal = terrain_name or PF.params_file_terrain(path)
    unc = read_uncertainty(path)
    return RobotModel(vehicle, {t.name: t for t in tmap.terrains}, tuple(used) + tuple(reporting), dict(values), (cal,) if cal else (), unc,
                      source=str(path))


def robot_on_map(robot: Any, tmap: Any) -> tuple[Any, Any, list[str]]:
    """A calibrated robot on a map: the map with the robot's fitted terrain values, and the robot with the map's terrains.

    The map's zones of the terrain the robot was calibrated on take its fitted values (the
    parameter file's, by :func:`map_with_params_file`, as ``plan`` applies them); the other
    zones keep their own values and lie outside the calibration. A map without the
    calibrated terrain keeps all its values (a note says so).

    Parameters
    ----------
    robot : RobotModel
        The robot (``model.robot.robot_from_params_file``).
    tmap : TerrainMap or None
        The map (None: nothing to apply).

    Returns
    -------
    tmap : TerrainMap or None
    robot : RobotModel
        Its ``terrains`` those of the map (the calibrated one with the fitted values).
    notes : list of str
    """
    from dataclasses import replace as dc_replace

    if tmap is None:
        return None, robot, []
    names = [t.name for t in tmap.terrains]
    cal = robot.calibrated[0] if robot.calibrated else None
    notes: list[str] = []
    if robot.source and (cal is None or cal in names):
        tmap, veh, _, notes = map_with_params_file(tmap, robot.vehicle, robot.source, cal)
        robot = replace(robot, vehicle=veh)
    else:
        tmap = dc_replace(tmap, terrains=tuple(robot.terrains.get(t.name, t) if t.name in robot.calibrated else t for t in tmap.terrains))
        if cal is not None and cal not in names:
            notes.append(f"map {tmap.name!r} has no {cal!r} (the terrain the robot was calibrated on): its terrains keep their own values, "
                         "outside the calibration")
    return tmap, dc_replace(robot, terrains={t.name: t for t in tmap.terrains}), notes


__all__ = ["robot_on_map", "route_profile_energy", "Trajectory", "RouteAssessment", "distinct_samples", "assess_trajectory", "power_effects", "route_trajectory", "profile_trajectory", "route_profile_trajectory", "assess_profile", "assess_route_profile", "assess_arc", "map_with_params_file", "robot_for_map", "TERRAIN_KEYS"]
