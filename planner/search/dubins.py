"""Dubins words (shortest forward paths of bounded curvature, Dubins 1957) computed in
Python, because OMPL's Python path objects do not expose the segment types.

A word is three pieces ``L``/``S``/``R`` (left arc, straight, right arc) at one turning
radius. ``dubins_words`` returns all admissible words between two poses, shortest first;
the tests check the shortest against OMPL's own ``DubinsStateSpace.distance`` and every
word by integrating it to the goal pose. Formulas: Shkel & Lumelsky (2001), in the
normalised frame where the start is at the origin and the goal at distance ``d`` on the x
axis (lengths in units of the radius).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from skidsteer.model.errors import SolverError
from skidsteer.model.kinematics import arc_pose

TWO_PI = 2.0 * math.pi


def mod2pi(a: float) -> float:
    """Angle reduced to [0, 2 pi) [rad].

    Parameters
    ----------
    a : float
        An angle [rad], any value.

    Returns
    -------
    float
        ``a`` modulo 2 pi, in [0, 2 pi) [rad].
    """
    return a - TWO_PI * math.floor(a / TWO_PI)


@dataclass(frozen=True)
class DubinsWord:
    """One Dubins word at one turning radius.

    Attributes
    ----------
    types : str
        Piece types, e.g. ``"LSR"`` (left arc, straight, right arc).
    lengths_m : (float, float, float)
        Length of each piece [m].
    radius_m : float
        Turning radius [m].
    """

    types: str  # e.g. "LSR"
    lengths_m: tuple[float, float, float]
    radius_m: float

    @property
    def length_m(self) -> float:
        """Total length [m]."""
        return sum(self.lengths_m)

    def curvatures(self) -> tuple[float, float, float]:
        """Signed geometric curvature of each piece [1/m] (left positive)."""
        k = 1.0 / self.radius_m
        return tuple(k if t == "L" else -k if t == "R" else 0.0 for t in self.types)  # type: ignore[return-value]


def _normalised(start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float) -> tuple[float, float, float]:
    """Shkel & Lumelsky's frame: the distance in radii, and both headings from the bearing."""
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    d = math.hypot(dx, dy) / radius_m
    th = mod2pi(math.atan2(dy, dx)) if d > 0 else 0.0
    return d, mod2pi(start[2] - th), mod2pi(goal[2] - th)


def _words(d: float, a: float, b: float) -> list[tuple[str, float, float, float]]:
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    out = []
    # LSL
    tmp = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
    if tmp >= 0.0:
        th = math.atan2(cb - ca, d + sa - sb)
        out.append(("LSL", mod2pi(-a + th), math.sqrt(tmp), mod2pi(b - th)))
    # RSR
    tmp = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
    if tmp >= 0.0:
        th = math.atan2(ca - cb, d - sa + sb)
        out.append(("RSR", mod2pi(a - th), math.sqrt(tmp), mod2pi(-b + th)))
    # LSR
    tmp = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
    if tmp >= 0.0:
        p = math.sqrt(tmp)
        th = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out.append(("LSR", mod2pi(-a + th), p, mod2pi(-mod2pi(b) + th)))
    # RSL
    tmp = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
    if tmp >= 0.0:
        p = math.sqrt(tmp)
        th = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out.append(("RSL", mod2pi(a - th), p, mod2pi(b - th)))
    # RLR
    tmp = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1.0:
        p = mod2pi(TWO_PI - math.acos(tmp))
        t = mod2pi(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        out.append(("RLR", t, p, mod2pi(a - b - t + p)))
    # LRL
    tmp = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1.0:
        p = mod2pi(TWO_PI - math.acos(tmp))
        t = mod2pi(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
        out.append(("LRL", t, p, mod2pi(mod2pi(b) - a - t + p)))
    return out


def dubins_words(start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float) -> list[DubinsWord]:
    """All admissible Dubins words from ``start`` to ``goal``, shortest first.

    Parameters
    ----------
    start, goal : (float, float, float)
        Poses (x [m], y [m], heading [rad]).
    radius_m : float
        Turning radius [m].

    Returns
    -------
    list of DubinsWord
    """
    words = [DubinsWord(w, (t * radius_m, p * radius_m, q * radius_m), radius_m) for w, t, p, q in _words(*_normalised(start, goal, radius_m))]
    words.sort(key=lambda w: w.length_m)
    return words


def shortest_word(start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float) -> DubinsWord:
    """The shortest Dubins word from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : (float, float, float)
        Poses (x [m], y [m], heading [rad]).
    radius_m : float
        Turning radius [m].

    Returns
    -------
    DubinsWord
    """
    words = dubins_words(start, goal, radius_m)
    if not words:  # cannot happen for Dubins (LSL or RSR always exists for finite d)
        raise SolverError("no Dubins word")
    return words[0]


def shortest(start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float) -> tuple[str, float, float, float]:
    """The shortest word as a plain tuple, for the local planner's inner loop.

    No objects are made for the words it discards.

    Parameters
    ----------
    start, goal : (float, float, float)
        Poses (x [m], y [m], heading [rad]).
    radius_m : float
        Turning radius [m].

    Returns
    -------
    (str, float, float, float)
        ``(types, l0, l1, l2)``, lengths [m].
    """
    t, l0, l1, l2 = _shortest(*_normalised(start, goal, radius_m))
    return t, l0 * radius_m, l1 * radius_m, l2 * radius_m


def shortest_radii(start: tuple[float, float, float], goal: tuple[float, float, float], radii_m: Sequence[float]) -> list[tuple[str, float, float, float]]:
    """:func:`shortest` at each of several radii, with the same arithmetic.

    The bearing and both headings in Shkel & Lumelsky's frame (and their sines and cosines)
    do not depend on the radius, so they are computed once.

    Parameters
    ----------
    start, goal : (float, float, float)
        Poses (x [m], y [m], heading [rad]).
    radii_m : sequence of float
        Turning radii [m].

    Returns
    -------
    list of (str, float, float, float)
        Per radius ``(types, l0, l1, l2)``, lengths [m].
    """
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    h = math.hypot(dx, dy)
    th = mod2pi(math.atan2(dy, dx))
    moving = (mod2pi(start[2] - th), mod2pi(goal[2] - th))
    still = (mod2pi(start[2]), mod2pi(goal[2]))  # d == 0: the bearing is taken as 0
    trig: dict[bool, tuple[float, ...]] = {}
    out = []
    for r in radii_m:
        d = h / r
        key = d > 0
        ab = trig.get(key)
        if ab is None:
            a, b = moving if key else still
            ab = trig[key] = (a, b, math.sin(a), math.sin(b), math.cos(a), math.cos(b), math.cos(a - b))
        t, l0, l1, l2 = _shortest_trig(d, *ab)
        out.append((t, l0 * r, l1 * r, l2 * r))
    return out


def _shortest(d: float, a: float, b: float) -> tuple[str, float, float, float]:
    """``min(_words(d, a, b))`` by total length (the first of equal ones, in ``_words``'s
    order), with the same arithmetic, without building the other words (the local planner
    asks for a dozen per motion)."""
    return _shortest_trig(d, a, b, math.sin(a), math.sin(b), math.cos(a), math.cos(b), math.cos(a - b))


def _shortest_trig(d: float, a: float, b: float, sa: float, sb: float, ca: float, cb: float, cab: float) -> tuple[str, float, float, float]:
    """:func:`_shortest` given the sines and cosines of the headings and of their difference."""
    floor, atan2, sqrt = math.floor, math.atan2, math.sqrt
    best = ("", 0.0, 0.0, 0.0)
    top = math.inf
    dd = d * d
    # LSL
    tmp = 2.0 + dd - 2.0 * cab + 2.0 * d * (sa - sb)
    if tmp >= 0.0:
        th = atan2(cb - ca, d + sa - sb)
        u, v = -a + th, b - th
        u, p, v = u - TWO_PI * floor(u / TWO_PI), sqrt(tmp), v - TWO_PI * floor(v / TWO_PI)
        if u + p + v < top:
            top, best = u + p + v, ("LSL", u, p, v)
    # RSR
    tmp = 2.0 + dd - 2.0 * cab + 2.0 * d * (sb - sa)
    if tmp >= 0.0:
        th = atan2(ca - cb, d - sa + sb)
        u, v = a - th, -b + th
        u, p, v = u - TWO_PI * floor(u / TWO_PI), sqrt(tmp), v - TWO_PI * floor(v / TWO_PI)
        if u + p + v < top:
            top, best = u + p + v, ("RSR", u, p, v)
    # LSR
    tmp = -2.0 + dd + 2.0 * cab + 2.0 * d * (sa + sb)
    if tmp >= 0.0:
        p = sqrt(tmp)
        th = atan2(-ca - cb, d + sa + sb) - atan2(-2.0, p)
        u = -a + th
        bm = b - TWO_PI * floor(b / TWO_PI)
        v = -bm + th
        u, v = u - TWO_PI * floor(u / TWO_PI), v - TWO_PI * floor(v / TWO_PI)
        if u + p + v < top:
            top, best = u + p + v, ("LSR", u, p, v)
    # RSL
    tmp = -2.0 + dd + 2.0 * cab - 2.0 * d * (sa + sb)
    if tmp >= 0.0:
        p = sqrt(tmp)
        th = atan2(ca + cb, d - sa - sb) - atan2(2.0, p)
        u, v = a - th, b - th
        u, v = u - TWO_PI * floor(u / TWO_PI), v - TWO_PI * floor(v / TWO_PI)
        if u + p + v < top:
            top, best = u + p + v, ("RSL", u, p, v)
    # RLR
    tmp = (6.0 - dd + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1.0:
        p = mod2pi(TWO_PI - math.acos(tmp))
        t = mod2pi(a - atan2(ca - cb, d - sa + sb) + p / 2.0)
        v = mod2pi(a - b - t + p)
        if t + p + v < top:
            top, best = t + p + v, ("RLR", t, p, v)
    # LRL
    tmp = (6.0 - dd + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1.0:
        p = mod2pi(TWO_PI - math.acos(tmp))
        t = mod2pi(-a - atan2(ca - cb, d + sa - sb) + p / 2.0)
        v = mod2pi(mod2pi(b) - a - t + p)
        if t + p + v < top:
            top, best = t + p + v, ("LRL", t, p, v)
    if not best[0]:  # cannot happen for finite inputs (LSL or RSR always exists)
        raise SolverError("no Dubins word")
    return best


def propagate(pose: tuple[float, float, float], curvature: float, length: float) -> tuple[float, float, float]:
    """Pose after driving ``length`` [m] at constant geometric curvature [1/m].

    Parameters
    ----------
    pose : (float, float, float)
        Start pose (x [m], y [m], heading [rad]).
    curvature : float
        Signed geometric curvature [1/m] (left positive, 0 straight).
    length : float
        Arc length [m].

    Returns
    -------
    (float, float, float)
        End pose, by :func:`skidsteer.model.kinematics.arc_pose`.
    """
    return arc_pose(pose[0], pose[1], pose[2], length, curvature * length)


__all__ = ["DubinsWord", "dubins_words", "shortest_word", "shortest", "shortest_radii", "propagate", "mod2pi"]
