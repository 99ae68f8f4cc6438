"""The figure of `skidsteer experiment`: the designed calibration drive's commands over time."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from skidsteer.figures.plots import savefig, use_agg


def plot_drive(program: Any, free: Sequence[str], path: str | Path) -> str:
    """The commanded speed and curvature (``1 / cmd_radius``, 0 on a straight line) of a
    calibration drive over its duration.

    Parameters
    ----------
    program : Program
        The drive (``model.experiment.design(...).program``).
    free : sequence of str
        The parameters it was designed to identify (named in the title).
    path : str or Path
        The PNG file to write.

    Returns
    -------
    str
        The file written.
    """
    use_agg()
    import matplotlib.pyplot as plt

    t = np.linspace(0.0, program.duration, 2000)
    v, r = program.commands(t)
    fig, ax = plt.subplots(2, 1, figsize=(9, 4), sharex=True)
    ax[0].plot(t, v)
    ax[0].set_ylabel("cmd_v [m/s]")
    with np.errstate(divide="ignore"):
        ax[1].plot(t, np.where(np.isfinite(r), 1.0 / r, 0.0))
    ax[1].set_ylabel("1 / cmd_radius [1/m]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle(f"designed calibration drive ({', '.join(free)})", fontsize=9)
    return savefig(fig, path)
