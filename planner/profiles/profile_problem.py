"""A velocity-profile problem and its setup: the path, vehicle, objective and settings
(``ProfileProblem``), the constants of the NLP at its evaluation points (``node_data``: the
exact model's resistance torques, mass matrix and wheel-speed caps), and the path of a plan
(``path_of_plan``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import kinematics as K
from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.limits import limits_of

from ..routes.ground_path import GroundPath, PathGrid

Objective = Literal["time", "energy", "weighted"]
OBJECTIVES = ("time", "energy", "weighted")


@dataclass(frozen=True)
class ProfileProblem:
    """One velocity-profile problem.

    Attributes
    ----------
    path : GroundPath or PathGrid
        The path; a ``GroundPath`` is sampled at ``nodes`` nodes (default from its length).
    vehicle : Vehicle
    terrains : mapping str -> Terrain, optional
        Terrain of each name used by the path (default: the embedded terrains by name).
    objective : "time", "energy" or "weighted"
        ``weighted`` minimises ``E + weight_w * T``.
    deadline_s : float, optional
        Upper bound on the total time [s] (minimum energy under a deadline).
    weight_w : float
        Price of time [J/s = W] of the weighted objective (the JSON's ``time_cost_W``; as
        ``plan``'s ``weight_w``).
    v_start, v_end : float
        Speeds at the ends [m/s].
    accel_max, decel_max : float
        Bounds on the linear acceleration and deceleration [m/s^2] (``inf``: none).
    v_cap : float
        An extra cap on the linear speed [m/s] (``inf``: only the wheel-speed limit).
    """

    path: GroundPath | PathGrid
    vehicle: P.Vehicle
    terrains: Mapping[str, P.Terrain] | None = None
    objective: Objective = "time"
    nodes: int | None = None
    deadline_s: float | None = None
    weight_w: float = 10.0
    v_start: float = 0.0
    v_end: float = 0.0
    accel_max: float = math.inf
    decel_max: float = math.inf
    v_cap: float = math.inf
    law: str = "exponential"
    extra_nodes: tuple[float, ...] = ()  # arc lengths [m] added as nodes (refinement)
    #: a calibrated robot's effects in the objective and the limits (``model.robot.with_effects``:
    #: torques and electrical hooks; effects that change the loads are refused), their values,
    #: and the terrain their hooks see (the calibrated one)
    effects: tuple[Any, ...] = ()
    effect_values: Mapping[str, float] | None = None
    effect_terrain: P.Terrain | None = None

    def validated(self) -> "ProfileProblem":
        """The problem itself, after checking its settings.

        Returns
        -------
        ProfileProblem

        Raises
        ------
        InputError
            A setting out of range (``param`` names it).
        """
        if self.objective not in OBJECTIVES:
            raise InputError(f"objective {self.objective!r}: choose one of {', '.join(OBJECTIVES)}", param="objective")
        for name, val in (("v_start", self.v_start), ("v_end", self.v_end)):
            if not (math.isfinite(val) and val >= 0):
                raise InputError(f"{name} {val}: must be a finite speed >= 0 m/s", param=name)
        for name, val in (("accel_max", self.accel_max), ("decel_max", self.decel_max), ("v_cap", self.v_cap)):
            if math.isnan(val) or val <= 0:
                raise InputError(f"{name} {val}: must be > 0", param=name)
        if self.deadline_s is not None and not (math.isfinite(self.deadline_s) and self.deadline_s > 0):
            raise InputError(f"deadline_s {self.deadline_s}: must be a positive number of seconds", param="deadline_s")
        if not (math.isfinite(self.weight_w) and self.weight_w >= 0):
            raise InputError(f"weight_w {self.weight_w}: must be >= 0 W", param="weight_w")
        if self.nodes is not None and (int(self.nodes) != self.nodes or self.nodes < 3):
            raise InputError(f"nodes {self.nodes}: need an integer >= 3", param="nodes")
        if self.effects:
            from skidsteer.model.robot import refuse_loads, require_casadi

            refuse_loads(self.effects, "the profile's NLP")
            require_casadi(self.effects, self.vehicle, self.fx_terrain(), self.effect_values, where="profile")
        return self

    def fx_terrain(self) -> P.Terrain:
        """The terrain the effects' hooks see (``effect_terrain``, else the path's first)."""
        if self.effect_terrain is not None:
            return self.effect_terrain
        names = list(self.terrains or {}) or ["vinyl"]
        return self.terrain(names[0])

    def grid(self) -> PathGrid:
        """The nodes of the NLP.

        Returns
        -------
        PathGrid
            The path's grid: ``nodes`` equally spaced nodes plus the knots, zone ends and
            ``extra_nodes`` (a ``PathGrid`` given as the path is returned as it is).
        """
        if isinstance(self.path, PathGrid):
            return self.path
        return self.path.grid(self.nodes or self.path.default_nodes(), self.extra_nodes)

    def terrain(self, name: str) -> P.Terrain:
        """The terrain of a name on the path.

        Parameters
        ----------
        name : str

        Returns
        -------
        Terrain
            From ``terrains``, else the embedded terrain of that name.
        """
        if self.terrains and name in self.terrains:
            return self.terrains[name]
        return P.terrain(name, vehicle=self.vehicle)


@dataclass(frozen=True)
class NodeData:
    """Constants of the NLP (SI).

    Attributes
    ----------
    s : ndarray (N,)
        Node arc lengths [m].
    ds : ndarray (N-1,)
        Interval lengths [m].
    curvature, curvature_cmd : ndarray (N,)
        Geometric curvature and commanded curvature ``alpha kappa`` with the node's terrain
        [1/m].
    pitch : ndarray (N,)
        Grade [rad].
    terrain : tuple of str (N,)
    res_l, res_r : ndarray (N,)
        Resistance + gravity torque at the wheel for forward travel [N m] (speed independent).
    m_a, m_b : ndarray (N,)
        Mass-matrix diagonal and off-diagonal entries [kg m^2].
    v_wheel_cap : ndarray (N,)
        Linear speed at which a wheel reaches ``omega_max`` on either side of the node [m/s].
    e_s, e_kc, e_dkc, e_pitch : ndarray (3(N-1),)
        The evaluation points, in the order (start, middle, end) of each interval, all with
        the interval's terrain: arc length [m], commanded curvature [1/m], its slope along
        the path [1/m^2], grade [rad].
    e_terrain : tuple of str (3(N-1),)
    e_res_l, e_res_r, e_ma, e_mb, e_cap : ndarray (3(N-1),)
        Resistance + gravity [N m], mass matrix [kg m^2] and wheel-speed cap [m/s] there.
    """

    s: np.ndarray
    ds: np.ndarray
    curvature: np.ndarray
    curvature_cmd: np.ndarray
    pitch: np.ndarray
    terrain: tuple[str, ...]
    res_l: np.ndarray
    res_r: np.ndarray
    m_a: np.ndarray
    m_b: np.ndarray
    v_wheel_cap: np.ndarray
    e_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_kc: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_dkc: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_pitch: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_terrain: tuple[str, ...] = ()
    e_res_l: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_res_r: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_ma: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_mb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_cap: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _interleave(*cols: np.ndarray) -> np.ndarray:
    return np.stack(cols, axis=1).ravel()


def _unit_resistance(pb: ProfileProblem, names: Sequence[str], kc: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, ...]:
    """Resistance + gravity torques at unit forward speed, mass-matrix entries and the
    wheel-speed cap for each (terrain, commanded curvature, pitch) (exact model)."""
    veh = pb.vehicle
    res_l, res_r, m_a, m_b = (np.empty(kc.size) for _ in range(4))
    arr = np.array(names, dtype=object)
    for name in dict.fromkeys(names):
        tr = pb.terrain(name)
        sel = arr == name
        # unit forward speed: the resistance is the same at every speed > 0 (rate independence)
        wl, wr = K.wheel_speeds_from_curvature(np.ones(int(sel.sum())), kc[sel], veh.r, veh.B)
        rl, rr = D.resistance_torques(wl, wr, veh, tr, contact=D.Contact(pitch=pitch[sel], law=pb.law))  # type: ignore[arg-type]
        gl, gr = D.gravity_torques(veh, pitch[sel])
        res_l[sel], res_r[sel] = rl + gl, rr + gr
        M = D.mass_matrix(veh, tr.alpha)
        m_a[sel], m_b[sel] = M[0, 0], M[0, 1]
    wl1, wr1 = K.wheel_speeds_from_curvature(np.ones(kc.size), kc, veh.r, veh.B)
    return res_l, res_r, m_a, m_b, limits_of(veh).wheel_speed.speed_cap(wl1, wr1)


def node_data(problem: ProfileProblem, grid: PathGrid | None = None) -> NodeData:
    """Evaluate the model once per evaluation point (exact resistance torques, mass matrix).

    The evaluation points are both ends and the middle of every node interval, on the
    path's own curvature and grade.

    Parameters
    ----------
    problem : ProfileProblem
        The problem (path, vehicle, terrains, friction law).
    grid : PathGrid, optional
        The nodes; default ``problem.grid()``.

    Returns
    -------
    NodeData

    Raises
    ------
    InputError
        Fewer than 3 nodes, or node arc lengths that do not increase.
    """
    g = grid or problem.grid()
    n = g.n
    if n < 3:
        raise InputError(f"{getattr(problem.path, 'source', 'path')}: the path gives {n} nodes; need at least 3")
    s = g.s
    ds = np.diff(s)
    if not np.all(ds > 0):
        raise InputError(f"{getattr(problem.path, 'source', 'path')}: node arc lengths do not increase")
    e_s = _interleave(s[:-1], 0.5 * (s[:-1] + s[1:]), s[1:])
    mid = np.repeat(0.5 * (s[:-1] + s[1:]), 3)
    dsr = np.repeat(ds, 3)
    path = problem.path
    if isinstance(path, GroundPath):
        probe = e_s + 1e-9 * dsr * np.sign(mid - e_s)  # each end on its interval's side
        e_terr = path.terrain_at(mid)
        kap = path.curvature(probe)
        dkap = path.curvature_slope(e_s, toward=mid)
        e_pitch = path.pitch(probe)
    else:  # a bare grid: linear curvature and grade between nodes, the start node's terrain
        i0 = np.repeat(np.arange(n - 1), 3)
        u = np.tile([0.0, 0.5, 1.0], n - 1)
        kap = (1 - u) * g.curvature[i0] + u * g.curvature[i0 + 1]
        dkap = np.repeat(np.diff(g.curvature) / ds, 3)
        e_pitch = (1 - u) * g.pitch[i0] + u * g.pitch[i0 + 1]
        e_terr = tuple(g.terrain[i] for i in i0)
    alphas = {t: problem.terrain(t).alpha for t in dict.fromkeys(tuple(e_terr) + tuple(g.terrain))}  # one file read per name
    alpha = np.array([alphas[t] for t in e_terr])
    e_kc, e_dkc = alpha * kap, alpha * dkap
    e_res_l, e_res_r, e_ma, e_mb, e_cap = _unit_resistance(problem, e_terr, e_kc, e_pitch)
    n_alpha = np.array([alphas[t] for t in g.terrain])
    kc = n_alpha * g.curvature
    res_l, res_r, m_a, m_b, _ = _unit_resistance(problem, g.terrain, kc, g.pitch)
    cap = np.full(n, np.inf)
    cap[:-1] = np.minimum(cap[:-1], e_cap[0::3])
    cap[1:] = np.minimum(cap[1:], e_cap[2::3])
    return NodeData(s, ds, g.curvature, kc, g.pitch, g.terrain, res_l, res_r, m_a, m_b, cap,
                    e_s, e_kc, e_dkc, e_pitch, tuple(e_terr), e_res_l, e_res_r, e_ma, e_mb, e_cap)


def _stop_nodes(pb: ProfileProblem, nd: NodeData) -> np.ndarray:
    """Indices of the nodes where the path stops (turns in place, reversing)."""
    stops = getattr(pb.path, "stops", ())
    if not stops:
        return np.zeros(0, np.intp)
    idx = np.array([int(np.argmin(np.abs(nd.s - x))) for x in stops], np.intp)
    return idx[(idx > 0) & (idx < nd.s.size - 1)]



def path_of_plan(data: Mapping[str, Any], *, tmap: Any = None, source: str = "plan", transition_m: float | None = None) -> GroundPath:
    """The path of a plan, with the map's grade and terrain along it when ``tmap`` is given.

    Parameters
    ----------
    data : mapping
        ``skidsteer plan --json`` or ``PlanResult.to_dict``.
    tmap : TerrainMap, optional
    source : str
        Named in errors.
    transition_m : float, optional
        Length of the curvature transitions between segments [m].

    Returns
    -------
    GroundPath
    """
    from ..routes.ground_path import DEFAULT_TRANSITION_M, with_map
    from ..routes.ground_path_plan import from_plan

    path = from_plan(data, source=source, transition_m=DEFAULT_TRANSITION_M if transition_m is None else transition_m)
    return with_map(path, tmap) if tmap is not None else path


__all__ = ["OBJECTIVES", "ProfileProblem", "NodeData", "node_data", "path_of_plan"]
