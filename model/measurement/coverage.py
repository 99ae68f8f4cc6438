"""Calibration coverage: the operating region a calibration's training samples cover, and
the share of a log or a route that lies outside it.

A calibration (``skidsteer fit``) is only evidence where its training logs drove. Each
sample is labelled on five variables:

* ``maneuver``: the differential-drive radius of the wheel speeds (``kinematics.
  commanded_radius``): ``turn in place`` (|r_c| < B/2: the inner wheel turns backwards or
  stands), ``tight arc`` (B/2 to 2.5 m), ``wide arc`` (2.5 to 15 m), ``straight``;
* ``speed``: the body speed r (omega_l + omega_r)/2 [m/s] (``reverse`` below -0.05 m/s);
* ``acceleration``: |r (domega_l + domega_r)/2| [m/s^2];
* ``pitch``: the grade [rad] (``flat`` within +-0.03 rad; a log without pitch counts as flat,
  the model's assumption, and the report says so);
* ``braking``: which motor the model says brakes (``tau omega < 0``: it generates), when the
  wheel torques are given (``none``, ``left motor``, ``right motor``, ``both``).

The region is the time [s] the training spent in each label, and in each joint cell of
(maneuver, braking). A label or cell is *covered* when the training spent at least
``min_time_s`` there. A sample is *outside* when one of its labels or its joint cell is not
covered; ``coverage`` reports the share of time outside, per variable, the labels the
calibration never saw, and those it saw much less than the log drives them (at least 3
times less, in at least 10 % of the log). A label seen that rarely, for less than
``RARE_MIN_S`` in all the training and in less than ``RARE_MAX_TRAIN_PCT`` = 10 % of it (not
one of the calibration's main maneuvers), counts as outside too: the calibration's error there
rests on a few maneuvers (a turn-heavy run against a calibration with a few seconds of
turns in place).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..kinematics import commanded_radius
from ..params_file import params_file_table
from ..status import CoverageStatus

VARIABLES = ("maneuver", "speed", "acceleration", "pitch", "braking")
JOINT = ("maneuver", "braking")
MIN_TIME_S = 3.0  # [s] a label the training drove for less than this is not covered
# [s] a label driven >= 3x more than in calibration, which the calibration saw for less than
# this (about ten maneuvers of 3 s), counts as outside: its residual rests on a few maneuvers
RARE_MIN_S = 30.0
# [%] ... and that made up less than this share of the calibration's time: a label that is a
# tenth or more of the training is one of its main maneuvers, not a rare one
RARE_MAX_TRAIN_PCT = 10.0
WIDE_ARC_M, STRAIGHT_M = 2.5, 15.0
SPEED_EDGES = (0.0, 0.15, 0.3, 0.5, 0.8, 1.2, math.inf)  # [m/s]
ACCEL_EDGES = (0.0, 0.1, 0.3, 0.6, math.inf)  # [m/s^2]
PITCH_FLAT = 0.03  # [rad]
PITCH_STEEP = 0.1  # [rad]


def _cut(x: np.ndarray, edges: Sequence[float], unit: str) -> np.ndarray:
    idx = np.clip(np.searchsorted(np.asarray(edges), x, side="right") - 1, 0, len(edges) - 2)
    names = [f">= {a:g} {unit}" if math.isinf(b) else f"{a:g} to {b:g} {unit}" for a, b in zip(edges[:-1], edges[1:])]
    return np.asarray(names, dtype=object)[idx]


def features(
    omega_l: Any, omega_r: Any, domega_l: Any, domega_r: Any, vehicle: Any, *,
    pitch: Any = None, tau_l: Any = None, tau_r: Any = None,
) -> dict[str, np.ndarray]:
    """Labels of every coverage variable per sample.

    Parameters
    ----------
    omega_l, omega_r : array (N,)
        Wheel speeds [rad/s] (a log's filtered speeds, or a route's profile).
    domega_l, domega_r : array (N,)
        Wheel accelerations [rad/s^2].
    vehicle : Vehicle
        Its r and B turn the wheel speeds into body speed and radius.
    pitch : array (N,), optional
        Grade [rad]; None (not logged) is labelled ``flat (not logged)``.
    tau_l, tau_r : array (N,), optional
        Wheel torques [N m] (a one-step prediction or a profile); None gives ``not assessed``.

    Returns
    -------
    dict variable -> array (N,) of str labels
    """
    wl, wr = np.asarray(omega_l, float), np.asarray(omega_r, float)
    r, B = vehicle.r, vehicle.B
    rc = np.abs(commanded_radius(wl, wr, B))
    man = np.where(rc < B / 2, "turn in place", np.where(rc < WIDE_ARC_M, "tight arc", np.where(rc < STRAIGHT_M, "wide arc", "straight")))
    v = r * (wl + wr) / 2
    speed = np.where(v < -0.05, "reverse", _cut(np.abs(v), SPEED_EDGES, "m/s"))
    a = np.abs(r * (np.asarray(domega_l, float) + np.asarray(domega_r, float)) / 2)
    out = {"maneuver": man.astype(object), "speed": speed.astype(object), "acceleration": _cut(a, ACCEL_EDGES, "m/s^2")}
    n = wl.size
    if pitch is None:
        out["pitch"] = np.full(n, "flat (not logged)", dtype=object)
    else:
        p = np.asarray(pitch, float)
        lab = np.where(np.abs(p) < PITCH_FLAT, "flat", np.where(p >= PITCH_STEEP, "steep uphill", np.where(p > 0, "uphill",
                       np.where(p <= -PITCH_STEEP, "steep downhill", "downhill"))))
        out["pitch"] = lab.astype(object)
    if tau_l is None or tau_r is None:
        out["braking"] = np.full(n, "not assessed", dtype=object)
    else:
        bl = np.asarray(tau_l, float) * wl < 0
        br = np.asarray(tau_r, float) * wr < 0
        out["braking"] = np.where(bl & br, "both", np.where(bl, "left motor", np.where(br, "right motor", "none"))).astype(object)
    return out


def _flat(label: str) -> str:
    return "flat" if label.startswith("flat") else label


def _joint(f: Mapping[str, np.ndarray]) -> np.ndarray:
    a = f[JOINT[0]]
    for v in JOINT[1:]:
        a = a + "|" + f[v]
    return a


@dataclass(frozen=True)
class Region:
    """The operating region of a calibration.

    Attributes
    ----------
    terrain : str
        The terrain calibrated.
    time_s : dict
        Time [s] the training samples spent in each label of each variable
        (``time_s[variable][label]``) and each joint cell (``time_s["joint"]["maneuver|braking"]``).
    min_time_s : float
        A label with less training time [s] is not covered.
    pitch_logged : bool
        Whether the training logs had a pitch.
    """

    terrain: str
    time_s: dict[str, dict[str, float]]
    min_time_s: float = MIN_TIME_S
    pitch_logged: bool = False

    @property
    def duration_s(self) -> float:
        """Total training time [s] (the sum over the maneuver labels)."""
        return float(sum(self.time_s.get("maneuver", {}).values()))

    def covered(self, variable: str, label: str) -> bool:
        """Whether the training spent at least ``min_time_s`` in ``label`` of ``variable``.

        Parameters
        ----------
        variable : str
            One of ``VARIABLES``.
        label : str
            A label from ``features`` (pitch labels ``flat ...`` count as ``flat``; an
            unassessed braking side is never held against a log).

        Returns
        -------
        bool
        """
        if variable == "pitch":
            label = _flat(label)
        if variable == "braking" and label == "not assessed":
            return True
        return self.time_s.get(variable, {}).get(label, 0.0) >= self.min_time_s

    def share(self, variable: str, label: str) -> float:
        """Fraction (0..1) of the training time spent in ``label`` of ``variable``.

        Parameters
        ----------
        variable, label : str
            As in ``covered``.

        Returns
        -------
        float
        """
        d = self.duration_s
        return self.time_s.get(variable, {}).get(label, 0.0) / d if d > 0 else 0.0

    def to_toml(self) -> str:
        """The ``[coverage]`` table of a parameter file (read back by ``read_region``).

        Returns
        -------
        str
            TOML text ending with a newline.
        """
        import tomli_w  # the same writer as the rest of the parameter file

        table = {"terrain": str(self.terrain), "min_time_s": float(self.min_time_s), "pitch_logged": bool(self.pitch_logged),
                 "time_s": {var: {str(k): float(v) for k, v in sorted(d.items())} for var, d in self.time_s.items()}}
        return tomli_w.dumps({"coverage": table})


def region_of(feats: Sequence[Mapping[str, np.ndarray]], weights: Sequence[np.ndarray], terrain: str, *, min_time_s: float = MIN_TIME_S,
              pitch_logged: bool = False) -> Region:
    """The region covered by training samples.

    Parameters
    ----------
    feats : sequence of dict
        Per log, the labels of its predicted samples (``features``).
    weights : sequence of array (n_i,)
        Per log, the time [s] each sample stands for.
    terrain : str
        The terrain calibrated.
    min_time_s : float
        Training time [s] a label needs to be covered.
    pitch_logged : bool
        Whether the training logs had a pitch.

    Returns
    -------
    Region
    """
    time_s: dict[str, dict[str, float]] = {}
    for f, w in zip(feats, weights):
        w = np.asarray(w, float)
        cols = dict(f) | {"joint": _joint(f)}
        for var, lab in cols.items():
            lab = np.asarray([_flat(x) for x in lab], dtype=object) if var == "pitch" else lab
            d = time_s.setdefault(var, {})
            for L in np.unique(lab):
                d[str(L)] = d.get(str(L), 0.0) + float(w[lab == L].sum())
    return Region(terrain, time_s, min_time_s, pitch_logged)


@dataclass(frozen=True)
class Coverage:
    """The share of a log or route outside a calibration's region.

    Attributes
    ----------
    outside_pct : float
        Time share [%] of the samples with a label or joint cell the calibration did not cover.
    by : dict
        Per variable (and ``joint``): time share [%] outside on that variable.
    never_seen : list of dict
        Labels the calibration did not cover, with the share [%] of this log/route in them.
    rarely_seen : list of dict
        Labels covered, but driven here at least 3 times more than in training (and in at
        least 10 % of the time); ``counted_outside`` when the training spent less than
        ``RARE_MIN_S`` there (``train_s``), so that their samples are in ``outside``.
    outside : ndarray (N,) bool
        Per sample.
    """

    outside_pct: float
    by: dict[str, float]
    never_seen: list[dict[str, Any]]
    rarely_seen: list[dict[str, Any]]
    outside: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, bool))
    note: str = ""

    @property
    def status(self) -> CoverageStatus:
        """``covered``, or ``outside`` when more than 5 % lies outside or a maneuver is driven
        far more than the calibration saw; ``not covered`` when there was nothing to assess
        (no samples: never reported as covered)."""
        if not math.isfinite(self.outside_pct):
            return CoverageStatus.NOT_COVERED
        counted = any(d.get("counted_outside") for d in self.rarely_seen)
        return CoverageStatus.OUTSIDE if self.outside_pct > 5.0 or counted else CoverageStatus.COVERED

    def to_dict(self) -> dict[str, Any]:
        """The coverage for ``--json`` (``"coverage": {...}``).

        Returns
        -------
        dict
            ``status``, ``outside_pct`` [%], ``by`` [%], ``never_seen``, ``rarely_seen``, ``note``.
        """
        return {"status": self.status, "outside_pct": self.outside_pct, "by": dict(self.by), "never_seen": list(self.never_seen),
                "rarely_seen": list(self.rarely_seen), "note": self.note}

    def text(self) -> str:
        """One line for reports naming the maneuvers the calibration never (or rarely) saw."""
        s = f"coverage: {self.outside_pct:.1f} % outside the calibration's operating region"
        parts = [f"{d['variable']} {d['label']} ({d['pct']:.0f} % here, never calibrated)" for d in self.never_seen if d["pct"] >= 0.5]
        parts += [f"{d['variable']} {d['label']} ({d['pct']:.0f} % here, {d['train_pct']:.1f} % in calibration"
                  + (f", {d['train_s']:.0f} s: counted outside)" if d.get("counted_outside") else ")") for d in self.rarely_seen]
        if parts:
            s += "; not calibrated for: " + ", ".join(parts)
        if self.note:
            s += f" ({self.note})"
        return s


def coverage(region: Region, feats: Mapping[str, np.ndarray], weights: Any = None) -> Coverage:
    """The share of samples outside a calibration's region.

    Parameters
    ----------
    region : Region
        The calibration's region.
    feats : dict
        Labels per variable, arrays (N,) (``features``).
    weights : array (N,), optional
        Time [s] each sample stands for (default: equal).

    Returns
    -------
    Coverage
        With ``outside_pct`` NaN and status ``not covered`` when there are no samples.
    """
    n = len(next(iter(feats.values()))) if feats else 0
    w = np.ones(n) if weights is None else np.asarray(weights, float)
    tot = float(w.sum())
    if n == 0 or tot <= 0:
        return Coverage(math.nan, {}, [], [], np.zeros(n, bool), "no samples")
    outside = np.zeros(n, bool)
    by: dict[str, float] = {}
    never: list[dict[str, Any]] = []
    rare: list[dict[str, Any]] = []
    cols = dict(feats) | {"joint": _joint(feats)}
    for var, lab in cols.items():
        bad = np.zeros(n, bool)
        for L in np.unique(lab):
            sel = lab == L
            pct = 100.0 * float(w[sel].sum()) / tot
            L = str(L)
            if var == "joint":
                ok = region.time_s.get("joint", {}).get(L, 0.0) >= region.min_time_s
                if L.endswith("|not assessed"):
                    ok = any(k.startswith(L.rsplit("|", 1)[0] + "|") and v >= region.min_time_s for k, v in region.time_s.get("joint", {}).items())
            else:
                ok = region.covered(var, L)
            if not ok:
                bad |= sel
                if var != "joint":
                    never.append({"variable": var, "label": L, "pct": pct, "train_pct": 100.0 * region.share(var, _flat(L) if var == "pitch" else L)})
            elif var in ("maneuver", "pitch", "braking"):
                key = _flat(L) if var == "pitch" else L
                tr = 100.0 * region.share(var, key)
                if pct >= 10.0 and pct >= 3.0 * tr:
                    train_s = region.time_s.get(var, {}).get(key, 0.0)
                    # driven far more than calibrated, and calibrated on only a few maneuvers:
                    # the calibration's error there is not measured, so these samples count
                    # as outside (the interval widens for them)
                    thin = train_s < RARE_MIN_S and tr < RARE_MAX_TRAIN_PCT
                    if thin:
                        bad |= sel
                    rare.append({"variable": var, "label": L, "pct": pct, "train_pct": tr, "train_s": train_s, "counted_outside": bool(thin)})
        by[var] = 100.0 * float(w[bad].sum()) / tot
        outside |= bad
    note = ""
    if any(str(x).endswith("(not logged)") for x in feats.get("pitch", [])[:1]):
        note = "no pitch given: taken as flat"
    return Coverage(100.0 * float(w[outside].sum()) / tot, by, never, rare, outside, note)


def read_region(path: str | Path | None) -> Region | None:
    """The ``[coverage]`` of a parameter file written by ``skidsteer fit --out``.

    Parameters
    ----------
    path : str or Path or None
        The parameter file.

    Returns
    -------
    Region or None
        None when the file has no ``[coverage]`` or ``path`` is None.

    Raises
    ------
    InputError
        A malformed table, naming the file.
    """
    found = params_file_table(path, "coverage")
    if found is None:
        return None
    p, c = found
    if not isinstance(c, Mapping) or not isinstance(c.get("time_s", {}), Mapping):
        raise InputError(f"{p}: [coverage] must be a table with [coverage.time_s.*] tables")
    ts: dict[str, dict[str, float]] = {}
    for var, d in dict(c.get("time_s", {})).items():
        if not isinstance(d, Mapping) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and x >= 0 for x in d.values()):
            raise InputError(f"{p}: [coverage.time_s.{var}] must map labels to times >= 0 [s]")
        ts[str(var)] = {str(k): float(x) for k, x in d.items()}
    mt = c.get("min_time_s", MIN_TIME_S)
    if isinstance(mt, bool) or not isinstance(mt, (int, float)) or not mt > 0:
        raise InputError(f"{p}: [coverage] min_time_s must be a positive number of seconds")
    return Region(str(c.get("terrain", "")), ts, float(mt), bool(c.get("pitch_logged", False)))


def route_coverage(region: Region, vehicle: Any, t: Any, omega_l: Any, omega_r: Any, *, pitch: Any = None, tau_l: Any = None, tau_r: Any = None) -> Coverage:
    """Coverage of a route or profile: the hook for ``check``, ``profile`` and ``plan``.

    Parameters
    ----------
    region : Region
        The calibration's region (``read_region``).
    vehicle : Vehicle
        For r and B.
    t : array (N,)
        Sample times [s] (at least two).
    omega_l, omega_r : array (N,)
        Wheel speeds [rad/s].
    pitch : array (N,), optional
        Grade [rad].
    tau_l, tau_r : array (N,), optional
        Wheel torques [N m] (for the braking side).

    Returns
    -------
    Coverage
    """
    t = np.asarray(t, float)
    wl, wr = np.asarray(omega_l, float), np.asarray(omega_r, float)
    if t.size < 2:
        raise InputError("coverage: a route needs at least two samples")
    dwl, dwr = np.gradient(wl, t), np.gradient(wr, t)
    w = np.gradient(t)
    w[0] *= 0.5
    w[-1] *= 0.5
    return coverage(region, features(wl, wr, dwl, dwr, vehicle, pitch=pitch, tau_l=tau_l, tau_r=tau_r), w)


__all__ = ["VARIABLES", "Region", "Coverage", "features", "region_of", "coverage", "read_region", "route_coverage", "MIN_TIME_S", "RARE_MIN_S", "RARE_MAX_TRAIN_PCT"]
