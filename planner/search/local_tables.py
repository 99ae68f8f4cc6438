"""The edge tables of the local planner: the steady feasible speeds and motor powers of every
(terrain, curvature, grade) row, built once per planner from the model's fast path, and the
raster cells they are looked up in; which candidate radii are drivable at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from skidsteer.model import power as PW
from skidsteer.model.dynamics import gravity_torques
from skidsteer.model.kinematics import wheel_speeds_from_curvature
from skidsteer.model.traction import traction_grade
from skidsteer.model.steady import turn_in_place_wheel_speeds

from .arcs_rates import MIN_SPEED, TURN_RATE_MAX, rate_grid
from .arcs import ArcModel
from ...model.limits import speed_interval

@dataclass(frozen=True)
class EdgeTables:
    """Everything the local planner's inner loop looks up, as flat numpy arrays.

    The steady torques on a piece depend only on the terrain, the piece's curvature (one of
    the map's candidate radii, left or right, or straight: a finite set) and the grade, and
    enter every limit and the energy affinely in the speed (see ``arcs``). So, per terrain
    ``k``, curvature id ``c`` (0 straight, ``1 + i`` left at ``radii[i]``, ``1 + n + i``
    right; ``tip_ccw``/``tip_cw`` a turn in place per unit yaw rate; ``rev0 + c`` the same
    curvature driven backwards) and grade ``g`` on a grid of spacing <= ``DG`` (the map's
    steepest grade at most), ``table[(k * n_curv + c) * n_grade + j]`` holds ``lo, hi``
    (feasible speeds [m/s], margin applied), and ``a_l, c_l, a_r, c_r`` with each motor's
    power ``P = a v + c`` [W] (``a`` in J/m, ``c`` in W). Built once per ``LocalPlanner``
    with the model's fast path (``FastModel.resistance``, ``speed_interval``); the grade is
    rounded to the grid (error <= DG/2 = 0.00025 in grade, ~0.004 N m of gravity torque; a
    turn in place's top yaw rate is steep in the grade: ~0.5 % per 0.00025 on asphalt).

    Attributes
    ----------
    table : array, shape (n_terrain * n_curv * n_grade, 6)
    n_terrain, n_curv, n_grade : int
    g_max, inv_dg : float
        Steepest grade of the grid [-] and 1 / its spacing.
    x0, y0, inv_res : float
        The raster's corner [m] and 1 / its cell size [1/m].
    nx, ny : int
    free, terrain, gx, gy : array, shape (ny * nx,)
        The raster's cells, flattened.
    recover : bool
        The vehicle recovers regenerated power.
    tip_ccw, tip_cw, rev0 : int
        Curvature ids of the turns in place and of the first backwards row.
    """

    table: np.ndarray  # (n_terrain * n_curv * n_grade, 6)
    n_terrain: int
    n_curv: int
    n_grade: int
    g_max: float
    inv_dg: float
    x0: float
    y0: float
    inv_res: float
    nx: int
    ny: int
    free: np.ndarray  # (ny * nx,) bool
    terrain: np.ndarray  # (ny * nx,) intp
    gx: np.ndarray  # (ny * nx,) dz/dx
    gy: np.ndarray
    recover: bool
    #: curvature ids of a turn in place CCW and CW: their rows are per unit *yaw rate*
    #: (``lo, hi`` [rad/s], ``a`` [J/rad], ``c`` [W]); the last two ids of ``n_curv``
    tip_ccw: int = -1
    tip_cw: int = -1
    #: curvature id of the first backwards row (straight backwards; + forward id)
    rev0: int = -1
    #: with the robot's effects: the rates [m/s or rad/s] of ``e_grid`` (geometric) ...
    rate_grid: np.ndarray | None = None
    #: ... and each row's energy per unit [J/m or J/rad] at them, from the steady states
    #: with every effect (``ArcModel.rate_table``); ``lo, hi`` then come from the same
    #: states (``ArcModel.rate_bounds``) and the ``a, c`` columns are not used
    e_grid: np.ndarray | None = None

    DG = 0.0005

    def free_at(self, x: float, y: float) -> bool:
        """Whether the raster cell under a point is free.

        Parameters
        ----------
        x, y : float
            Point [m].

        Returns
        -------
        bool
            False outside the raster.
        """
        i = math.floor((x - self.x0) * self.inv_res)
        j = math.floor((y - self.y0) * self.inv_res)
        return 0 <= i < self.nx and 0 <= j < self.ny and bool(self.free[j * self.nx + i])

    #: most grade rows of a table (per terrain and curvature): a vehicle that could drive
    #: grades beyond ``N_GRADE_MAX * DG / 2`` gets a coarser grade spacing, not a larger table
    N_GRADE_MAX = 20_001
    #: pitch samples [rad] of the search for the steepest drivable grade
    N_PITCH_SCAN = 801

    @staticmethod
    def _rows(model: ArcModel, kap: np.ndarray, pitch: np.ndarray, grid: np.ndarray | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per terrain, the rows ``lo, hi, a_l, c_l, a_r, c_r`` of every curvature id (outer)
        at every pitch (inner); with a rate ``grid`` (the robot's effects) ``lo, hi`` from the
        rate table, the affine columns zero, and per terrain the energy rows on the grid."""
        veh = model.vehicle
        out = []
        e_out: list[np.ndarray] = []
        for k, fm in enumerate(model.fast):
            kc = model.alpha[k] * kap
            # turn in place at unit yaw rate, CCW then CW (curvature ids len(kap), +1);
            # then backwards (ids rev0 + forward id): speed -v on travel curvature kappa is
            # the vehicle's commanded curvature -alpha kappa at speed -v
            tl1, tr1 = turn_in_place_wheel_speeds(veh, model.map.terrains[k], np.array([1.0, -1.0]))
            fl, fr = wheel_speeds_from_curvature(1.0, kc, veh.r, veh.B)
            bl, br = wheel_speeds_from_curvature(-1.0, -kc, veh.r, veh.B)
            w1l = np.repeat(np.concatenate([fl, tl1, bl]), len(pitch))
            w1r = np.repeat(np.concatenate([fr, tr1, br]), len(pitch))
            p = np.tile(pitch, 2 * len(kap) + 2)
            tl, tr = fm.resistance(w1l, w1r, p)
            grav, _ = gravity_torques(veh, p)
            tl, tr = tl + grav, tr + grav
            if grid is not None:  # the effects: tabulated on rates, the limits on what is drawn
                tid = np.full(w1l.shape, k, np.intp)
                e, feas = model.rate_table(tid, w1l, w1r, p, grid)
                lo, hi = model.rate_bounds(tid, w1l, w1r, p, grid, feas)
                e_out.append(e)
                out.append(np.column_stack([lo, hi] + [np.zeros(lo.shape)] * 4))
                continue
            lo, hi = speed_interval(veh, w1l, w1r, tl, tr, 1.0 - model.margin)
            # power = a v + c per motor: mechanical part per m/s of speed, copper part
            out.append(np.column_stack([lo, hi, PW.mechanical_power(tl, w1l, veh), PW.electrical_power(tl, veh), PW.mechanical_power(tr, w1r, veh), PW.electrical_power(tr, veh)]))
        return out, e_out

    @classmethod
    def drivable_grade(cls, model: ArcModel, kap: np.ndarray) -> float:
        """The steepest grade [-] (uphill or downhill) the tables must hold, at most the map's.

        A grade is drivable when it is within the traction limit of some terrain of the map,
        ``tan p <= mu + c_rr`` (``model.traction.traction_grade``, the rule ``check`` applies to
        the terrain under each point), and some piece
        (any terrain, curvature, direction, or a turn in place) is drivable there at some
        speed within every motor limit. The result is the steepest drivable grade plus one
        scan step: the tables' edge rows, which then stand for every steeper grade, are
        no-go. So no table grows with the map's slopes (a 50 m step in a DEM).

        Parameters
        ----------
        model : ArcModel
        kap : array
            The travel curvatures [1/m] of the table (straight, left, right).

        Returns
        -------
        float
        """
        p_map = float(model.map.max_slope) if model.map.has_elevation else 0.0
        if p_map <= 0.0:
            return 0.0
        g_traction = max(traction_grade(t) for t in model.map.terrains)  # the one traction rule (check applies it per terrain)
        p_lim = min(p_map, math.atan(g_traction))
        pitch = np.linspace(-p_lim, p_lim, cls.N_PITCH_SCAN)
        ok = np.zeros(len(pitch), bool)
        # the chapter's model bounds the table (the effects' rate tables over every scanned
        # grade would cost more than the table itself)
        for r in cls._rows(model, kap, pitch)[0]:
            lo, hi = r[:, 0], r[:, 1]
            ok |= (hi >= np.maximum(lo, MIN_SPEED)).reshape(-1, len(pitch)).any(axis=0)
        if not ok.any():
            return 0.0
        step = float(pitch[1] - pitch[0])
        return math.tan(min(float(np.max(np.abs(pitch[ok]))) + step, p_map))

    @classmethod
    def build(cls, model: ArcModel, radii_m: Sequence[float], rate_top: float = TURN_RATE_MAX) -> "EdgeTables":
        """The tables of a model's map for the candidate radii.

        The grade grid spans the drivable grades only (:meth:`drivable_grade`); a sample on a
        steeper cell takes the grid's edge row, which is then marked infeasible. Its size is
        bounded (``N_GRADE_MAX``) whatever the map's slopes.

        Parameters
        ----------
        model : ArcModel
        radii_m : sequence of float
            Candidate turning radii [m] (geometric, positive).
        rate_top : float
            With the robot's effects: the highest rate tabulated [m/s and rad/s] (the speed
            cap or more).

        Returns
        -------
        EdgeTables
        """
        veh = model.vehicle
        kap = np.array([0.0] + [1.0 / r for r in radii_m] + [-1.0 / r for r in radii_m])
        g_map = math.tan(model.map.max_slope) if model.map.has_elevation else 0.0
        g_max = min(cls.drivable_grade(model, kap), g_map) if g_map > 0 else 0.0
        truncated = g_max < g_map
        n_grade = 1 if g_max == 0 else min(2 * math.ceil(g_max / cls.DG) + 1, cls.N_GRADE_MAX)
        if truncated and n_grade == 1:  # nothing drivable on any slope: flat rows only, the grid's one row no-go
            n_grade, g_max = 3, cls.DG
        grades = np.linspace(-g_max, g_max, n_grade)
        grid = rate_grid(rate_top) if model.effects else None
        rows, e_rows = cls._rows(model, kap, np.arctan(grades), grid)
        if truncated:  # the edge rows stand for every steeper grade: no-go
            for r in rows:
                edge = r.reshape(-1, n_grade, 6)
                edge[:, [0, -1], 0] = np.inf
                edge[:, [0, -1], 1] = -np.inf
        rs = model.raster
        ny, nx = rs.free.shape
        return cls(
            np.vstack(rows), len(model.fast), 2 * len(kap) + 2, n_grade, g_max, (n_grade - 1) / (2 * g_max) if n_grade > 1 else 0.0,
            rs.x0, rs.y0, 1.0 / rs.res_m, nx, ny, rs.free.ravel().copy(), rs.terrain.ravel().astype(np.intp), rs.gx.ravel().copy(), rs.gy.ravel().copy(),
            bool(veh.recover_regen), len(kap), len(kap) + 1, len(kap) + 2, grid, np.vstack(e_rows) if e_rows else None,
        )

    def moving_rows(self) -> np.ndarray:
        """Mask of the table rows of driving pieces (not turns in place)."""
        c = (np.arange(len(self.table)) // self.n_grade) % self.n_curv
        return (c != self.tip_ccw) & (c != self.tip_cw)


#: actual turning radii [m] the planner chooses from when a map lists no ``radii_m``
#: (geometric steps over the range a skid-steered vehicle drives, from far below B/2 to
#: nearly straight; ``drivable_radii`` keeps those drivable on some terrain of the map)
FREE_RADII_M = (0.1, 0.15, 0.25, 0.4, 0.6, 1.0, 1.6, 2.5, 4.0)


def drivable_radii(model: ArcModel, candidates: Sequence[float] = FREE_RADII_M) -> tuple[float, ...]:
    """The candidate radii drivable on flat ground of at least one of the map's terrains.

    Drivable: at some speed within every limit (margin kept), by the fast path.

    Parameters
    ----------
    model : ArcModel
    candidates : sequence of float
        Geometric turning radii [m].

    Returns
    -------
    tuple of float
        The drivable candidates, in their order.
    """
    veh = model.vehicle
    kap = np.array([1.0 / r for r in candidates])
    ok = np.zeros(len(kap), bool)
    for k, fm in enumerate(model.fast):
        w1l, w1r = wheel_speeds_from_curvature(1.0, model.alpha[k] * kap, veh.r, veh.B)
        tl, tr = fm.resistance(w1l, w1r, np.zeros(len(kap)))
        lo, hi = speed_interval(veh, w1l, w1r, tl, tr, 1.0 - model.margin)
        ok |= hi >= np.maximum(lo, MIN_SPEED)
    return tuple(r for r, o in zip(candidates, ok) if o)


__all__ = ["EdgeTables", "FREE_RADII_M", "drivable_radii"]
