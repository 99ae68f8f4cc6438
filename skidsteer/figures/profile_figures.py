"""The figures of `skidsteer profile` and `skidsteer pareto`: speed profiles along their path."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from skidsteer.figures.plots import savefig, use_agg


def plot_profiles(results: Sequence[Any], labels: Sequence[str], path: str | Path) -> str:
    """Speed, each motor's power and the cumulative energy along the path of one or more
    speed profiles (``profile.ProfileResult``), against the wheel-speed and power limits.

    Parameters
    ----------
    results : sequence of ProfileResult
        Solved profiles along one path.
    labels : sequence of str
        A legend entry per profile.
    path : str or Path
        The PNG file to write.

    Returns
    -------
    str
        The file written.
    """
    use_agg()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    veh = results[0].problem.vehicle
    for res, lab in zip(results, labels):
        axes[0].plot(res.s, res.v, label=lab)
        for side, ax, name in (("l", axes[1], "left"), ("r", axes[2], "right")):
            ax.plot(res.eval_s, res.arrays[f"P_{side}"], label=f"{lab}")
        axes[3].plot(res.s, np.concatenate([[0.0], np.cumsum(res.interval_energy())]), label=lab)
    nd = results[0].nodes
    axes[0].plot(nd.s, np.minimum(nd.v_wheel_cap, 2 * np.max(results[0].v) + 0.1), "k:", lw=1, label="wheel-speed limit")
    axes[0].set_ylabel("speed [m/s]")
    for ax, name in ((axes[1], "left"), (axes[2], "right")):
        ax.axhline(veh.P_max, color="r", ls="--", lw=1, label=f"limit {veh.P_max:g} W")
        ax.set_ylabel(f"{name} motor power [W]")
    axes[3].set_ylabel("cumulative energy [J]")
    axes[3].set_xlabel("arc length s [m]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    return savefig(fig, path)


__all__ = ["plot_profiles"]
