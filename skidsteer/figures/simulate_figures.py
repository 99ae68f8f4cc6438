"""The figures of `skidsteer simulate`: a closed-loop run's signals and path."""

from __future__ import annotations

import math
from pathlib import Path

from skidsteer.model.simulate import SimResult
from skidsteer.figures.plots import OUTSIDE, savefig, use_agg


def plot_run(res: SimResult, d: Path, stem: str) -> list[str]:
    """The signals of a closed-loop run (wheel speeds and commands, currents, power with the
    limit, voltages) and its path.

    Parameters
    ----------
    res : SimResult
        The run (``simulate.simulate``).
    d : Path
        The folder to write into.
    stem : str
        The start of the file names (``STEM_signals.png``, ``STEM_path.png``).

    Returns
    -------
    list of str
        The files written.
    """
    use_agg()
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    t = res.t
    ax[0].plot(t, res.cmd_omega_l, "C0--", lw=1, label="left commanded")
    ax[0].plot(t, res.omega_l, "C0", label="left")
    ax[0].plot(t, res.cmd_omega_r, "C1--", lw=1, label="right commanded")
    ax[0].plot(t, res.omega_r, "C1", label="right")
    ax[0].set_ylabel("wheel speed [rad/s]")
    ax[0].legend(fontsize=8, **OUTSIDE)
    ax[1].plot(t, res.i_l, "C0", label="left")
    ax[1].plot(t, res.i_r, "C1", label="right")
    ax[1].set_ylabel("current [A]")
    ax[1].legend(fontsize=8, **OUTSIDE)
    ax[2].plot(t, res.P_l, "C0", label="left")
    ax[2].plot(t, res.P_r, "C1", label="right")
    if res.vehicle is not None and math.isfinite(res.vehicle.P_max):
        ax[2].axhline(res.vehicle.P_max, color="k", ls=":", lw=1, label=f"P_max {res.vehicle.P_max:g} W")
    sat = res.sat_l | res.sat_r
    if sat.any():
        ax[2].fill_between(t, 0, 1, where=sat, transform=ax[2].get_xaxis_transform(), color="r", alpha=0.1, label="a drive at its limit")
    ax[2].set_ylabel("power U i [W]")
    ax[2].legend(fontsize=8, **OUTSIDE)
    ax[3].plot(t, res.u_l, "C0", label="left")
    ax[3].plot(t, res.u_r, "C1", label="right")
    ax[3].set_ylabel("voltage [V]")
    ax[3].set_xlabel("t [s]")
    fig.suptitle(f"closed-loop run: {res.program.name if res.program else ''}")
    out = [savefig(fig, d / f"{stem}_signals.png")]
    fig, axp = plt.subplots(figsize=(6, 6))
    axp.plot(res.x, res.y, label="path")
    axp.plot(res.x[:1], res.y[:1], "go", label="start")
    axp.plot(res.x[-1:], res.y[-1:], "rs", label="end")
    axp.legend(fontsize=8)
    axp.set_aspect("equal")
    axp.set_xlabel("x [m]")
    axp.set_ylabel("y [m]")
    axp.set_title("path (eq 3 integrated)")
    out.append(savefig(fig, d / f"{stem}_path.png"))
    return out


__all__ = ["plot_run"]
