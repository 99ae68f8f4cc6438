"""The outcome of one plan: :class:`PlanResult` (status, route, its exact re-evaluation and
verification, the planner's statistics) with its :class:`Segment` stretches, and the JSON
object ``skidsteer plan --json`` prints of them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skidsteer.model.status import PlanStatus

from .arcs_exact import ExactEvaluation
from .arcs_pieces import Piece
from ..world.maps_model import TerrainMap
from ..routes.route import Segment

Pose3 = tuple[float, float, float]


@dataclass(frozen=True)
class PlanResult:
    """Outcome of one plan.

    Attributes
    ----------
    status : PlanStatus
        ``OK`` (JSON ``"ok"``) or ``NO_FEASIBLE_ROUTE`` (``"no feasible route"``).
    objective, planner, map_name : str
    start, goal : (float, float, float)
        x [m], y [m], heading [rad].
    message : str
        Why there is no route, or which limit the exact model finds exceeded.
    weight_w, speed_mps : float or None
        The weighted objective's price of time [J/s]; the fixed speed [m/s].
    poses : tuple of poses
        The planner's route through its states.
    pieces, speeds : tuple
        The route rebuilt by the local planner, and each chunk's speed [m/s] (a turn in
        place's: its yaw rate [rad/s]).
    planner_cost : float
        The objective by the fast path (what the planner minimised).
    fast : dict
        Energy [J], time [s] and length [m] by the fast path.
    exact : ExactEvaluation or None
        The exact model's re-evaluation.
    segments : tuple of Segment
    stats, limits : dict
        The planner's statistics; the vehicle's limits.
    verified : dict, optional
        How the route was verified (``points``, ``spacing_m``, ``turn_spacing_rad``,
        ``max_excess_pct``, ``repaired_chunks``, ``peak_power_w``; ``RouteVerification``;
        ``min_clearance_m``: the least gap between the robot disc and any bound, obstacle or
        no-go area on the exact map, every ``clearance_spacing_m`` along the route).
    map_file : str or None
        The map's TOML file when it is not an embedded map (``maps.map_file``), so that a
        plan JSON finds its map again.
    """

    status: str
    objective: str
    planner: str
    map_name: str
    start: Pose3
    goal: Pose3
    message: str = ""
    weight_w: float | None = None
    speed_mps: float | None = None
    poses: tuple[Pose3, ...] = ()
    pieces: tuple[Piece, ...] = ()
    speeds: tuple[float, ...] = ()
    planner_cost: float = math.inf  # the objective by the fast path (what OMPL minimised)
    fast: dict[str, float] = field(default_factory=dict)  # energy/time/length by the fast path
    exact: ExactEvaluation | None = None
    segments: tuple[Segment, ...] = ()
    stats: dict[str, Any] = field(default_factory=dict)
    limits: dict[str, float] = field(default_factory=dict)
    verified: dict[str, Any] | None = None
    map_file: str | None = None

    @property
    def ok(self) -> bool:
        """A route was found."""
        return self.status == PlanStatus.OK

    def terrains_crossed(self, tmap: TerrainMap) -> dict[str, float]:
        """Metres of route on each terrain (exact samples).

        Parameters
        ----------
        tmap : TerrainMap

        Returns
        -------
        dict of str to float
            Terrain name -> length [m], terrains not crossed left out.
        """
        if self.exact is None:
            return {}
        ex = self.exact
        ds = np.diff(np.concatenate([[0.0], ex.s])) if len(ex.s) else np.zeros(0)
        ds = np.full(len(ex.s), ex.length_m / max(len(ex.s), 1))
        out: dict[str, float] = {}
        for k, name in enumerate(tmap.terrain_names()):
            m = float(np.sum(ds[ex.terrain == k]))
            if m > 0:
                out[name] = m
        return out

    def to_dict(self, tmap: TerrainMap | None = None) -> dict[str, Any]:
        """The plan as the JSON object ``skidsteer plan --json`` prints.

        Parameters
        ----------
        tmap : TerrainMap, optional
            The map, for the terrain metres and the grade summary.

        Returns
        -------
        dict
        """
        ex = self.exact
        d: dict[str, Any] = {
            "status": self.status,
            "message": self.message,
            "objective": self.objective,
            "weight_w": self.weight_w,
            "planner": self.planner,
            "scenario": self.map_name,
            **({"map_file": self.map_file} if self.map_file else {}),
            "start": {"x": self.start[0], "y": self.start[1], "heading": self.start[2]},
            "goal": {"x": self.goal[0], "y": self.goal[1], "heading": self.goal[2]},
            "speed_policy": "fixed" if self.speed_mps is not None else "fastest feasible per segment",
            "speed_mps": self.speed_mps,
            "limit_w": self.limits.get("P_max", math.nan),
            "limits": self.limits,
            "stats": self.stats,
        }
        if ex is None:
            d.update({"length_m": None, "time_s": None, "energy_j": None, "peak_power_w": None, "segments": []})
            return d
        gain = float(np.ptp(tmap.elevation(ex.x, ex.y))) if tmap is not None and len(ex.x) else 0.0
        d.update(
            {
                "length_m": ex.length_m,
                "time_s": ex.time_s,
                "energy_j": ex.energy_j,
                "peak_power_w": dict(self.verified["peak_power_w"]) if self.verified else ex.peak_power_w,
                "verified": self.verified,
                "feasible": ex.feasible,
                "violations": [v.to_dict() for v in ex.violations],
                "planner_estimate": {"cost": self.planner_cost, **self.fast},
                "terrain_m": self.terrains_crossed(tmap) if tmap is not None else {},
                "grade": {
                    "max_uphill_rad": float(np.max(ex.pitch)) if len(ex.pitch) else 0.0,
                    "max_downhill_rad": float(-np.min(ex.pitch)) if len(ex.pitch) else 0.0,
                    "elevation_range_m": gain,
                    "climb_m": float(np.sum(np.maximum(np.diff(tmap.elevation(ex.x, ex.y)), 0.0))) if tmap is not None and len(ex.x) > 1 else 0.0,
                },
                "radii_used_m": sorted({round(abs(p.radius_m), 6) for p in self.pieces if math.isfinite(p.radius_m)}),
                "poses": [list(p) for p in self.poses],
                "segments": [s.to_dict() for s in self.segments],
            }
        )
        return d


__all__ = ["Segment", "PlanResult"]
