"""Where a diagnosis's model fails: the scaled residual binned by operating variable
(turning radius, speed, acceleration, pitch, motoring vs generating, time, position,
terrain label) and over consecutive time windows."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .diagnose_data import LogData, Problem
from ..kinematics import commanded_radius
from ..params import Vehicle


@dataclass(frozen=True)
class Bin:
    """The scaled residual in one bin of one operating variable.

    Attributes
    ----------
    variable : str
        ``"turning radius"``, ``"speed"``, ``"left motor"``, ...
    label : str
        The bin (``"0 to 1 m"``, ``"generating"``, ...).
    n : int
        Samples in it.
    rms : float
        Rms of the scaled residual there (1 = the noise level).
    mean : float
        Its mean (positive: over-predicted).
    stands_out : bool
        True when the failure is concentrated there (``where_it_fails``).
    """

    variable: str
    label: str
    n: int
    rms: float
    mean: float
    stands_out: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The JSON form."""
        return {"variable": self.variable, "bin": self.label, "n": self.n, "rms": self.rms, "mean": self.mean, "stands_out": self.stands_out}


def _bins_for(d: LogData, vehicle: Vehicle) -> dict[str, np.ndarray]:
    """Per-sample labels of every binning variable (arrays of str over the used samples)."""
    p = d.prep
    m = p.mask
    wl, wr = p.omega_l[m], p.omega_r[m]
    r = vehicle.r
    out: dict[str, np.ndarray] = {}
    rc = np.abs(commanded_radius(wl, wr, vehicle.B))
    out["turning radius"] = _cut(rc, [0.0, 1.0, 2.5, 6.0, 15.0, math.inf], "m", inf_label="straight (> 15 m)")
    v = np.abs(r * (wl + wr) / 2)
    out["speed"] = _cut(v, [0.0, 0.15, 0.3, 0.45, math.inf], "m/s")
    a = r * (p.domega_l[m] + p.domega_r[m]) / 2
    out["acceleration"] = _cut(a, [-math.inf, -0.3, -0.05, 0.05, 0.3, math.inf], "m/s^2")
    if np.any(d.pitch != 0):
        out["pitch"] = _cut(d.pitch, [-math.inf, -0.05, -0.015, 0.015, 0.05, math.inf], "rad")
    t = p.t[m]
    edges = np.linspace(t[0], t[-1], 7)
    out["time"] = _cut(t, list(edges[:-1]) + [math.inf], "s")
    log = d.log
    if log.has("x") and log.has("y"):
        x, y = np.asarray(log["x"], float)[m], np.asarray(log["y"], float)[m]
        if np.isfinite(x).all() and np.isfinite(y).all() and (np.ptp(x) > 0.5 or np.ptp(y) > 0.5):
            qx = np.quantile(x, [1 / 3, 2 / 3])
            qy = np.quantile(y, [1 / 3, 2 / 3])
            ix = np.searchsorted(qx, x)
            iy = np.searchsorted(qy, y)
            nx = np.array(["west", "centre", "east"])[ix]
            ny = np.array(["south", "middle", "north"])[iy]
            out["position"] = np.char.add(np.char.add(ny, "-"), nx)
    labels = log.text.get("terrain") if log.text else None
    if labels:
        lab = np.asarray(labels, dtype=object)[m]
        if len(set(lab)) > 1:
            out["terrain"] = lab.astype(str)
    return out


def _cut(x: np.ndarray, edges: Sequence[float], unit: str, inf_label: str | None = None) -> np.ndarray:
    idx = np.clip(np.searchsorted(np.asarray(edges), x, side="right") - 1, 0, len(edges) - 2)
    names = []
    for k in range(len(edges) - 1):
        a, b = edges[k], edges[k + 1]
        if math.isinf(b) and inf_label:
            names.append(inf_label)
        elif math.isinf(a):
            names.append(f"< {b:g} {unit}")
        elif math.isinf(b):
            names.append(f">= {a:g} {unit}")
        else:
            names.append(f"{a:.3g} to {b:.3g} {unit}")
    return np.asarray(names, dtype=object)[idx].astype(str)


def where_it_fails(problem: Problem, res: list[dict[str, np.ndarray]], min_share: float = 0.03, ratio: float = 1.5) -> list[Bin]:
    """Scaled residuals (current and voltage channels pooled per sample) binned by each variable.

    Bins whose rms exceeds ``ratio`` times the overall rms, or whose mean lies beyond half
    the overall rms, with at least ``min_share`` of the samples, stand out.

    Parameters
    ----------
    problem : Problem
        The prepared logs, the model and the noise level per channel.
    res : list of dict of ndarray (n_used,)
        Raw residuals per log and channel (``Problem.raw_residuals``).
    min_share : float
        Smallest fraction of the samples a bin that stands out must hold.
    ratio : float
        Rms over the overall rms above which a bin stands out.

    Returns
    -------
    list of Bin
        Every bin of every variable.
    """
    per_var: dict[str, dict[str, list[np.ndarray]]] = {}
    allr = []
    # per sample: rms over the channels, signed mean over the channels
    for d, r in zip(problem.data, res):
        z = np.vstack([r[c] / d.scale[c] for c in d.channels])
        e2 = np.mean(z**2, axis=0)
        mu = np.mean(z, axis=0)
        allr.append(e2)
        # motoring vs generating, per side (from the measured current and speed)
        labels = _bins_for(d, problem.model.vehicle)
        m = d.prep.mask
        for side in ("l", "r"):
            i = d.measured.get(f"i_{side}")
            w = d.prep.omega_l[m] if side == "l" else d.prep.omega_r[m]
            zc = r[f"i_{side}"] / d.scale[f"i_{side}"]
            lab = np.where(i * w < 0, "generating", "motoring")
            for L in ("motoring", "generating"):
                sel = lab == L
                per_var.setdefault(f"{'left' if side == 'l' else 'right'} motor", {}).setdefault(L, []).append(np.vstack([zc[sel] ** 2, zc[sel]]))
        for var, lab in labels.items():
            for L in np.unique(lab):
                sel = lab == L
                per_var.setdefault(var, {}).setdefault(str(L), []).append(np.vstack([e2[sel], mu[sel]]))
    tot = np.concatenate(allr)
    overall = math.sqrt(float(np.mean(tot))) if tot.size else math.nan
    n_all = tot.size
    out: list[Bin] = []
    for var, groups in per_var.items():
        for L, arrs in groups.items():
            a = np.hstack(arrs)
            n = a.shape[1]
            if n == 0:
                continue
            rms = math.sqrt(float(np.mean(a[0])))
            mean = float(np.mean(a[1]))
            big = n >= min_share * n_all and (rms > ratio * overall or abs(mean) > 0.5 * overall) and rms > 1.3
            out.append(Bin(var, L, n, rms, mean, bool(big)))
    return out


def describe_bins(bins: Sequence[Bin], limit: int = 5) -> list[str]:
    so = sorted((b for b in bins if b.stands_out), key=lambda b: -b.rms)[:limit]
    out = []
    for b in so:
        bias = "over-predicted" if b.mean > 0 else "under-predicted"
        out.append(f"{b.variable} {b.label}: rms {b.rms:.2f}x noise, {bias} on average ({b.mean:+.2f}x), {b.n} samples")
    return out


def windows(t: np.ndarray, e2: np.ndarray, window_s: float) -> list[tuple[float, float, float, int]]:
    """(start [s], end [s], rms, samples) of consecutive ``window_s`` windows of the
    squared scaled residual ``e2`` over the times ``t``."""
    k = np.floor((t - t[0]) / window_s).astype(int)
    out = []
    for j in np.unique(k):
        sel = k == j
        out.append((float(t[sel][0]), float(t[sel][-1]), math.sqrt(float(np.mean(e2[sel]))), int(sel.sum())))
    return out


def worst_windows(problem: Problem, res: list[dict[str, np.ndarray]], window_s: float = 10.0, top: int = 3) -> list[dict[str, Any]]:
    out = []
    for d, r in zip(problem.data, res):
        t = d.prep.t[d.prep.mask]
        z = np.vstack([r[c] / d.scale[c] for c in d.channels])
        out += [{"file": d.log.path, "start_s": w0, "end_s": w1, "rms": rms}
                for w0, w1, rms, n in windows(t, np.mean(z**2, axis=0), window_s) if n >= 10]
    return sorted(out, key=lambda w: -w["rms"])[:top]


__all__ = ["Bin", "where_it_fails"]
