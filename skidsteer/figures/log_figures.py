"""Figures of a log comparison (``model.compare.LogComparison``): time series, residuals,
predicted against measured; used by `compare` and `fit`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from skidsteer.model.measurement.compare import LogComparison
from skidsteer.model.measurement.compare_metrics import measured_channels, predicted_for_comparison
from skidsteer.model.measurement.logs import MeasurementLog
from skidsteer.model.reporting import fmt as _fmt
from skidsteer.figures.plots import OUTSIDE, savefig


def _stem(log: MeasurementLog) -> str:
    p = Path(log.path)
    return (f"{p.parent.name}_{p.stem}" if p.parent.name else p.stem).replace(" ", "_")


def plot_comparison(c: LogComparison, d: Path) -> list[str]:
    """Time series (measured and predicted), residuals, predicted vs measured of one log.

    Parameters
    ----------
    c : LogComparison
        The comparison of one log (``model.compare.compare_log``).
    d : Path
        The folder to write the three PNG files into.

    Returns
    -------
    list of str
        The files written.
    """
    import matplotlib.pyplot as plt

    L = c.log
    meas = measured_channels(L)
    chans = [k for k in ("i_l", "i_r", "u_l", "u_r", "P_l", "P_r") if k in c.channels]
    mask = c.one_step.mask
    out = []
    n = len(chans) + 1
    fig, ax = plt.subplots(n, 1, figsize=(11, 2.0 * n), sharex=True)
    ax[0].plot(L.t, L["omega_l"], ".", ms=2, color="C0", label="omega_l measured")
    ax[0].plot(L.t, L["omega_r"], ".", ms=2, color="C3", label="omega_r measured")
    ax[0].plot(L.t, c.one_step.left.omega, "-", lw=0.8, color="C0", label="omega_l filtered")
    ax[0].plot(L.t, c.one_step.right.omega, "-", lw=0.8, color="C3", label="omega_r filtered")
    if c.rollout is not None:
        ax[0].plot(L.t, c.rollout.left.omega, "--", lw=0.8, color="C0", label="omega_l rollout")
        ax[0].plot(L.t, c.rollout.right.omega, "--", lw=0.8, color="C3", label="omega_r rollout")
    ax[0].set_ylabel("wheel speed [rad/s]")
    ax[0].legend(fontsize=7, **OUTSIDE)
    for a, k in zip(ax[1:], chans):
        a.plot(L.t, meas[k], "-", lw=0.7, color="k", label=f"{k} measured")
        a.plot(L.t, predicted_for_comparison(c.one_step, L, k), "-", lw=0.8, color="C1", label=f"{k} one-step")
        if c.rollout is not None and k in c.rollout_channels:
            a.plot(L.t, predicted_for_comparison(c.rollout, L, k), "-", lw=0.6, color="C2", label=f"{k} rollout")
        ex = ~mask
        if ex.any():
            a.plot(L.t[ex], meas[k][ex], "x", ms=3, color="0.6", label="excluded")
        m = c.channels[k]
        a.set_ylabel(f"{k} [{m.unit}]")
        a.set_title(f"{k}: one-step fit {_fmt(m.fit_pct)} %, RMSE {_fmt(m.rmse, '.3g')} {m.unit}", fontsize=8, loc="left")
        a.legend(fontsize=7, **OUTSIDE)
    ax[-1].set_xlabel("t [s]")
    fig.suptitle(f"{L.name}: {c.vehicle.name} on {c.terrain.name}; charge error {_fmt(c.charge_error_pct, '+.1f')} %", fontsize=9)
    out.append(savefig(fig, d / f"{_stem(L)}_timeseries.png"))

    fig, ax = plt.subplots(len(chans), 1, figsize=(11, 1.8 * len(chans)), sharex=True, squeeze=False)
    for a, k in zip(ax[:, 0], chans):
        res = predicted_for_comparison(c.one_step, L, k) - meas[k]
        a.plot(L.t, np.where(mask, res, np.nan), "-", lw=0.7, color="C1")
        a.axhline(0, color="k", lw=0.5)
        a.set_ylabel(f"{k} pred-meas [{c.channels[k].unit}]", fontsize=7)
    ax[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"{L.name}: one-step residuals (predicted - measured)", fontsize=9)
    out.append(savefig(fig, d / f"{_stem(L)}_residuals.png"))

    cols = min(len(chans), 3)
    rows = int(math.ceil(len(chans) / cols))
    fig, ax = plt.subplots(rows, cols, figsize=(4 * cols, 3.6 * rows), squeeze=False)
    for j, k in enumerate(chans):
        a = ax[j // cols, j % cols]
        y = meas[k][mask]
        yh = predicted_for_comparison(c.one_step, L, k)[mask]
        a.plot(y, yh, ".", ms=2, alpha=0.5)
        lo = float(np.nanmin(np.concatenate([y, yh]))) if y.size else 0.0
        hi = float(np.nanmax(np.concatenate([y, yh]))) if y.size else 1.0
        a.plot([lo, hi], [lo, hi], "k-", lw=0.6)
        a.set_xlabel(f"{k} measured [{c.channels[k].unit}]")
        a.set_ylabel(f"{k} one-step [{c.channels[k].unit}]")
        a.set_title(f"fit {_fmt(c.channels[k].fit_pct)} %", fontsize=8)
    for j in range(len(chans), rows * cols):
        ax[j // cols, j % cols].axis("off")
    fig.suptitle(f"{L.name}: predicted vs measured (one-step)", fontsize=9)
    out.append(savefig(fig, d / f"{_stem(L)}_scatter.png"))
    return out


__all__ = ["plot_comparison"]
