"""The time-versus-energy Pareto front along one path, by the epsilon-constraint method:
minimum energy subject to ``T <= T_k`` for deadlines between the minimum time and the time
of the unconstrained minimum-energy profile (beyond which the front is flat: going slower
saves nothing).

What the model says (and this module measures on each path): friction torque does not
depend on speed, so work against resistance per metre is fixed by the path and the copper
loss per metre, ``R_e i^2 / v``, *falls* with speed. Slowing down on a cruise does not save
energy; what the energy-optimal profile changes is how hard it accelerates (copper loss at
high current, ``i^2``), how much kinetic energy it builds up that braking then throws away
(``sigma`` discards generated power), and, on power-limited turns and grades, nothing at all
(both profiles sit on the same limit). ``differences`` splits the energy gap by where it
arises along the path.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.status import ProfileStatus

from .profile import ProfileProblem, ProfileResult, solve_min_energy_at_time, solve_profile


@dataclass(frozen=True)
class ParetoFront:
    """Points (time [s], energy [J]) from the minimum-time to the minimum-energy profile.

    Attributes
    ----------
    min_time, min_energy : ProfileResult
        The two ends of the front.
    points : tuple of ProfileResult
        In order of increasing time limit.
    differences : dict
        The energy gap by cause (:func:`differences`).
    status : ProfileStatus
        ``OK``, or the status of the end profile that failed (``status_text`` then gives
        its JSON ``status``, e.g. ``"failed: <Ipopt reason>"``).
    """

    min_time: ProfileResult
    min_energy: ProfileResult
    points: tuple[ProfileResult, ...]
    differences: dict[str, Any] = field(default_factory=dict)
    status: ProfileStatus = ProfileStatus.OK

    @property
    def status_text(self) -> str:
        """The JSON ``status`` of the front."""
        if self.status == ProfileStatus.OK:
            return str(self.status)
        failed = self.min_time if not self.min_time.success else self.min_energy
        return failed.status_text

    def table(self) -> list[dict[str, Any]]:
        """One row per point (``pareto --json``'s points).

        Returns
        -------
        list of dict
            Time limit and result [s], energy [J] and its parts, peak power of each motor
            [W], status and solve time [s].
        """
        rows = []
        for r in self.points:
            ep = r.energy_parts
            rows.append(
                {
                    "time_limit_s": r.deadline_s,
                    "total_time_s": r.total_time_s,
                    "total_energy_J": r.total_energy_J,
                    "copper_J": ep.get("copper"),
                    "resistance_J": ep.get("resistance"),
                    "discarded_generation_J": ep.get("discarded_generation"),
                    "peak_P_l_W": float(np.max(r.P_l)) if r.success else None,
                    "peak_P_r_W": float(np.max(r.P_r)) if r.success else None,
                    "status": r.status_text,
                    "solve_time_s": r.solve_time_s,
                }
            )
        return rows

    def to_dict(self) -> dict[str, Any]:
        """The ``pareto --json`` object.

        Returns
        -------
        dict
        """
        return {
            "status": self.status_text,
            "min_time_s": self.min_time.total_time_s,
            "energy_at_min_time_J": self.min_time.total_energy_J,
            "min_energy_J": self.min_energy.total_energy_J,
            "time_at_min_energy_s": self.min_energy.total_time_s,
            "energy_saving_fraction": 1 - self.min_energy.total_energy_J / self.min_time.total_energy_J,
            "points": self.table(),
            "differences": self.differences,
        }


def _interval_energy(r: ProfileResult) -> np.ndarray:
    """Energy drawn in each interval [J] (N-1,)."""
    return r.interval_energy()


def differences(fast: ProfileResult, slow: ProfileResult, *, accel_tol: float = 0.02, curv_tol: float = 0.5) -> dict[str, Any]:
    """Where along the path the minimum-time profile spends more energy than the minimum-energy one.

    The gap is split by what the minimum-time profile is doing there: accelerating, braking,
    cruising on a turn (|commanded curvature| > ``curv_tol``), on a grade, or cruising
    straight. Also the steady energy per metre of the path's straightest and tightest nodes,
    the scale on which the *route* changes the energy.

    Parameters
    ----------
    fast, slow : ProfileResult
        The minimum-time and minimum-energy profiles.
    accel_tol : float
        |acceleration| [m/s^2] above which an interval accelerates or brakes.
    curv_tol : float
        |commanded curvature| [1/m] above which an interval turns.

    Returns
    -------
    dict
        ``energy_gap_J``, ``gap_by_phase_J``, ``fraction_of_path_same_speed``,
        ``resistance_work_per_m_J`` (``min``, ``max``) and a ``note``.
    """
    # per interval of the fast profile (refinement may have given the two different nodes:
    # the slow profile's cumulative energy is interpolated at the fast one's nodes)
    cum_slow = np.interp(fast.s, slow.s, np.concatenate([[0.0], np.cumsum(_interval_energy(slow))]))
    dE = _interval_energy(fast) - np.diff(cum_slow)
    nd = fast.nodes
    kc = np.abs((nd.curvature_cmd[:-1] + nd.curvature_cmd[1:]) / 2)
    grade = np.abs((nd.pitch[:-1] + nd.pitch[1:]) / 2) > 1e-3
    a = fast.a
    cls = np.where(a > accel_tol, "accelerating", np.where(a < -accel_tol, "braking", np.where(grade, "grade", np.where(kc > curv_tol, "turning", "cruising straight"))))
    by = {c: float(np.sum(dE[cls == c])) for c in ("accelerating", "braking", "turning", "grade", "cruising straight")}
    total = float(np.sum(dE))
    # power-limited stretches where both profiles sit on the same limit
    v_slow = np.sqrt(np.interp(fast.s, slow.s, slow.v**2))
    same = np.abs(fast.v - v_slow) <= 1e-3 * np.maximum(fast.v, 1e-3)
    # route scale: steady work against resistance per metre, straightest vs tightest node
    res = np.abs(nd.res_l) + np.abs(nd.res_r)
    veh = fast.problem.vehicle
    per_m = res / veh.r / veh.eta  # [J/m] mechanical part, speed-independent
    return {
        "energy_gap_J": total,
        "gap_by_phase_J": by,
        "fraction_of_path_same_speed": float(np.mean(same)),
        "resistance_work_per_m_J": {"min": float(np.min(per_m)), "max": float(np.max(per_m))},
        "note": (
            "positive gap = the minimum-time profile uses more energy there; the phases are those of the "
            "minimum-time profile. Work against resistance per metre does not depend on the speed, so its "
            "spread along the path (min..max) is what choosing another route can change."
        ),
    }


def pareto_front(problem: ProfileProblem, points: int = 8, progress: Callable[[int, int], None] | None = None) -> ParetoFront:
    """Epsilon-constraint sweep of minimum-energy profiles over ``points`` deadlines.

    The deadlines run from the minimum time to the time of the unconstrained
    minimum-energy profile; each solve is warm-started from the previous one.

    Parameters
    ----------
    problem : ProfileProblem
        The path and vehicle (its objective and deadline are replaced).
    points : int
        Number of deadlines, >= 2.
    progress : callable (done, total), optional
        Called with the number of deadlines solved and ``points`` as the sweep proceeds.

    Returns
    -------
    ParetoFront
        Its status is that of the minimum-time or minimum-energy solve when one of them
        fails (the front then holds only the minimum-time profile).

    Raises
    ------
    InputError
        ``points`` < 2.
    """
    if points < 2:
        raise InputError(f"points {points}: need at least 2", param="points")
    fast = solve_profile(replace(problem, objective="time", deadline_s=None))
    if not fast.success:
        return ParetoFront(fast, fast, (fast,), {}, status=fast.status)
    slow = solve_profile(replace(problem, objective="energy", deadline_s=None))
    if not slow.success:
        return ParetoFront(fast, slow, (fast,), {}, status=slow.status)
    T0, T1 = fast.total_time_s, slow.total_time_s
    out: list[ProfileResult] = []
    warm = None
    fr = np.linspace(0.0, 1.0, points)
    for k, f in enumerate(fr):
        # the first point: a hair above the minimum time, where the feasible set is not a point
        T = T0 * (1 + 1e-4) + f * max(T1 - T0 * (1 + 1e-4), 0.0)
        r = solve_min_energy_at_time(problem, T, warm=warm)
        if r.success:
            warm = r
        out.append(r)
        if progress:
            progress(k + 1, points)
    return ParetoFront(fast, slow, tuple(out), differences(fast, slow))


__all__ = ["ParetoFront", "pareto_front", "differences"]
