"""The chapter's characteristic numbers (section 4.1 and 5.2), computed from the model, and
the calibration of unpublished parameters to them.

Published (Yu, Collins & Chuy 2011, modified Pioneer 3-AT on lab vinyl):

* at 0.2 m/s the inner motor consumes power above r_upper ~ 10^1.1 m, generates between
  r_lower ~ 10^0 m and r_upper, and consumes again below r_lower (Figs. 8, 11);
* the outer motor's power at very large radius is ~ 3 W with the exponential friction
  model and ~ 35 W with Coulomb friction (Fig. 8);
* at 0.7 m/s and 1.2 m the outer motor needs ~ 58 W > 51 W, the total ~ 58 W (Fig. 17).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .measurement.fitting import FitResult, fit
from .parameter import Parameter
from .params import DEFAULT_FREE, Terrain, Vehicle, with_values
from .steady import steady_state

# (value, tolerance) of each published characteristic
PUBLISHED = {
    "log10_r_lower": (0.0, 0.1),  # decades
    "log10_r_upper": (1.1, 0.1),
    "outer_power_large_radius_exponential_w": (3.0, 0.10),  # relative
    "outer_power_large_radius_coulomb_w": (35.0, 0.10),
    "arc_0p7_1p2_outer_w": (58.0, 0.10),
    "arc_0p7_1p2_total_w": (58.0, 0.10),
}
LARGE_RADIUS_M = 1e4  # the chapter's largest commanded radius (Figs. 6-12)
SWEEP_SPEED = 0.2  # m/s, Figs. 6-12
ARC_SPEED, ARC_RADIUS = 0.7, 1.2  # Fig. 17


def inner_power(vehicle: Vehicle, terrain: Terrain, radius: Any, speed: float = SWEEP_SPEED, law: str = "exponential") -> np.ndarray:
    """Inner (left, CCW) motor power P_l [W] at commanded radius ``radius`` [m].

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The model.
    radius : float or array (N,)
        Commanded radius [m].
    speed : float
        Commanded speed [m/s] (default the chapter's sweep speed).
    law : str
        Friction law, ``exponential`` or ``coulomb``.

    Returns
    -------
    ndarray (N,)
        P_l [W] (negative: the motor generates).
    """
    return steady_state(vehicle, terrain, speed, radius, law=law).left.P  # type: ignore[arg-type]


def inner_transition_radii(vehicle: Vehicle, terrain: Terrain, speed: float = SWEEP_SPEED, lo: float = -0.7, hi: float = 4.0) -> tuple[float, float]:
    """(r_lower, r_upper) [m]: commanded radii where the inner motor's power changes sign.

    r_upper is the largest radius below which the inner motor generates; r_lower the
    smallest radius above which it generates. NaN where the model has no such crossing.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The model.
    speed : float
        Commanded speed [m/s].
    lo, hi : float
        The search range of log10 of the radius.

    Returns
    -------
    tuple of float
        (r_lower, r_upper) [m].
    """
    e = np.linspace(lo, hi, 471)
    P = inner_power(vehicle, terrain, 10.0**e, speed)
    s = np.sign(P)
    idx = np.flatnonzero(s[:-1] * s[1:] < 0)
    if idx.size == 0:
        return math.nan, math.nan

    def f(x: float) -> float:
        return float(inner_power(vehicle, terrain, np.array([10.0**x]), speed)[0])

    from scipy.optimize import brentq  # scipy.optimize only when a root is sought (start-up)

    roots = [brentq(f, e[k], e[k + 1], xtol=1e-6) for k in idx]
    neg_to_pos = [r for r, k in zip(roots, idx) if s[k] < 0]  # P < 0 below, > 0 above: r_upper
    pos_to_neg = [r for r, k in zip(roots, idx) if s[k] > 0]  # P > 0 below, < 0 above: r_lower
    r_upper = 10.0 ** max(neg_to_pos) if neg_to_pos else math.nan
    r_lower = 10.0 ** min(pos_to_neg) if pos_to_neg else math.nan
    return r_lower, r_upper


@dataclass(frozen=True)
class Characteristics:
    """The model's values of the chapter's characteristic numbers.

    Attributes
    ----------
    r_lower_m, r_upper_m : float
        The inner motor's transition radii [m] (Fig. 8).
    outer_large_exponential_w, outer_large_coulomb_w : float
        Outer motor power at a large radius [W], both friction laws.
    arc_outer_w, arc_inner_w, arc_total_w : float
        Motor powers on the Fig. 17 arc [W].
    limit_w, total_limit_w : float
        Per-motor and vehicle power limits [W].
    arc_feasible : bool
        Whether the Fig. 17 arc is within the limits.
    """

    r_lower_m: float
    r_upper_m: float
    outer_large_exponential_w: float
    outer_large_coulomb_w: float
    arc_outer_w: float
    arc_inner_w: float
    arc_total_w: float
    limit_w: float
    total_limit_w: float
    arc_feasible: bool

    def as_targets(self) -> dict[str, float]:
        """The numbers compared with ``PUBLISHED`` (radii as log10)."""
        return {
            "log10_r_lower": math.log10(self.r_lower_m) if self.r_lower_m > 0 else math.nan,
            "log10_r_upper": math.log10(self.r_upper_m) if self.r_upper_m > 0 else math.nan,
            "outer_power_large_radius_exponential_w": self.outer_large_exponential_w,
            "outer_power_large_radius_coulomb_w": self.outer_large_coulomb_w,
            "arc_0p7_1p2_outer_w": self.arc_outer_w,
            "arc_0p7_1p2_total_w": self.arc_total_w,
        }

    def comparison(self) -> list[dict[str, Any]]:
        """Published value, model value, error and whether within the target tolerance."""
        rows = []
        for key, model in self.as_targets().items():
            pub, tol = PUBLISHED[key]
            if key.startswith("log10"):
                err = model - pub
                ok = abs(err) <= tol + 1e-12
                rows.append({"quantity": key, "published": pub, "model": model, "error": err, "unit": "decade", "tolerance": tol, "within": bool(ok)})
            else:
                err = model / pub - 1.0
                ok = abs(err) <= tol + 1e-12
                rows.append({"quantity": key, "published": pub, "model": model, "error": err, "unit": "relative", "tolerance": tol, "within": bool(ok)})
        return rows

    def to_dict(self) -> dict[str, Any]:
        """The numbers as JSON."""
        return {
            "inner_transition_radii_m": [self.r_lower_m, self.r_upper_m],
            "outer_power_large_radius_w": {"exponential": self.outer_large_exponential_w, "coulomb": self.outer_large_coulomb_w},
            "arc_0p7_1p2": {
                "outer_w": self.arc_outer_w,
                "inner_w": self.arc_inner_w,
                "total_w": self.arc_total_w,
                "limit_w": self.limit_w,
                "total_limit_w": self.total_limit_w,
                "feasible": self.arc_feasible,
            },
        }


def characteristics(vehicle: Vehicle, terrain: Terrain) -> Characteristics:
    """The chapter's characteristic numbers computed with the model.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The model.

    Returns
    -------
    Characteristics
    """
    r_lo, r_hi = inner_transition_radii(vehicle, terrain)
    big = steady_state(vehicle, terrain, SWEEP_SPEED, LARGE_RADIUS_M)
    big_c = steady_state(vehicle, terrain, SWEEP_SPEED, LARGE_RADIUS_M, law="coulomb")
    arc = steady_state(vehicle, terrain, ARC_SPEED, ARC_RADIUS)
    return Characteristics(
        r_lower_m=r_lo,
        r_upper_m=r_hi,
        outer_large_exponential_w=float(big.right.P[0]),
        outer_large_coulomb_w=float(big_c.right.P[0]),
        arc_outer_w=float(arc.right.P[0]),
        arc_inner_w=float(arc.left.P[0]),
        arc_total_w=float(arc.P_total[0]),
        limit_w=vehicle.P_max,
        total_limit_w=vehicle.total_power_limit,
        arc_feasible=not arc.violations(0),
    )


def _residuals(ch: Characteristics, weights: dict[str, float] | None = None) -> np.ndarray:
    out = []
    for key, model in ch.as_targets().items():
        pub, tol = PUBLISHED[key]
        w = 1.0 if weights is None else weights.get(key, 1.0)
        if not math.isfinite(model):
            out.append(10.0 * w)  # the crossing is missing: a large, finite penalty
        elif key.startswith("log10"):
            out.append(w * (model - pub) / tol)
        else:
            out.append(w * (model / pub - 1.0) / tol)
    return np.asarray(out)


CALIBRATION_BOUNDS: dict[str, tuple[float, float]] = {
    "mu": (0.1, 1.5),
    "K": (2e-4, 0.05),
    "c_rr": (0.005, 0.3),
    "L": (0.2, 0.7),
    "C": (0.0, 0.19),
}


@dataclass(frozen=True)
class Calibration:
    """The unpublished parameters fitted to the chapter's numbers.

    Attributes
    ----------
    fit : FitResult
        The least-squares fit.
    vehicle, terrain : Vehicle, Terrain
        The fitted model.
    before, after : Characteristics
        The numbers before and after the fit.
    notes : list of str
    """

    fit: FitResult
    vehicle: Vehicle
    terrain: Terrain
    before: Characteristics
    after: Characteristics
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The calibration as JSON."""
        return {
            "fit": self.fit.to_dict(),
            "before": self.before.comparison(),
            "after": self.after.comparison(),
            "notes": self.notes,
        }


#: the floor the chapter's characteristic numbers were measured on
CHAPTER_TERRAIN = "vinyl"
#: the robot they were measured with (its embedded file)
CHAPTER_VEHICLE = "pioneer3at"


def require_chapter_model(vehicle: Vehicle, terrain: Terrain, free: Sequence[str] = ()) -> None:
    """Refuse to fit another robot or floor to the chapter's numbers.

    The published characteristics (transition radii, powers) are those of the chapter's
    modified Pioneer 3-AT on lab vinyl: fitting a Husky on ice to them gives the Pioneer's
    friction labelled as the Husky's. The vehicle is the chapter's when every value its
    embedded file marks ``published`` (B, r, R_e, K_T, gear, eta, P_max, ...) is the same
    (those being fitted aside); the terrain when it is the lab's vinyl.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The model to calibrate.
    free : sequence of str
        The parameters being fitted (their starting values may differ).

    Raises
    ------
    InputError
        Naming the values that differ, and pointing to ``skidsteer fit`` for other robots.
    """
    from .errors import InputError
    from .params import vehicle as load_vehicle

    ref = load_vehicle(CHAPTER_VEHICLE)
    keys = [k for k, src in ref.sources.items() if str(src).startswith("published") and k not in free and hasattr(vehicle, k)]
    differ = [k for k in keys if not _same(getattr(vehicle, k), getattr(ref, k))]
    if differ:
        shown = ", ".join(f"{k} {getattr(vehicle, k):g} vs {getattr(ref, k):g}" for k in differ[:4])
        raise InputError(
            f"calibrate fits to the chapter's published numbers, measured with its Pioneer 3-AT on lab vinyl: vehicle "
            f"{vehicle.name!r} is not that robot ({shown}); calibrate another vehicle from its own logs with `skidsteer fit`",
            param="vehicle",
        )
    if terrain.name != CHAPTER_TERRAIN:
        raise InputError(
            f"calibrate fits to the chapter's published numbers, measured on lab vinyl: terrain {terrain.name!r} is another "
            f"floor (its values would be vinyl's under its name); fit it from logs with `skidsteer fit`",
            param="terrain",
        )


def _same(a: Any, b: Any) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=0.0) or (math.isinf(float(a)) and a == b)


def calibrate(vehicle: Vehicle, terrain: Terrain, free: Sequence[str] | dict[str, tuple[float, float]] = DEFAULT_FREE, max_nfev: int = 60) -> Calibration:
    """Fit the unpublished parameters to the chapter's characteristic numbers.

    Each residual is the model's error over its published tolerance (0.1 decade for the
    transition radii, 10 % for the powers), so a residual within [-1, 1] meets the target.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The starting model.
    free : sequence of str or dict of str to (float, float)
        The parameters to fit, optionally with bounds (default ``params.DEFAULT_FREE``, as
        ``skidsteer calibrate``; bounds from ``CALIBRATION_BOUNDS``).
    max_nfev : int
        Largest number of model evaluations.

    Returns
    -------
    Calibration
    """
    bounds = free if isinstance(free, dict) else {k: CALIBRATION_BOUNDS.get(k, (0.0, math.inf)) for k in free}
    require_chapter_model(vehicle, terrain, free=tuple(bounds))
    from .params import PARAMETER_SPEC

    start = {**{k: getattr(vehicle, k) for k in PARAMETER_SPEC if hasattr(vehicle, k)}, **{k: getattr(terrain, k) for k in PARAMETER_SPEC if hasattr(terrain, k)}}
    params = {k: Parameter(k, float(v), PARAMETER_SPEC[k][0], *bounds.get(k, (-math.inf, math.inf)), vary=k in bounds) for k, v in start.items()}

    def residual(values: dict[str, float]) -> np.ndarray:
        try:
            v, t = with_values(vehicle, terrain, {k: values[k] for k in bounds})
        except Exception:
            return np.full(len(PUBLISHED), 10.0)
        return _residuals(characteristics(v, t))

    res = fit(residual, params, max_nfev=max_nfev, diff_step=1e-4)
    v, t = with_values(vehicle, terrain, {k: res.params[k].value for k in bounds})
    return Calibration(res, v, t, characteristics(vehicle, terrain), characteristics(v, t))


__all__ = ["PUBLISHED", "CALIBRATION_BOUNDS", "Characteristics", "characteristics", "inner_transition_radii", "calibrate", "Calibration",
           "require_chapter_model", "CHAPTER_VEHICLE", "CHAPTER_TERRAIN"]


FIG18_DURATION_S = 10.0  # [s] long enough for the outer wheel to settle at its power limit


def fig18_run(vehicle: Vehicle, terrain: Terrain) -> Any:
    """The chapter's Fig. 18 case in closed loop: ``ARC_SPEED`` on the ``ARC_RADIUS`` commanded radius.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The plant.

    Returns
    -------
    SimResult
        The 10 s run logged at 50 Hz (``simulate.simulate``).
    """
    from .programs import Program, Segment
    from .simulate import simulate

    prog = Program("fig18", (Segment(FIG18_DURATION_S, ARC_SPEED, ARC_RADIUS),), accel=1.0)
    return simulate(vehicle, terrain, prog, rate_hz=50.0)


def fig18_summary(sim: Any) -> dict[str, float]:
    """Settled wheel speeds against the commands over the last 2 s of the Fig. 18 run.

    Parameters
    ----------
    sim : SimResult
        ``fig18_run``'s result.

    Returns
    -------
    dict
        Commanded and settled wheel speeds [rad/s] of both sides, the outer wheel's
        shortfall [%] and power [W], and the share of the time its drive is power-limited.
    """
    tail = sim.t >= sim.t[-1] - 2.0
    cmd = float(np.mean(sim.cmd_omega_r[tail]))
    got = float(np.mean(sim.omega_r[tail]))
    return {
        "outer_commanded_rad_s": cmd,
        "outer_settled_rad_s": got,
        "outer_shortfall_pct": 100.0 * (1.0 - got / cmd),
        "outer_power_w": float(np.mean(sim.P_r[tail])),
        "inner_commanded_rad_s": float(np.mean(sim.cmd_omega_l[tail])),
        "inner_settled_rad_s": float(np.mean(sim.omega_l[tail])),
        "outer_power_limited_fraction": float(np.mean(sim.sat_power_r[tail])),
    }


def _notes(unmet: list[str]) -> list[str]:
    """Why a published number is missed: what the chapter's constants allow (CALIBRATION.md)."""
    notes = []
    if "log10_r_lower" in unmet:
        notes.append(
            "r_lower cannot be brought within 0.1 decade of 10^0 m together with the other numbers: with the "
            "published motor constants (K_T, gear, eta, R_e) the inner motor stops generating where "
            "omega_l = eta R_e |tau_l| / (K_T gear eta)^2, and the friction that gives 3 W / 35 W / 58 W puts that "
            "crossing near 10^0.13 m; the best fit is shown (scenarios/CALIBRATION.md)."
        )
    if any(k.startswith("arc_0p7") for k in unmet):
        notes.append("the 0.7 m/s, 1.2 m arc power is outside 10 % of the published 58 W; see scenarios/CALIBRATION.md")
    return notes


@dataclass(frozen=True)
class Reproduction:
    """The chapter's numbers and its Fig. 18 closed loop, reproduced with the model.

    Attributes
    ----------
    vehicle, terrain : Vehicle, Terrain
        The model.
    characteristics : Characteristics
        The characteristic numbers.
    fig18 : SimResult
        The Fig. 18 closed-loop run.
    closed_loop : dict
        ``fig18_summary`` of that run.
    """

    vehicle: Vehicle
    terrain: Terrain
    characteristics: Characteristics
    fig18: Any = field(repr=False)
    closed_loop: dict[str, float] = field(default_factory=dict)

    @property
    def unmet(self) -> list[str]:
        """The published numbers the model misses beyond their tolerance."""
        return [r["quantity"] for r in self.characteristics.comparison() if not r["within"]]

    def to_dict(self) -> dict[str, Any]:
        """The report of `skidsteer reproduce` (without its figures)."""
        unmet = self.unmet
        return self.characteristics.to_dict() | {
            "vehicle": self.vehicle.name, "terrain": self.terrain.name, "comparison": self.characteristics.comparison(),
            "targets_met": not unmet, "unmet": unmet, "notes": _notes(unmet), "fig18_closed_loop": self.closed_loop,
        }


def reproduce(vehicle: Vehicle, terrain: Terrain) -> Reproduction:
    """The chapter's characteristic numbers and its Fig. 18 closed loop with this model.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The model.

    Returns
    -------
    Reproduction
    """
    sim = fig18_run(vehicle, terrain)
    return Reproduction(vehicle, terrain, characteristics(vehicle, terrain), sim, fig18_summary(sim))


__all__ += ["fig18_run", "fig18_summary", "Reproduction", "reproduce"]
