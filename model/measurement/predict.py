"""One-step (inverse-dynamics) prediction of a measurement log: the predictor that
``compare``, ``fit``, ``diagnose`` and ``experiment`` share.

From the *measured* wheel speeds and their derivatives (the documented filter of
``signals``), the chapter's inverse dynamics (eq 26) gives the motor torques, the motor model
(eqs 36, 27, 45) the currents, voltages and per-motor power. Nothing is integrated, so errors
do not accumulate; it tests the resistance and motor models sample by sample.

**Ground.** The base model is the chapter's: flat ground. A logged ``pitch`` is handed to
the effects (``StepContext.pitch``) and is used only when asked for: the ``grade`` effect
adds the gravity along the heading, ``r m g sin(pitch)/2`` per side (times ``grade_k``) and
the cos(pitch) reduction of the normal load (``Grade.loads``). Gravity is therefore counted
once, and never without the user (or ``diagnose``) choosing it.

The two traps of real logs are handled explicitly, and every report counts them:

* **standstill**: when both wheel surface speeds are below ``v_still`` (0.03 m/s by default)
  static friction holds whatever torque is applied and the sliding-friction model does not
  determine the torque; those samples are *excluded*, and so are the samples within half a
  filter window of a standstill (breakaway, and the window would straddle the stop);
* **noisy, quantised speeds**: speeds and accelerations are estimated by a local polynomial
  (Savitzky-Golay) fit; every used sample is *smoothed* (count reported), samples in a
  segment shorter than the window are *excluded*.
"""

from __future__ import annotations

from dataclasses import dataclass
from collections import OrderedDict
from typing import Any, Mapping

import numpy as np

from .. import dynamics as D
from .. import power as PW
from ..effect_api import StepContext
from ..effects import apply_electrical, combined_loads, extra_torques
from ..friction import shear_field
from .logs import MeasurementLog
from ..params import G, PARAMETER_SPEC, Terrain, Vehicle, with_values
from ..robot import DriveModel
from .signals import DerivativeFilter, quantum, smooth_derivative

V_STILL = 0.03  # [m/s] wheel surface speed below which a side is at standstill
CHANNELS = ("i_l", "i_r", "u_l", "u_r", "P_l", "P_r", "omega_l", "omega_r")


@dataclass(frozen=True)
class Exclusion:
    """Samples a rule excluded from (or smoothed for) the comparison, and why.

    Attributes
    ----------
    rule : str
        The rule's name (``standstill``, ``short-segment``, ...).
    count : int
        Samples concerned.
    action : str
        ``"excluded"`` or ``"smoothed"``.
    reason : str
        In words.
    """

    rule: str
    count: int
    action: str  # "excluded" or "smoothed"
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """The exclusion as the reports' JSON object.

        Returns
        -------
        dict
            ``rule``, ``count``, ``action``, ``reason``.
        """
        return {"rule": self.rule, "count": self.count, "action": self.action, "reason": self.reason}


@dataclass(frozen=True)
class Prepared:
    """The parameter-independent part of a one-step prediction for one log.

    Attributes
    ----------
    log : MeasurementLog
    t : ndarray (N,)
        Time [s], over all rows of the log.
    omega_l, omega_r : ndarray (N,)
        Smoothed wheel speeds [rad/s] (the measurement where no estimate exists).
    domega_l, domega_r : ndarray (N,)
        Their derivatives [rad/s^2] (0 where no estimate exists).
    pitch : ndarray (N,)
        Logged grade [rad] (0 where not logged).
    mask : ndarray of bool (N,)
        The samples that are predicted.
    exclusions : tuple of Exclusion
    filter_text : str
        The derivative filter, in words.
    window : int
        The filter window [samples].
    weights : ndarray (N,)
        Time each sample represents [s] (0 outside the mask).
    """

    log: MeasurementLog
    t: np.ndarray
    omega_l: np.ndarray
    omega_r: np.ndarray
    domega_l: np.ndarray
    domega_r: np.ndarray
    pitch: np.ndarray
    mask: np.ndarray
    exclusions: tuple[Exclusion, ...]
    filter_text: str
    window: int
    weights: np.ndarray  # time each sample represents [s] (0 outside the mask)

    @property
    def n_used(self) -> int:
        """Number of predicted samples."""
        return int(self.mask.sum())


@dataclass(frozen=True)
class Prediction:
    """Predicted channels for one log, arrays (N,) over the log's rows (NaN where excluded).

    Attributes
    ----------
    kind : str
        ``"one-step"`` or ``"rollout"``.
    t : ndarray (N,)
        Time [s].
    left, right : MotorState
        Per side: wheel torque ``tau`` [N m], current ``i`` [A], voltage ``U`` [V],
        per-motor power ``P`` [W] (``U i``), and the wheel speed ``omega`` [rad/s] used
        (one-step: smoothed measurement; rollout: simulated).
    mask : ndarray of bool (N,)
        Samples predicted.
    exclusions : tuple of Exclusion
        With counts and reasons.
    filter_text : str
        The derivative filter, in words.
    """

    kind: str
    t: np.ndarray
    left: PW.MotorState
    right: PW.MotorState
    mask: np.ndarray
    exclusions: tuple[Exclusion, ...] = ()
    filter_text: str = ""

    def channel(self, name: str) -> np.ndarray:
        """The predicted channel ``name``.

        Parameters
        ----------
        name : str
            A log column of a side: one of ``CHANNELS``, or ``tau_l``/``tau_r``.

        Returns
        -------
        ndarray (N,)
        """
        quantity, _, side = name.rpartition("_")
        field = {"omega": "omega", "tau": "tau", "i": "i", "u": "U", "P": "P"}.get(quantity)
        if field is None or side not in ("l", "r"):
            raise KeyError(f"{name!r} is not a predicted channel (one of {', '.join(CHANNELS)}, tau_l, tau_r)")
        return getattr(self.left if side == "l" else self.right, field)


# ---------------------------------------------------------------------------------------
# one-step prediction


def prepare(log: MeasurementLog, vehicle: Vehicle, *, filt: DerivativeFilter = DerivativeFilter(), v_still: float = V_STILL) -> Prepared:
    """Smooth and differentiate the wheel speeds, and decide which samples are predicted.

    Parameters
    ----------
    log : MeasurementLog
        The measured log.
    vehicle : Vehicle
        Its wheel radius turns ``v_still`` [m/s] into a wheel speed.
    filt : DerivativeFilter
        Derivative filter of the wheel accelerations.
    v_still : float
        Standstill threshold on the wheel surface speed [m/s].

    Returns
    -------
    Prepared
    """
    t = log.t
    N = t.size
    sl = smooth_derivative(t, log["omega_l"], log.segments, filt)
    sr = smooth_derivative(t, log["omega_r"], log.segments, filt)
    valid = sl.valid & sr.valid
    exclusions: list[Exclusion] = []
    dt = log.dt_median
    ftext = filt.describe(dt)
    q = [quantum(log[c]) for c in ("omega_l", "omega_r")]
    qtext = (f"; speeds are quantised to {np.nanmean(q):.4g} rad/s ({np.nanmean(q) * vehicle.r:.4g} m/s)"
             if any(np.isfinite(q)) else "")
    exclusions.append(Exclusion(
        "derivative-filter", int(valid.sum()), "smoothed",
        f"wheel speeds smoothed and differentiated by a {ftext}{qtext}",
    ))
    short = ~valid
    if short.any():
        exclusions.append(Exclusion(
            "short-segment", int(short.sum()), "excluded",
            f"in segments shorter than the {sl.window}-sample filter window: no derivative estimate",
        ))
    w_still = v_still / vehicle.r
    still = (np.abs(log["omega_l"]) < w_still) & (np.abs(log["omega_r"]) < w_still)
    near = np.zeros(N, bool)
    if still.any():  # within half a window of a standstill sample (a dilation by cumulative sums)
        half = sl.window // 2
        c = np.concatenate([[0], np.cumsum(still)])
        i = np.arange(N)
        near = (c[np.minimum(i + half + 1, N)] - c[np.maximum(i - half, 0)]) > 0
        near &= ~still
    n_still = int((still & valid).sum())
    n_near = int((near & valid).sum())
    if n_still:
        exclusions.append(Exclusion(
            "standstill", n_still, "excluded",
            f"both wheel surface speeds below {v_still:g} m/s: static friction holds whatever torque is applied, "
            "the sliding-friction model does not determine it",
        ))
    if n_near:
        exclusions.append(Exclusion(
            "near-standstill", n_near, "excluded",
            f"within {sl.window // 2} samples of a standstill: breakaway from static friction, and the filter window straddles the stop",
        ))
    mask = valid & ~still & ~near
    pitch = np.zeros(N)
    if log.has("pitch"):
        pitch = log["pitch"].copy()
        bad = np.isnan(pitch) & mask
        if bad.any():
            exclusions.append(Exclusion("pitch-missing", int(bad.sum()), "excluded", "pitch is logged but empty at these samples"))
        mask &= ~np.isnan(pitch)
        pitch = np.where(np.isnan(pitch), 0.0, pitch)
    wts = np.where(mask, sample_weights(log), 0.0)
    wl = np.where(valid, sl.y, log["omega_l"])
    wr = np.where(valid, sr.y, log["omega_r"])
    return Prepared(log, t, wl, wr, np.nan_to_num(sl.dy), np.nan_to_num(sr.dy), pitch, mask, tuple(exclusions), ftext, sl.window, wts)


def sample_weights(log: MeasurementLog) -> np.ndarray:
    """The time each sample stands for: half the steps to its neighbours within its segment.

    The trapezoidal rule's weights, so ``sum(w * y)`` is the integral of ``y`` over each
    segment (a two-sample segment gives each sample half its span).

    Parameters
    ----------
    log : MeasurementLog
        Times [s] and contiguous segments.

    Returns
    -------
    ndarray (N,)
        [s]; 0 for a segment of one sample.
    """
    t = log.t
    wts = np.zeros(t.size)
    for a, b in log.segments:
        tt = t[a:b]
        if tt.size > 1:
            wts[a:b] = np.gradient(tt) if tt.size > 2 else np.full(tt.size, (tt[-1] - tt[0]) / 2)
            wts[a] *= 0.5 if tt.size > 2 else 1.0
            wts[b - 1] *= 0.5 if tt.size > 2 else 1.0
    return wts


# Sliding friction per patch, cached per log. The shear-stress integral is linear in the
# patch's pressure and in mu, and the shear displacement of every quadrature node does not
# depend on K: the displacements (``friction.shear_field``) are computed once per set of
# wheel speeds and geometry, and the friction of each of the four patches at unit pressure
# and mu = 1 for a given K costs one exponential per node. Any load split (``loads`` hooks),
# mu, c_rr or K is then cheap; only alpha or the patch geometry recompute the displacements.
_FIELDS: "OrderedDict[tuple, tuple]" = OrderedDict()
_BASIS: "OrderedDict[tuple, tuple[np.ndarray, ...]]" = OrderedDict()
_BASIS_SIZE = 24


def _lru_get(cache: OrderedDict, key: tuple, make: Any) -> Any:
    hit = cache.get(key)
    if hit is None:
        hit = cache[key] = make()
        while len(cache) > _BASIS_SIZE:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return hit


def patch_basis(omega_l: np.ndarray, omega_r: np.ndarray, vehicle: Vehicle, terrain: Terrain) -> tuple[np.ndarray, ...]:
    """Sliding friction of the four patches at unit pressure and mu = 1.

    ``F_side = mu (p_front basis_front + p_rear basis_rear)`` equals
    ``friction.sliding_friction_side`` with those pressures (linearity of eq 9 in p and mu).
    Cached by the speeds' contents and the geometry (r, B, b, L, C, alpha), then by K.

    Parameters
    ----------
    omega_l, omega_r : ndarray (N,)
        Wheel speeds [rad/s].
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.

    Returns
    -------
    front_left, rear_left, front_right, rear_right : ndarray (N,)
        Friction [N per Pa].
    """
    wl = np.ascontiguousarray(omega_l, dtype=float)
    wr = np.ascontiguousarray(omega_r, dtype=float)
    v, ter = vehicle, terrain
    gkey = (wl.size, hash(wl.tobytes()), hash(wr.tobytes()), v.r, v.B, v.b, v.L, v.C, float(ter.alpha))
    geo = dict(r=v.r, B=v.B, b=v.b, L=v.L, C=v.C, alpha=float(ter.alpha))
    fields = _lru_get(_FIELDS, gkey, lambda: tuple(shear_field(wl, wr, side, **geo) for side in (-1, 1)))

    def make() -> tuple[np.ndarray, ...]:
        fl, rl = fields[0].patch_friction(float(ter.K))
        fr, rr = fields[1].patch_friction(float(ter.K))
        return fl, rl, fr, rr

    return _lru_get(_BASIS, gkey + (float(ter.K),), make)


def resistance(
    omega_l: np.ndarray, omega_r: np.ndarray, vehicle: Vehicle, terrain: Terrain, loads: D.Loads | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Resistance torques at the wheels on flat ground, through the cached per-patch friction.

    Equal to ``dynamics.resistance_torques(..., Contact(loads=loads))`` (the same quadrature,
    evaluated per patch through ``patch_basis``): sliding friction plus rolling resistance
    ``c_rr`` times each side's share of the weight.

    Parameters
    ----------
    omega_l, omega_r : ndarray (N,)
        Wheel speeds [rad/s].
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    loads : Loads, optional
        Normal-load split (fractions of the weight per patch, scalars or (N,)); default even.

    Returns
    -------
    tau_l_Res, tau_r_Res : ndarray (N,)
        [N m].
    """
    loads = D.EVEN_LOADS if loads is None else loads
    wl = np.asarray(omega_l, float)
    wr = np.asarray(omega_r, float)
    fl, rl, fr, rr = patch_basis(wl, wr, vehicle, terrain)
    pw = vehicle.m * G / D.patch_area(vehicle)  # pressure [Pa] per unit load fraction
    F_l = terrain.mu * pw * (loads.front_left * fl + loads.rear_left * rl)
    F_r = terrain.mu * pw * (loads.front_right * fr + loads.rear_right * rr)
    f_l = D.rolling_resistance(wl, vehicle, terrain.c_rr, loads.front_left + loads.rear_left, 1.0)
    f_r = D.rolling_resistance(wr, vehicle, terrain.c_rr, loads.front_right + loads.rear_right, 1.0)
    return vehicle.r * (F_l + f_l), vehicle.r * (F_r + f_r)


def split_values(values: Mapping[str, float] | None, vehicle: Vehicle, terrain: Terrain) -> tuple[Vehicle, Terrain, dict[str, float]]:
    """Apply the chapter's symbols in ``values`` to the vehicle and terrain.

    Parameters
    ----------
    values : mapping str -> float, optional
        Chapter symbols and effect parameters.
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.

    Returns
    -------
    vehicle, terrain : Vehicle, Terrain
        With the chapter symbols applied.
    values : dict str -> float
        All values: chapter symbols filled from the models, effect parameters as given.
    """
    values = dict(values or {})
    chapter = {k: v for k, v in values.items() if k in PARAMETER_SPEC}
    if chapter:
        vehicle, terrain = with_values(vehicle, terrain, chapter)
    full = {k: float(getattr(vehicle, k)) for k in PARAMETER_SPEC if hasattr(vehicle, k)}
    full.update({k: float(getattr(terrain, k)) for k in PARAMETER_SPEC if hasattr(terrain, k)})
    full.update(values)
    return vehicle, terrain, full


def one_step(
    log: MeasurementLog | Prepared,
    model: DriveModel,
    *,
    filt: DerivativeFilter = DerivativeFilter(),
    v_still: float = V_STILL,
) -> Prediction:
    """One-step (inverse-dynamics) prediction of currents, torques, voltages and power.

    Flat ground: the logged pitch reaches the effects only (the ``grade`` effect turns it
    into gravity); see the module docstring.

    Parameters
    ----------
    log : MeasurementLog or Prepared
        A log, or the result of ``prepare`` (reused across a fit's evaluations).
    model : DriveModel
        The vehicle and terrain (the chapter's parameters), the effects (``effect_api``,
        applied in order) and the values overriding the vehicle/terrain (chapter symbols)
        and giving the effects' parameters (defaults: each effect parameter's ``value``).
    filt : DerivativeFilter
        Derivative filter of the wheel accelerations (used only when ``log`` is not
        ``Prepared``).
    v_still : float
        Standstill threshold on the wheel surface speed [m/s] (used only when ``log`` is not
        ``Prepared``).

    Returns
    -------
    Prediction
        ``kind="one-step"``; arrays (N,), NaN outside ``mask``.
    """
    effects = model.effects
    prep = log if isinstance(log, Prepared) else prepare(log, model.vehicle, filt=filt, v_still=v_still)
    defaults = {k: p.value for e in effects for k, p in dict(getattr(e, "params", {}) or {}).items()}
    vehicle, terrain, vals = split_values({**defaults, **dict(model.values or {})}, model.vehicle, model.terrain)
    m = prep.mask
    extra = {c: prep.log[c][m] for c in prep.log.data if c not in ("t", "omega_l", "omega_r", "pitch")}
    ctx = StepContext(prep.t[m], prep.omega_l[m], prep.omega_r[m], prep.domega_l[m], prep.domega_r[m], prep.pitch[m], vehicle, terrain, extra)
    # the effects' hooks, through the same helpers as the closed-loop simulator
    loads = combined_loads(effects, ctx, vals)
    res = resistance(ctx.omega_l, ctx.omega_r, vehicle, terrain, loads)
    # flat ground unless an effect says otherwise: gravity from the logged pitch is the
    # ``grade`` effect's torque, never added here as well (no ``pitch`` passed)
    tau_l, tau_r = D.inverse_dynamics(ctx.omega_l, ctx.omega_r, ctx.domega_l, ctx.domega_r, vehicle, terrain, resistance=res)
    dl, dr = extra_torques(effects, ctx, vals)
    tau_l, tau_r = tau_l + dl, tau_r + dr
    i_l, i_r = PW.current(tau_l, vehicle), PW.current(tau_r, vehicle)
    u_l, u_r = PW.voltage(tau_l, ctx.omega_l, vehicle), PW.voltage(tau_r, ctx.omega_r, vehicle)
    i_l, i_r, u_l, u_r = apply_electrical(effects, ctx, vals, i_l, i_r, u_l, u_r)

    def full(a: Any) -> np.ndarray:
        out = np.full(m.size, np.nan)
        out[m] = np.broadcast_to(np.asarray(a, float), (int(m.sum()),))
        return out

    left = PW.motor_state(full(tau_l), prep.omega_l, vehicle, i=full(i_l), U=full(u_l), P=full(u_l * i_l))
    right = PW.motor_state(full(tau_r), prep.omega_r, vehicle, i=full(i_r), U=full(u_r), P=full(u_r * i_r))
    return Prediction("one-step", prep.t, left, right, m.copy(), prep.exclusions, prep.filter_text)


__all__ = ["V_STILL", "CHANNELS", "Exclusion", "Prepared", "Prediction", "prepare", "sample_weights", "patch_basis", "resistance", "split_values", "one_step"]
