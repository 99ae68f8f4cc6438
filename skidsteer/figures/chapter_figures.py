"""The chapter's Figs. 4, 6-12, 17 and 18 drawn from the model (matplotlib, PNG); the runs
they show come from ``model.chapter`` and ``model.steady``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from skidsteer.model.chapter import ARC_RADIUS, ARC_SPEED, SWEEP_SPEED, fig18_run, fig18_summary
from skidsteer.model.params import Terrain, Vehicle
from skidsteer.model.steady import steady_state
from skidsteer.figures.plots import savefig, use_agg

XLABEL = r"commanded turning radius $\log_{10} r_c$ [m]"


def _sweep(vehicle: Vehicle, terrain: Terrain, speed: float, law: str = "exponential"):
    e = np.linspace(-0.7, 4.0, 236)
    return e, steady_state(vehicle, terrain, speed, 10.0**e, law=law)  # type: ignore[arg-type]


class _Sheet:
    """Where the figures go, and the transition radii marked on some of them."""

    def __init__(self, out: Path, r_lower: float | None, r_upper: float | None) -> None:
        self.out, self.r_lower, self.r_upper = out, r_lower, r_upper
        self.files: list[str] = []

    def save(self, fig: Any, name: str) -> None:
        self.files.append(savefig(fig, self.out / name))

    def marks(self, ax: Any) -> None:
        for r, lab in ((self.r_lower, r"$\underline{r}$"), (self.r_upper, r"$\bar{r}$")):
            if r and np.isfinite(r):
                ax.axvline(np.log10(r), color="0.6", ls=":", lw=1)
                # inside the axes, beside the line: above them it would run into the title
                ax.text(np.log10(r), 0.97, " " + lab, transform=ax.get_xaxis_transform(), ha="left", va="top")


def make_figures(vehicle: Vehicle, terrain: Terrain, out: Path, r_lower: float | None = None, r_upper: float | None = None, fig18: Any = None) -> list[str]:
    """Draw the chapter's figures into ``out``.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The model.
    out : Path
        The folder (it exists).
    r_lower, r_upper : float, optional
        The inner motor's transition radii [m] (``model.chapter.characteristics``), marked
        on Figs. 8 and 11.
    fig18 : SimResult, optional
        The Fig. 18 closed-loop run (default: ``model.chapter.fig18_run``).

    Returns
    -------
    list of str
        The PNG files written.
    """
    use_agg()
    sheet = _Sheet(Path(out), r_lower, r_upper)
    _steady_figures(vehicle, terrain, sheet)
    _fig17(vehicle, terrain, sheet)
    _fig18(vehicle, terrain, fig18 if fig18 is not None else fig18_run(vehicle, terrain), sheet)
    return sheet.files


def _steady_figures(vehicle: Vehicle, terrain: Terrain, sheet: _Sheet) -> None:
    """Figs. 4 and 6-12: the steady-state sweep over the commanded radius."""
    import matplotlib.pyplot as plt

    e, st = _sweep(vehicle, terrain, SWEEP_SPEED)
    _, sc = _sweep(vehicle, terrain, SWEEP_SPEED, "coulomb")
    xl = XLABEL
    sub = f"{vehicle.name} on {terrain.name}, {SWEEP_SPEED} m/s CCW steady state"
    save, marks = sheet.save, sheet.marks

    # Fig 4: resistance torque, exponential (9) vs Coulomb (24)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(e, st.left.tau, "b-", label="inner, exponential (9)")
    ax.plot(e, st.right.tau, "r-", label="outer, exponential (9)")
    ax.plot(e, sc.left.tau, "b--", label="inner, Coulomb (24)")
    ax.plot(e, sc.right.tau, "r--", label="outer, Coulomb (24)")
    ax.set(xlabel=xl, ylabel="resistance torque [N m]", title="Fig. 4 resistance torque\n" + sub)
    ax.axhline(0, color="k", lw=0.5)
    ax.legend(fontsize=8)
    save(fig, "fig04_resistance_torque.png")

    # Fig 6: wheel torques
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(e, st.left.tau, "b-", label=r"inner $\tau_l$")
    ax.plot(e, st.right.tau, "r-", label=r"outer $\tau_r$")
    ax.axhline(0, color="k", lw=0.5)
    ax.set(xlabel=xl, ylabel="wheel torque [N m]", title="Fig. 6 steady-state wheel torques\n" + sub)
    ax.legend()
    save(fig, "fig06_torques.png")

    # Fig 7: wheel angular velocities
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(e, st.left.omega, "b-", label=r"inner $\omega_l$")
    ax.plot(e, st.right.omega, "r-", label=r"outer $\omega_r$")
    ax.set(xlabel=xl, ylabel="wheel angular velocity [rad/s]", title="Fig. 7 wheel angular velocities\n" + sub)
    ax.legend()
    save(fig, "fig07_wheel_speeds.png")

    # Fig 8: per-motor power, exponential vs Coulomb
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(e, st.left.P, "b-", label="inner, exponential")
    ax.plot(e, st.right.P, "r-", label="outer, exponential")
    ax.plot(e, sc.left.P, "b--", label="inner, Coulomb")
    ax.plot(e, sc.right.P, "r--", label="outer, Coulomb")
    ax.axhline(0, color="k", lw=0.5)
    ax.set(xlabel=xl, ylabel="motor power [W]", title="Fig. 8 motor power (39), (45)\n" + sub)
    ax.legend(fontsize=8)
    marks(ax)
    save(fig, "fig08_motor_power.png")

    # Fig 9: vehicle power (47)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(e, st.P_total, "k-", label="exponential")
    ax.plot(e, sc.P_total, "k--", label="Coulomb")
    ax.set(xlabel=xl, ylabel=r"$P = \sigma(P_l) + \sigma(P_r)$ [W]", title="Fig. 9 vehicle power (47)\n" + sub)
    ax.legend()
    save(fig, "fig09_vehicle_power.png")

    # Figs 10, 11: total, mechanical, electrical parts per motor
    for num, side, name in ((10, st.right, "outer"), (11, st.left, "inner")):
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(e, side.P, "k-", label="total")
        ax.plot(e, side.P_m, "g--", label=r"mechanical $\tau\omega/\eta$")
        ax.plot(e, side.P_e, "m-.", label=r"electrical $R_e i^2$")
        ax.axhline(0, color="k", lw=0.5)
        ax.set(xlabel=xl, ylabel="power [W]", title=f"Fig. {num} {name} motor power parts\n" + sub)
        ax.legend()
        if num == 11:
            marks(ax)
        save(fig, f"fig{num}_{name}_power_parts.png")

    # Fig 12: mechanical and electrical percentages of the vehicle's power
    fig, ax = plt.subplots(figsize=(6, 4))
    tot = st.left.P + st.right.P
    ax.plot(e, 100 * (st.left.P_m + st.right.P_m) / tot, "g-", label="mechanical")
    ax.plot(e, 100 * (st.left.P_e + st.right.P_e) / tot, "m-", label="electrical")
    ax.set(xlabel=xl, ylabel="share of P_l + P_r [%]", title="Fig. 12 mechanical vs electrical power\n" + sub)
    ax.legend()
    save(fig, "fig12_power_percentages.png")


def _fig17(vehicle: Vehicle, terrain: Terrain, sheet: _Sheet) -> None:
    """Fig. 17: per-motor power at the arc speed against the drive's limit."""
    import matplotlib.pyplot as plt

    xl = XLABEL
    # Fig 17: per-motor power at 0.7 m/s against the 51 W limit
    e17, s17 = _sweep(vehicle, terrain, ARC_SPEED)
    a = steady_state(vehicle, terrain, ARC_SPEED, ARC_RADIUS)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(e17, s17.left.P, "b-", label="inner")
    ax.plot(e17, s17.right.P, "r-", label="outer")
    ax.axhline(vehicle.P_max, color="k", ls="--", label=f"per-side limit {vehicle.P_max:g} W")
    ax.plot([np.log10(ARC_RADIUS)] * 2, [a.left.P[0], a.right.P[0]], "ks", mfc="none", ms=8, label=f"{ARC_RADIUS} m")
    ax.axhline(0, color="k", lw=0.5)
    ax.set(xlabel=xl, ylabel="motor power [W]", title=f"Fig. 17 power at {ARC_SPEED} m/s vs drive limit\n{vehicle.name} on {terrain.name}")
    ax.legend(fontsize=8)
    sheet.save(fig, "fig17_power_limit_0p7.png")


def _fig18(vehicle: Vehicle, terrain: Terrain, sim: Any, sheet: _Sheet) -> None:
    """Fig. 18: closed loop, the outer wheel cannot reach its command under its power limit."""
    import matplotlib.pyplot as plt

    # Fig 18: closed loop, the outer wheel cannot reach its command under its 51 W limit
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    a1.plot(sim.t, sim.cmd_omega_r, "r--", label="outer commanded")
    a1.plot(sim.t, sim.omega_r, "r-", label="outer simulated")
    a1.plot(sim.t, sim.cmd_omega_l, "b--", label="inner commanded")
    a1.plot(sim.t, sim.omega_l, "b-", label="inner simulated")
    a1.set(ylabel="wheel speed [rad/s]", title=f"Fig. 18 closed loop, {ARC_SPEED} m/s at {ARC_RADIUS} m\n{vehicle.name} on {terrain.name}")
    a1.legend(fontsize=8)
    a2.plot(sim.t, sim.P_r, "r-", label="outer")
    a2.plot(sim.t, sim.P_l, "b-", label="inner")
    a2.axhline(vehicle.P_max, color="k", ls="--", label=f"limit {vehicle.P_max:g} W")
    a2.set(xlabel="time [s]", ylabel="drive power [W]")
    a2.legend(fontsize=8)
    sheet.save(fig, "fig18_closed_loop_0p7.png")


__all__ = ["make_figures", "fig18_run", "fig18_summary"]  # the runs re-exported from model.chapter
