"""Longitudinal sliding friction of each side: the shear-stress / shear-displacement law (9)
integrated over the four contact patches (10-23), and the Coulomb alternative (24).

This module is the one place where the shear-displacement integral lives.

Geometry (chapter Fig. 3). Body frame x to the right, y forward, origin at the centre. Each
side has a front patch ``C/2 <= y <= L/2`` and a rear patch ``-L/2 <= y <= -C/2``, each of
width ``b`` centred on the wheel line ``x = +-B/2``. The tread moves backward relative to the
body at speed ``w = r*omega``; a tread element enters the patch at its leading edge (the front
edge when ``w > 0``, the rear edge for a reversing wheel) and has been in contact for
``t = s/|w|`` where ``s`` is its distance from that edge.

Stable closed form. With the yaw rate ``phidot`` and ``phi = phidot*t`` the rotation since
entry, the chapter's displacements (14)-(15), (17)-(18) are rewritten without the turning
radius ``R`` (which is infinite on a straight line and makes ``R*(cos(phi)-1)`` cancel):

    j_X = sgn(w) s (cos(phi)-1)/phi - 2 (X - X_icr) sin^2(phi/2) - y sin(phi)
    j_Y = (X - X_icr) sin(phi) + sgn(w) s (sin(phi)/phi - 1) - 2 y sin^2(phi/2)

where ``X`` is the element's lateral coordinate and ``X_icr = +-alpha*B/2`` the lateral
coordinate of that side's tread ICR (eq 2 for a symmetric vehicle). Expanding R*(...) with
``v_y = R*phidot`` recovers (14)-(15) exactly. The sliding velocity of the element is
``phidot*(-y, X - X_icr)`` (eq 11), so the friction direction is R-free too.

Wheel at rest. When ``w = 0`` and the body turns, an element never leaves the patch: the shear
displacement grows without bound and the friction is fully developed (``1 - exp(-j/K) = 1``).
Likewise when an element has been in contact for more than half a revolution of the body
(``|phi| > pi``), the closed-form displacement, which measures a chord, would shrink again;
the friction is taken as fully developed there (the displacement then exceeds ``2*(|X - X_icr|)``,
hundreds of K on any real vehicle). This is the only place where the chapter's formula is
extended, and only for an almost stationary tread.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Literal

import numpy as np

from .backend import NUMPY, Backend, backend_of, safe_div
from .errors import InputError

FrictionLaw = Literal["exponential", "coulomb"]
FRICTION_LAWS = ("exponential", "coulomb")


@dataclass(frozen=True)
class Quadrature:
    """Tensor Gauss-Legendre rule on each patch.

    The along-patch rule is graded towards the leading edge (where the shear stress builds up
    over a few K) by the substitution ``s = S*u**grade``.

    Attributes
    ----------
    nx : int
        Nodes across the tread width.
    ny : int
        Nodes along the patch.
    grade : float
        Exponent of the grading (1: plain Gauss-Legendre).
    """
    nx: int = 3
    ny: int = 8
    grade: float = 2.0

    def __post_init__(self) -> None:
        if self.nx < 1 or self.ny < 1:
            raise InputError(f"quadrature needs at least one node in each direction (nx={self.nx}, ny={self.ny})", param="quadrature")


DEFAULT_QUADRATURE = Quadrature()
FINE_QUADRATURE = Quadrature(nx=12, ny=160)


@lru_cache(maxsize=64)
def _unit_rule(q: Quadrature) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes on the unit square: (xi in [-1/2, 1/2], u in [0, 1] graded, weights)."""
    gx, wx = np.polynomial.legendre.leggauss(q.nx)
    gy, wy = np.polynomial.legendre.leggauss(q.ny)
    xi = gx / 2.0
    u = (gy + 1.0) / 2.0  # in (0, 1)
    # s/S = u**grade, ds = grade*u**(grade-1) du
    s = u**q.grade
    ws = wy / 2.0 * q.grade * u ** (q.grade - 1.0)
    XI, S = np.meshgrid(xi, s, indexing="ij")
    W = np.outer(wx / 2.0, ws)
    return XI.ravel(), S.ravel(), W.ravel()


def patch_nodes(B: float, b: float, L: float, C: float, side: int, leading_front: bool, q: Quadrature):
    """Quadrature nodes of one side's two patches for one direction of tread motion.

    Parameters
    ----------
    B, b, L, C : float
        Track, tread width, wheelbase and patch gap [m] (chapter Fig. 2).
    side : int
        -1 left, +1 right.
    leading_front : bool
        The tread moves forward (its leading edge is the front of each patch).
    q : Quadrature
        The quadrature rule.

    Returns
    -------
    X, y, s, weight, is_front : ndarray (M,)
        Node coordinates [m], distance from the leading edge ``s`` [m], area weights [m^2]
        and whether the node is on the front patch.
    """
    xi, su, w = _unit_rule(q)
    S = (L - C) / 2.0  # patch length along y
    X = side * B / 2.0 + xi * b
    out = []
    for front in (True, False):
        lo, hi = (C / 2.0, L / 2.0) if front else (-L / 2.0, -C / 2.0)
        # leading edge: the front edge of each patch for a forward-moving tread
        y = hi - su * S if leading_front else lo + su * S
        out.append((X, y, su * S, w * b * S, np.full(X.shape, front)))
    return tuple(np.concatenate([o[i] for o in out]) for i in range(5))


@dataclass(frozen=True)
class _SideNodes:
    X: np.ndarray
    y_fwd: np.ndarray
    y_rev: np.ndarray
    s: np.ndarray
    wgt: np.ndarray
    front: np.ndarray  # 1.0 front patch, 0.0 rear
    dX: np.ndarray  # lateral offset from this side's tread ICR
    ey_fwd: np.ndarray
    ey_rev: np.ndarray


@lru_cache(maxsize=256)
def _side_nodes(B: float, b: float, L: float, C: float, side: int, alpha: float, q: Quadrature) -> _SideNodes:
    X, y_fwd, s, wgt, front = patch_nodes(B, b, L, C, side, True, q)
    _, y_rev, _, _, _ = patch_nodes(B, b, L, C, side, False, q)
    dX = X - side * alpha * B / 2.0
    return _SideNodes(X, y_fwd, y_rev, s, wgt, front.astype(float), dX, dX / np.hypot(y_fwd, dX), dX / np.hypot(y_rev, dX))


def sliding_friction_side(
    omega_l: Any,
    omega_r: Any,
    side: int,
    *,
    r: float,
    B: float,
    b: float,
    L: float,
    C: float,
    alpha: float,
    mu: Any,
    K: Any,
    p_front: Any,
    p_rear: Any,
    law: FrictionLaw = "exponential",
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    xp: Backend | None = None,
) -> Any:
    """Longitudinal sliding friction F_f [N] on one side (eq 19 right, eq 22 left).

    Positive F_f resists forward rotation of that side's wheels (it enters the resistance
    torque as ``r*(F_f + f_r)``, eqs 20 and 23).

    Parameters
    ----------
    omega_l, omega_r : array_like (N,) or CasADi scalar
        Wheel angular speeds [rad/s].
    side : {-1, +1}
        -1 left, +1 right.
    r, B, b, L, C : float
        Wheel radius, vehicle width, tread width and patch distances [m].
    alpha : float
        Expansion factor (eq 2).
    mu, K : float
        Friction coefficient and shear deformation modulus [m] of this side.
    p_front, p_rear : float or array_like (N,)
        Normal pressure on the front and rear patch [Pa].
    law : {"exponential", "coulomb"}
        Shear stress ``p mu (1 - exp(-j/K))`` (9) or ``p mu`` (24).
    quadrature : Quadrature
        Gauss-Legendre rule of the integral over each patch.
    xp : Backend, optional
        Array back end (numpy or CasADi); default: the one of the inputs.

    Returns
    -------
    F_f : ndarray (N,) or CasADi expression
        Sliding friction force on the side [N].
    """
    if law not in FRICTION_LAWS:
        raise InputError(f"unknown friction law {law!r}; use one of {FRICTION_LAWS}", param="law")
    xp = xp or backend_of(omega_l, omega_r, mu, K, p_front, p_rear)
    args = dict(side=side, r=r, B=B, b=b, L=L, C=C, alpha=alpha, law=law, quadrature=quadrature, xp=xp)
    if xp.name != "numpy":
        return _friction_block(omega_l, omega_r, mu, K, p_front, p_rear, **args)
    # numpy: blocks of points keep the (points x nodes) temporaries in cache; parameters that
    # are scalars stay scalars (node-only weights, a matrix-vector product per block)
    vals = [np.asarray(a, float) for a in (omega_l, omega_r, mu, K, p_front, p_rear)]
    shape = np.broadcast_shapes(*(v.shape for v in vals))
    n = int(np.prod(shape)) if shape else 1
    flat = [float(v) if v.ndim == 0 else np.broadcast_to(v, shape).ravel() for v in vals]
    flat[0], flat[1] = (np.broadcast_to(vals[k], shape).ravel() for k in (0, 1))
    if n <= _BLOCK:
        return _friction_block(*flat, **args).reshape(shape)
    out = np.empty(n)
    for k in range(0, n, _BLOCK):
        out[k : k + _BLOCK] = _friction_block(*(a if isinstance(a, float) else a[k : k + _BLOCK] for a in flat), **args)
    return out.reshape(shape)


_BLOCK = 128


def _friction_block(omega_l, omega_r, mu, K, p_front, p_rear, *, side, r, B, b, L, C, alpha, law, quadrature, xp):
    P = xp.points
    mu_, K_, pf, pr = P(mu), P(K), P(p_front), P(p_rear)
    sh = _shear_block(omega_l, omega_r, side=side, r=r, B=B, b=b, L=L, C=C, alpha=alpha, quadrature=quadrature, xp=xp, coulomb=law == "coulomb")
    N = xp.nodes
    # pressure x area weight of each node, times the friction direction
    pw_ey = xp.where(N(sh.nodes.front) > 0.5, pf, pr) * N(sh.nodes.wgt) * sh.ey
    if law == "coulomb":
        factor = 1.0
    else:
        # 1 - exp(-j/K) as -expm1(-j/K): j/K ~ 1e-11 near straight motion would lose digits
        factor = xp.where(sh.developed, 1.0, -xp.expm1(-sh.j / K_))
    # F_f = -sum p mu factor sign(phidot) e_y dA over the nodes
    if xp.name == "numpy" and np.ndim(pw_ey) == 1:  # node-only weights: one matrix-vector product
        total = factor @ pw_ey if np.ndim(factor) == 2 else np.full(sh.phidot.shape[0], float(np.sum(pw_ey)))
        return -np.sign(sh.phidot[:, 0]) * np.reshape(mu_, -1) * total
    return xp.sum_nodes((-xp.sign(sh.phidot) * mu_) * (pw_ey * factor))


@dataclass(frozen=True)
class _Shear:
    """The K-independent part of one side's friction at a block of points: the shear
    displacement j [m] of every node, where friction is fully developed, and the sliding
    direction e_y (node-only when every point's tread runs the same way)."""

    nodes: _SideNodes
    phidot: Any  # yaw rate [rad/s], points
    ey: Any
    j: Any
    developed: Any


def _shear_block(omega_l, omega_r, *, side, r, B, b, L, C, alpha, quadrature, xp, coulomb=False) -> _Shear:
    P = xp.points
    wl, wr = P(omega_l), P(omega_r)
    w = r * (wr if side > 0 else wl)  # tread speed of this side [m/s]
    phidot = r * (wr - wl) / (alpha * B)  # eq (3)
    # Forward and reversing treads have different leading edges: the node sets share their
    # (X, s, weight) and differ only in y, chosen per operating point. The sliding direction
    # phidot*(-y, dX) (eq 11) depends on the nodes only; the longitudinal friction opposes
    # its y part, e_y = dX/|(y, dX)|.
    nd = _side_nodes(B, b, L, C, side, alpha, quadrature)
    N = xp.nodes
    fwd = w >= 0
    if xp.name == "numpy" and bool(np.all(fwd)):  # the common case: no per-point selection
        yn, ey = nd.y_fwd, nd.ey_fwd
    elif xp.name == "numpy" and not bool(np.any(fwd)):
        yn, ey = nd.y_rev, nd.ey_rev
    else:
        yn = xp.where(fwd, N(nd.y_fwd), N(nd.y_rev))
        ey = xp.where(fwd, N(nd.ey_fwd), N(nd.ey_rev))
    if coulomb:  # Coulomb's law needs no displacement
        return _Shear(nd, phidot, ey, None, None)
    sn = N(nd.s)
    aw = xp.fabs(w)
    sg_s = xp.sign(w) * sn  # signed distance travelled by the tread since entry [m]
    # A (nearly) resting tread, |w| < 1e-12 |phidot| m: every element more than ~1e-11 m
    # from the leading edge has turned by more than pi, so all nodes are fully developed.
    # Deciding it per point first keeps phidot/|w| finite (no overflow as |w| -> 0).
    all_developed = xp.fabs(phidot) * 1e-12 > aw
    ratio = safe_div(xp, phidot, xp.where(all_developed, 0.0, aw))
    phi = ratio * sn  # body rotation since the element entered
    h = xp.sin(phi / 2.0)
    # cos(phi/2) >= 0 wherever it matters (|phi| <= pi; beyond, the friction is fully
    # developed and the displacement unused), so numpy takes it from h: one sine, not two
    c = np.sqrt(1.0 - h * h) if xp.name == "numpy" else xp.cos(phi / 2.0)
    sin_phi = 2.0 * h * c
    hh = 2.0 * h * h  # 1 - cos(phi)
    dXn = N(nd.dX)
    c1, s1 = _c1_s1(xp, phi, hh, sin_phi)
    jX = sg_s * c1 - dXn * hh - yn * sin_phi
    jY = dXn * sin_phi + sg_s * s1 - yn * hh
    # a 1e-200 m^2 floor keeps d(sqrt)/dj finite for CasADi on a straight line, far below
    # any displacement that matters (j ~ 1e-16 m at R ~ 1e15 m)
    j = xp.sqrt(jX * jX + jY * jY + 1e-200)
    developed = _or(xp, all_developed, xp.fabs(phi) > math.pi)
    return _Shear(nd, phidot, ey, j, developed)


@dataclass(frozen=True)
class ShearField:
    """The shear displacement of every quadrature node of one side at many operating points.

    Numpy arrays, kept so that the friction for any K, mu and pressures costs only the
    exponential and a weighted sum (a fit that varies K re-uses it). Build with
    ``shear_field``.

    Attributes
    ----------
    blocks : tuple
        The displacements, in blocks of operating points.
    """
    blocks: tuple[_Shear, ...]

    def patch_friction(self, K: float) -> tuple[np.ndarray, np.ndarray]:
        """Front- and rear-patch sliding friction at shear modulus ``K``, exactly as
        ``sliding_friction_side``.

        Parameters
        ----------
        K : float
            Shear deformation modulus [m].

        Returns
        -------
        front, rear : ndarray (N,)
            Friction [N per Pa of pressure] at mu = 1.
        """
        out_f, out_r = [], []
        for sh in self.blocks:
            nd = sh.nodes
            factor = np.where(sh.developed, 1.0, -np.expm1(-sh.j / K))
            sgn = -np.sign(sh.phidot[:, 0])
            for weights, out in ((nd.front * nd.wgt, out_f), ((1.0 - nd.front) * nd.wgt, out_r)):
                w_ey = weights * sh.ey
                out.append(sgn * (factor @ w_ey if np.ndim(w_ey) == 1 else np.sum(factor * w_ey, axis=-1)))
        return np.concatenate(out_f), np.concatenate(out_r)


def shear_field(omega_l: Any, omega_r: Any, side: int, *, r: float, B: float, b: float, L: float, C: float, alpha: float, quadrature: Quadrature = DEFAULT_QUADRATURE) -> ShearField:
    """The K-independent shear displacements of one side at many wheel speeds.

    Parameters
    ----------
    omega_l, omega_r : array_like (N,)
        Wheel speeds [rad/s].
    side : int
        -1 left, +1 right.
    r, B, b, L, C : float
        Wheel radius, track, tread width, wheelbase and patch gap [m].
    alpha : float
        The terrain's expansion factor.
    quadrature : Quadrature
        Gauss-Legendre rule of the integral over each patch.

    Returns
    -------
    ShearField
    """
    wl = np.ravel(np.asarray(omega_l, float))
    wr = np.ravel(np.asarray(omega_r, float))
    geo = dict(side=side, r=r, B=B, b=b, L=L, C=C, alpha=alpha, quadrature=quadrature, xp=NUMPY)
    return ShearField(tuple(_shear_block(wl[k : k + _BLOCK], wr[k : k + _BLOCK], **geo) for k in range(0, wl.size, _BLOCK)))


def _c1_s1(xp: Backend, phi: Any, hh: Any, sin_phi: Any) -> tuple[Any, Any]:
    """(cos(phi) - 1)/phi and sin(phi)/phi - 1, finite at phi = 0 and without cancellation.

    The first is -(2 sin^2(phi/2))/phi: no cancellation, only 0/0 at phi = 0 to avoid. The
    second cancels for small phi (it is ~ -phi^2/6): a Taylor series below |phi| < 1e-2
    (truncation ~1e-16 relative)."""
    zero = phi == 0
    c1 = -hh / xp.where(zero, 1.0, phi)
    small = xp.fabs(phi) < 1e-2
    p2 = phi * phi
    s1 = xp.where(small, p2 * (p2 / 120.0 - 1.0 / 6.0), sin_phi / xp.where(small, 1.0, phi) - 1.0)
    return c1, s1


def _or(xp: Backend, a: Any, b: Any) -> Any:
    if xp.name == "numpy":
        return a | b
    import casadi as ca

    return ca.logic_or(a, b)


__all__ = [
    "Quadrature",
    "DEFAULT_QUADRATURE",
    "FINE_QUADRATURE",
    "FRICTION_LAWS",
    "sliding_friction_side",
    "shear_field",
    "ShearField",
    "patch_nodes",
]
