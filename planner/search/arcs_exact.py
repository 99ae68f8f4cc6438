"""A route re-evaluated with the exact model: the records ``ArcModel.exact`` (samples every
few centimetres, energy, time, per-motor states, violations) and ``ArcModel.verify`` (every
limit's largest excess at the dense verification points) return, and the spacing of those
points.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skidsteer.model import power as PW
from skidsteer.model.limits import Violation

#: largest outer-wheel travel between a route's verification points [m]
VERIFY_DS_M = 0.005
#: largest heading step between a turn in place's verification points [rad]
VERIFY_DPSI_RAD = 0.01


@dataclass(frozen=True)
class RouteVerification:
    """A route evaluated with the exact model at every verification point.

    Attributes
    ----------
    points : int
        Points evaluated.
    spacing_m : float
        Largest outer-wheel travel between two points of a straight or an arc [m].
    turn_spacing_rad : float
        Largest heading step between two points of a turn in place [rad].
    max_excess_pct : dict of str to float
        Largest excess over each limit (``power``, ``voltage``, ``current``, ``speed``,
        ``total-power``) [%]; negative: headroom.
    chunk_excess_pct : ndarray (chunks,)
        The largest excess over any limit in each chunk [%].
    s, x, y, heading, pitch : ndarray (points,)
        Arc length [m], position [m], vehicle heading [rad] and grade along it [rad] at each point.
    terrain : ndarray of int (points,)
        Terrain index on the map.
    worst_pct : ndarray (points,)
        The largest excess over any limit at each point [%].
    peak_power_w : dict of str to float
        Largest power of each motor [W] (``left``, ``right``).
    chunk_peak_power_w : (ndarray, ndarray)
        Largest power of the left and the right motor in each chunk [W].
    """

    points: int
    spacing_m: float
    turn_spacing_rad: float
    max_excess_pct: dict[str, float]
    chunk_excess_pct: np.ndarray
    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    pitch: np.ndarray
    terrain: np.ndarray
    worst_pct: np.ndarray
    peak_power_w: dict[str, float] = field(default_factory=dict)
    chunk_peak_power_w: tuple[np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0))

    @property
    def worst_excess_pct(self) -> float:
        """The largest excess over any limit anywhere on the route [%]."""
        return max(self.max_excess_pct.values(), default=-100.0)

    def to_dict(self) -> dict[str, Any]:
        """The route JSON's ``verified`` object: ``points``, ``spacing_m``, ``turn_spacing_rad``,
        ``max_excess_pct``."""
        return {"points": self.points, "spacing_m": self.spacing_m, "turn_spacing_rad": self.turn_spacing_rad, "max_excess_pct": dict(self.max_excess_pct)}


@dataclass(frozen=True)
class ExactEvaluation:
    """A route re-evaluated with the exact model at samples every ``ds`` metres.

    Attributes
    ----------
    s, x, y, heading, curvature : ndarray (N,)
        Arc length [m], position [m], vehicle heading [rad] and geometric curvature [1/m]
        of each sample.
    speed : ndarray (N,)
        Signed linear speed [m/s] (0 in a turn in place, negative reversing).
    terrain, pitch : ndarray (N,)
        Terrain index on the map and grade along the heading [rad].
    left, right : MotorState
        Per-motor states (arrays (N,)): ``P`` the power each drive supplies (negative when
        generating); ``omega_l``, ``tau_l``, ``i_l``, ``u_l``, ``P_l`` and their ``_r`` read
        them.
    energy_j, time_s, length_m : float
        Energy drawn from the battery [J] (sigma unless the vehicle recovers power), time
        [s] and length [m] of the route.
    chunk_energy_j, chunk_time_s : ndarray (chunks,)
        The same per chunk.
    violations : tuple of Violation
        Every limit exceeded (empty: feasible).
    yaw_rate : ndarray (N,)
        Turn-in-place yaw rate [rad/s] (0 moving).
    """

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    speed: np.ndarray
    terrain: np.ndarray
    pitch: np.ndarray
    left: PW.MotorState
    right: PW.MotorState
    energy_j: float
    time_s: float
    length_m: float
    chunk_energy_j: np.ndarray
    chunk_time_s: np.ndarray
    violations: tuple[Violation, ...]
    yaw_rate: np.ndarray = field(default_factory=lambda: np.zeros(0))  # turn-in-place yaw rate [rad/s] (0 moving)

    @property
    def feasible(self) -> bool:
        """No limit violated."""
        return not self.violations

    @property
    def peak_power_w(self) -> dict[str, float]:
        """Largest power of each motor [W]: ``{"left", "right"}``."""
        return {"left": float(np.max(self.left.P)), "right": float(np.max(self.right.P))}


__all__ = ["ExactEvaluation", "RouteVerification", "VERIFY_DS_M", "VERIFY_DPSI_RAD"]
